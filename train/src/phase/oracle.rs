//! The PPO phase's learner: the oracle on the teacher observation, or an RL baseline on the student
//! observation (`oracle.observation`); values come from its critic on arrival.

use hover_config::PolicyObservation;
use hover_learner::{Checkpoint, PpoConfig, PpoDims, PpoLearner};
use hover_proto::trajectory::TrajectoryRequirements;
use hover_proto::{EnvSpec, TrajectoryChunk};

use super::{PhaseLearner, Update};
use crate::role::rollout_batch;
use crate::TrainError;

pub struct OracleLearner {
    learner: PpoLearner,
    observation: PolicyObservation,
}

impl OracleLearner {
    /// A new learner for environments of `spec`.
    pub fn new(config: PpoConfig, observation: PolicyObservation, spec: &EnvSpec) -> Result<Self, TrainError> {
        let width = |name: &str| spec.observation(name).map_or(0, |l| l.size as usize);
        let dims = PpoDims {
            observations: width(input_layout(observation)),
            critic_observations: width("critic"),
            actions: spec.action_size as usize,
        };
        Ok(OracleLearner {
            learner: PpoLearner::new(config, dims)?,
            observation,
        })
    }

    /// The learner `checkpoint` holds.
    pub fn resume(checkpoint: &Checkpoint, observation: PolicyObservation) -> Result<Self, TrainError> {
        Ok(OracleLearner {
            learner: PpoLearner::from_checkpoint(checkpoint)?,
            observation,
        })
    }

    pub fn into_inner(self) -> PpoLearner {
        self.learner
    }
}

fn input_layout(observation: PolicyObservation) -> &'static str {
    match observation {
        PolicyObservation::Teacher => "teacher",
        PolicyObservation::Student => "student",
    }
}

impl PhaseLearner for OracleLearner {
    const NETWORK: hover_actor::role::PhaseNetwork = hover_actor::role::PhaseNetwork::Oracle;
    const CURVE: &'static str = "oracle";
    const COLUMNS: &'static [&'static str] = &[
        "Train/mean_step_reward",
        "Loss/value_function",
        "Loss/surrogate",
        "Loss/entropy",
        "Policy/mean_kl",
        "Loss/learning_rate",
        "Policy/mean_noise_std",
    ];
    const ON_POLICY: bool = true;

    fn requirements(&self) -> TrajectoryRequirements {
        TrajectoryRequirements {
            observations: vec![input_layout(self.observation).into(), "critic".into()],
            policy_gradient: true,
        }
    }

    fn iteration(&self) -> u64 {
        self.learner.iteration()
    }

    fn export_acting_policy(&self) -> Result<Vec<u8>, TrainError> {
        Ok(self.learner.export_acting_policy()?)
    }

    fn checkpoint(&self) -> Result<Checkpoint, TrainError> {
        Ok(self.learner.checkpoint()?)
    }

    fn update(&mut self, chunks: &[TrajectoryChunk]) -> Result<Update, TrainError> {
        let batch = rollout_batch(chunks, &self.learner, input_layout(self.observation))?;
        let stats = self.learner.update(&batch)?;
        let samples = batch.samples();
        let mean_step_reward = batch.rewards.iter().map(|r| f64::from(*r)).sum::<f64>() / samples as f64;
        Ok(Update {
            samples,
            values: vec![
                mean_step_reward,
                stats.mean_value_loss,
                stats.mean_surrogate_loss,
                stats.mean_entropy,
                stats.mean_kl,
                stats.learning_rate,
                stats.mean_noise_std,
            ],
            summary: format!("value loss {:>8.4} | kl {:>6.4}", stats.mean_value_loss, stats.mean_kl),
        })
    }
}
