//! How long each training phase of a run lasts. Shared by the single-process trainer, the coordinator
//! (which runs the phase pipeline) and the roles, so every process reads the same defaults.

use serde::{Deserialize, Serialize};

/// How long each phase runs; a phase ends at whichever limit comes first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Schedule {
    /// Policy steps per environment per iteration (rsl_rl's `num_steps_per_env`).
    pub steps_per_env: usize,
    pub oracle_iterations: u64,
    pub oracle_minutes: f64,
    pub distill_iterations: u64,
    pub distill_minutes: f64,
    /// Iterations between checkpoints (and one at the end of each phase).
    pub checkpoint_interval: u64,
    /// In a distributed run's PPO phase, each actor rolls out one batch per policy version and waits
    /// for the next version (on-policy, as one process; nothing is simulated for a version the learner
    /// will drop). Off: actors run ahead, and chunks older than the learner's `--max-policy-lag` are
    /// dropped and counted. DAgger is always asynchronous: its labels are recomputed on arrival.
    pub synchronous_ppo: bool,
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule {
            steps_per_env: 24,
            oracle_iterations: 1500,
            oracle_minutes: 30.0,
            distill_iterations: 500,
            distill_minutes: 15.0,
            checkpoint_interval: 50,
            synchronous_ppo: true,
        }
    }
}
