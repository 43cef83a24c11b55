//! The learner crate's integration tests: one module per behaviour, in one test binary (one link,
//! one set of monomorphised dependencies).

mod common;

mod adaptive_kl_schedule;
mod batch_validation;
mod checkpoint_errors;
mod checkpoint_round_trip;
mod config_validation;
mod dagger_replay_window;
mod distillation_loss;
mod gae_hand_computed;
mod loss_clipping;
mod policy_forward_matches_tch;
mod ppo_learns_bandit;
mod rpath_runs_without_library_path;
mod seeded_determinism;
