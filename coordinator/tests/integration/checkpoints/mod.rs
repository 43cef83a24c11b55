//! Behaviour of the checkpoint store on a real file system.

mod corrupt_checkpoints_refused;
mod crash_mid_write_keeps_previous_latest;
mod retention_keeps_last_and_phase_ends;
mod write_read_round_trip;

use hover_coordinator::checkpoints::CheckpointRequest;

pub fn request(phase: &str, iteration: u64, phase_end: bool) -> CheckpointRequest {
    CheckpointRequest {
        run: "run-1".to_string(),
        phase: phase.to_string(),
        iteration,
        phase_end,
    }
}
