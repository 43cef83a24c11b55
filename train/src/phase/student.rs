//! The DAgger phase's learner: the student on the labels of an oracle, its mean action on the teacher
//! observation of the same step expressed in the student's parametrisation.

use hover_actor::env::{ActionTargets, EnvConfig};
use hover_actor::role::PhaseNetwork;
use hover_core::robot::RobotModel;
use hover_learner::{Checkpoint, DaggerConfig, DaggerDims, DaggerLearner, PpoLearner};
use hover_proto::trajectory::TrajectoryRequirements;
use hover_proto::{EnvSpec, TrajectoryChunk};

use super::{PhaseLearner, Update};
use crate::role::distillation_batch;
use crate::TrainError;

pub struct StudentLearner {
    student: DaggerLearner,
    oracle: PpoLearner,
    labels_of: LabelConversion,
}

impl StudentLearner {
    /// A new student for environments of `spec` (the run's `env`), labelled by `oracle`.
    pub fn new(config: DaggerConfig, oracle: PpoLearner, env: &EnvConfig, spec: &EnvSpec) -> Result<Self, TrainError> {
        let width = |name: &str| spec.observation(name).map_or(0, |l| l.size as usize);
        let (teacher, actions) = (width("teacher"), spec.action_size as usize);
        if oracle.dims().observations != teacher || oracle.dims().actions != actions {
            return Err(TrainError::Config {
                file: "run config".into(),
                message: format!(
                    "the oracle takes {} observations and gives {} actions; this run's environment has {teacher} \
                     and {actions}: distil with the config the oracle was trained with",
                    oracle.dims().observations,
                    oracle.dims().actions,
                ),
            });
        }
        let dims = DaggerDims {
            observations: width("student"),
            actions,
        };
        Ok(StudentLearner {
            student: DaggerLearner::new(config, dims)?,
            oracle,
            labels_of: LabelConversion::new(env, &RobotModel::h1()),
        })
    }

    /// The student `checkpoint` holds, labelled by `oracle`.
    pub fn resume(checkpoint: &Checkpoint, oracle: PpoLearner, env: &EnvConfig) -> Result<Self, TrainError> {
        Ok(StudentLearner {
            student: DaggerLearner::from_checkpoint(checkpoint)?,
            oracle,
            labels_of: LabelConversion::new(env, &RobotModel::h1()),
        })
    }

    pub fn into_inner(self) -> DaggerLearner {
        self.student
    }
}

impl PhaseLearner for StudentLearner {
    const NETWORK: PhaseNetwork = PhaseNetwork::Student;
    const CURVE: &'static str = "distill";
    const COLUMNS: &'static [&'static str] = &["Loss/distillation", "Loss/learning_rate"];
    const ON_POLICY: bool = false;

    fn requirements(&self) -> TrajectoryRequirements {
        TrajectoryRequirements {
            observations: vec!["teacher".into(), "student".into(), "reference_action".into()],
            policy_gradient: false,
        }
    }

    fn iteration(&self) -> u64 {
        self.student.iteration()
    }

    fn export_acting_policy(&self) -> Result<Vec<u8>, TrainError> {
        Ok(self.student.export_acting_policy()?)
    }

    fn checkpoint(&self) -> Result<Checkpoint, TrainError> {
        Ok(self.student.checkpoint()?)
    }

    fn update(&mut self, chunks: &[TrajectoryChunk]) -> Result<Update, TrainError> {
        let batch = distillation_batch(chunks, &self.oracle, &self.labels_of)?;
        let stats = self.student.update(&batch)?;
        Ok(Update {
            samples: batch.samples,
            values: vec![stats.mean_loss, stats.learning_rate],
            summary: format!("loss {:>8.4}", stats.mean_loss),
        })
    }
}

/// How the oracle's actions become the student's DAgger labels: the same joint targets, in the student's
/// parametrisation (around the default pose, the uniform `action_scale`). With the oracle's targets
/// `c + s_o ⊙ a_o` (c the reference's next frame or the default pose), the label is
/// `a = (s_o / s) ⊙ a_o + r`, where `r = (c − q_default) / s` is the environment's `reference_action`
/// for an oracle around the reference and 0 otherwise.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelConversion {
    /// `s_o / s` per joint.
    ratios: Vec<f32>,
    around_reference: bool,
}

impl LabelConversion {
    /// The conversion for an oracle acting in `env` (the run's environment config) on `model`.
    pub fn new(env: &EnvConfig, model: &RobotModel) -> LabelConversion {
        LabelConversion {
            ratios: env
                .action_scales(model)
                .iter()
                .map(|s| (s / env.action_scale) as f32)
                .collect(),
            around_reference: env.action == ActionTargets::Reference,
        }
    }

    /// Whether the environment must provide `reference_action` for [`Self::apply`].
    pub fn needs_reference_action(&self) -> bool {
        self.around_reference
    }

    /// Converts `[rows, joints]` oracle actions in place; `reference_action` has the same shape (unused,
    /// and may be empty, for an oracle around the default pose).
    pub fn apply(&self, actions: &mut [f32], reference_action: &[f32]) -> Result<(), String> {
        let joints = self.ratios.len();
        if !actions.len().is_multiple_of(joints) {
            return Err(format!(
                "{} oracle actions are not rows of {joints} joints",
                actions.len()
            ));
        }
        if self.around_reference && reference_action.len() != actions.len() {
            return Err(format!(
                "{} oracle actions against {} reference actions",
                actions.len(),
                reference_action.len()
            ));
        }
        for (i, a) in actions.iter_mut().enumerate() {
            *a *= self.ratios[i % joints];
            if self.around_reference {
                *a += reference_action[i];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use hover_actor::env::ActionScaleRule;

    use super::*;

    #[test]
    fn labels_are_the_oracles_targets_in_the_students_parametrisation() {
        let model = RobotModel::h1();
        let ankle = model.joint_index("left_ankle").unwrap();
        let knee = model.joint_index("left_knee").unwrap();
        let mut env = EnvConfig::default();
        // Around the default pose with the uniform scale: the oracle's action is the label.
        let mut actions = vec![0.5f32; model.num_joints()];
        LabelConversion::new(&env, &model).apply(&mut actions, &[]).unwrap();
        assert!(actions.iter().all(|&a| a == 0.5));

        // Around the reference, with effort / stiffness scales: the H1's ankle (40 N·m, 20 N·m/rad)
        // has 0.25 · 40 / 20 = 0.5 rad per unit, twice the student's 0.25; its knee (300 N·m,
        // 200 N·m/rad) 0.375, 1.5 times. Label = ratio · a + reference_action.
        env.action = ActionTargets::Reference;
        env.action_scale_rule = ActionScaleRule::EffortOverStiffness;
        let conversion = LabelConversion::new(&env, &model);
        assert!(conversion.needs_reference_action());
        let mut actions = vec![1.0f32; model.num_joints()];
        let reference_action = vec![0.25f32; model.num_joints()];
        conversion.apply(&mut actions, &reference_action).unwrap();
        assert!((actions[ankle] - (2.0 + 0.25)).abs() < 1e-6, "{}", actions[ankle]);
        assert!((actions[knee] - (1.5 + 0.25)).abs() < 1e-6, "{}", actions[knee]);
        assert!(conversion
            .apply(&mut actions, &[0.0; 3])
            .unwrap_err()
            .contains("reference actions"));
    }
}
