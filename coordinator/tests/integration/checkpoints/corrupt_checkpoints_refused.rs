use std::fs::{self, OpenOptions};

use hover_coordinator::checkpoints::{CheckpointStore, Retention, StoreError};

use super::request;

fn store_with_two() -> (tempfile::TempDir, CheckpointStore, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let (store, _) = CheckpointStore::open(dir.path(), Retention::default()).unwrap();
    let first = store
        .write(&request("oracle", 1, false), &[("policy.safetensors", &[1u8; 4096])])
        .unwrap()
        .id;
    let second = store
        .write(&request("oracle", 2, false), &[("policy.safetensors", &[2u8; 4096])])
        .unwrap()
        .id;
    (dir, store, first, second)
}

fn corrupt_problem(error: StoreError, expected_id: &str) -> String {
    match error {
        StoreError::Corrupt { id, problem } => {
            assert_eq!(id, expected_id);
            problem
        }
        other => panic!("expected Corrupt, got {other}"),
    }
}

#[test]
fn truncated_file_is_refused_naming_id_and_file() {
    let (dir, store, _, second) = store_with_two();
    let file = OpenOptions::new()
        .write(true)
        .open(dir.path().join(&second).join("policy.safetensors"))
        .unwrap();
    file.set_len(1000).unwrap();
    let problem = corrupt_problem(store.read(&second).unwrap_err(), &second);
    assert_eq!(
        problem,
        "file policy.safetensors: 1000 bytes, manifest says 4096 (truncated)"
    );
}

#[test]
fn altered_file_is_refused_naming_id_and_file() {
    let (dir, store, _, second) = store_with_two();
    let path = dir.path().join(&second).join("policy.safetensors");
    let mut data = fs::read(&path).unwrap();
    data[100] ^= 0x40;
    fs::write(&path, data).unwrap();
    let problem = corrupt_problem(store.read(&second).unwrap_err(), &second);
    assert!(problem.starts_with("file policy.safetensors: sha256 is "), "{problem}");
    assert!(problem.ends_with("(altered)"), "{problem}");
}

#[test]
fn altered_manifest_is_refused() {
    let (dir, store, first, _) = store_with_two();
    let path = dir.path().join(&first).join("manifest.json");
    fs::write(
        &path,
        fs::read_to_string(&path)
            .unwrap()
            .replace("\"iteration\": 1", "\"iteration\": "),
    )
    .unwrap();
    let problem = corrupt_problem(store.read(&first).unwrap_err(), &first);
    assert!(problem.starts_with("manifest.json: invalid:"), "{problem}");
    assert_eq!(store.list().unwrap().damaged[0].id, first);
}

#[test]
fn latest_pointing_at_a_corrupt_checkpoint_falls_back_at_open() {
    let (dir, store, first, second) = store_with_two();
    drop(store);
    fs::write(dir.path().join(&second).join("policy.safetensors"), [9u8; 4096]).unwrap();
    let (store, recovery) = CheckpointStore::open(dir.path(), Retention::default()).unwrap();
    assert_eq!(recovery.latest.as_deref(), Some(first.as_str()));
    let reason = recovery.replaced_latest.unwrap();
    assert!(reason.contains(&second) && reason.contains("altered"), "{reason}");
    assert_eq!(store.latest_id().unwrap(), Some(first));
}

#[test]
fn latest_pointing_at_a_missing_checkpoint_falls_back_at_open() {
    let (dir, store, first, second) = store_with_two();
    drop(store);
    fs::remove_dir_all(dir.path().join(&second)).unwrap();
    let (store, recovery) = CheckpointStore::open(dir.path(), Retention::default()).unwrap();
    assert_eq!(recovery.latest.as_deref(), Some(first.as_str()));
    assert!(recovery.replaced_latest.unwrap().contains("not found"));
    assert_eq!(store.read_latest().unwrap().unwrap().manifest.id, first);
}

#[test]
fn store_with_no_verified_checkpoint_has_no_latest() {
    let (dir, store, first, second) = store_with_two();
    drop(store);
    for id in [&first, &second] {
        fs::write(dir.path().join(id).join("policy.safetensors"), b"garbage").unwrap();
    }
    let (store, recovery) = CheckpointStore::open(dir.path(), Retention::default()).unwrap();
    assert_eq!(recovery.latest, None);
    assert!(recovery.replaced_latest.unwrap().contains("truncated"));
    assert_eq!(store.latest_id().unwrap(), None);
    assert!(store.read_latest().unwrap().is_none());
}
