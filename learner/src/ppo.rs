//! PPO of the oracle: clipped surrogate, clipped value loss, entropy bonus, adaptive-KL learning rate,
//! global gradient clipping, shuffled minibatches over several epochs.

use hover_core::policy::PolicyWeights;
use tch::{Device, Kind, Tensor};

use crate::actor_critic::ActorCritic;
use crate::adam::Adam;
use crate::batch::{PpoDims, RolloutBatch};
use crate::checkpoint::{Checkpoint, CheckpointReader, CheckpointWriter};
use crate::config::{LearningRateSchedule, PpoConfig};
use crate::device::{DeviceChoice, ResolveDevice};
use crate::error::LearnerError;
use crate::gae::{generalized_advantages, GaeInput};
use crate::losses::{
    clip_gradient_norm, clipped_surrogate_loss, gaussian_entropy, gaussian_kl, gaussian_log_prob, value_loss,
};
use crate::normalizer::RunningNormalizer;
use crate::rng::LearnerRng;
use crate::tensor_util::{matrix, scalar, to_f32_vec, vector};
use crate::value_scale::ValueScale;

/// Checkpoint `kind` of a PPO learner.
pub const PPO_KIND: &str = "ppo";

/// Statistics of one [`PpoLearner::update`], averaged over its minibatch steps.
#[derive(Debug, Clone, PartialEq)]
pub struct PpoStats {
    /// Mean value loss.
    pub mean_value_loss: f64,
    /// Mean clipped surrogate loss.
    pub mean_surrogate_loss: f64,
    /// Mean policy entropy.
    pub mean_entropy: f64,
    /// Mean KL(behaviour ‖ current) measured before each step.
    pub mean_kl: f64,
    /// Learning rate after the update.
    pub learning_rate: f64,
    /// Mean standard deviation of the policy's Gaussian after the update (the exploration noise).
    pub mean_noise_std: f64,
    /// Fraction of samples whose ratio left [1 − ε, 1 + ε].
    pub clip_fraction: f64,
    /// Mean global gradient norm before clipping.
    pub mean_grad_norm: f64,
    /// Minibatch steps taken.
    pub minibatch_steps: usize,
}

/// What [`PpoLearner::act`] returns for N environments.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSample {
    /// `[N, actions]` sampled actions.
    pub actions: Vec<f32>,
    /// `[N]` log-probabilities of the sampled actions.
    pub log_probs: Vec<f32>,
    /// `[N]` critic values.
    pub values: Vec<f32>,
    /// `[N, actions]` policy means.
    pub action_means: Vec<f32>,
    /// `[N, actions]` policy standard deviations.
    pub action_stds: Vec<f32>,
}

/// The PPO learner of the oracle.
#[derive(Debug)]
pub struct PpoLearner {
    config: PpoConfig,
    dims: PpoDims,
    device: Device,
    model: ActorCritic,
    optimizer: Adam,
    learning_rate: f64,
    iteration: u64,
    update_rng: LearnerRng,
    act_rng: LearnerRng,
    /// Statistics of the value targets; used only with `config.value_normalization`.
    value_scale: ValueScale,
}

struct MinibatchTensors {
    observations: Tensor,
    critic_observations: Tensor,
    actions: Tensor,
    old_log_probs: Tensor,
    old_means: Tensor,
    old_stds: Tensor,
    old_values: Tensor,
    returns: Tensor,
    advantages: Tensor,
}

impl MinibatchTensors {
    fn select(&self, indices: &Tensor) -> Result<Self, LearnerError> {
        let take = |t: &Tensor| t.f_index_select(0, indices).map_err(LearnerError::from);
        Ok(Self {
            observations: take(&self.observations)?,
            critic_observations: take(&self.critic_observations)?,
            actions: take(&self.actions)?,
            old_log_probs: take(&self.old_log_probs)?,
            old_means: take(&self.old_means)?,
            old_stds: take(&self.old_stds)?,
            old_values: take(&self.old_values)?,
            returns: take(&self.returns)?,
            advantages: take(&self.advantages)?,
        })
    }
}

#[derive(Default)]
struct StepStats {
    value_loss: f64,
    surrogate_loss: f64,
    entropy: f64,
    kl: f64,
    clip_fraction: f64,
    grad_norm: f64,
}

impl PpoLearner {
    /// A fresh learner; parameters are drawn from stream 0 of `config.seed`, actions from stream 1.
    pub fn new(config: PpoConfig, dims: PpoDims) -> Result<Self, LearnerError> {
        config.validate()?;
        validate_dims(&dims)?;
        let device = config.device.resolve()?;
        let mut update_rng = LearnerRng::new(config.seed, 0);
        let model = ActorCritic::new(&dims, &config, &mut update_rng, device)?;
        let optimizer = Adam::new(config.adam.clone(), &model.parameters())?;
        Ok(Self {
            learning_rate: config.learning_rate,
            act_rng: LearnerRng::new(config.seed, 1),
            config,
            dims,
            device,
            model,
            optimizer,
            iteration: 0,
            update_rng,
            value_scale: ValueScale::default(),
        })
    }

    /// The resolved configuration.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }

    /// Network widths.
    pub fn dims(&self) -> &PpoDims {
        &self.dims
    }

    /// The device the networks live on.
    pub fn device(&self) -> Device {
        self.device
    }

    /// Updates done.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Current learning rate.
    pub fn learning_rate(&self) -> f64 {
        self.learning_rate
    }

    /// The actor-critic.
    pub fn model(&self) -> &ActorCritic {
        &self.model
    }

    /// Samples actions for `envs` observations and evaluates the critic (rollouts inside the learner).
    pub fn act(
        &mut self,
        observations: &[f32],
        critic_observations: &[f32],
        envs: usize,
    ) -> Result<ActionSample, LearnerError> {
        let _guard = tch::no_grad_guard();
        let actions_width = self.dims.actions;
        let means = self.model.action_mean(&self.observation_tensor(observations, envs)?)?;
        let action_means = to_f32_vec(&means)?;
        let std = to_f32_vec(&self.model.log_std.f_exp()?)?;
        let action_stds: Vec<f32> = (0..envs).flat_map(|_| std.iter().copied()).collect();
        let actions: Vec<f32> = action_means
            .iter()
            .zip(&action_stds)
            .map(|(mean, std)| mean + std * self.act_rng.standard_normal())
            .collect();
        let action_tensor = matrix(&actions, envs, actions_width, self.device)?;
        let log_probs = to_f32_vec(&gaussian_log_prob(&action_tensor, &means, &self.model.log_std)?)?;
        let values = self.values(critic_observations, envs)?;
        Ok(ActionSample {
            actions,
            log_probs,
            values,
            action_means,
            action_stds,
        })
    }

    /// Mean actions `[rows, actions]` of actor observations: the oracle's DAgger labels.
    pub fn mean_actions(&self, observations: &[f32], rows: usize) -> Result<Vec<f32>, LearnerError> {
        let _guard = tch::no_grad_guard();
        to_f32_vec(&self.model.action_mean(&self.observation_tensor(observations, rows)?)?)
    }

    /// Critic values `[rows]` of critic observations (for `values`, `final_values`, `last_values`).
    pub fn values(&self, critic_observations: &[f32], rows: usize) -> Result<Vec<f32>, LearnerError> {
        let _guard = tch::no_grad_guard();
        let expected = rows * self.dims.critic_observations;
        if critic_observations.len() != expected {
            return Err(length_error("critic_observations", critic_observations.len(), expected));
        }
        let input = matrix(critic_observations, rows, self.dims.critic_observations, self.device)?;
        let mut values = to_f32_vec(&self.model.value(&input)?)?;
        if self.config.value_normalization {
            self.value_scale.denormalize_in_place(&mut values);
        }
        Ok(values)
    }

    /// One PPO update on a rollout; afterwards the normalisers absorb the batch's observations.
    ///
    /// The normalisers stay frozen during the gradient steps so that the current policy's log-probabilities
    /// are comparable with those of the behaviour policy, which acted with the published (frozen) one.
    pub fn update(&mut self, batch: &RolloutBatch) -> Result<PpoStats, LearnerError> {
        batch.validate(&self.dims)?;
        let samples = batch.samples();
        let minibatch_size = samples / self.config.num_mini_batches;
        if minibatch_size == 0 {
            return Err(LearnerError::Batch {
                field: "steps",
                reason: format!(
                    "{samples} samples cannot fill {} minibatches",
                    self.config.num_mini_batches
                ),
            });
        }
        let all = self.batch_tensors(batch)?;
        let mut totals = StepStats::default();
        let mut steps = 0usize;
        for _ in 0..self.config.num_learning_epochs {
            let permutation = self.update_rng.permutation(samples);
            for chunk in permutation.chunks_exact(minibatch_size) {
                let indices = Tensor::from_slice(chunk).f_to_device(self.device)?;
                let step = self.minibatch_step(&all.select(&indices)?)?;
                totals.value_loss += step.value_loss;
                totals.surrogate_loss += step.surrogate_loss;
                totals.entropy += step.entropy;
                totals.kl += step.kl;
                totals.clip_fraction += step.clip_fraction;
                totals.grad_norm += step.grad_norm;
                steps += 1;
            }
        }
        self.model.actor_normalizer.update(&all.observations)?;
        self.model.critic_normalizer.update(&all.critic_observations)?;
        self.iteration += 1;
        let n = steps as f64;
        let mean_noise_std = scalar(&self.model.log_std.f_exp()?.f_mean(Kind::Float)?)?;
        Ok(PpoStats {
            mean_value_loss: totals.value_loss / n,
            mean_surrogate_loss: totals.surrogate_loss / n,
            mean_entropy: totals.entropy / n,
            mean_kl: totals.kl / n,
            learning_rate: self.learning_rate,
            mean_noise_std,
            clip_fraction: totals.clip_fraction / n,
            mean_grad_norm: totals.grad_norm / n,
            minibatch_steps: steps,
        })
    }

    fn batch_tensors(&mut self, batch: &RolloutBatch) -> Result<MinibatchTensors, LearnerError> {
        let gae = generalized_advantages(&GaeInput {
            steps: batch.steps,
            envs: batch.envs,
            rewards: &batch.rewards,
            values: &batch.values,
            terminated: &batch.terminated,
            truncated: &batch.truncated,
            final_values: &batch.final_values,
            last_values: &batch.last_values,
            gamma: self.config.gamma,
            lambda: self.config.lambda,
        });
        let mut advantages = gae.advantages;
        if self.config.normalize_advantage {
            normalize_in_place(&mut advantages);
        }
        let (old_values, returns) = if self.config.value_normalization {
            self.value_scale
                .update(&gae.returns, self.config.value_normalization_window);
            (
                self.value_scale.normalize(&batch.values),
                self.value_scale.normalize(&gae.returns),
            )
        } else {
            (batch.values.clone(), gae.returns)
        };
        let samples = batch.samples();
        let device = self.device;
        let dims = &self.dims;
        Ok(MinibatchTensors {
            observations: matrix(&batch.observations, samples, dims.observations, device)?,
            critic_observations: matrix(&batch.critic_observations, samples, dims.critic_observations, device)?,
            actions: matrix(&batch.actions, samples, dims.actions, device)?,
            old_log_probs: vector(&batch.log_probs, device)?,
            old_means: matrix(&batch.action_means, samples, dims.actions, device)?,
            old_stds: matrix(&batch.action_stds, samples, dims.actions, device)?,
            old_values: vector(&old_values, device)?,
            returns: vector(&returns, device)?,
            advantages: vector(&advantages, device)?,
        })
    }

    fn minibatch_step(&mut self, batch: &MinibatchTensors) -> Result<StepStats, LearnerError> {
        let config = &self.config;
        let means = self.model.action_mean(&batch.observations)?;
        let log_std = &self.model.log_std;
        let kl = tch::no_grad(|| {
            let stds = log_std.f_exp()?.f_expand_as(&means)?;
            gaussian_kl(&batch.old_means, &batch.old_stds, &means, &stds).and_then(|kl| scalar(&kl))
        })?;
        if config.schedule == LearningRateSchedule::Adaptive {
            self.learning_rate = adapt_learning_rate(self.learning_rate, kl, config);
        }
        let log_probs = gaussian_log_prob(&batch.actions, &means, log_std)?;
        let ratio = log_probs.f_sub(&batch.old_log_probs)?.f_exp()?;
        let surrogate = clipped_surrogate_loss(&ratio, &batch.advantages, config.clip_param)?;
        let values = self.model.value(&batch.critic_observations)?;
        let value = value_loss(
            &values,
            &batch.old_values,
            &batch.returns,
            config.clip_param,
            config.use_clipped_value_loss,
        )?;
        let entropy = gaussian_entropy(log_std)?;
        let loss = surrogate
            .f_add(&value.f_mul_scalar(config.value_loss_coef)?)?
            .f_sub(&entropy.f_mul_scalar(config.entropy_coef)?)?;
        let loss_value = scalar(&loss)?;
        if !loss_value.is_finite() {
            return Err(LearnerError::NonFiniteUpdate { what: "loss" });
        }
        let clip_fraction = scalar(
            &ratio
                .f_sub_scalar(1.0)?
                .f_abs()?
                .f_gt(config.clip_param)?
                .f_to_kind(Kind::Float)?
                .f_mean(Kind::Float)?,
        )?;
        for parameter in self.model.parameters_mut() {
            parameter.zero_grad();
        }
        loss.f_backward()?;
        let grad_norm = clip_gradient_norm(&self.model.parameters(), config.max_grad_norm)?;
        if !grad_norm.is_finite() {
            return Err(LearnerError::NonFiniteUpdate { what: "gradient" });
        }
        let mut parameters = self.model.parameters_mut();
        let mut rates = vec![self.learning_rate; parameters.len()];
        if let (Some(rate), Some(log_std)) = (config.std_learning_rate, rates.last_mut()) {
            // The log std is the last parameter (`ActorCritic::parameters_mut`).
            *log_std = rate;
        }
        self.optimizer.step_with_rates(&mut parameters, &rates)?;
        Ok(StepStats {
            value_loss: scalar(&value)?,
            surrogate_loss: scalar(&surrogate)?,
            entropy: scalar(&entropy)?,
            kl,
            clip_fraction,
            grad_norm,
        })
    }

    /// The acting policy as plain weights (actor MLP, actor normaliser, log std).
    pub fn acting_weights(&self) -> Result<PolicyWeights, LearnerError> {
        self.model.acting_weights()
    }

    /// The acting policy as safetensors bytes for publishing to actors (`hover_core::policy` format).
    pub fn export_acting_policy(&self) -> Result<Vec<u8>, LearnerError> {
        Ok(self.acting_weights()?.to_safetensors()?)
    }

    /// Every parameter by checkpoint name, copied to the CPU (for comparisons and logging).
    pub fn parameters_by_name(&self) -> Result<Vec<(String, Vec<f32>)>, LearnerError> {
        self.model
            .parameter_names()
            .into_iter()
            .zip(self.model.parameters())
            .map(|(n, p)| Ok((n, to_f32_vec(p)?)))
            .collect()
    }

    /// Parameters, Adam state, normalisers, counters, learning rate, generators and config.
    pub fn checkpoint(&self) -> Result<Checkpoint, LearnerError> {
        let mut writer = CheckpointWriter::default();
        writer.parameters_with_moments(&self.model.parameter_names(), &self.model.parameters(), &self.optimizer)?;
        write_normalizer(&mut writer, "actor_normalizer", &self.model.actor_normalizer);
        write_normalizer(&mut writer, "critic_normalizer", &self.model.critic_normalizer);
        writer.f64s("learner.learning_rate", &[self.learning_rate]);
        let scale = &self.value_scale;
        writer.f64s("value_scale", &[scale.mean(), scale.var(), scale.count()]);
        writer.counter("learner.iteration", self.iteration);
        writer.rng("rng.update", &self.update_rng);
        writer.rng("rng.act", &self.act_rng);
        Ok(writer.finish(PPO_KIND, self.iteration, &self.config, &self.dims)?)
    }

    /// Restores a learner exactly as it was saved; its next update equals the one it would have made.
    pub fn from_checkpoint(checkpoint: &Checkpoint) -> Result<Self, LearnerError> {
        Self::from_checkpoint_on(checkpoint, None)
    }

    /// Restores a learner onto `device` instead of the saved one (a checkpoint written on a CUDA machine
    /// resumed on a CPU one); `None` keeps the saved choice.
    pub fn from_checkpoint_on(checkpoint: &Checkpoint, device: Option<DeviceChoice>) -> Result<Self, LearnerError> {
        checkpoint.expect_kind(PPO_KIND)?;
        let reader = CheckpointReader::new(checkpoint)?;
        let (mut config, dims): (PpoConfig, PpoDims) = checkpoint.config_and_dims()?;
        if let Some(device) = device {
            config.device = device;
        }
        let mut learner = Self::new(config, dims)?;
        let device = learner.device;
        let names = learner.model.parameter_names();
        let shapes = learner.model.parameter_shapes();
        let adam = learner.config.adam.clone();
        learner.optimizer =
            reader.parameters_with_moments(&names, &shapes, learner.model.parameters_mut(), adam, device)?;
        let normalizer_config = learner.config.obs_normalization.clone();
        learner.model.actor_normalizer = read_normalizer(
            &reader,
            "actor_normalizer",
            dims.observations,
            &normalizer_config,
            device,
        )?;
        learner.model.critic_normalizer = read_normalizer(
            &reader,
            "critic_normalizer",
            dims.critic_observations,
            &normalizer_config,
            device,
        )?;
        learner.learning_rate = reader.f64s("learner.learning_rate", 1)?[0];
        let scale = reader.f64s("value_scale", 3)?;
        learner.value_scale = ValueScale::from_state(scale[0], scale[1], scale[2]);
        learner.iteration = reader.counter("learner.iteration")?;
        learner.update_rng = reader.rng("rng.update")?;
        learner.act_rng = reader.rng("rng.act")?;
        Ok(learner)
    }

    fn observation_tensor(&self, observations: &[f32], rows: usize) -> Result<Tensor, LearnerError> {
        let expected = rows * self.dims.observations;
        if observations.len() != expected {
            return Err(length_error("observations", observations.len(), expected));
        }
        matrix(observations, rows, self.dims.observations, self.device)
    }
}

/// rsl_rl's rule: KL above twice the target divides the rate by 1.5, below half the target (and > 0)
/// multiplies it by 1.5, within the configured bounds.
pub fn adapt_learning_rate(learning_rate: f64, kl: f64, config: &PpoConfig) -> f64 {
    if kl > 2.0 * config.desired_kl {
        (learning_rate / 1.5).max(config.min_learning_rate)
    } else if kl < config.desired_kl / 2.0 && kl > 0.0 {
        (learning_rate * 1.5).min(config.max_learning_rate)
    } else {
        learning_rate
    }
}

pub(crate) fn write_normalizer(writer: &mut CheckpointWriter, prefix: &str, normalizer: &RunningNormalizer) {
    writer.f64s(&format!("{prefix}.mean"), normalizer.mean());
    writer.f64s(&format!("{prefix}.var"), normalizer.var());
    writer.f64s(&format!("{prefix}.count"), &[normalizer.count()]);
}

pub(crate) fn read_normalizer(
    reader: &CheckpointReader<'_>,
    prefix: &str,
    size: usize,
    config: &crate::config::NormalizerConfig,
    device: Device,
) -> Result<RunningNormalizer, LearnerError> {
    let mean = reader.f64s(&format!("{prefix}.mean"), size)?;
    let var = reader.f64s(&format!("{prefix}.var"), size)?;
    let count = reader.f64s(&format!("{prefix}.count"), 1)?[0];
    RunningNormalizer::from_state(mean, var, count, config.clone(), device)
}

/// (x − mean) / (std + 1e-8) with the unbiased std, as rsl_rl normalises advantages.
fn normalize_in_place(values: &mut [f32]) {
    let n = values.len() as f64;
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = if values.len() > 1 {
        values.iter().map(|&v| (f64::from(v) - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let std = var.sqrt();
    for v in values.iter_mut() {
        *v = ((f64::from(*v) - mean) / (std + 1e-8)) as f32;
    }
}

fn validate_dims(dims: &PpoDims) -> Result<(), LearnerError> {
    for (field, width) in [
        ("observations", dims.observations),
        ("critic_observations", dims.critic_observations),
        ("actions", dims.actions),
    ] {
        if width == 0 {
            return Err(LearnerError::Config {
                field,
                reason: "width must be ≥ 1".into(),
            });
        }
    }
    Ok(())
}

pub(crate) fn length_error(field: &'static str, found: usize, expected: usize) -> LearnerError {
    LearnerError::Batch {
        field,
        reason: format!("has {found} elements, expected {expected}"),
    }
}
