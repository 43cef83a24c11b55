//! The vectorised HOVER environment: many simulated robots stepped in parallel, each tracking a reference
//! motion under a command mask, producing the teacher, critic and student observations, rewards with
//! their per-term breakdown, and episode ends.
//!
//! Each environment owns its generator, seeded from the run seed and its index, so the outputs are the
//! same whatever the number of threads. An episode ends by failure (`terminated`: tilt, contact of a
//! non-foot body, a keypoint too far from its reference) or without one (`truncated`: the time limit or
//! the end of the reference motion), and the environment resets itself at once; the critic observation
//! of the state it ended in is kept for bootstrapping truncated episodes. A non-finite value anywhere in
//! a step ends that environment's episode with zero reward, is counted, and never reaches an output.

mod config;
mod slot;
mod stats;
mod vec_env;

pub use config::{ActionScaleRule, ActionTargets, EnvConfig, ObservationSet};
pub use slot::SlotTiming;
pub use stats::{EndReason, EpisodeStats};
pub use vec_env::{CurriculaState, StepBuffers, VecEnv};

use hover_core::validation::ValidationError;

use crate::sim::SimError;

#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error("simulation: {0}")]
    Sim(#[from] SimError),
    #[error(transparent)]
    Core(#[from] ValidationError),
    #[error("the motion library is empty")]
    NoMotions,
    #[error("non-finite value in {0}")]
    NonFinite(String),
    #[error("invalid environment config: {field}: {message}")]
    Config { field: &'static str, message: String },
    #[error("actions: expected {expected} values ({num_envs} environments × {num_actions}), got {got}")]
    ActionShape {
        expected: usize,
        num_envs: usize,
        num_actions: usize,
        got: usize,
    },
}
