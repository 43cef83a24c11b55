//! The coordinator streams checkpoints through bounded memory: a 192 MiB checkpoint uploaded and pulled
//! back leaves its peak resident memory far below the checkpoint's size. Before, an upload was
//! reassembled in memory and a pull read every file and concatenated them, so the coordinator held
//! each checkpoint at least twice over.

use std::time::Duration;

use hover_proto::transfer::sha256_hex;
use hover_tests::{
    peak_resident_bytes, pull_checkpoint, unrepeating_bytes, upload_checkpoint, wait_for, LocalRun, TINY_CONFIG,
};

const CHECKPOINT_BYTES: usize = 192 << 20;

#[test]
fn regression_a_checkpoint_passes_through_the_coordinator_without_being_held_whole() {
    let run = LocalRun::new(TINY_CONFIG);
    let coordinator = run.coordinator();
    let address = run.address();
    wait_for(&address, Duration::from_secs(30), |_| true)
        .unwrap_or_else(|| panic!("no coordinator{}", run.logs_text()));
    let before = peak_resident_bytes(coordinator.child.id());
    let data = unrepeating_bytes(CHECKPOINT_BYTES);
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let stored = runtime.block_on(upload_checkpoint(
        &address,
        1,
        &[("big.bin", data.clone()), ("small.json", b"{}".to_vec())],
    ));
    let pulled = runtime.block_on(pull_checkpoint(&address, &stored.id));
    assert_eq!(pulled.payload.len(), CHECKPOINT_BYTES + 2);
    assert_eq!(sha256_hex(&pulled.payload[..CHECKPOINT_BYTES]), sha256_hex(&data));

    let peak = peak_resident_bytes(coordinator.child.id());
    let grown = peak.saturating_sub(before);
    assert!(
        grown < CHECKPOINT_BYTES as u64 / 2,
        "the coordinator's peak resident memory grew by {} MiB for a {} MiB checkpoint (from {} MiB)",
        grown >> 20,
        CHECKPOINT_BYTES >> 20,
        before >> 20
    );
}
