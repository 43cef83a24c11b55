//! Regression: the penalty curriculum used to be read from a second, top-level copy of its settings, so
//! `env.rewards.penalty_curriculum` in a run config was silently ignored.

use std::sync::Arc;

use hover_actor::env::{EnvConfig, VecEnv};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;

#[test]
fn reward_penalty_curriculum_settings_reach_the_environment() {
    let mut config = EnvConfig {
        num_envs: 1,
        ..EnvConfig::default()
    };
    config.rewards.penalty_curriculum.initial_scale = 0.1;
    let env = VecEnv::new(&RobotModel::h1(), &config, Arc::new(builtin::library())).unwrap();
    assert_eq!(env.penalty_curriculum().scale(), 0.1);
}
