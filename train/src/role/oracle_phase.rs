//! The oracle phase's learner: PPO on the teacher observation, values from the critic.

use hover_learner::{Checkpoint, PpoDims, PpoLearner};
use hover_proto::trajectory::TrajectoryRequirements;
use hover_proto::{PhaseState, TrajectoryChunk};

use super::phase_learner::{PhaseLearner, Update};
use super::phases::{resume_or_new, Context};
use super::{rollout_batch, RoleError};

pub struct OracleLearner(PpoLearner);

impl PhaseLearner for OracleLearner {
    const NETWORK: &'static str = "oracle";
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

    fn requirements() -> TrajectoryRequirements {
        TrajectoryRequirements {
            observations: vec!["teacher".into(), "critic".into()],
            policy_gradient: true,
        }
    }

    fn start(context: &Context, phase: &PhaseState) -> Result<Self, RoleError> {
        let spec = &context.shared.spec;
        let width = |name: &str| spec.observation(name).map_or(0, |l| l.size as usize);
        let learner = resume_or_new(
            context,
            phase,
            |checkpoint| Ok(PpoLearner::from_checkpoint(checkpoint)?),
            || {
                Ok(PpoLearner::new(
                    context.config.ppo.clone(),
                    PpoDims {
                        observations: width("teacher"),
                        critic_observations: width("critic"),
                        actions: spec.action_size as usize,
                    },
                )?)
            },
        )?;
        Ok(OracleLearner(learner))
    }

    fn iteration(&self) -> u64 {
        self.0.iteration()
    }

    fn export_acting_policy(&self) -> Result<Vec<u8>, RoleError> {
        Ok(self.0.export_acting_policy()?)
    }

    fn checkpoint(&self) -> Result<Checkpoint, RoleError> {
        Ok(self.0.checkpoint()?)
    }

    fn update(&mut self, chunks: &[TrajectoryChunk]) -> Result<Update, RoleError> {
        let batch = rollout_batch(chunks, &self.0)?;
        let stats = self.0.update(&batch)?;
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
