//! Why episodes end under a fixed policy: a histogram of end reasons and mean lengths.
//!
//! `cargo run --release -p hover-actor --example episode_ends -- [num_envs] [policy_steps] [action_std] [clip prefixes,comma,separated]`
//!
//! With `action_std = 0` the robot holds the default pose offset by nothing: the reference-free baseline
//! a trained policy must beat.

use std::collections::BTreeMap;
use std::sync::Arc;

use hover_actor::env::{EnvConfig, VecEnv};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;
use rand::{Rng, SeedableRng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let num_envs: usize = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(16);
    let steps: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(500);
    let std: f32 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0.0);
    let prefixes: Vec<String> = args
        .get(4)
        .map(|s| s.split(',').map(str::to_string).collect())
        .unwrap_or_default();
    let model = RobotModel::h1();
    let config = EnvConfig {
        num_envs,
        ..EnvConfig::default()
    };
    let mut env = VecEnv::new(&model, &config, Arc::new(builtin::library().with_prefixes(&prefixes)?))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut reasons: BTreeMap<String, (usize, f64)> = BTreeMap::new();
    for _ in 0..steps {
        let actions: Vec<f32> = (0..num_envs * model.num_joints())
            .map(|_| if std > 0.0 { rng.random_range(-std..std) } else { 0.0 })
            .collect();
        for (_, stats) in &env.step(&actions)?.finished {
            let entry = reasons.entry(format!("{:?}", stats.reason)).or_default();
            entry.0 += 1;
            entry.1 += f64::from(stats.length);
        }
    }
    for (reason, (count, length)) in &reasons {
        println!(
            "{reason:>18}: {count:>5} episodes, mean length {:.1} steps",
            length / *count as f64
        );
    }
    Ok(())
}
