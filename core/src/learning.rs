//! The learner's configurations, `[ppo]` and `[dagger]` of a run config (TOML/JSON through serde;
//! PPO's defaults are the official HOVER settings, DAgger's say where they depart). Here rather than in
//! the learner so that every process checks a run config the same way without linking libtorch.

use serde::{Deserialize, Serialize};

/// A configuration field out of range or inconsistent.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("config field `{field}`: {reason}")]
pub struct FieldError {
    pub field: &'static str,
    pub reason: String,
}

/// Device choice of a run config: `auto` uses CUDA when libtorch sees a device, else the CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DeviceChoice {
    /// CUDA device 0 when available, else CPU.
    #[default]
    Auto,
    /// Always the CPU.
    Cpu,
    /// CUDA device 0; an error when none is available.
    Cuda,
}

/// How the PPO learning rate evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LearningRateSchedule {
    /// rsl_rl's adaptive rule on the KL divergence to the behaviour policy.
    #[default]
    Adaptive,
    /// Constant learning rate.
    Fixed,
}

/// Running observation normalisation: clip((x − mean) / sqrt(var + epsilon), ±clip).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NormalizerConfig {
    /// Clip of the normalised value.
    pub clip: f32,
    /// Added to the variance. 1e-4 floors the denominator at 0.01, as rsl_rl's
    /// `EmpiricalNormalization` does (ε = 0.01 on the std): a feature that barely varied (a constant up
    /// to rounding) stays near 0 instead of being blown up to ±clip, where a few such features dominate
    /// the first layer's input.
    pub epsilon: f32,
}

impl Default for NormalizerConfig {
    fn default() -> Self {
        Self {
            clip: 5.0,
            epsilon: 1e-4,
        }
    }
}

/// Adam hyper-parameters other than the learning rate (PyTorch defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdamConfig {
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Added to the root of the second moment.
    pub epsilon: f64,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self {
            beta1: 0.9,
            beta2: 0.999,
            epsilon: 1e-8,
        }
    }
}

/// PPO of the oracle (HOVER / rsl_rl settings by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Seed of parameter initialisation, minibatch shuffling and action sampling.
    pub seed: u64,
    /// Where the networks live.
    pub device: DeviceChoice,
    /// Hidden widths of the actor MLP (ELU).
    pub actor_hidden: Vec<usize>,
    /// Hidden widths of the critic MLP (ELU).
    pub critic_hidden: Vec<usize>,
    /// Initial standard deviation of the Gaussian policy.
    pub init_std: f64,
    /// Initial learning rate.
    pub learning_rate: f64,
    /// Learning-rate schedule.
    pub schedule: LearningRateSchedule,
    /// KL target of the adaptive schedule.
    pub desired_kl: f64,
    /// Lower bound of the adaptive learning rate.
    pub min_learning_rate: f64,
    /// Upper bound of the adaptive learning rate.
    pub max_learning_rate: f64,
    /// Discount.
    pub gamma: f64,
    /// GAE λ.
    pub lambda: f64,
    /// PPO ratio clip ε (also the value clip).
    pub clip_param: f64,
    /// Passes over each batch.
    pub num_learning_epochs: usize,
    /// Minibatches per pass.
    pub num_mini_batches: usize,
    /// Entropy bonus coefficient.
    pub entropy_coef: f64,
    /// A fixed learning rate for the policy's log standard deviation instead of the adaptive one. With
    /// small batches the adaptive rate settles where Adam's near-sign steps on the wide first layer keep
    /// the KL on target — 1e-5 to 3e-5 on the quickstart — and there the one log-std parameter per joint
    /// moves at most 0.03 in a thousand updates: σ stays where it started. None: the shared rate.
    pub std_learning_rate: Option<f64>,
    /// Value loss coefficient.
    pub value_loss_coef: f64,
    /// Clip the value loss around the behaviour values.
    pub use_clipped_value_loss: bool,
    /// Global gradient norm bound.
    pub max_grad_norm: f64,
    /// Normalise advantages over the batch.
    pub normalize_advantage: bool,
    /// Train the critic on returns normalised by their running mean and spread (off in rsl_rl and the
    /// official settings; the quickstart turns it on because its few environments cannot afford the
    /// thousands of updates a critic needs to grow to HOVER's return scale).
    pub value_normalization: bool,
    /// Observation normalisers of actor and critic.
    pub obs_normalization: NormalizerConfig,
    /// Samples the return statistics of value normalisation remember: older returns weigh less as new
    /// ones arrive (the count is capped here), so the scale follows a policy whose returns grow.
    pub value_normalization_window: f64,
    /// Adam moments.
    pub adam: AdamConfig,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            device: DeviceChoice::Auto,
            actor_hidden: vec![512, 256, 128],
            critic_hidden: vec![512, 256, 128],
            init_std: 1.0,
            learning_rate: 1e-3,
            schedule: LearningRateSchedule::Adaptive,
            desired_kl: 0.01,
            min_learning_rate: 1e-5,
            max_learning_rate: 1e-2,
            gamma: 0.99,
            lambda: 0.95,
            clip_param: 0.2,
            num_learning_epochs: 5,
            num_mini_batches: 4,
            entropy_coef: 0.005,
            std_learning_rate: None,
            value_loss_coef: 1.0,
            use_clipped_value_loss: true,
            max_grad_norm: 0.2,
            normalize_advantage: true,
            value_normalization: false,
            obs_normalization: NormalizerConfig::default(),
            value_normalization_window: 100_000.0,
            adam: AdamConfig::default(),
        }
    }
}

impl PpoConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), FieldError> {
        validate_hidden("actor_hidden", &self.actor_hidden)?;
        validate_hidden("critic_hidden", &self.critic_hidden)?;
        positive("init_std", self.init_std)?;
        positive("learning_rate", self.learning_rate)?;
        positive("desired_kl", self.desired_kl)?;
        positive("min_learning_rate", self.min_learning_rate)?;
        positive("max_learning_rate", self.max_learning_rate)?;
        if self.min_learning_rate > self.max_learning_rate {
            return Err(config_error("min_learning_rate", "exceeds max_learning_rate"));
        }
        unit_interval("gamma", self.gamma)?;
        unit_interval("lambda", self.lambda)?;
        positive("clip_param", self.clip_param)?;
        at_least_one("num_learning_epochs", self.num_learning_epochs)?;
        at_least_one("num_mini_batches", self.num_mini_batches)?;
        non_negative("entropy_coef", self.entropy_coef)?;
        if let Some(rate) = self.std_learning_rate {
            positive("std_learning_rate", rate)?;
        }
        non_negative("value_loss_coef", self.value_loss_coef)?;
        positive("max_grad_norm", self.max_grad_norm)?;
        validate_normalizer(&self.obs_normalization)?;
        positive("value_normalization_window", self.value_normalization_window)?;
        validate_adam(&self.adam)
    }
}

/// DAgger's regression loss on one sample's action error â − a.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistillationLoss {
    /// ‖â − a‖²: fits the mean of the oracle's actions over what the student cannot tell apart; a sample
    /// far from its label pulls in proportion to its distance.
    #[default]
    SquaredNorm,
    /// ‖â − a‖ (the official code's): every sample pulls with the same strength, however far the student
    /// is from its label.
    Norm,
}

/// DAgger distillation of the student. The defaults are this project's; the official code's are 1 epoch
/// of 1 minibatch, gradient norm 0.2 and the [`DistillationLoss::Norm`] loss (configs/hover_official.toml).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaggerConfig {
    /// Seed of parameter initialisation and minibatch shuffling.
    pub seed: u64,
    /// Where the network lives.
    pub device: DeviceChoice,
    /// Hidden widths of the student MLP (ELU).
    pub hidden: Vec<usize>,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Passes over each batch.
    pub num_learning_epochs: usize,
    /// Minibatches per pass.
    pub num_mini_batches: usize,
    /// How many of the newest batches each update draws its minibatches from: DAgger's aggregated data
    /// set, bounded. 1 (the official code) regresses on the newest batch alone. More keeps the same
    /// number and size of minibatch steps but draws them from a wider set of the student's own states,
    /// and holds that many batches in memory (4 bytes per observation and label value). The window is
    /// not part of a checkpoint: a resumed learner refills it from its next batches.
    pub replay_batches: usize,
    /// Global gradient norm bound; none by default.
    pub max_grad_norm: Option<f64>,
    /// The regression loss.
    pub loss: DistillationLoss,
    /// Student observation normaliser.
    pub obs_normalization: NormalizerConfig,
    /// Adam moments.
    pub adam: AdamConfig,
}

impl Default for DaggerConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            device: DeviceChoice::Auto,
            hidden: vec![512, 256, 128],
            learning_rate: 5e-4,
            num_learning_epochs: 5,
            num_mini_batches: 4,
            replay_batches: 1,
            max_grad_norm: None,
            loss: DistillationLoss::SquaredNorm,
            obs_normalization: NormalizerConfig::default(),
            adam: AdamConfig::default(),
        }
    }
}

impl DaggerConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), FieldError> {
        validate_hidden("hidden", &self.hidden)?;
        positive("learning_rate", self.learning_rate)?;
        at_least_one("num_learning_epochs", self.num_learning_epochs)?;
        at_least_one("num_mini_batches", self.num_mini_batches)?;
        at_least_one("replay_batches", self.replay_batches)?;
        if let Some(norm) = self.max_grad_norm {
            positive("max_grad_norm", norm)?;
        }
        validate_normalizer(&self.obs_normalization)?;
        validate_adam(&self.adam)
    }
}

fn config_error(field: &'static str, reason: impl Into<String>) -> FieldError {
    FieldError {
        field,
        reason: reason.into(),
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(config_error(field, format!("must be finite and > 0, is {value}")))
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(config_error(field, format!("must be finite and ≥ 0, is {value}")))
    }
}

fn unit_interval(field: &'static str, value: f64) -> Result<(), FieldError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(config_error(field, format!("must lie in [0, 1], is {value}")))
    }
}

fn at_least_one(field: &'static str, value: usize) -> Result<(), FieldError> {
    if value >= 1 {
        Ok(())
    } else {
        Err(config_error(field, "must be ≥ 1"))
    }
}

fn validate_hidden(field: &'static str, hidden: &[usize]) -> Result<(), FieldError> {
    if hidden.contains(&0) {
        Err(config_error(field, format!("widths must be ≥ 1, are {hidden:?}")))
    } else {
        Ok(())
    }
}

fn validate_normalizer(config: &NormalizerConfig) -> Result<(), FieldError> {
    if !(config.clip.is_finite() && config.clip > 0.0) {
        return Err(config_error(
            "obs_normalization.clip",
            format!("must be finite and > 0, is {}", config.clip),
        ));
    }
    if !(config.epsilon.is_finite() && config.epsilon >= 0.0) {
        return Err(config_error(
            "obs_normalization.epsilon",
            format!("must be finite and ≥ 0, is {}", config.epsilon),
        ));
    }
    Ok(())
}

fn validate_adam(config: &AdamConfig) -> Result<(), FieldError> {
    for (field, beta) in [("adam.beta1", config.beta1), ("adam.beta2", config.beta2)] {
        if !(0.0..1.0).contains(&beta) {
            return Err(config_error(field, format!("must lie in [0, 1), is {beta}")));
        }
    }
    positive("adam.epsilon", config.epsilon)
}
