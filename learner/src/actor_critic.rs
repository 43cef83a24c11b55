//! The oracle's actor-critic: Gaussian policy with state-independent log std, and a critic on the
//! privileged observation, each behind its own running normaliser.

use hover_core::policy::PolicyWeights;
use tch::{Device, Tensor};

use crate::batch::PpoDims;
use crate::config::PpoConfig;
use crate::error::LearnerError;
use crate::mlp::Mlp;
use crate::normalizer::RunningNormalizer;
use crate::rng::LearnerRng;
use crate::tensor_util::{to_f32_vec, vector};

/// Name of the log-std parameter in checkpoints.
pub const LOG_STD_NAME: &str = "log_std";

/// Actor MLP (mean action), log std, critic MLP (value) and their observation normalisers.
#[derive(Debug)]
pub struct ActorCritic {
    pub(crate) actor: Mlp,
    pub(crate) critic: Mlp,
    pub(crate) log_std: Tensor,
    pub(crate) actor_normalizer: RunningNormalizer,
    pub(crate) critic_normalizer: RunningNormalizer,
}

impl ActorCritic {
    /// Fresh networks: actor, then critic drawn from `rng`; log std = ln(init_std).
    pub fn new(dims: &PpoDims, config: &PpoConfig, rng: &mut LearnerRng, device: Device) -> Result<Self, LearnerError> {
        let actor = Mlp::new(dims.observations, &config.actor_hidden, dims.actions, rng, device)?;
        let critic = Mlp::new(dims.critic_observations, &config.critic_hidden, 1, rng, device)?;
        let log_std = vector(&vec![config.init_std.ln() as f32; dims.actions], device)?.set_requires_grad(true);
        Ok(Self {
            actor,
            critic,
            log_std,
            actor_normalizer: RunningNormalizer::new(dims.observations, config.obs_normalization.clone(), device)?,
            critic_normalizer: RunningNormalizer::new(
                dims.critic_observations,
                config.obs_normalization.clone(),
                device,
            )?,
        })
    }

    /// Mean action `[batch, actions]` of raw actor observations `[batch, observations]`.
    pub fn action_mean(&self, observations: &Tensor) -> Result<Tensor, LearnerError> {
        self.actor.forward(&self.actor_normalizer.normalize(observations)?)
    }

    /// Value `[batch]` of raw critic observations `[batch, critic_observations]`.
    pub fn value(&self, critic_observations: &Tensor) -> Result<Tensor, LearnerError> {
        Ok(self
            .critic
            .forward(&self.critic_normalizer.normalize(critic_observations)?)?
            .f_squeeze_dim(-1)?)
    }

    /// The state-independent log standard deviation `[actions]`.
    pub fn log_std(&self) -> &Tensor {
        &self.log_std
    }

    /// Trainable parameters: actor layers, critic layers, log std.
    pub fn parameters(&self) -> Vec<&Tensor> {
        let mut parameters = self.actor.parameters();
        parameters.extend(self.critic.parameters());
        parameters.push(&self.log_std);
        parameters
    }

    /// Mutable parameters in the order of [`Self::parameters`].
    pub fn parameters_mut(&mut self) -> Vec<&mut Tensor> {
        let mut parameters = self.actor.parameters_mut();
        parameters.extend(self.critic.parameters_mut());
        parameters.push(&mut self.log_std);
        parameters
    }

    /// Checkpoint names in the order of [`Self::parameters`].
    pub fn parameter_names(&self) -> Vec<String> {
        let mut names = self.actor.parameter_names("actor");
        names.extend(self.critic.parameter_names("critic"));
        names.push(LOG_STD_NAME.to_owned());
        names
    }

    /// Shapes in the order of [`Self::parameters`].
    pub fn parameter_shapes(&self) -> Vec<Vec<usize>> {
        let mut shapes = self.actor.parameter_shapes();
        shapes.extend(self.critic.parameter_shapes());
        shapes.push(vec![self.actor.widths()[self.actor.widths().len() - 1]]);
        shapes
    }

    /// What actors need to act: actor layers, actor normaliser, log std.
    pub fn acting_weights(&self) -> Result<PolicyWeights, LearnerError> {
        let config = self.actor_normalizer.config();
        Ok(PolicyWeights {
            layers: self.actor.dense_weights()?,
            normalizer_mean: self.actor_normalizer.mean_f32(),
            normalizer_var: self.actor_normalizer.var_f32(),
            obs_clip: config.clip,
            obs_epsilon: config.epsilon,
            log_std: Some(to_f32_vec(&self.log_std)?),
        })
    }
}
