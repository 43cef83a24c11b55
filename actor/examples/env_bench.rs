//! Environment steps per second against raw physics steps per second of the same worlds, in one run.
//!
//! `cargo run --release -p hover-actor --example env_bench -- [num_envs] [policy_steps] [rounds] [engine]`
//! (engine `rapier`, the default, or `mujoco` with `--features mujoco`).
//!
//! The environment's work beyond physics (reference sampling, kinematics, observations, rewards,
//! terminations, resets) is the overhead printed at the end; the target is at most 15 %.

use std::sync::Arc;
use std::time::Instant;

use hover_actor::env::{EnvConfig, VecEnv};
use hover_actor::sim::{simulator, Engine, PhysicsParams, SimConfig};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let num_envs: usize = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(16);
    let policy_steps: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(200);
    let engine: Engine = args.get(4).map(|s| s.parse()).transpose()?.unwrap_or_default();
    let model = RobotModel::h1();
    let config = EnvConfig {
        num_envs,
        seed: 1,
        sim: SimConfig {
            engine,
            ..SimConfig::default()
        },
        ..EnvConfig::default()
    };
    let decimation = config.sim.decimation;
    let library = Arc::new(builtin::library());
    println!(
        "{engine}: {num_envs} environments, {policy_steps} policy steps, {} threads",
        rayon::current_num_threads()
    );

    // Small random actions: the robots move, fall now and then, and reset, as in training.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let actions: Vec<Vec<f32>> = (0..policy_steps)
        .map(|_| {
            (0..num_envs * model.num_joints())
                .map(|_| rng.random_range(-0.3f32..0.3))
                .collect()
        })
        .collect();

    // Rounds alternate between the two so that both see the same machine load; the fastest round of
    // each is reported (interference only ever slows a round down).
    let rounds: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(5);
    let mut env = VecEnv::new(&model, &config, library)?;
    let mut worlds = (0..num_envs)
        .map(|_| simulator(&model, &config.sim, &PhysicsParams::nominal(&model)))
        .collect::<Result<Vec<_>, _>>()?;
    let standing = RobotState::default_standing(&model);
    let (mut env_seconds, mut raw_seconds, mut episodes) = (f64::INFINITY, f64::INFINITY, 0);
    for _ in 0..rounds {
        let start = Instant::now();
        for a in &actions {
            episodes += env.step(a)?.finished.len();
        }
        env_seconds = env_seconds.min(start.elapsed().as_secs_f64());

        let start = Instant::now();
        for (step, a) in actions.iter().enumerate() {
            worlds
                .par_iter_mut()
                .zip(a.par_chunks(model.num_joints()))
                .try_for_each(|(sim, action)| {
                    // Restart fallen robots as the environment would, so both run comparable states.
                    if step % 50 == 0 {
                        sim.set_state(&standing)?;
                    }
                    let targets: Vec<f64> = model
                        .joints
                        .iter()
                        .zip(action)
                        .map(|(j, a)| j.default_position + 0.25 * f64::from(*a))
                        .collect();
                    sim.step_control(&targets)
                })?;
        }
        raw_seconds = raw_seconds.min(start.elapsed().as_secs_f64());
    }
    let env_physics_rate = (num_envs * policy_steps * decimation) as f64 / env_seconds;
    let raw_physics_rate = (num_envs * policy_steps * decimation) as f64 / raw_seconds;

    println!(
        "environment: {:.0} env steps/s ({:.0} physics steps/s), {episodes} episodes ended",
        env_physics_rate / decimation as f64,
        env_physics_rate
    );
    println!("raw physics: {:.0} physics steps/s", raw_physics_rate);
    let timing = env.timing();
    println!(
        "inside the environment, same worlds: step time / physics time = {:.3} (overhead {:.1} %)",
        timing.total.as_secs_f64() / timing.physics.as_secs_f64(),
        (timing.total.as_secs_f64() / timing.physics.as_secs_f64() - 1.0) * 100.0
    );
    println!(
        "wall clock, environment / separate standing worlds: {:.3} (overhead {:.1} %)",
        env_seconds / raw_seconds,
        (env_seconds / raw_seconds - 1.0) * 100.0
    );
    Ok(())
}
