//! The safetensors layout of a published acting policy (format version 1).
//!
//! Tensors, all F32:
//! - `layers.{i}.weight` `[out, in]` and `layers.{i}.bias` `[out]` for i = 0..n, ELU between layers, none
//!   after the last;
//! - `normalizer.mean` and `normalizer.var` `[in]`, applied first as clip((x − mean) / sqrt(var + ε), ±c);
//!   `normalizer.clip` `[1]` = c and `normalizer.epsilon` `[1]` = ε;
//! - `log_std` `[out]`, only for a stochastic (PPO) policy; actors that sample draw a ~ N(mean, exp(log_std)).
//!
//! The layer count is the number of consecutive `layers.{i}.weight` tensors. The only metadata entry is
//! `format` = `hover-mlp-policy/1`; a single entry keeps the encoding byte-for-byte deterministic (the
//! safetensors header writes metadata in hash-map order).

/// The metadata key naming the format.
pub const KEY_FORMAT: &str = "format";
/// Its value: format name and version (activation ELU, as above).
pub const FORMAT: &str = "hover-mlp-policy/1";

/// Tensor name of the normaliser mean.
pub const NORMALIZER_MEAN: &str = "normalizer.mean";
/// Tensor name of the normaliser variance.
pub const NORMALIZER_VAR: &str = "normalizer.var";
/// Tensor name of the normaliser clip `[1]`.
pub const NORMALIZER_CLIP: &str = "normalizer.clip";
/// Tensor name of the normaliser epsilon `[1]`.
pub const NORMALIZER_EPSILON: &str = "normalizer.epsilon";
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
