//! Adam with explicit state, so that checkpoints hold its moments and step and resume bit for bit.

use tch::Tensor;

use crate::config::AdamConfig;
use crate::error::LearnerError;

/// Adam (PyTorch's update rule, no weight decay, no amsgrad) over a fixed, ordered parameter list.
#[derive(Debug)]
pub struct Adam {
    config: AdamConfig,
    first_moments: Vec<Tensor>,
    second_moments: Vec<Tensor>,
    step: u64,
}

impl Adam {
    /// Zero moments for parameters shaped like `parameters`.
    pub fn new(config: AdamConfig, parameters: &[&Tensor]) -> Result<Self, LearnerError> {
        let zeros = |p: &&Tensor| p.f_zeros_like().map_err(LearnerError::from);
        Ok(Self {
            first_moments: parameters.iter().map(zeros).collect::<Result<_, _>>()?,
            second_moments: parameters.iter().map(zeros).collect::<Result<_, _>>()?,
            config,
            step: 0,
        })
    }

    /// Restores a state saved from [`Self::first_moments`], [`Self::second_moments`] and [`Self::step`].
    pub fn from_state(config: AdamConfig, first_moments: Vec<Tensor>, second_moments: Vec<Tensor>, step: u64) -> Self {
        Self {
            config,
            first_moments,
            second_moments,
            step,
        }
    }

    /// One step with learning rate `lr` using the gradients held by `parameters`.
    pub fn step(&mut self, parameters: &mut [&mut Tensor], lr: f64) -> Result<(), LearnerError> {
        let rates = vec![lr; parameters.len()];
        self.step_with_rates(parameters, &rates)
    }

    /// One step with a learning rate per parameter (`rates[i]` for `parameters[i]`).
    pub fn step_with_rates(&mut self, parameters: &mut [&mut Tensor], rates: &[f64]) -> Result<(), LearnerError> {
        if rates.len() != parameters.len() {
            return Err(LearnerError::Config {
                field: "learning rates",
                reason: format!("{} rates for {} parameters", rates.len(), parameters.len()),
            });
        }
        let _guard = tch::no_grad_guard();
        self.step += 1;
        let AdamConfig { beta1, beta2, epsilon } = self.config;
        let bias_correction1 = 1.0 - beta1.powi(self.step as i32);
        let bias_correction2_sqrt = (1.0 - beta2.powi(self.step as i32)).sqrt();
        for (((parameter, m), v), lr) in parameters
            .iter_mut()
            .zip(&mut self.first_moments)
            .zip(&mut self.second_moments)
            .zip(rates)
        {
            let step_size = lr / bias_correction1;
            let grad = parameter.grad();
            if !grad.defined() {
                continue;
            }
            // m ← β1 m + (1 − β1) g;  v ← β2 v + (1 − β2) g²;  p ← p − lr/bc1 · m / (sqrt(v)/sqrt(bc2) + ε)
            let _ = m.f_mul_scalar_(beta1)?;
            let _ = m.f_add_(&grad.f_mul_scalar(1.0 - beta1)?)?;
            let _ = v.f_mul_scalar_(beta2)?;
            let _ = v.f_add_(&grad.f_square()?.f_mul_scalar(1.0 - beta2)?)?;
            let denominator = v.f_sqrt()?.f_div_scalar(bias_correction2_sqrt)?.f_add_scalar(epsilon)?;
            let _ = parameter.f_sub_(&m.f_div(&denominator)?.f_mul_scalar(step_size)?)?;
        }
        Ok(())
    }

    /// First moments, in parameter order.
    pub fn first_moments(&self) -> &[Tensor] {
        &self.first_moments
    }

    /// Second moments, in parameter order.
    pub fn second_moments(&self) -> &[Tensor] {
        &self.second_moments
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }
}
