//! Policy inference without libtorch: the acting MLP of the oracle and the student, loaded from the
//! safetensors file the learner publishes, evaluated batched in f32.
//!
//! The file layout is defined once, in [`format`](mod@format); the learner writes it through [`PolicyWeights`] and
//! actors and deploy read it through [`MlpPolicy::from_safetensors`].

pub mod error;
pub mod format;
pub mod mlp;
pub mod normalizer;
pub mod weights;

pub use error::PolicyError;
pub use mlp::{ForwardScratch, MlpPolicy};
pub use normalizer::ObservationNormalizer;
pub use weights::{DenseWeights, PolicyWeights};

#[cfg(test)]
mod tests;
