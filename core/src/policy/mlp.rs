//! The batched MLP forward pass.

use super::error::PolicyError;
use super::normalizer::ObservationNormalizer;
use super::weights::{DenseWeights, PolicyWeights};

/// An acting policy: observation normaliser, then dense layers with ELU between them.
///
/// The output is the action mean (oracle) or the action (student). [`MlpPolicy::log_std`] is present for a
/// Gaussian policy.
#[derive(Debug, Clone)]
pub struct MlpPolicy {
    normalizer: ObservationNormalizer,
    layers: Vec<DenseWeights>,
    log_std: Option<Vec<f32>>,
}

/// Reusable buffers of a forward pass, so the 50 Hz hot path allocates nothing after warm-up.
#[derive(Debug, Default, Clone)]
pub struct ForwardScratch {
    current: Vec<f32>,
    next: Vec<f32>,
}

impl MlpPolicy {
    /// Loads a policy published by the learner (safetensors, format version 1).
    pub fn from_safetensors(bytes: &[u8]) -> Result<Self, PolicyError> {
        Self::from_weights(PolicyWeights::from_safetensors(bytes)?)
    }

    /// Builds a policy from validated weights.
    pub fn from_weights(weights: PolicyWeights) -> Result<Self, PolicyError> {
        weights.validate()?;
        let normalizer = ObservationNormalizer::new(
            weights.normalizer_mean,
            weights.normalizer_var,
            weights.obs_clip,
            weights.obs_epsilon,
        )?;
        Ok(Self {
            normalizer,
            layers: weights.layers,
            log_std: weights.log_std,
        })
    }

    /// Observation width.
    pub fn input_size(&self) -> usize {
        self.layers[0].inputs
    }

    /// Action width.
    pub fn output_size(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// Log standard deviation of a Gaussian policy.
    pub fn log_std(&self) -> Option<&[f32]> {
        self.log_std.as_deref()
    }

    /// The observation normaliser.
    pub fn normalizer(&self) -> &ObservationNormalizer {
        &self.normalizer
    }

    /// Forward pass of `batch` row-major observations `[batch, input]`, returning `[batch, output]`.
    pub fn forward(&self, observations: &[f32], batch: usize) -> Result<Vec<f32>, PolicyError> {
        let mut out = vec![0.0; batch * self.output_size()];
        self.forward_into(observations, batch, &mut out, &mut ForwardScratch::default())?;
        Ok(out)
    }

    /// Forward pass into `out` (`[batch, output]`), reusing `scratch`.
    pub fn forward_into(
        &self,
        observations: &[f32],
        batch: usize,
        out: &mut [f32],
        scratch: &mut ForwardScratch,
    ) -> Result<(), PolicyError> {
        let input = self.input_size();
        if observations.len() != batch * input {
            return Err(PolicyError::InputSize {
                batch,
                input,
                found: observations.len(),
            });
        }
        let output = self.output_size();
        if out.len() != batch * output {
            return Err(PolicyError::OutputSize {
                batch,
                output,
                found: out.len(),
            });
        }
        scratch.current.resize(batch * input, 0.0);
        for (row, normalized) in observations
            .chunks_exact(input)
            .zip(scratch.current.chunks_exact_mut(input))
        {
            self.normalizer.normalize_row(row, normalized);
        }
        let last = self.layers.len() - 1;
        for (index, layer) in self.layers.iter().enumerate() {
            if index == last {
                dense(layer, &scratch.current, batch, out);
            } else {
                scratch.next.resize(batch * layer.outputs, 0.0);
                dense(layer, &scratch.current, batch, &mut scratch.next);
                scratch.next.iter_mut().for_each(|v| *v = elu(*v));
                std::mem::swap(&mut scratch.current, &mut scratch.next);
            }
        }
        Ok(())
    }
}

/// Below this batch size a direct matrix-vector product beats packing W for a GEMM on every call.
const MATRIX_VECTOR_MAX_BATCH: usize = 4;

/// y = x Wᵀ + b for row-major x `[batch, in]`, W `[out, in]`, y `[batch, out]`.
fn dense(layer: &DenseWeights, x: &[f32], batch: usize, y: &mut [f32]) {
    debug_assert_eq!(x.len(), batch * layer.inputs);
    debug_assert_eq!(y.len(), batch * layer.outputs);
    if batch <= MATRIX_VECTOR_MAX_BATCH {
        for (x_row, y_row) in x.chunks_exact(layer.inputs).zip(y.chunks_exact_mut(layer.outputs)) {
            for ((y_value, w_row), bias) in y_row
                .iter_mut()
                .zip(layer.weight.chunks_exact(layer.inputs))
                .zip(&layer.bias)
            {
                *y_value = dot(w_row, x_row) + bias;
            }
        }
        return;
    }
    for row in y.chunks_exact_mut(layer.outputs) {
        row.copy_from_slice(&layer.bias);
    }
    // SAFETY: the pointers cover exactly the strided extents given: x is batch × inputs (row stride inputs),
    // W read transposed is inputs × outputs (row stride 1, column stride inputs), y is batch × outputs;
    // lengths are guaranteed by PolicyWeights::validate and the checks in forward_into.
    unsafe {
        matrixmultiply::sgemm(
            batch,
            layer.inputs,
            layer.outputs,
            1.0,
            x.as_ptr(),
            layer.inputs as isize,
            1,
            layer.weight.as_ptr(),
            1,
            layer.inputs as isize,
            1.0,
            y.as_mut_ptr(),
            layer.outputs as isize,
            1,
        );
    }
}

/// Dot product with eight independent accumulators, so the compiler can keep them in one SIMD register.
#[inline]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let (a_chunks, b_chunks) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = a_chunks
        .remainder()
        .iter()
        .zip(b_chunks.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (a8, b8) in a_chunks.zip(b_chunks) {
        for lane in 0..8 {
            lanes[lane] += a8[lane] * b8[lane];
        }
    }
    lanes.iter().sum::<f32>() + tail
}

/// ELU with α = 1.
#[inline]
fn elu(x: f32) -> f32 {
    if x > 0.0 {
        x
    } else {
        x.exp_m1()
    }
}
