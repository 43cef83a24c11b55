//! Errors of the learner.

use std::path::PathBuf;

use hover_core::policy::PolicyError;
use thiserror::Error;

/// Why a learner operation failed.
#[derive(Debug, Error)]
pub enum LearnerError {
    /// libtorch reported an error.
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    /// A configuration field is out of range or inconsistent.
    #[error("config field `{field}`: {reason}")]
    Config { field: &'static str, reason: String },
    /// CUDA was requested but libtorch sees no CUDA device.
    #[error("device = \"cuda\" was requested but no CUDA device is available")]
    CudaUnavailable,
    /// A batch field has the wrong length or holds a non-finite value.
    #[error("batch field `{field}`: {reason}")]
    Batch { field: &'static str, reason: String },
    /// A minibatch produced a non-finite loss or gradient; the update stopped before applying that step
    /// (earlier minibatch steps of the same update remain applied).
    #[error("non-finite {what} in a minibatch step; the update stopped before applying it")]
    NonFiniteUpdate { what: &'static str },
    /// The acting policy could not be encoded.
    #[error("acting policy: {0}")]
    Policy(#[from] PolicyError),
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
}

/// Why a checkpoint could not be written or read.
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// Reading or writing a file failed.
    #[error("checkpoint file {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// The manifest is not valid JSON of the expected shape.
    #[error("checkpoint manifest {path}: {source}")]
    Manifest { path: PathBuf, source: serde_json::Error },
    /// The manifest is of another format or version.
    #[error("checkpoint format: expected {expected}, found {found}")]
    Format { expected: String, found: String },
    /// The checkpoint holds another learner (`ppo` vs `dagger`).
    #[error("checkpoint kind: expected {expected}, found {found}")]
    Kind { expected: &'static str, found: String },
    /// The tensor file does not hash to the manifest's sha256 (corrupt or truncated).
    #[error("checkpoint tensors sha256 mismatch: manifest {expected}, file {found}")]
    Checksum { expected: String, found: String },
    /// The tensor file is not readable safetensors.
    #[error("checkpoint tensors: {0}")]
    Safetensors(#[from] safetensors::SafeTensorError),
    /// The tensor file and the manifest list different tensors, shapes or dtypes.
    #[error("checkpoint tensor list differs from the manifest: {0}")]
    TensorList(String),
    /// A tensor the learner needs is absent.
    #[error("checkpoint lacks tensor `{0}`")]
    MissingTensor(String),
    /// A tensor has another shape or dtype than the configuration implies.
    #[error("checkpoint tensor `{name}`: expected {expected}, found {found}")]
    TensorMismatch {
        name: String,
        expected: String,
        found: String,
    },
    /// The stored configuration is invalid.
    #[error("checkpoint config: {0}")]
    Config(String),
}

impl From<crate::config::FieldError> for LearnerError {
    fn from(error: crate::config::FieldError) -> Self {
        LearnerError::Config {
            field: error.field,
            reason: error.reason,
        }
    }
}
