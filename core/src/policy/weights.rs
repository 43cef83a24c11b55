//! Policy weights as plain vectors, and their safetensors encoding (see [`super::format`]).

use std::collections::HashMap;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use super::error::PolicyError;
use super::format;

/// One dense layer: y = W x + b with W row-major `[outputs, inputs]`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseWeights {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Row-major `[outputs, inputs]`.
    pub weight: Vec<f32>,
    /// `[outputs]`.
    pub bias: Vec<f32>,
}

/// Everything an actor needs to act: layers, normaliser statistics and, for a stochastic policy, log std.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyWeights {
    /// Dense layers in order; ELU between them, none after the last.
    pub layers: Vec<DenseWeights>,
    /// Normaliser mean `[inputs]`.
    pub normalizer_mean: Vec<f32>,
    /// Normaliser variance `[inputs]`.
    pub normalizer_var: Vec<f32>,
    /// Normaliser clip.
    pub obs_clip: f32,
    /// Normaliser epsilon added to the variance.
    pub obs_epsilon: f32,
    /// Log standard deviation `[outputs]` of a Gaussian policy; `None` for a deterministic one.
    pub log_std: Option<Vec<f32>>,
}

impl PolicyWeights {
    /// Checks that the layer chain, normaliser and log std fit together and hold finite values.
    pub fn validate(&self) -> Result<(), PolicyError> {
        let first = self.layers.first().ok_or(PolicyError::NoLayers)?;
        let mut width = first.inputs;
        for (index, layer) in self.layers.iter().enumerate() {
            let weight_name = format::layer_weight(index);
            let bias_name = format::layer_bias(index);
            if layer.inputs != width || layer.weight.len() != layer.outputs * layer.inputs {
                return Err(PolicyError::WrongShape {
                    name: weight_name,
                    expected: vec![layer.outputs, width],
                    found: vec![layer.outputs, layer.inputs],
                });
            }
            if layer.bias.len() != layer.outputs {
                return Err(PolicyError::WrongShape {
                    name: bias_name,
                    expected: vec![layer.outputs],
                    found: vec![layer.bias.len()],
                });
            }
            check_finite(&weight_name, &layer.weight)?;
            check_finite(&bias_name, &layer.bias)?;
            width = layer.outputs;
        }
        for (name, values) in [
            (format::NORMALIZER_MEAN, &self.normalizer_mean),
            (format::NORMALIZER_VAR, &self.normalizer_var),
        ] {
            if values.len() != first.inputs {
                return Err(PolicyError::WrongShape {
                    name: name.to_owned(),
                    expected: vec![first.inputs],
                    found: vec![values.len()],
                });
            }
        }
        if let Some(log_std) = &self.log_std {
            if log_std.len() != width {
                return Err(PolicyError::WrongShape {
                    name: format::LOG_STD.to_owned(),
                    expected: vec![width],
                    found: vec![log_std.len()],
                });
            }
            check_finite(format::LOG_STD, log_std)?;
        }
        Ok(())
    }

    /// Input width of the first layer.
    pub fn input_size(&self) -> usize {
        self.layers.first().map_or(0, |layer| layer.inputs)
    }

    /// Output width of the last layer.
    pub fn output_size(&self) -> usize {
        self.layers.last().map_or(0, |layer| layer.outputs)
    }

    /// Encodes the weights as a safetensors file of format version 1.
    pub fn to_safetensors(&self) -> Result<Vec<u8>, PolicyError> {
        self.validate()?;
        let mut named: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        for (index, layer) in self.layers.iter().enumerate() {
            named.push((
                format::layer_weight(index),
                vec![layer.outputs, layer.inputs],
                f32_bytes(&layer.weight),
            ));
            named.push((format::layer_bias(index), vec![layer.outputs], f32_bytes(&layer.bias)));
        }
        named.push((
            format::NORMALIZER_MEAN.to_owned(),
            vec![self.normalizer_mean.len()],
            f32_bytes(&self.normalizer_mean),
        ));
        named.push((
            format::NORMALIZER_VAR.to_owned(),
            vec![self.normalizer_var.len()],
            f32_bytes(&self.normalizer_var),
        ));
        named.push((format::NORMALIZER_CLIP.to_owned(), vec![1], f32_bytes(&[self.obs_clip])));
        named.push((
            format::NORMALIZER_EPSILON.to_owned(),
            vec![1],
            f32_bytes(&[self.obs_epsilon]),
        ));
        if let Some(log_std) = &self.log_std {
            named.push((format::LOG_STD.to_owned(), vec![log_std.len()], f32_bytes(log_std)));
        }
        let views = named
            .iter()
            .map(|(name, shape, data)| Ok((name.as_str(), TensorView::new(Dtype::F32, shape.clone(), data)?)))
            .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()?;
        let metadata = HashMap::from([(format::KEY_FORMAT.to_owned(), format::FORMAT.to_owned())]);
        Ok(safetensors::serialize(views, Some(metadata))?)
    }

    /// Decodes and validates a safetensors file of format version 1.
    pub fn from_safetensors(bytes: &[u8]) -> Result<Self, PolicyError> {
        let (_, header) = SafeTensors::read_metadata(bytes)?;
        let tensors = SafeTensors::deserialize(bytes)?;
        let empty = HashMap::new();
        let metadata = header.metadata().as_ref().unwrap_or(&empty);
        expect_metadata(metadata, format::KEY_FORMAT, format::FORMAT)?;
        let layer_count = (0..)
            .take_while(|&index| tensors.tensor(&format::layer_weight(index)).is_ok())
            .count();
        let mut layers = Vec::with_capacity(layer_count);
        for index in 0..layer_count {
            let (weight_shape, weight) = read_f32(&tensors, &format::layer_weight(index))?;
            let [outputs, inputs] = weight_shape[..] else {
                return Err(PolicyError::WrongShape {
                    name: format::layer_weight(index),
                    expected: vec![0, 0],
                    found: weight_shape,
                });
            };
            let (_, bias) = read_f32(&tensors, &format::layer_bias(index))?;
            layers.push(DenseWeights {
                inputs,
                outputs,
                weight,
                bias,
            });
        }
        let (_, normalizer_mean) = read_f32(&tensors, format::NORMALIZER_MEAN)?;
        let (_, normalizer_var) = read_f32(&tensors, format::NORMALIZER_VAR)?;
        let obs_clip = read_scalar(&tensors, format::NORMALIZER_CLIP)?;
        let obs_epsilon = read_scalar(&tensors, format::NORMALIZER_EPSILON)?;
        let log_std = match tensors.tensor(format::LOG_STD) {
            Ok(_) => Some(read_f32(&tensors, format::LOG_STD)?.1),
            Err(_) => None,
        };
        let weights = Self {
            layers,
            normalizer_mean,
            normalizer_var,
            obs_clip,
            obs_epsilon,
            log_std,
        };
        weights.validate()?;
        Ok(weights)
    }
}

fn check_finite(name: &str, values: &[f32]) -> Result<(), PolicyError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(PolicyError::NonFinite {
            name: name.to_owned(),
            index,
        }),
        None => Ok(()),
    }
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn read_f32(tensors: &SafeTensors<'_>, name: &str) -> Result<(Vec<usize>, Vec<f32>), PolicyError> {
    let view = tensors
        .tensor(name)
        .map_err(|_| PolicyError::MissingTensor { name: name.to_owned() })?;
    if view.dtype() != Dtype::F32 {
        return Err(PolicyError::WrongDtype {
            name: name.to_owned(),
            found: format!("{:?}", view.dtype()),
        });
    }
    let values = view
        .data()
        .chunks_exact(4)
        .map(|chunk| f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]))
        .collect();
    Ok((view.shape().to_vec(), values))
}

fn read_scalar(tensors: &SafeTensors<'_>, name: &str) -> Result<f32, PolicyError> {
    match read_f32(tensors, name)? {
        (shape, values) if shape == [1] => Ok(values[0]),
        (shape, _) => Err(PolicyError::WrongShape {
            name: name.to_owned(),
            expected: vec![1],
            found: shape,
        }),
    }
}

fn expect_metadata(metadata: &HashMap<String, String>, key: &'static str, expected: &str) -> Result<(), PolicyError> {
    match metadata.get(key) {
        Some(found) if found == expected => Ok(()),
        found => Err(PolicyError::Metadata {
            key,
            expected: expected.to_owned(),
            found: found.cloned().unwrap_or_else(|| "nothing".to_owned()),
        }),
    }
}
