//! Shared set-up of the environment tests: the built-in motions and a small environment.
#![allow(dead_code)] // each test file uses a part

use std::sync::Arc;

use hover_actor::env::{EnvConfig, VecEnv};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;
use rand::{Rng, SeedableRng};

pub fn small_env(num_envs: usize, seed: u64) -> VecEnv {
    small_env_on(hover_actor::sim::Engine::Rapier, num_envs, seed)
}

/// [`small_env`] on `engine`.
pub fn small_env_on(engine: hover_actor::sim::Engine, num_envs: usize, seed: u64) -> VecEnv {
    let mut config = EnvConfig {
        num_envs,
        seed,
        ..EnvConfig::default()
    };
    config.sim.engine = engine;
    VecEnv::new(&RobotModel::h1(), &config, Arc::new(builtin::library())).expect("environment builds")
}

/// A seeded sequence of small random actions, `[steps][num_envs × num_actions]`.
pub fn random_actions(steps: usize, len: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..steps)
        .map(|_| (0..len).map(|_| rng.random_range(-0.5f32..0.5)).collect())
        .collect()
}
