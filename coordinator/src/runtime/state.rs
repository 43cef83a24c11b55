//! The run state that survives a coordinator restart, persisted in `<run dir>/run_state.json` through a
//! synced temporary file and an atomic rename.

use std::path::{Path, PathBuf};

use hover_proto::{PhaseState, RunState, RunStatus};
use serde::{Deserialize, Serialize};

use super::{PhasePlan, RuntimeError};
use crate::checkpoints::durable::replace_file;

pub const RUN_STATE_FILE: &str = "run_state.json";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PersistedRun {
    pub run_id: String,
    /// `RunStatus` name, e.g. `RUN_STATUS_RUNNING`.
    pub status: String,
    pub epoch: u64,
    pub phase_index: usize,
    /// Iterations the learner last reported in this phase.
    pub phase_iteration: u64,
    /// Seconds the phase has been running, over all coordinator lifetimes.
    pub phase_running_s: f64,
    /// Seconds the run has been running, over all phases and coordinator lifetimes (absent in run
    /// states written before it was kept: counted from the restart).
    #[serde(default)]
    pub run_running_s: f64,
    pub end_requested: bool,
    pub message: String,
}

impl PersistedRun {
    pub fn new(run_id: &str) -> PersistedRun {
        PersistedRun {
            run_id: run_id.to_string(),
            status: RunStatus::Running.as_str_name().to_string(),
            epoch: 1,
            phase_index: 0,
            phase_iteration: 0,
            phase_running_s: 0.0,
            run_running_s: 0.0,
            end_requested: false,
            message: String::new(),
        }
    }

    pub fn path(run_dir: &Path) -> PathBuf {
        run_dir.join(RUN_STATE_FILE)
    }

    /// The persisted state of `run_dir`, if any.
    pub fn load(run_dir: &Path) -> Result<Option<PersistedRun>, RuntimeError> {
        let path = Self::path(run_dir);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(RuntimeError::Io { path, source }),
        };
        let state: PersistedRun = serde_json::from_str(&text).map_err(|e| RuntimeError::State {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if RunStatus::from_str_name(&state.status).is_none() {
            return Err(RuntimeError::State {
                path,
                message: format!("status {:?} is not a run status", state.status),
            });
        }
        Ok(Some(state))
    }

    /// Replaces the persisted state atomically.
    pub fn save(&self, run_dir: &Path) -> Result<(), RuntimeError> {
        let json = serde_json::to_vec_pretty(self).map_err(|e| RuntimeError::State {
            path: Self::path(run_dir),
            message: e.to_string(),
        })?;
        replace_file(run_dir, RUN_STATE_FILE, &json)?;
        Ok(())
    }

    pub fn status(&self) -> RunStatus {
        RunStatus::from_str_name(&self.status).unwrap_or(RunStatus::Failed)
    }

    pub fn set_status(&mut self, status: RunStatus) {
        self.status = status.as_str_name().to_string();
    }

    /// The wire form, with the phase described by `phases`.
    pub fn to_wire(&self, phases: &[PhasePlan]) -> RunState {
        let phase = phases.get(self.phase_index.min(phases.len().saturating_sub(1)));
        RunState {
            run_id: self.run_id.clone(),
            status: self.status() as i32,
            epoch: self.epoch,
            phase: phase.map(|p| PhaseState {
                index: self.phase_index as u32,
                name: p.name.clone(),
                kind: p.kind as i32,
                iteration: self.phase_iteration,
                target_iterations: p.target_iterations,
                required_observations: p.observations.clone(),
                end_requested: self.end_requested,
                running_seconds: self.phase_running_s,
                time_limit_seconds: p.minutes * 60.0,
            }),
            message: self.message.clone(),
            running_seconds: self.run_running_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_state_round_trips_through_the_run_dir() {
        let dir = tempfile::tempdir().unwrap();
        assert!(PersistedRun::load(dir.path()).unwrap().is_none());
        let mut state = PersistedRun::new("r");
        state.epoch = 4;
        state.phase_index = 1;
        state.set_status(RunStatus::Paused);
        state.save(dir.path()).unwrap();
        assert_eq!(PersistedRun::load(dir.path()).unwrap(), Some(state));
    }

    #[test]
    fn a_corrupt_run_state_is_refused_with_its_path() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(PersistedRun::path(dir.path()), "{ not json").unwrap();
        let error = PersistedRun::load(dir.path()).unwrap_err().to_string();
        assert!(error.contains(RUN_STATE_FILE), "{error}");
    }
}
