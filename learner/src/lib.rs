//! Networks, PPO and DAgger. The only crate that links libtorch.
//!
//! The algorithm core is transport-free: it consumes [`RolloutBatch`] and [`DistillationBatch`] (plain
//! vectors), produces [`PpoStats`] / [`DaggerStats`], exports acting policies as safetensors bytes in the
//! `hover_core::policy` format, and saves and restores its complete state as a [`Checkpoint`].

pub mod actor_critic;
pub mod adam;
pub mod batch;
pub mod checkpoint;
pub mod config;
pub mod dagger;
pub mod device;
pub mod error;
pub mod gae;
pub mod losses;
pub mod mlp;
pub mod normalizer;
pub mod ppo;
pub mod rng;
pub mod tensor_util;
pub mod value_scale;

pub use batch::{DistillationBatch, PpoDims, RolloutBatch};
pub use checkpoint::{Checkpoint, CheckpointManifest};
pub use config::{DaggerConfig, DistillationLoss, LearningRateSchedule, NormalizerConfig, PpoConfig};
pub use dagger::{DaggerDims, DaggerLearner, DaggerStats};
pub use device::{DeviceChoice, ResolveDevice};
pub use error::{CheckpointError, LearnerError};
pub use ppo::{ActionSample, PpoLearner, PpoStats};
