//! The `[evaluation]` section of a run config: what the run's evaluation phase evaluates. The
//! environment is the run's own; this section sets seeds, clip length, randomisation and switches.

use serde::{Deserialize, Serialize};

use crate::env::EnvConfig;

use super::{EvalConfig, EvalError};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalPhaseConfig {
    /// Number of seeds (0, 1, ...); spreads are over these.
    pub seeds: u64,
    /// Play at most this much of each clip (seconds); unset plays clips to their end.
    pub max_clip_seconds: Option<f64>,
    /// Keep the run's domain randomisation.
    pub randomize: bool,
    /// Measure the scripted mode switches of [`EvalConfig::default`] (a student only).
    pub switches: bool,
    /// At most this many plays at once on one actor.
    pub max_envs: usize,
}

impl Default for EvalPhaseConfig {
    fn default() -> Self {
        let whole = EvalConfig::default();
        EvalPhaseConfig {
            seeds: whole.seeds.len() as u64,
            max_clip_seconds: whole.max_clip_seconds,
            randomize: whole.randomize,
            switches: true,
            max_envs: whole.max_envs,
        }
    }
}

impl EvalPhaseConfig {
    /// The whole evaluation over the run's environment `env`: every table mode and, when asked, the
    /// default switches. Errors name the field of the section.
    pub fn eval_config(&self, env: &EnvConfig) -> Result<EvalConfig, EvalError> {
        let mut config = EvalConfig {
            env: env.clone(),
            seeds: (0..self.seeds).collect(),
            max_clip_seconds: self.max_clip_seconds,
            randomize: self.randomize,
            max_envs: self.max_envs,
            ..EvalConfig::default()
        };
        if !self.switches {
            config.switches.clear();
        }
        config.validate()?;
        Ok(config)
    }
}
