//! A multilayer perceptron held as explicit parameter tensors (ELU between layers, none after the last).

use hover_core::policy::DenseWeights;
use tch::{Device, Tensor};

use crate::error::LearnerError;
use crate::rng::LearnerRng;
use crate::tensor_util::{matrix, to_f32_vec, vector};

/// One dense layer's parameters: weight `[out, in]`, bias `[out]`.
#[derive(Debug)]
pub struct DenseLayer {
    /// `[out, in]`.
    pub weight: Tensor,
    /// `[out]`.
    pub bias: Tensor,
}

/// An MLP with parameters that require gradients.
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<DenseLayer>,
    widths: Vec<usize>,
}

impl Mlp {
    /// An MLP `input → hidden… → output` initialised as PyTorch's `nn.Linear` default
    /// (weights and biases uniform in ±1/sqrt(fan_in)), drawn from `rng` so that it is reproducible and
    /// independent of libtorch's global generator.
    pub fn new(
        input: usize,
        hidden: &[usize],
        output: usize,
        rng: &mut LearnerRng,
        device: Device,
    ) -> Result<Self, LearnerError> {
        let widths: Vec<usize> = std::iter::once(input)
            .chain(hidden.iter().copied())
            .chain([output])
            .collect();
        let mut layers = Vec::with_capacity(widths.len() - 1);
        for pair in widths.windows(2) {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let bound = 1.0 / (fan_in as f32).sqrt();
            let weight: Vec<f32> = (0..fan_in * fan_out).map(|_| rng.uniform(-bound, bound)).collect();
            let bias: Vec<f32> = (0..fan_out).map(|_| rng.uniform(-bound, bound)).collect();
            layers.push(DenseLayer {
                weight: matrix(&weight, fan_out, fan_in, device)?.set_requires_grad(true),
                bias: vector(&bias, device)?.set_requires_grad(true),
            });
        }
        Ok(Self { layers, widths })
    }

    /// Input width, hidden widths and output width.
    pub fn widths(&self) -> &[usize] {
        &self.widths
    }

    /// Forward pass of `[batch, input]`.
    pub fn forward(&self, input: &Tensor) -> Result<Tensor, LearnerError> {
        let last = self.layers.len() - 1;
        let mut x = input.shallow_clone();
        for (index, layer) in self.layers.iter().enumerate() {
            x = x.f_linear(&layer.weight, Some(&layer.bias))?;
            if index != last {
                x = x.f_elu()?;
            }
        }
        Ok(x)
    }

    /// Parameters in a fixed order: weight and bias of each layer.
    pub fn parameters(&self) -> Vec<&Tensor> {
        self.layers
            .iter()
            .flat_map(|layer| [&layer.weight, &layer.bias])
            .collect()
    }

    /// Mutable parameters in the order of [`Self::parameters`].
    pub fn parameters_mut(&mut self) -> Vec<&mut Tensor> {
        self.layers
            .iter_mut()
            .flat_map(|layer| [&mut layer.weight, &mut layer.bias])
            .collect()
    }

    /// Names of the parameters under `prefix`, in the order of [`Self::parameters`].
    pub fn parameter_names(&self, prefix: &str) -> Vec<String> {
        (0..self.layers.len())
            .flat_map(|index| {
                [
                    format!("{prefix}.layers.{index}.weight"),
                    format!("{prefix}.layers.{index}.bias"),
                ]
            })
            .collect()
    }

    /// Shapes of the parameters in the order of [`Self::parameters`].
    pub fn parameter_shapes(&self) -> Vec<Vec<usize>> {
        self.widths
            .windows(2)
            .flat_map(|pair| [vec![pair[1], pair[0]], vec![pair[1]]])
            .collect()
    }

    /// The parameters as plain vectors for the pure-Rust policy.
    pub fn dense_weights(&self) -> Result<Vec<DenseWeights>, LearnerError> {
        self.layers
            .iter()
            .zip(self.widths.windows(2))
            .map(|(layer, pair)| {
                Ok(DenseWeights {
                    inputs: pair[0],
                    outputs: pair[1],
                    weight: to_f32_vec(&layer.weight)?,
                    bias: to_f32_vec(&layer.bias)?,
                })
            })
            .collect()
    }
}
