//! The distillation phase's learner: DAgger of the student on the labels of the oracle, which is the
//! newest oracle checkpoint in the store.

use hover_core::robot::RobotModel;

use crate::distill::LabelConversion;
use hover_learner::{Checkpoint, DaggerDims, DaggerLearner, PpoLearner};
use hover_proto::trajectory::TrajectoryRequirements;
use hover_proto::{PhaseState, TrajectoryChunk};

use super::phase_learner::{PhaseLearner, Update};
use super::phases::{newest_checkpoint, resume_or_new, Context};
use super::{distillation_batch, RoleError};

pub struct StudentLearner {
    student: DaggerLearner,
    oracle: PpoLearner,
    labels_of: LabelConversion,
}

impl PhaseLearner for StudentLearner {
    const NETWORK: &'static str = "student";
    const CURVE: &'static str = "distill";
    const COLUMNS: &'static [&'static str] = &["Loss/distillation", "Loss/learning_rate"];
    const ON_POLICY: bool = false;

    fn requirements() -> TrajectoryRequirements {
        TrajectoryRequirements {
            observations: vec!["teacher".into(), "student".into(), "reference_action".into()],
            policy_gradient: false,
        }
    }

    fn start(context: &Context, phase: &PhaseState) -> Result<Self, RoleError> {
        let spec = &context.shared.spec;
        let (oracle_meta, oracle_checkpoint) = newest_checkpoint(context, "oracle")?.ok_or_else(|| {
            RoleError::Protocol("distillation needs an oracle checkpoint, and the store has none".into())
        })?;
        let oracle = PpoLearner::from_checkpoint(&oracle_checkpoint)?;
        tracing::info!(oracle_checkpoint = %oracle_meta.id, "distilling");
        let student = resume_or_new(
            context,
            phase,
            |checkpoint| Ok(DaggerLearner::from_checkpoint(checkpoint)?),
            || {
                Ok(DaggerLearner::new(
                    context.config.dagger.clone(),
                    DaggerDims {
                        observations: spec.observation("student").map_or(0, |l| l.size as usize),
                        actions: spec.action_size as usize,
                    },
                )?)
            },
        )?;
        Ok(StudentLearner {
            student,
            oracle,
            labels_of: LabelConversion::new(&context.config.env, &RobotModel::h1()),
        })
    }

    fn iteration(&self) -> u64 {
        self.student.iteration()
    }

    fn export_acting_policy(&self) -> Result<Vec<u8>, RoleError> {
        Ok(self.student.export_acting_policy()?)
    }

    fn checkpoint(&self) -> Result<Checkpoint, RoleError> {
        Ok(self.student.checkpoint()?)
    }

    fn update(&mut self, chunks: &[TrajectoryChunk]) -> Result<Update, RoleError> {
        let batch = distillation_batch(chunks, &self.oracle, &self.labels_of)?;
        let stats = self.student.update(&batch)?;
        Ok(Update {
            samples: batch.samples,
            values: vec![stats.mean_loss, stats.learning_rate],
            summary: format!("loss {:>8.4}", stats.mean_loss),
        })
    }
}
