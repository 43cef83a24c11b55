//! Errors of loading and evaluating a policy.

use thiserror::Error;

/// Why a policy file could not be loaded or a forward pass could not run.
#[derive(Debug, Error)]
pub enum PolicyError {
    /// The bytes are not a readable safetensors file (truncated, bad header, overlapping data).
    #[error("policy file is not valid safetensors: {0}")]
    Safetensors(#[from] safetensors::SafeTensorError),
    /// The file is safetensors but not a HOVER MLP policy, or of another format version.
    #[error("policy file metadata `{key}`: expected {expected}, found {found}")]
    Metadata {
        key: &'static str,
        expected: String,
        found: String,
    },
    /// A tensor the layout requires is absent.
    #[error("policy file lacks tensor `{name}`")]
    MissingTensor { name: String },
    /// A tensor is stored with another element type than f32.
    #[error("policy tensor `{name}` has dtype {found}, expected F32")]
    WrongDtype { name: String, found: String },
    /// A tensor's shape does not fit the layer chain.
    #[error("policy tensor `{name}` has shape {found:?}, expected {expected:?}")]
    WrongShape {
        name: String,
        expected: Vec<usize>,
        found: Vec<usize>,
    },
    /// A parameter is NaN or infinite.
    #[error("policy tensor `{name}` holds a non-finite value at index {index}")]
    NonFinite { name: String, index: usize },
    /// The network has no layer.
    #[error("policy has no layers")]
    NoLayers,
    /// A normaliser setting is invalid (clip must be positive, epsilon non-negative, both finite).
    #[error("policy normaliser `{field}` is invalid: {value}")]
    InvalidNormalizer { field: &'static str, value: f32 },
    /// The observation buffer does not hold `batch` rows of the input size.
    #[error("observation buffer has {found} values, expected {batch} rows × {input} = {}", batch * input)]
    InputSize { batch: usize, input: usize, found: usize },
    /// The output buffer does not hold `batch` rows of the output size.
    #[error("output buffer has {found} values, expected {batch} rows × {output} = {}", batch * output)]
    OutputSize { batch: usize, output: usize, found: usize },
}
