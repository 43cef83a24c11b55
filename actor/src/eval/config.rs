//! What an evaluation runs: the environment it starts from, the modes, seeds, switches and limits.

use hover_core::command::NamedMode;
use serde::{Deserialize, Serialize};

use crate::env::EnvConfig;

use super::EvalError;

/// Which observation a policy reads, told apart by its input width.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolicyInput {
    /// The oracle: the teacher observation with the whole reference.
    Teacher,
    /// The student (or a specialist or multi-mode RL baseline): proprioception and a masked command.
    Student,
}

/// A scripted switch: the episode starts in `from` and changes to `to` at `at_fraction` of the clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchScript {
    pub from: NamedMode,
    pub to: NamedMode,
    #[serde(default = "midpoint")]
    pub at_fraction: f64,
}

fn midpoint() -> f64 {
    0.5
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// The run's environment. Evaluation keeps its simulation, rewards and terminations and sets the
    /// number of environments, the seed, the starts and masks itself; randomisation is turned off
    /// unless `randomize`.
    pub env: EnvConfig,
    /// Modes a student is evaluated in (a teacher policy is evaluated once, as the oracle).
    pub modes: Vec<NamedMode>,
    /// One evaluation per seed (the environment seed); spreads are over these.
    pub seeds: Vec<u64>,
    /// Keep the environment's domain randomisation (otherwise nominal physics, no noise, no pushes).
    pub randomize: bool,
    /// Terminate on the mean distance of all keypoints, as the official evaluator does, rather than on
    /// the run's own distance rule.
    pub official_distance_rule: bool,
    /// Play at most this much of each clip (seconds); `None` plays clips to their end.
    pub max_clip_seconds: Option<f64>,
    /// Scripted switches, for student policies.
    pub switches: Vec<SwitchScript>,
    /// Length of the windows before and after a switch that are measured (seconds).
    pub switch_window_s: f64,
    /// At most this many plays run at once (one environment each); more run in successive batches.
    pub max_envs: usize,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            env: EnvConfig::default(),
            modes: super::table_modes().to_vec(),
            seeds: vec![0],
            randomize: false,
            official_distance_rule: true,
            max_clip_seconds: None,
            switches: vec![
                SwitchScript {
                    from: NamedMode::ExBody,
                    to: NamedMode::H2o,
                    at_fraction: 0.5,
                },
                SwitchScript {
                    from: NamedMode::HumanPlus,
                    to: NamedMode::OmniH2o,
                    at_fraction: 0.5,
                },
            ],
            switch_window_s: 1.0,
            max_envs: 512,
        }
    }
}

impl EvalConfig {
    pub fn validate(&self) -> Result<(), EvalError> {
        let bad = |field, message: String| Err(EvalError::Config { field, message });
        if self.seeds.is_empty() {
            return bad("seeds", "needs at least one seed".into());
        }
        if self.max_envs == 0 {
            return bad("max_envs", "must be at least 1".into());
        }
        if let Some(s) = self.max_clip_seconds {
            if !(s.is_finite() && s > 0.0) {
                return bad("max_clip_seconds", format!("{s} must be finite and positive"));
            }
        }
        if !(self.switch_window_s.is_finite() && self.switch_window_s > 0.0) {
            return bad(
                "switch_window_s",
                format!("{} must be finite and positive", self.switch_window_s),
            );
        }
        for (i, s) in self.switches.iter().enumerate() {
            if !(s.at_fraction > 0.0 && s.at_fraction < 1.0) {
                return bad(
                    "switches",
                    format!("switch {i}: at_fraction {} is not in (0, 1)", s.at_fraction),
                );
            }
        }
        Ok(())
    }
}
