//! The actor role of the distributed runtime: registers with the coordinator, pulls the acting policy
//! from the learner, steps its vectorised environment and streams trajectory chunks tagged with the
//! policy version that produced them. It acts with `hover_core::policy` (no libtorch). In the evaluation
//! phase it evaluates units of the run's evaluation, leased from the coordinator (`evaluation`).

mod chunk;
mod config;
mod evaluation;
mod gaussian;
mod rollout;
mod spec;
mod worker;

pub use chunk::{encode_rollout, ChunkTag, Rollout, RolloutStep};
pub use config::{phase_observations, RolloutConfig};
pub use gaussian::{gaussian_log_prob, GaussianSampler};
pub use rollout::{phase_env_config, seed_of, PhaseNetwork, PhaseRollouts};
pub use spec::{env_spec, env_spec_hash};
pub use worker::{run_actor, ActorOptions};

use hover_proto::transfer::TransferError;
use hover_proto::transport::TransportError;

/// Why the actor role stopped or retried.
#[derive(Debug, thiserror::Error)]
pub enum ActorError {
    #[error("transport: {0}")]
    Transport(#[from] TransportError),
    #[error("rpc {call}: {status}")]
    Rpc { call: &'static str, status: tonic::Status },
    #[error("policy transfer: {0}")]
    Transfer(#[from] TransferError),
    #[error("policy: {0}")]
    Policy(#[from] hover_core::policy::PolicyError),
    #[error("environment: {0}")]
    Env(#[from] crate::env::EnvError),
    #[error("motions: {0}")]
    Motion(#[from] hover_core::motion::MotionError),
    #[error("evaluation: {0}")]
    Eval(#[from] crate::eval::EvalError),
    #[error("run config from the coordinator: {0}")]
    Config(String),
    #[error("the coordinator refused this actor: {0}")]
    Refused(String),
    #[error("{0}")]
    Protocol(String),
}

impl ActorError {
    /// Errors that retrying cannot fix (a refusal at registration, a bad config, TLS settings that do not
    /// fit an address): the process exits.
    pub fn is_fatal(&self) -> bool {
        match self {
            ActorError::Refused(_) | ActorError::Config(_) => true,
            ActorError::Transport(error) => error.is_settings(),
            _ => false,
        }
    }
}
