//! The actor crate's integration tests: one module per behaviour, in one test binary (one link,
//! one set of monomorphised dependencies).

mod env_support;

mod env_action_targets;
mod env_determinism;
mod env_episodes;
mod env_non_finite_actions;
mod env_observation_sets;
mod env_overflowing_observations;
mod env_reward_config_reaches_the_curriculum;
mod env_scripted_episodes;
mod env_student_history;
mod sim_actuation;
mod sim_determinism;
mod sim_inputs;
mod sim_standing;
mod sim_state;
mod sim_support;
