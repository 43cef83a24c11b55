//! Single-process training: the vectorised environment and the learner in one process, phase after
//! phase (oracle PPO, then DAgger distillation of the student). The distributed roles run the same
//! loops split across processes; this is the reference they are measured against, and the quickest way
//! to train on one machine.

mod config;
mod distill;
mod log;
mod motions;
mod oracle;

use std::path::PathBuf;

pub use config::{apply_override, MotionSource, RunConfig, Schedule};
pub use distill::{distill_student, DistillIteration};
pub use log::{CsvLog, EpisodeSummary};
pub use motions::load_motions;
pub use oracle::{train_oracle, OracleIteration};

#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("{file}: {message}")]
    Config { file: String, message: String },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Env(#[from] hover_actor::env::EnvError),
    #[error(transparent)]
    Learner(#[from] hover_learner::LearnerError),
    #[error(transparent)]
    Checkpoint(#[from] hover_learner::CheckpointError),
    #[error(transparent)]
    Motion(#[from] hover_core::motion::MotionError),
}
