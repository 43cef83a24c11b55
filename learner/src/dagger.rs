//! DAgger distillation of the student: a deterministic MLP regressed onto the oracle's mean actions.

use std::collections::VecDeque;

use hover_core::policy::PolicyWeights;
use tch::{Device, Tensor};

use crate::adam::Adam;
use crate::batch::DistillationBatch;
use crate::checkpoint::{Checkpoint, CheckpointReader, CheckpointWriter};
use crate::config::DaggerConfig;
use crate::device::{DeviceChoice, ResolveDevice};
use crate::error::LearnerError;
use crate::losses::{clip_gradient_norm, distillation_loss};
use crate::mlp::Mlp;
use crate::normalizer::RunningNormalizer;
use crate::ppo::{length_error, read_normalizer, write_normalizer};
use crate::rng::LearnerRng;
use crate::tensor_util::{matrix, scalar, to_f32_vec};

/// Checkpoint `kind` of a DAgger learner.
pub const DAGGER_KIND: &str = "dagger";

/// Widths of the student.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaggerDims {
    /// Student observation width, 1782 for the H1 student.
    pub observations: usize,
    /// Action width, 19 for the H1.
    pub actions: usize,
}

/// Statistics of one [`DaggerLearner::update`], averaged over its minibatch steps.
#[derive(Debug, Clone, PartialEq)]
pub struct DaggerStats {
    /// Mean distillation loss, ‖â − a‖² or ‖â − a‖ as configured (see [`distillation_loss`]).
    pub mean_loss: f64,
    /// Mean global gradient norm (before clipping, when clipping is configured).
    pub mean_grad_norm: f64,
    /// Learning rate.
    pub learning_rate: f64,
    /// Minibatch steps taken.
    pub minibatch_steps: usize,
}

/// The DAgger learner of the student.
#[derive(Debug)]
pub struct DaggerLearner {
    config: DaggerConfig,
    dims: DaggerDims,
    device: Device,
    student: Mlp,
    normalizer: RunningNormalizer,
    optimizer: Adam,
    iteration: u64,
    rng: LearnerRng,
    /// The newest `config.replay_batches` batches as (observations, labels), oldest first.
    replay: VecDeque<(Tensor, Tensor)>,
}

impl DaggerLearner {
    /// A fresh student; parameters and shuffles are drawn from stream 0 of `config.seed`.
    pub fn new(config: DaggerConfig, dims: DaggerDims) -> Result<Self, LearnerError> {
        config.validate()?;
        for (field, width) in [("observations", dims.observations), ("actions", dims.actions)] {
            if width == 0 {
                return Err(LearnerError::Config {
                    field,
                    reason: "width must be ≥ 1".into(),
                });
            }
        }
        let device = config.device.resolve()?;
        let mut rng = LearnerRng::new(config.seed, 0);
        let student = Mlp::new(dims.observations, &config.hidden, dims.actions, &mut rng, device)?;
        let normalizer = RunningNormalizer::new(dims.observations, config.obs_normalization.clone(), device)?;
        let optimizer = Adam::new(config.adam.clone(), &student.parameters())?;
        Ok(Self {
            config,
            dims,
            device,
            student,
            normalizer,
            optimizer,
            iteration: 0,
            rng,
            replay: VecDeque::new(),
        })
    }

    /// The resolved configuration.
    pub fn config(&self) -> &DaggerConfig {
        &self.config
    }

    /// Network widths.
    pub fn dims(&self) -> &DaggerDims {
        &self.dims
    }

    /// Updates done.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// The student's actions `[rows, actions]` (deterministic).
    pub fn act(&self, observations: &[f32], rows: usize) -> Result<Vec<f32>, LearnerError> {
        let _guard = tch::no_grad_guard();
        let expected = rows * self.dims.observations;
        if observations.len() != expected {
            return Err(length_error("observations", observations.len(), expected));
        }
        let input = matrix(observations, rows, self.dims.observations, self.device)?;
        to_f32_vec(&self.forward(&input)?)
    }

    fn forward(&self, observations: &Tensor) -> Result<Tensor, LearnerError> {
        self.student.forward(&self.normalizer.normalize(observations)?)
    }

    /// One DAgger update; afterwards the normaliser absorbs the batch's observations.
    pub fn update(&mut self, batch: &DistillationBatch) -> Result<DaggerStats, LearnerError> {
        batch.validate(self.dims.observations, self.dims.actions)?;
        let minibatch_size = batch.samples / self.config.num_mini_batches;
        if minibatch_size == 0 {
            return Err(LearnerError::Batch {
                field: "samples",
                reason: format!(
                    "{} samples cannot fill {} minibatches",
                    batch.samples, self.config.num_mini_batches
                ),
            });
        }
        let observations = matrix(&batch.observations, batch.samples, self.dims.observations, self.device)?;
        let labels = matrix(&batch.oracle_actions, batch.samples, self.dims.actions, self.device)?;
        if self.replay.len() == self.config.replay_batches {
            self.replay.pop_front();
        }
        self.replay
            .push_back((observations.shallow_clone(), labels.shallow_clone()));
        let (window_observations, window_labels) = if self.replay.len() == 1 {
            (observations.shallow_clone(), labels)
        } else {
            let (observations, labels): (Vec<&Tensor>, Vec<&Tensor>) = self.replay.iter().map(|(o, l)| (o, l)).unzip();
            (Tensor::f_cat(&observations, 0)?, Tensor::f_cat(&labels, 0)?)
        };
        let window_samples = window_observations.size()[0] as usize;
        // The same minibatch steps as on the newest batch alone, drawn from the whole window.
        let steps_per_epoch = batch.samples / minibatch_size;
        let (mut loss_total, mut grad_total, mut steps) = (0.0, 0.0, 0usize);
        for _ in 0..self.config.num_learning_epochs {
            let permutation = self.rng.permutation(window_samples);
            for chunk in permutation.chunks_exact(minibatch_size).take(steps_per_epoch) {
                let indices = Tensor::from_slice(chunk).f_to_device(self.device)?;
                let predicted = self.forward(&window_observations.f_index_select(0, &indices)?)?;
                let labels = window_labels.f_index_select(0, &indices)?;
                let loss = distillation_loss(&predicted, &labels, self.config.loss)?;
                let loss_value = scalar(&loss)?;
                if !loss_value.is_finite() {
                    return Err(LearnerError::NonFiniteUpdate { what: "loss" });
                }
                for parameter in self.student.parameters_mut() {
                    parameter.zero_grad();
                }
                loss.f_backward()?;
                let grad_norm = clip_gradient_norm(
                    &self.student.parameters(),
                    self.config.max_grad_norm.unwrap_or(f64::INFINITY),
                )?;
                if !grad_norm.is_finite() {
                    return Err(LearnerError::NonFiniteUpdate { what: "gradient" });
                }
                self.optimizer
                    .step(&mut self.student.parameters_mut(), self.config.learning_rate)?;
                loss_total += loss_value;
                grad_total += grad_norm;
                steps += 1;
            }
        }
        self.normalizer.update(&observations)?;
        self.iteration += 1;
        Ok(DaggerStats {
            mean_loss: loss_total / steps as f64,
            mean_grad_norm: grad_total / steps as f64,
            learning_rate: self.config.learning_rate,
            minibatch_steps: steps,
        })
    }

    /// The acting policy as plain weights (student MLP and normaliser, no log std).
    pub fn acting_weights(&self) -> Result<PolicyWeights, LearnerError> {
        let config = self.normalizer.config();
        Ok(PolicyWeights {
            layers: self.student.dense_weights()?,
            normalizer_mean: self.normalizer.mean_f32(),
            normalizer_var: self.normalizer.var_f32(),
            obs_clip: config.clip,
            obs_epsilon: config.epsilon,
            log_std: None,
        })
    }

    /// The acting policy as safetensors bytes for publishing (`hover_core::policy` format).
    pub fn export_acting_policy(&self) -> Result<Vec<u8>, LearnerError> {
        Ok(self.acting_weights()?.to_safetensors()?)
    }

    /// Every parameter by checkpoint name, copied to the CPU.
    pub fn parameters_by_name(&self) -> Result<Vec<(String, Vec<f32>)>, LearnerError> {
        self.student
            .parameter_names("student")
            .into_iter()
            .zip(self.student.parameters())
            .map(|(name, parameter)| Ok((name, to_f32_vec(parameter)?)))
            .collect()
    }

    /// Parameters, Adam state, normaliser, counters, generator and config.
    pub fn checkpoint(&self) -> Result<Checkpoint, LearnerError> {
        let mut writer = CheckpointWriter::default();
        let names = self.student.parameter_names("student");
        writer.parameters_with_moments(&names, &self.student.parameters(), &self.optimizer)?;
        write_normalizer(&mut writer, "normalizer", &self.normalizer);
        writer.counter("learner.iteration", self.iteration);
        writer.rng("rng.update", &self.rng);
        Ok(writer.finish(DAGGER_KIND, self.iteration, &self.config, &self.dims)?)
    }

    /// Restores a learner exactly as it was saved.
    pub fn from_checkpoint(checkpoint: &Checkpoint) -> Result<Self, LearnerError> {
        Self::from_checkpoint_on(checkpoint, None)
    }

    /// Restores a learner onto `device` instead of the saved one (a checkpoint written on a CUDA machine
    /// resumed on a CPU one); `None` keeps the saved choice.
    pub fn from_checkpoint_on(checkpoint: &Checkpoint, device: Option<DeviceChoice>) -> Result<Self, LearnerError> {
        checkpoint.expect_kind(DAGGER_KIND)?;
        let reader = CheckpointReader::new(checkpoint)?;
        let (mut config, dims): (DaggerConfig, DaggerDims) = checkpoint.config_and_dims()?;
        if let Some(device) = device {
            config.device = device;
        }
        let mut learner = Self::new(config, dims)?;
        let device = learner.device;
        let names = learner.student.parameter_names("student");
        let shapes = learner.student.parameter_shapes();
        let adam = learner.config.adam.clone();
        learner.optimizer =
            reader.parameters_with_moments(&names, &shapes, learner.student.parameters_mut(), adam, device)?;
        let normalizer_config = learner.config.obs_normalization.clone();
        learner.normalizer = read_normalizer(&reader, "normalizer", dims.observations, &normalizer_config, device)?;
        learner.iteration = reader.counter("learner.iteration")?;
        learner.rng = reader.rng("rng.update")?;
        Ok(learner)
    }
}
