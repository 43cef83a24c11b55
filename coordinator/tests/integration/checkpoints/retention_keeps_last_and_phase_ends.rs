use hover_coordinator::checkpoints::{CheckpointStore, Retention};

use super::request;

#[test]
fn retention_keeps_the_last_k_and_every_phase_end() {
    let dir = tempfile::tempdir().unwrap();
    let (store, _) = CheckpointStore::open(dir.path(), Retention { keep_last: 2 }).unwrap();
    for iteration in 1..=6 {
        // Iteration 3 ends the oracle phase.
        let phase = if iteration <= 3 { "oracle" } else { "student" };
        store
            .write(
                &request(phase, iteration, iteration == 3),
                &[("policy.safetensors", &[iteration as u8; 64])],
            )
            .unwrap();
    }
    let ids: Vec<_> = store
        .list()
        .unwrap()
        .checkpoints
        .into_iter()
        .map(|manifest| manifest.id)
        .collect();
    assert_eq!(
        ids,
        [
            "000003-oracle-00000003",
            "000005-student-00000005",
            "000006-student-00000006"
        ]
    );
    assert_eq!(store.latest_id().unwrap().as_deref(), Some("000006-student-00000006"));
    // Nothing but the kept checkpoints and LATEST remains in the directory.
    let mut entries: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|entry| entry.unwrap().file_name().into_string().unwrap())
        .collect();
    entries.sort();
    assert_eq!(
        entries,
        [
            "000003-oracle-00000003",
            "000005-student-00000005",
            "000006-student-00000006",
            "LATEST"
        ]
    );
}
