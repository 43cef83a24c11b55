//! How far the PD controller alone sags from a clip: a zero residual action (targets on the reference's
//! next frame), no randomisation, one clip from its start. Prints, every `every` policy steps, the joint
//! errors q − q_ref, the pelvis height error and the mean keypoint error, until the episode ends.
//!
//! `cargo run --release -p hover-actor --example pd_sag -- [clip] [policy_steps] [every] [oracle.safetensors]`
//!
//! The error a trained residual policy must cancel is what this prints at the first steps, before the
//! robot starts to fall. With an oracle's `policy.safetensors` (trained with `env.action = "reference"`),
//! its mean action is played instead of zero: where the trained policy holds the robot.

use std::sync::Arc;

use hover_actor::env::{ActionTargets, EnvConfig, VecEnv};
use hover_core::motion::builtin;
use hover_core::policy::MlpPolicy;
use hover_core::randomization::RandomizationConfig;
use hover_core::robot::RobotModel;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let clip = args.get(1).cloned().unwrap_or_else(|| "stand_0".into());
    let steps: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(50);
    let every: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(5);
    let policy = args
        .get(4)
        .map(|path| MlpPolicy::from_safetensors(&std::fs::read(path)?).map_err(Box::<dyn std::error::Error>::from))
        .transpose()?;
    let model = RobotModel::h1();
    let config = EnvConfig {
        num_envs: 1,
        action: ActionTargets::Reference,
        random_start: false,
        randomization: RandomizationConfig::off(),
        ..EnvConfig::default()
    };
    let library = Arc::new(builtin::library().with_prefixes(std::slice::from_ref(&clip))?);
    let mut env = VecEnv::new(&model, &config, library)?;
    let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    let ankle = model
        .keypoints
        .iter()
        .position(|k| k.name == "left_ankle_link")
        .ok_or("no left_ankle_link keypoint")?;
    println!(
        "reference pelvis z {:.3} m, left ankle z {:.3} m",
        env.reference(0).root.translation.z,
        env.reference(0).keypoint_positions[ankle].z
    );
    println!(
        "step  height_err_mm  ankle_z_err_mm  mean_keypoint_err_mm  {}",
        names.join(" ")
    );
    let mut actions = vec![0.0f32; model.num_joints()];
    for step in 0..steps {
        if let Some(policy) = &policy {
            actions = policy.forward(&env.buffers().teacher, 1)?;
        }
        if step % every == 0 {
            let robot = env.robot_state(0);
            let reference = env.reference(0);
            let frame = hover_core::state::MotionFrame::from_state(&model, robot);
            let keypoint_err = frame
                .keypoint_positions
                .iter()
                .zip(&reference.keypoint_positions)
                .map(|(a, b)| (*a - *b).length())
                .sum::<f64>()
                / frame.keypoint_positions.len() as f64;
            let joint_err: Vec<String> = robot
                .q
                .iter()
                .zip(&reference.q)
                .map(|(q, r)| format!("{:+.3}", q - r))
                .collect();
            println!(
                "{step:>4}  {:>13.1}  {:>14.1}  {:>20.1}  {}",
                (robot.root.translation.z - reference.root.translation.z) * 1e3,
                (frame.keypoint_positions[ankle].z - reference.keypoint_positions[ankle].z) * 1e3,
                keypoint_err * 1e3,
                joint_err.join(" ")
            );
        }
        let buffers = env.step(&actions)?;
        if let Some((_, stats)) = buffers.finished.first() {
            println!("episode ended at step {}: {:?}", step + 1, stats.reason);
            break;
        }
    }
    Ok(())
}
