//! An evaluation split into independent units, one per mode and one per scripted switch (or the oracle
//! as one unit), so that several processes can share it, and the units' results joined back into the
//! results the whole evaluation would have given: modes in the configured order, then the switches.

use serde::{Deserialize, Serialize};

use super::{EvalConfig, EvalError, EvalResults, PolicyInput};

/// One part of an evaluation: the same environment, seeds and limits, a subset of the modes and switches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalUnit {
    /// `mode-<name>`, `switch-<index>-<from>-<to>` or `oracle`; unique within one split.
    pub id: String,
    pub config: EvalConfig,
    /// The rows its results must hold: mode names (or `oracle`) and switches as `(from, to)`.
    pub expected_modes: Vec<String>,
    pub expected_switches: Vec<(String, String)>,
}

/// Splits `whole` for a policy reading `input`: a teacher is evaluated once, as the oracle, in one unit;
/// a student gets one unit per mode and one per switch, in that order.
pub fn split_units(whole: &EvalConfig, input: PolicyInput) -> Vec<EvalUnit> {
    let part = |modes, switches| EvalConfig {
        modes,
        switches,
        ..whole.clone()
    };
    if input == PolicyInput::Teacher {
        return vec![EvalUnit {
            id: "oracle".into(),
            config: part(whole.modes.clone(), Vec::new()),
            expected_modes: vec!["oracle".into()],
            expected_switches: Vec::new(),
        }];
    }
    let modes = whole.modes.iter().map(|&mode| EvalUnit {
        id: format!("mode-{}", mode.name()),
        config: part(vec![mode], Vec::new()),
        expected_modes: vec![mode.name().into()],
        expected_switches: Vec::new(),
    });
    let switches = whole.switches.iter().enumerate().map(|(i, script)| EvalUnit {
        id: format!("switch-{i}-{}-{}", script.from.name(), script.to.name()),
        config: part(Vec::new(), vec![script.clone()]),
        expected_modes: Vec::new(),
        expected_switches: vec![(script.from.name().into(), script.to.name().into())],
    });
    modes.chain(switches).collect()
}

impl EvalUnit {
    /// Checks that `results` are this unit's: its modes and switches, nothing else.
    pub fn check(&self, results: &EvalResults) -> Result<(), EvalError> {
        let modes: Vec<&str> = results.modes.iter().map(|m| m.mode.as_str()).collect();
        let switches: Vec<(&str, &str)> = results
            .switches
            .iter()
            .map(|s| (s.from.as_str(), s.to.as_str()))
            .collect();
        let expected_switches: Vec<(&str, &str)> = self
            .expected_switches
            .iter()
            .map(|(f, t)| (f.as_str(), t.as_str()))
            .collect();
        if modes != self.expected_modes || switches != expected_switches {
            return Err(EvalError::Unit {
                unit: self.id.clone(),
                message: format!(
                    "results hold modes {modes:?} and switches {switches:?}; the unit is modes {:?} and switches {expected_switches:?}",
                    self.expected_modes
                ),
            });
        }
        if results.seeds != self.config.seeds {
            return Err(EvalError::Unit {
                unit: self.id.clone(),
                message: format!(
                    "results are over seeds {:?}; the unit's are {:?}",
                    results.seeds, self.config.seeds
                ),
            });
        }
        Ok(())
    }
}

/// Joins the results of the units of one split, given in the split's order, into one, labelled `label`.
/// The units must agree on the policy input, the clips, the seeds and the settings.
pub fn merge_units(label: &str, parts: &[(&EvalUnit, &EvalResults)]) -> Result<EvalResults, EvalError> {
    let Some((_, first)) = parts.first() else {
        return Err(EvalError::Merge("no unit results to merge".into()));
    };
    let mut merged = EvalResults {
        label: label.to_string(),
        modes: Vec::new(),
        switches: Vec::new(),
        ..(*first).clone()
    };
    for (unit, results) in parts {
        unit.check(results)?;
        let disagree = |what: &str| {
            Err(EvalError::Merge(format!(
                "unit {} differs from unit {} in its {what}",
                unit.id, parts[0].0.id
            )))
        };
        if results.policy_input != first.policy_input {
            return disagree("policy input");
        }
        if results.clips != first.clips {
            return disagree("clips");
        }
        if results.randomized != first.randomized || results.max_clip_seconds != first.max_clip_seconds {
            return disagree("settings (randomisation, clip length)");
        }
        merged.modes.extend(results.modes.iter().cloned());
        merged.switches.extend(results.switches.iter().cloned());
    }
    Ok(merged)
}
