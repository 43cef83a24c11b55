//! The distillation phase in one process: DAgger. The student acts from the first step on its masked
//! command and proprioception; every step is labelled with the oracle's mean action on the teacher
//! observation.

use std::path::Path;

use hover_actor::role::{env_spec, PhaseNetwork};
use hover_core::robot::RobotModel;
use hover_learner::{DaggerLearner, PpoLearner};

use crate::phase::{
    create_curve, phase_schedule, run_phase, IterationRecord, LocalHost, LocalPhase, PhaseLearner, StudentLearner,
};
use crate::{load_motions, RunConfig, TrainError};
use hover_config::PolicyObservation;

/// Distils `oracle` into a student for the configured iterations or minutes with the phase loop every
/// learner runs, rolled out in this process; writes `distill_progress.csv`, its TensorBoard events
/// (`tb/distill/`) and the final checkpoint (`student/`) under `out`.
pub fn distill_student(
    config: &RunConfig,
    oracle: &PpoLearner,
    out: &Path,
    report: impl FnMut(&IterationRecord),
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
    let spec = env_spec(&model, &config.env)?;
    let oracle = PpoLearner::from_checkpoint(&oracle.checkpoint()?)?;
    let mut student = StudentLearner::new(config.dagger.clone(), oracle, &config.env, &spec)?;
    let schedule = &config.schedule;
    let observations = student.requirements().observations;
    let mut host = LocalHost::new(LocalPhase {
        model: &model,
        env: &config.env,
        motions,
        network: PhaseNetwork::Student,
        observations: &observations,
        steps_per_env: schedule.steps_per_env,
        dir: out.join("student"),
        target_iterations: schedule.distill_iterations,
        minutes: schedule.distill_minutes,
    })?;
    let mut progress = create_curve::<StudentLearner>(out)?;
    run_phase(
        &mut student,
        &mut host,
        &mut progress,
        phase_schedule(config, schedule.distill_iterations),
        report,
    )?;
    Ok(student.into_inner())
}
