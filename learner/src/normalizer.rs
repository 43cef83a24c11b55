//! Running observation normalisation (mean and variance with a sample count).

use hover_core::policy::normalizer::normalizer_denominator;
use tch::{Device, Kind, Tensor};

use crate::config::NormalizerConfig;
use crate::error::LearnerError;
use crate::tensor_util::vector;

/// Running mean and population variance of observations, merged batch by batch (Chan et al.) in f64.
///
/// Normalising is clip((x − mean) / sqrt(var + ε), ±clip) with mean and sqrt(var + ε) rounded to f32
/// exactly as `hover_core::policy` rounds them, so published policies normalise identically.
/// It is frozen between [`RunningNormalizer::update`] calls.
#[derive(Debug)]
pub struct RunningNormalizer {
    mean: Vec<f64>,
    var: Vec<f64>,
    count: f64,
    config: NormalizerConfig,
    device: Device,
    mean_tensor: Tensor,
    denominator_tensor: Tensor,
}

impl RunningNormalizer {
    /// A normaliser of `size` elements starting at mean 0, variance 1, count 0.
    pub fn new(size: usize, config: NormalizerConfig, device: Device) -> Result<Self, LearnerError> {
        Self::from_state(vec![0.0; size], vec![1.0; size], 0.0, config, device)
    }

    /// A normaliser with the given statistics.
    pub fn from_state(
        mean: Vec<f64>,
        var: Vec<f64>,
        count: f64,
        config: NormalizerConfig,
        device: Device,
    ) -> Result<Self, LearnerError> {
        let (mean_tensor, denominator_tensor) = device_statistics(&mean, &var, &config, device)?;
        Ok(Self {
            mean,
            var,
            count,
            config,
            device,
            mean_tensor,
            denominator_tensor,
        })
    }

    /// Number of elements.
    pub fn size(&self) -> usize {
        self.mean.len()
    }

    /// Normalises `[batch, size]` observations.
    pub fn normalize(&self, observations: &Tensor) -> Result<Tensor, LearnerError> {
        let clip = f64::from(self.config.clip);
        Ok(observations
            .f_sub(&self.mean_tensor)?
            .f_div(&self.denominator_tensor)?
            .f_clamp(-clip, clip)?)
    }

    /// Merges the statistics of `[rows, size]` observations.
    pub fn update(&mut self, observations: &Tensor) -> Result<(), LearnerError> {
        let rows = observations.size()[0] as f64;
        if rows == 0.0 {
            return Ok(());
        }
        let batch = observations.f_to_kind(Kind::Double)?;
        let batch_mean = batch.f_mean_dim([0i64].as_slice(), false, Kind::Double)?;
        let batch_var = batch
            .f_sub(&batch_mean)?
            .f_square()?
            .f_mean_dim([0i64].as_slice(), false, Kind::Double)?;
        let batch_mean = f64_vec(&batch_mean)?;
        let batch_var = f64_vec(&batch_var)?;
        let total = self.count + rows;
        for i in 0..self.mean.len() {
            let delta = batch_mean[i] - self.mean[i];
            let m2 = self.var[i] * self.count + batch_var[i] * rows + delta * delta * self.count * rows / total;
            self.mean[i] += delta * rows / total;
            self.var[i] = m2 / total;
        }
        self.count = total;
        let (mean_tensor, denominator_tensor) = device_statistics(&self.mean, &self.var, &self.config, self.device)?;
        self.mean_tensor = mean_tensor;
        self.denominator_tensor = denominator_tensor;
        Ok(())
    }

    /// Running mean (f64).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Running variance (f64).
    pub fn var(&self) -> &[f64] {
        &self.var
    }

    /// Number of observations merged so far.
    pub fn count(&self) -> f64 {
        self.count
    }

    /// The configuration (clip, epsilon).
    pub fn config(&self) -> &NormalizerConfig {
        &self.config
    }

    /// Mean rounded to f32, as published.
    pub fn mean_f32(&self) -> Vec<f32> {
        self.mean.iter().map(|&m| m as f32).collect()
    }

    /// Variance rounded to f32, as published.
    pub fn var_f32(&self) -> Vec<f32> {
        self.var.iter().map(|&v| v as f32).collect()
    }
}

fn device_statistics(
    mean: &[f64],
    var: &[f64],
    config: &NormalizerConfig,
    device: Device,
) -> Result<(Tensor, Tensor), LearnerError> {
    let mean32: Vec<f32> = mean.iter().map(|&m| m as f32).collect();
    let var32: Vec<f32> = var.iter().map(|&v| v as f32).collect();
    let denominator = normalizer_denominator(&var32, config.epsilon);
    Ok((vector(&mean32, device)?, vector(&denominator, device)?))
}

fn f64_vec(tensor: &Tensor) -> Result<Vec<f64>, LearnerError> {
    let flat = tensor.f_to_device(Device::Cpu)?.f_contiguous()?;
    Ok(Vec::<f64>::try_from(&flat)?)
}
