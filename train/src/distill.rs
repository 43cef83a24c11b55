//! The distillation phase: DAgger. The student acts from the first step on its masked command and
//! proprioception; every step is labelled with the oracle's mean action on the teacher observation.

use std::path::Path;
use std::time::Instant;

use hover_actor::env::{ActionTargets, EnvConfig, ObservationSet, VecEnv};
use hover_core::robot::RobotModel;
use hover_learner::{DaggerDims, DaggerLearner, DaggerStats, DistillationBatch, PpoLearner};

use crate::log::{EpisodeSummary, ProgressLog};
use crate::{load_motions, save_phase, RunConfig, TrainError};
use hover_config::PolicyObservation;

#[derive(Clone, Debug)]
pub struct DistillIteration {
    pub iteration: u64,
    pub stats: DaggerStats,
    pub episodes: EpisodeSummary,
    pub fps: f64,
    pub elapsed_s: f64,
}

const COLUMNS: [&str; 7] = [
    "iteration",
    "Train/mean_reward",
    "Train/mean_episode_length",
    "Train/survival",
    "Loss/distillation",
    "Loss/learning_rate",
    "Perf/total_fps",
];

/// Distils `oracle` into a student for the configured iterations or minutes; writes
/// `distill_progress.csv`, its TensorBoard events (`tb/distill/`) and the final checkpoint (`student/`)
/// under `out`.
pub fn distill_student(
    config: &RunConfig,
    oracle: &PpoLearner,
    out: &Path,
    mut report: impl FnMut(&DistillIteration),
) -> Result<DaggerLearner, TrainError> {
    if config.oracle.observation != PolicyObservation::Teacher {
        return Err(TrainError::Config {
            file: "run config".into(),
            message: "oracle.observation = \"student\" trains an RL baseline, which has no distillation phase \
                      (run it with --phases oracle)"
                .into(),
        });
    }
    let model = RobotModel::h1();
    let motions = load_motions(&config.motions, &model)?;
    let mut env_config = config.env.clone().for_student_policy();
    env_config.observations = ObservationSet {
        teacher: true,
        critic: false,
        student: true,
        reference_action: true,
    };
    let labels_of = LabelConversion::new(&config.env, &model);
    env_config.track_masked_keypoints_only = true;
    let mut env = VecEnv::new(&model, &env_config, motions)?;
    let teacher_width = env.teacher_layout().teacher.len();
    if oracle.dims().observations != teacher_width || oracle.dims().actions != env.num_actions() {
        return Err(TrainError::Config {
            file: "run config".into(),
            message: format!(
                "the oracle takes {} observations and gives {} actions; this run's environment has {teacher_width} \
                 and {}: distil with the config the oracle was trained with",
                oracle.dims().observations,
                oracle.dims().actions,
                env.num_actions()
            ),
        });
    }
    let dims = DaggerDims {
        observations: env.student_layout().student.len(),
        actions: env.num_actions(),
    };
    let mut student = DaggerLearner::new(config.dagger.clone(), dims)?;
    std::fs::create_dir_all(out).map_err(|source| TrainError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let mut progress = ProgressLog::create(out, "distill", &COLUMNS)?;
    let n = env.num_envs();

    let started = Instant::now();
    let schedule = &config.schedule;
    for iteration in 0..schedule.distill_iterations {
        if started.elapsed().as_secs_f64() > schedule.distill_minutes * 60.0 {
            break;
        }
        let iteration_started = Instant::now();
        let mut batch = DistillationBatch::default();
        let mut episodes = Vec::new();
        for _ in 0..schedule.steps_per_env {
            let observations = env.buffers().student.clone();
            let mut labels = oracle.mean_actions(&env.buffers().teacher, n)?;
            labels_of
                .apply(&mut labels, &env.buffers().reference_action)
                .map_err(|message| TrainError::Config {
                    file: "run config".into(),
                    message,
                })?;
            debug_assert_eq!(env.buffers().teacher.len(), n * teacher_width);
            let actions = student.act(&observations, n)?;
            let out = env.step(&actions)?;
            episodes.extend(out.finished.iter().map(|(_, s)| s.clone()));
            batch.observations.extend_from_slice(&observations);
            batch.oracle_actions.extend_from_slice(&labels);
            batch.samples += n;
        }
        let stats = student.update(&batch)?;
        let record = DistillIteration {
            iteration,
            stats,
            episodes: EpisodeSummary::of(&episodes),
            fps: batch.samples as f64 / iteration_started.elapsed().as_secs_f64(),
            elapsed_s: started.elapsed().as_secs_f64(),
        };
        progress.row(&[
            iteration as f64,
            record.episodes.mean_return,
            record.episodes.mean_length,
            record.episodes.survival,
            record.stats.mean_loss,
            record.stats.learning_rate,
            record.fps,
        ])?;
        report(&record);
        if schedule.checkpoint_interval > 0 && (iteration + 1) % schedule.checkpoint_interval == 0 {
            save_phase(
                &out.join("student"),
                &student.checkpoint()?,
                &student.export_acting_policy()?,
            )?;
        }
    }
    save_phase(
        &out.join("student"),
        &student.checkpoint()?,
        &student.export_acting_policy()?,
    )?;
    Ok(student)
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
