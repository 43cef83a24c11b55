//! The run configuration: one TOML file with the environment, the algorithms and the schedule, plus
//! dotted overrides from the command line (`--set ppo.learning_rate=3e-4`).

use std::path::Path;

use hover_actor::env::EnvConfig;
use hover_actor::eval::EvalPhaseConfig;
use hover_core::learning::{DaggerConfig, PpoConfig};
pub use hover_core::motion::MotionSource;
use hover_core::overrides::{apply_overrides, OverrideError};
use hover_core::robot::RobotModel;
pub use hover_core::schedule::Schedule;
use serde::{Deserialize, Serialize};

use crate::oracle::OracleConfig;

/// Why a run config was refused.
#[derive(Debug, thiserror::Error)]
pub enum RunConfigError {
    /// The file (or the defaults) is malformed or holds a value out of range.
    #[error("{file}: {message}")]
    Config { file: String, message: String },
    #[error("{}: {source}", path.display())]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    /// A `--set` override is malformed or refused.
    #[error(transparent)]
    Override(#[from] OverrideError),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    pub name: String,
    pub motions: MotionSource,
    pub schedule: Schedule,
    pub env: EnvConfig,
    /// The PPO phase's policy observation (the oracle's, or a baseline's).
    pub oracle: OracleConfig,
    pub ppo: PpoConfig,
    pub dagger: DaggerConfig,
    /// The distributed run's evaluation phase (read by the coordinator; the trainer keeps it with the run).
    pub evaluation: EvalPhaseConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            name: "hover".into(),
            motions: MotionSource::default(),
            schedule: Schedule::default(),
            env: EnvConfig::default(),
            oracle: OracleConfig::default(),
            ppo: PpoConfig::default(),
            dagger: DaggerConfig::default(),
            evaluation: EvalPhaseConfig::default(),
        }
    }
}

impl RunConfig {
    /// Reads `path` (or the defaults when `None`), applies `key=value` overrides, and validates.
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<RunConfig, RunConfigError> {
        let (text, file) = match path {
            Some(p) => (
                std::fs::read_to_string(p).map_err(|source| RunConfigError::Io {
                    path: p.to_path_buf(),
                    source,
                })?,
                p.display().to_string(),
            ),
            None => (String::new(), "<defaults>".to_string()),
        };
        RunConfig::parse(&text, &file, overrides)
    }

    /// Parses TOML `text` (named `file` in errors), applies `key=value` overrides, and validates; an
    /// error caused by an override names it.
    pub fn parse(text: &str, file: &str, overrides: &[String]) -> Result<RunConfig, RunConfigError> {
        let in_file = |message| RunConfigError::Config {
            file: file.to_string(),
            message,
        };
        let mut table: toml::Table = toml::from_str(text).map_err(|e| in_file(e.to_string()))?;
        let base = table.clone();
        let defaults = toml::Table::try_from(RunConfig::default()).map_err(|e| in_file(e.to_string()))?;
        let check = |t: &toml::Table| RunConfig::from_table(t.clone()).map(|_| ());
        if let Err(error) = apply_overrides(&mut table, &defaults, overrides, check) {
            // A file that is refused by itself is the file's error, unless an override mends it.
            return Err(match (error, RunConfig::from_table(base)) {
                (OverrideError::Rejected { .. }, Err(message)) => in_file(message),
                (error, _) => error.into(),
            });
        }
        RunConfig::from_table(table).map_err(in_file)
    }

    /// Deserialises and validates a configuration table; the error is the message alone.
    fn from_table(table: toml::Table) -> Result<RunConfig, String> {
        let config: RunConfig = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string())?;
        config.validate().map_err(|e| match e {
            RunConfigError::Config { message, .. } => message,
            other => other.to_string(),
        })?;
        Ok(config)
    }

    fn validate(&self) -> Result<(), RunConfigError> {
        let bad = |message: String| {
            Err(RunConfigError::Config {
                file: "run config".into(),
                message,
            })
        };
        if self.schedule.steps_per_env == 0 {
            return bad("schedule.steps_per_env must be at least 1".into());
        }
        for (field, v) in [
            ("oracle_minutes", self.schedule.oracle_minutes),
            ("distill_minutes", self.schedule.distill_minutes),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("schedule.{field} = {v} must be finite and non-negative"));
            }
        }
        self.env.sim.validate().map_err(|e| RunConfigError::Config {
            file: "run config".into(),
            message: format!("env.sim: {e}"),
        })?;
        self.env
            .validate(RobotModel::h1_cached())
            .map_err(|e| RunConfigError::Config {
                file: "run config".into(),
                message: format!("env: {e}"),
            })?;
        self.ppo.validate().map_err(|e| RunConfigError::Config {
            file: "run config".into(),
            message: format!("ppo: {e}"),
        })?;
        self.dagger.validate().map_err(|e| RunConfigError::Config {
            file: "run config".into(),
            message: format!("dagger: {e}"),
        })?;
        Ok(())
    }

    /// The resolved configuration as TOML, saved with the run.
    pub fn to_toml(&self) -> Result<String, RunConfigError> {
        toml::to_string(self).map_err(|e| RunConfigError::Config {
            file: "run config".into(),
            message: e.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_set_nested_values_with_toml_types() {
        let config = RunConfig::load(
            None,
            &[
                "ppo.learning_rate=3e-4".into(),
                "env.num_envs=7".into(),
                "name=run-a".into(),
            ],
        )
        .unwrap();
        assert_eq!(config.ppo.learning_rate, 3e-4);
        assert_eq!(config.env.num_envs, 7);
        assert_eq!(config.name, "run-a");
    }

    #[test]
    fn unknown_field_is_named() {
        let e = RunConfig::load(None, &["ppo.learning_rat=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("learning_rat"), "{e}");
    }

    #[test]
    fn invalid_value_is_refused() {
        let e = RunConfig::load(None, &["ppo.learning_rate=-1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--set ppo.learning_rate=-1"), "{e}");
        let e = RunConfig::load(None, &["novalue".into()]).unwrap_err().to_string();
        assert!(e.contains("novalue"), "{e}");
    }

    #[test]
    fn regression_a_bad_simulator_setting_is_refused_by_the_run_config_itself() {
        // It was checked only where a simulator was built (the actor, deploy), after the coordinator had
        // saved the run.
        let text = "[env.sim]\ndt = 0.0\n";
        let e = RunConfig::parse(text, "bad.toml", &[]).unwrap_err().to_string();
        assert!(
            e.contains("bad.toml") && e.contains("env.sim") && e.contains("dt"),
            "{e}"
        );
        let e = RunConfig::load(None, &["env.sim.pgs_iterations=0".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("pgs_iterations"), "{e}");
    }

    #[test]
    fn regression_a_bad_environment_setting_is_refused_by_the_run_config_itself() {
        // The environment checked these when an actor built it: the coordinator saved the run, and a
        // misspelt noise slice failed the actor's first episode.
        let e = RunConfig::load(
            None,
            &["env.randomization.observation_noise.scales={commandx=0.02}".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("observation_noise.scales.commandx"), "{e}");
        let e = RunConfig::load(None, &["env.termination.max_keypoint_distance=-1.0".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("max_keypoint_distance"), "{e}");
        let e = RunConfig::load(None, &["env.action_scale=0.0".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("action_scale"), "{e}");
        RunConfig::load(
            None,
            &["env.randomization.observation_noise.scales={command=0.02}".into()],
        )
        .expect("a slice of the student's observation");
    }

    #[test]
    fn noise_on_the_students_history_is_refused() {
        // The environment keeps the history's frames in the observation from step to step.
        let e = RunConfig::load(
            None,
            &["env.randomization.observation_noise.scales={history=0.01}".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("observation_noise.scales") && e.contains("'history'"), "{e}");
        RunConfig::load(
            None,
            &["env.randomization.observation_noise.scales={history=0.0,last_action=0.01}".into()],
        )
        .expect("no noise on the history, and the slice before it");
    }

    #[test]
    fn a_value_of_the_wrong_type_names_its_key() {
        let e = RunConfig::load(None, &["env.seed=1".into(), "schedule.oracle_iterations=abc".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--set schedule.oracle_iterations=abc"), "{e}");
    }

    #[test]
    fn resolved_config_round_trips() {
        let config = RunConfig::load(None, &["env.seed=9".into()]).unwrap();
        let again: RunConfig = toml::from_str(&config.to_toml().unwrap()).unwrap();
        assert_eq!(config, again);
    }

    /// `a.b.c` and the value of every non-table value under `table`.
    fn leaves(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                toml::Value::Table(inner) => leaves(inner, &path, out),
                other => out.push((path, other.clone())),
            }
        }
    }

    #[test]
    fn every_field_can_be_set_alone_over_an_empty_file() {
        let defaults = toml::Table::try_from(RunConfig::default()).unwrap();
        let mut fields = Vec::new();
        leaves(&defaults, "", &mut fields);
        assert!(fields.len() > 100, "only {} fields", fields.len());
        for (path, value) in fields {
            let assignment = format!("{path}={value}");
            let config = RunConfig::parse("", "empty.toml", std::slice::from_ref(&assignment))
                .unwrap_or_else(|e| panic!("{assignment}: {e}"));
            assert_eq!(config, RunConfig::default(), "{assignment} changed other fields");
        }
    }
}
