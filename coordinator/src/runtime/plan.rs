//! The phase pipeline of a run config: oracle PPO, then DAgger distillation, then evaluation, from the
//! run's name, schedule and `[evaluation]` table.

use hover_actor::eval::EvalPhaseConfig;
use hover_config::{PolicyObservation, RunConfig, RunConfigError};
use hover_proto::PhaseKind;

use super::RuntimeError;

/// One phase of the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct PhasePlan {
    /// Also the checkpoint store's phase name.
    pub name: String,
    pub kind: PhaseKind,
    /// The phase ends when the learner reaches this many iterations …
    pub target_iterations: u64,
    /// … or after this many minutes of running (0 = no time limit).
    pub minutes: f64,
    /// Observation layouts the actors send.
    pub observations: Vec<String>,
}

/// The run as the coordinator sees it.
#[derive(Clone, Debug)]
pub struct RunPlan {
    pub name: String,
    pub phases: Vec<PhasePlan>,
    /// The run config (TOML) every participant receives.
    pub config_toml: String,
    /// What the evaluation phase evaluates (the `[evaluation]` section).
    pub evaluation: EvalPhaseConfig,
}

/// The error of a refused run config, naming `file` and the field.
pub(super) fn refused(file: &str, error: RunConfigError) -> RuntimeError {
    match error {
        RunConfigError::Config { file, message } => RuntimeError::Config { file, message },
        other => RuntimeError::Config {
            file: file.to_string(),
            message: other.to_string(),
        },
    }
}

impl RunPlan {
    /// The pipeline of run config `text` (from `file`), which is checked whole as every role reads it.
    pub fn from_toml(text: &str, file: &str) -> Result<RunPlan, RuntimeError> {
        let config = RunConfig::parse(text, file, &[]).map_err(|e| refused(file, e))?;
        let s = &config.schedule;
        config
            .evaluation
            .eval_config(&Default::default())
            .map_err(|e| RuntimeError::Config {
                file: file.to_string(),
                message: format!("[evaluation]: {e}"),
            })?;
        let names = |list: &[&str]| list.iter().map(|s| s.to_string()).collect();
        let oracle = PhasePlan {
            name: "oracle".into(),
            kind: PhaseKind::OraclePpo,
            target_iterations: s.oracle_iterations,
            minutes: s.oracle_minutes,
            observations: match config.oracle.observation {
                PolicyObservation::Teacher => names(&["teacher", "critic"]),
                PolicyObservation::Student => names(&["student", "critic"]),
            },
        };
        let distill = PhasePlan {
            name: "distill".into(),
            kind: PhaseKind::DistillDagger,
            target_iterations: s.distill_iterations,
            minutes: s.distill_minutes,
            observations: names(&["teacher", "student", "reference_action"]),
        };
        let evaluation = PhasePlan {
            name: "evaluation".into(),
            kind: PhaseKind::Evaluation,
            target_iterations: 1,
            minutes: 0.0,
            observations: Vec::new(),
        };
        // An RL baseline (PPO on the student observation) has no oracle to distil: its PPO policy is what
        // the evaluation evaluates.
        let phases = match config.oracle.observation {
            PolicyObservation::Teacher => vec![oracle, distill, evaluation],
            PolicyObservation::Student => vec![oracle, evaluation],
        };
        Ok(RunPlan {
            name: config.name.clone(),
            phases,
            config_toml: text.to_string(),
            evaluation: config.evaluation.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_sets_the_phase_targets() {
        let plan = RunPlan::from_toml(
            "name = \"t\"\n[schedule]\noracle_iterations = 3\ndistill_iterations = 2\n[env]\nnum_envs = 2\n",
            "t.toml",
        )
        .unwrap();
        assert_eq!(plan.name, "t");
        let targets: Vec<u64> = plan.phases.iter().map(|p| p.target_iterations).collect();
        assert_eq!(targets, vec![3, 2, 1]);
        assert_eq!(plan.phases[1].kind, PhaseKind::DistillDagger);
    }

    #[test]
    fn a_baseline_run_trains_ppo_on_the_student_observation_and_evaluates_it() {
        let plan = RunPlan::from_toml("[oracle]\nobservation = \"student\"\n", "baseline.toml").unwrap();
        let kinds: Vec<PhaseKind> = plan.phases.iter().map(|p| p.kind).collect();
        assert_eq!(kinds, vec![PhaseKind::OraclePpo, PhaseKind::Evaluation]);
        assert_eq!(
            plan.phases[0].observations,
            vec!["student".to_string(), "critic".to_string()]
        );
        let oracle = RunPlan::from_toml("", "oracle.toml").unwrap();
        assert_eq!(
            oracle.phases[0].observations,
            vec!["teacher".to_string(), "critic".to_string()]
        );
    }

    #[test]
    fn a_bad_schedule_names_the_file_and_field() {
        let error = RunPlan::from_toml("[schedule]\noracle_minutes = -1.0\n", "bad.toml").unwrap_err();
        assert!(
            error.to_string().contains("bad.toml") && error.to_string().contains("oracle_minutes"),
            "{error}"
        );
        let error = RunPlan::from_toml("[evaluation]\nseeds = 0\n", "bad.toml").unwrap_err();
        assert!(
            error.to_string().contains("bad.toml") && error.to_string().contains("seeds"),
            "{error}"
        );
        let error = RunPlan::from_toml("[evaluation]\nmax_clip = 1.0\n", "bad.toml").unwrap_err();
        assert!(error.to_string().contains("max_clip"), "{error}");
    }

    #[test]
    fn the_evaluation_section_reaches_the_plan() {
        let plan = RunPlan::from_toml("[evaluation]\nseeds = 3\nmax_clip_seconds = 0.5\n", "t.toml").unwrap();
        assert_eq!(plan.evaluation.seeds, 3);
        assert_eq!(plan.evaluation.max_clip_seconds, Some(0.5));
    }
}
