//! The safetensors layout of a published acting policy (format version 1).
//!
//! Tensors, all F32:
//! - `layers.{i}.weight` `[out, in]` and `layers.{i}.bias` `[out]` for i = 0..n, ELU between layers, none
//!   after the last;
//! - `normalizer.mean` and `normalizer.var` `[in]`, applied first as clip((x − mean) / sqrt(var + ε), ±c);
//! - `log_std` `[out]`, only for a stochastic (PPO) policy; actors that sample draw a ~ N(mean, exp(log_std)).
//!
//! Metadata (strings): `format` = `hover-mlp-policy`, `format_version` = `1`, `activation` = `elu`,
//! `layers` = n, `obs_clip` = c, `obs_epsilon` = ε.

/// Value of the `format` metadata key.
pub const FORMAT_NAME: &str = "hover-mlp-policy";
/// Value of the `format_version` metadata key this code reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// The only activation of format version 1.
pub const ACTIVATION: &str = "elu";

/// Metadata key of the format name.
pub const KEY_FORMAT: &str = "format";
/// Metadata key of the format version.
pub const KEY_FORMAT_VERSION: &str = "format_version";
/// Metadata key of the activation.
pub const KEY_ACTIVATION: &str = "activation";
/// Metadata key of the number of dense layers.
pub const KEY_LAYERS: &str = "layers";
/// Metadata key of the normaliser's clip.
pub const KEY_OBS_CLIP: &str = "obs_clip";
/// Metadata key of the normaliser's epsilon.
pub const KEY_OBS_EPSILON: &str = "obs_epsilon";

/// Tensor name of the normaliser mean.
pub const NORMALIZER_MEAN: &str = "normalizer.mean";
/// Tensor name of the normaliser variance.
pub const NORMALIZER_VAR: &str = "normalizer.var";
/// Tensor name of the state-independent log standard deviation.
pub const LOG_STD: &str = "log_std";

/// Tensor name of layer `index`'s weight matrix `[out, in]`.
pub fn layer_weight(index: usize) -> String {
    format!("layers.{index}.weight")
}

/// Tensor name of layer `index`'s bias `[out]`.
pub fn layer_bias(index: usize) -> String {
    format!("layers.{index}.bias")
}
