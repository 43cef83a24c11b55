//! The evaluation phase's work: the units of one policy's evaluation (`hover_actor::eval::split_units`),
//! leased to actors one at a time. A lease lasts while its actor heartbeats; the unit of an actor that
//! went silent goes back to the pool. The first valid results of a unit are kept and later ones ignored,
//! so a unit evaluated twice (its first actor came back after the lease moved) counts once. When every
//! unit is in, the results merge into the run's `evaluation.json`.

use std::time::Instant;

use hover_actor::eval::{merge_units, split_units, EvalConfig, EvalError, EvalResults, EvalUnit, PolicyInput};
use serde::{Deserialize, Serialize};

use crate::evaluation::{EvalFile, Role};

/// Who evaluated a unit, and how long it was leased until its results came in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitRecord {
    pub unit: String,
    pub actor: String,
    pub seconds: f64,
}

/// `evaluation.json`: an `eval.json` of `hover eval` (what `hover report` reads) plus the evaluated
/// checkpoint and which actor evaluated which unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEvaluation {
    #[serde(flatten)]
    pub file: EvalFile,
    /// Store id of the evaluated checkpoint.
    pub checkpoint: String,
    pub units: Vec<UnitRecord>,
}

/// Why a claim or a submission was refused.
#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    #[error("unit {unit} is from epoch {got}; the evaluation phase is epoch {current}")]
    WrongEpoch { unit: String, got: u64, current: u64 },
    #[error("unknown evaluation unit {unit:?}; the units are {known}")]
    UnknownUnit { unit: String, known: String },
    #[error("results_json of unit {unit}: {message}")]
    Malformed { unit: String, message: String },
    #[error(transparent)]
    NotTheUnits(#[from] EvalError),
    #[error("unit config: {0}")]
    Encode(String),
}

/// What became of a submission.
#[derive(Clone, Debug, PartialEq)]
pub enum Submitted {
    Accepted,
    /// The unit was already in: these results are ignored.
    Duplicate {
        first_by: String,
    },
}

#[derive(Clone, Debug)]
enum UnitState {
    Free,
    Leased {
        actor: String,
        since: Instant,
    },
    Done {
        record: UnitRecord,
        results: Box<EvalResults>,
    },
}

#[derive(Clone, Debug)]
struct Slot {
    unit: EvalUnit,
    config_json: String,
    state: UnitState,
}

/// The units of one evaluation phase (one epoch) and their leases.
#[derive(Clone, Debug)]
pub struct EvalPool {
    pub epoch: u64,
    pub checkpoint_id: String,
    pub label: String,
    pub policy_input: PolicyInput,
    slots: Vec<Slot>,
    /// Set once the merge has been handed out, so that the phase ends once.
    pub finishing: bool,
}

/// A leased unit: its id and its config as JSON.
#[derive(Clone, Debug, PartialEq)]
pub struct Lease {
    pub unit: String,
    pub config_json: String,
}

impl EvalPool {
    /// The units of `whole` for a policy reading `input`, all free.
    pub fn new(
        epoch: u64,
        checkpoint_id: &str,
        label: &str,
        input: PolicyInput,
        whole: &EvalConfig,
    ) -> Result<EvalPool, PoolError> {
        let slots = split_units(whole, input)
            .into_iter()
            .map(|unit| {
                let config_json = serde_json::to_string(&unit.config).map_err(|e| PoolError::Encode(e.to_string()))?;
                Ok(Slot {
                    unit,
                    config_json,
                    state: UnitState::Free,
                })
            })
            .collect::<Result<Vec<_>, PoolError>>()?;
        Ok(EvalPool {
            epoch,
            checkpoint_id: checkpoint_id.to_string(),
            label: label.to_string(),
            policy_input: input,
            slots,
            finishing: false,
        })
    }

    /// Frees the units leased to actors that `alive` says are gone; the (unit, actor) pairs freed.
    pub fn release_dead(&mut self, alive: impl Fn(&str) -> bool) -> Vec<(String, String)> {
        let mut freed = Vec::new();
        for slot in &mut self.slots {
            if let UnitState::Leased { actor, .. } = &slot.state {
                if !alive(actor) {
                    freed.push((slot.unit.id.clone(), actor.clone()));
                    slot.state = UnitState::Free;
                }
            }
        }
        freed
    }

    /// Leases a unit to `actor`: the one it already holds (it asks again after a reconnect), else the
    /// first free one; `None` when none is free.
    pub fn claim(&mut self, actor: &str) -> Option<Lease> {
        let held = self
            .slots
            .iter()
            .position(|s| matches!(&s.state, UnitState::Leased { actor: a, .. } if a == actor));
        let index = held.or_else(|| self.slots.iter().position(|s| matches!(s.state, UnitState::Free)))?;
        let slot = &mut self.slots[index];
        if held.is_none() {
            slot.state = UnitState::Leased {
                actor: actor.to_string(),
                since: Instant::now(),
            };
        }
        Some(Lease {
            unit: slot.unit.id.clone(),
            config_json: slot.config_json.clone(),
        })
    }

    /// Takes `actor`'s results of `unit` (JSON) under `epoch`, checking they are that unit's.
    pub fn submit(&mut self, actor: &str, epoch: u64, unit: &str, results_json: &str) -> Result<Submitted, PoolError> {
        if epoch != self.epoch {
            return Err(PoolError::WrongEpoch {
                unit: unit.to_string(),
                got: epoch,
                current: self.epoch,
            });
        }
        let known = self.unit_ids().join(", ");
        let slot = self
            .slots
            .iter_mut()
            .find(|s| s.unit.id == unit)
            .ok_or_else(|| PoolError::UnknownUnit {
                unit: unit.to_string(),
                known,
            })?;
        let results: EvalResults = serde_json::from_str(results_json).map_err(|e| PoolError::Malformed {
            unit: unit.to_string(),
            message: e.to_string(),
        })?;
        slot.unit.check(&results)?;
        if results.policy_input != self.policy_input {
            return Err(PoolError::Malformed {
                unit: unit.to_string(),
                message: format!(
                    "the results are of a {:?} policy; the evaluated checkpoint is a {:?} policy",
                    results.policy_input, self.policy_input
                ),
            });
        }
        let seconds = match &slot.state {
            UnitState::Done { record, .. } => {
                return Ok(Submitted::Duplicate {
                    first_by: record.actor.clone(),
                })
            }
            UnitState::Leased { since, .. } => since.elapsed().as_secs_f64(),
            UnitState::Free => 0.0,
        };
        slot.state = UnitState::Done {
            record: UnitRecord {
                unit: unit.to_string(),
                actor: actor.to_string(),
                seconds,
            },
            results: Box::new(results),
        };
        Ok(Submitted::Accepted)
    }

    pub fn unit_ids(&self) -> Vec<String> {
        self.slots.iter().map(|s| s.unit.id.clone()).collect()
    }

    /// Units done, and in all.
    pub fn progress(&self) -> (usize, usize) {
        let done = self
            .slots
            .iter()
            .filter(|s| matches!(s.state, UnitState::Done { .. }))
            .count();
        (done, self.slots.len())
    }

    pub fn is_complete(&self) -> bool {
        let (done, total) = self.progress();
        done == total
    }

    /// The merged results, in unit order (modes in table order, then switches); an error while a unit
    /// is missing.
    pub fn merge(&self) -> Result<RunEvaluation, EvalError> {
        let mut parts = Vec::with_capacity(self.slots.len());
        let mut records = Vec::with_capacity(self.slots.len());
        for slot in &self.slots {
            match &slot.state {
                UnitState::Done { record, results } => {
                    parts.push((&slot.unit, results.as_ref()));
                    records.push(record.clone());
                }
                _ => return Err(EvalError::Merge(format!("unit {} is not in yet", slot.unit.id))),
            }
        }
        let results = merge_units(&self.label, &parts)?;
        Ok(RunEvaluation {
            file: EvalFile {
                role: match self.policy_input {
                    PolicyInput::Teacher => Role::Oracle,
                    PolicyInput::Student => Role::Generalist,
                },
                policy: format!("checkpoint {} (policy.safetensors)", self.checkpoint_id),
                results,
            },
            checkpoint: self.checkpoint_id.clone(),
            units: records,
        })
    }
}

#[cfg(test)]
mod tests;
