//! Training: the phase loop ([`phase`]) that `hover-train` runs in one process, phase after phase (oracle
//! PPO, then DAgger distillation of the student), and that the learner process ([`role`]) runs on the
//! actors' rollouts; this one process is the reference the distributed run is measured against, and the
//! quickest way to train on one machine.

mod distill;
mod log;
mod motions;
mod oracle;
pub mod phase;
pub mod role;
pub mod tensorboard;

use std::path::{Path, PathBuf};

use hover_learner::Checkpoint;

pub use distill::distill_student;
pub use hover_config::{MotionSource, OracleConfig, PolicyObservation, RunConfig, RunConfigError, Schedule};
pub use log::{tensorboard_tag, CsvLog, EpisodeSummary, ProgressLog, TENSORBOARD_DIR};
pub use motions::load_motions;
pub use oracle::{load_oracle, train_oracle};
pub use phase::student::LabelConversion;
pub use phase::IterationRecord;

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
    #[error(transparent)]
    EventFile(#[from] tensorboard::EventFileError),
    #[error(transparent)]
    Override(#[from] hover_core::overrides::OverrideError),
    #[error(transparent)]
    RunConfig(#[from] hover_config::RunConfigError),
    #[error("rollout: {0}")]
    Rollout(#[from] hover_actor::role::ActorError),
}

/// The acting policy's file inside a checkpoint directory: the `hover_core::policy` safetensors that
/// evaluation, actors and deploy run without libtorch.
pub use hover_core::file_names::POLICY_FILE;

/// Writes the learner checkpoint and the acting policy next to it into `dir`.
pub fn save_phase(dir: &Path, checkpoint: &Checkpoint, policy: &[u8]) -> Result<(), TrainError> {
    checkpoint.write_to_dir(dir)?;
    let path = dir.join(POLICY_FILE);
    hover_core::durable::replace_file(&path, policy).map_err(|source| TrainError::Io { path, source })
}
