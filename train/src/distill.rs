//! The distillation phase: DAgger. The student acts from the first step on its masked command and
//! proprioception; every step is labelled with the oracle's mean action on the teacher observation.

use std::path::Path;
use std::time::Instant;

use hover_actor::env::{ObservationSet, VecEnv};
use hover_core::robot::RobotModel;
use hover_learner::{DaggerDims, DaggerLearner, DaggerStats, DistillationBatch, PpoLearner};

use crate::baseline::PolicyObservation;
use crate::log::{EpisodeSummary, ProgressLog};
use crate::{load_motions, save_phase, RunConfig, TrainError};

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
    let mut env_config = config.env.clone();
    env_config.observations = ObservationSet {
        teacher: true,
        critic: false,
        student: true,
    };
    env_config.track_masked_keypoints_only = true;
    let mut env = VecEnv::new(&model, &env_config, motions)?;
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
    let teacher_width = env.teacher_layout().teacher.len();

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
            let labels = oracle.mean_actions(&env.buffers().teacher, n)?;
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
