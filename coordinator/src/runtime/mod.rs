//! The coordinator's side of the distributed runtime: the phase pipeline of the run config, the
//! registry of actors and learner with health checks, the run state persisted atomically in the run
//! directory (so a restarted coordinator carries on), the checkpoint RPCs backed by the checkpoint store,
//! and the evaluation phase, whose units the actors evaluate.

pub mod checkpoint_stream;
pub mod eval_phase;
pub mod eval_pool;
pub mod plan;
pub mod registry;
pub mod serve;
pub mod service;
pub mod state;

pub use plan::{PhasePlan, RunPlan};
pub use serve::{serve, ServeOptions};
pub use state::PersistedRun;

/// Why the coordinator could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("{file}: {message}")]
    Config { file: String, message: String },
    #[error(transparent)]
    Override(#[from] hover_core::overrides::OverrideError),
    #[error(
        "{file} is the config of the run being resumed, and {overrides} would change it; drop the \
         override or start a new run directory"
    )]
    ResumedRunConfig { file: String, overrides: String },
    #[error("{path}: {source}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("run state {path}: {message}")]
    State { path: std::path::PathBuf, message: String },
    #[error(transparent)]
    Store(#[from] crate::checkpoints::StoreError),
    #[error("transport: {0}")]
    Transport(#[from] hover_proto::transport::TransportError),
    #[error("environment spec: {0}")]
    Spec(#[from] hover_actor::role::ActorError),
    #[error("evaluation: {0}")]
    Evaluation(String),
    #[error("serving: {0}")]
    Serve(String),
}
