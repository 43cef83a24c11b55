//! The oracle phase in one process: PPO on the teacher observation; with `oracle.observation = "student"`
//! the same loop trains the RL baselines (see [`hover_config::oracle`]).

use std::path::Path;

use hover_actor::role::{env_spec, PhaseNetwork};
use hover_core::robot::RobotModel;
use hover_learner::{Checkpoint, PpoLearner};

use crate::phase::{
    create_curve, phase_schedule, run_phase, IterationRecord, LocalHost, LocalPhase, OracleLearner, PhaseLearner,
};
use crate::role::LEARNER_MANIFEST_FILE;
use crate::{load_motions, RunConfig, TrainError};

/// The oracle checkpoint an earlier run left in `dir`, to distil again: a `hover-train` run's `oracle/`,
/// or an oracle checkpoint of a distributed run's store (`checkpoints/<id>/`, pulled or in place).
pub fn load_oracle(dir: &Path) -> Result<PpoLearner, TrainError> {
    let checkpoint = if dir.join(LEARNER_MANIFEST_FILE).is_file() {
        Checkpoint::read_with_manifest(dir, LEARNER_MANIFEST_FILE)?
    } else {
        Checkpoint::read_from_dir(dir)?
    };
    Ok(PpoLearner::from_checkpoint(&checkpoint)?)
}

/// Trains the oracle (or, with `oracle.observation = "student"`, an RL baseline) for the configured
/// iterations or minutes with the phase loop every learner runs, rolled out in this process; writes
/// `oracle_progress.csv`, its TensorBoard events (`tb/oracle/`) and the final checkpoint (`oracle/`) under
/// `out`, calling `report` after every iteration.
pub fn train_oracle(
    config: &RunConfig,
    out: &Path,
    report: impl FnMut(&IterationRecord),
) -> Result<PpoLearner, TrainError> {
    let model = RobotModel::h1();
    let motions = load_motions(&config.motions, &model)?;
    let spec = env_spec(&model, &config.env)?;
    let mut learner = OracleLearner::new(config.ppo.clone(), config.oracle.observation, &spec)?;
    let schedule = &config.schedule;
    let observations = learner.requirements().observations;
    let mut host = LocalHost::new(LocalPhase {
        model: &model,
        env: &config.env,
        motions,
        network: PhaseNetwork::Oracle,
        observations: &observations,
        steps_per_env: schedule.steps_per_env,
        dir: out.join("oracle"),
        target_iterations: schedule.oracle_iterations,
        minutes: schedule.oracle_minutes,
    })?;
    let mut progress = create_curve::<OracleLearner>(out)?;
    run_phase(
        &mut learner,
        &mut host,
        &mut progress,
        phase_schedule(config, schedule.oracle_iterations),
        report,
    )?;
    Ok(learner.into_inner())
}

#[cfg(test)]
mod tests {
    use hover_learner::{PpoConfig, PpoDims};

    use super::*;

    fn tiny_oracle() -> PpoLearner {
        let config = PpoConfig {
            actor_hidden: vec![8],
            critic_hidden: vec![8],
            ..PpoConfig::default()
        };
        let dims = PpoDims {
            observations: 5,
            critic_observations: 6,
            actions: 3,
        };
        PpoLearner::new(config, dims).unwrap()
    }

    #[test]
    fn regression_an_oracle_checkpoint_of_a_distributed_runs_store_loads_for_distillation() {
        let oracle = tiny_oracle();
        let checkpoint = oracle.checkpoint().unwrap();
        let dir = tempfile::tempdir().unwrap();
        // A store checkpoint: the learner's manifest under its own name, beside the store's manifest.
        std::fs::write(
            dir.path().join(LEARNER_MANIFEST_FILE),
            serde_json::to_vec(&checkpoint.manifest).unwrap(),
        )
        .unwrap();
        std::fs::write(dir.path().join(crate::role::LEARNER_TENSORS_FILE), &checkpoint.tensors).unwrap();
        std::fs::write(dir.path().join("manifest.json"), br#"{"id": "000020-oracle-00000988"}"#).unwrap();
        let loaded = load_oracle(dir.path()).unwrap();
        assert_eq!(loaded.checkpoint().unwrap(), checkpoint);

        // A hover-train run's oracle/.
        let run = tempfile::tempdir().unwrap();
        checkpoint.write_to_dir(run.path()).unwrap();
        assert_eq!(load_oracle(run.path()).unwrap().checkpoint().unwrap(), checkpoint);
    }
}
