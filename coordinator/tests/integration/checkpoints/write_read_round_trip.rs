use hover_coordinator::checkpoints::{CheckpointStore, Retention, StoreError};
use sha2::{Digest, Sha256};

use super::request;

fn hex(data: &[u8]) -> String {
    hover_core::hex::encode(&Sha256::digest(data))
}

#[test]
fn written_checkpoint_reads_back_verified_and_becomes_latest() {
    let dir = tempfile::tempdir().unwrap();
    let (store, recovery) = CheckpointStore::open(dir.path(), Retention::default()).unwrap();
    assert_eq!(recovery.latest, None);
    assert!(recovery.replaced_latest.is_none());

    let policy = vec![3u8; 10_000];
    let state = b"{\"iteration\": 7}".to_vec();
    let manifest = store
        .write(
            &request("oracle", 7, false),
            &[("policy.safetensors", &policy), ("state.json", &state)],
        )
        .unwrap();
    assert_eq!(manifest.id, "000001-oracle-00000007");
    assert_eq!(manifest.size, 10_000 + state.len() as u64);
    assert_eq!(manifest.sha256, hex(&[policy.as_slice(), state.as_slice()].concat()));
    assert_eq!(manifest.files[0].sha256, hex(&policy));
    assert_eq!(store.latest_id().unwrap().as_deref(), Some(manifest.id.as_str()));

    let checkpoint = store.read_latest().unwrap().unwrap();
    assert_eq!(checkpoint.manifest, manifest);
    assert_eq!(checkpoint.file("policy.safetensors"), Some(policy.as_slice()));
    assert_eq!(checkpoint.file("state.json"), Some(state.as_slice()));

    let second = store
        .write(&request("oracle", 8, false), &[("policy.safetensors", b"v2")])
        .unwrap();
    assert_eq!(second.id, "000002-oracle-00000008");
    let listing = store.list().unwrap();
    let ids: Vec<_> = listing
        .checkpoints
        .iter()
        .map(|manifest| manifest.id.as_str())
        .collect();
    assert_eq!(ids, ["000001-oracle-00000007", "000002-oracle-00000008"]);
    assert!(listing.damaged.is_empty());

    // The manifest survives a reopen unchanged.
    drop(store);
    let (reopened, recovery) = CheckpointStore::open(dir.path(), Retention::default()).unwrap();
    assert_eq!(recovery.latest.as_deref(), Some("000002-oracle-00000008"));
    assert_eq!(reopened.verify("000001-oracle-00000007").unwrap(), manifest);
}

#[test]
fn unsafe_names_and_empty_checkpoints_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (store, _) = CheckpointStore::open(dir.path(), Retention::default()).unwrap();
    let error = store
        .write(&request("../escape", 1, false), &[("a", b"x")])
        .unwrap_err();
    assert!(
        matches!(error, StoreError::InvalidName { field: "phase", .. }),
        "{error}"
    );
    let error = store
        .write(&request("oracle", 1, false), &[("manifest.json", b"x")])
        .unwrap_err();
    assert!(
        matches!(error, StoreError::InvalidName { field: "file name", .. }),
        "{error}"
    );
    let error = store
        .write(&request("oracle", 1, false), &[("a", b"x"), ("a", b"y")])
        .unwrap_err();
    assert!(error.to_string().contains("appears twice"), "{error}");
    assert!(matches!(
        store.write(&request("oracle", 1, false), &[]),
        Err(StoreError::NoFiles)
    ));
    assert!(matches!(store.read("../etc"), Err(StoreError::InvalidName { .. })));
    assert!(matches!(
        store.read("000009-none-00000001"),
        Err(StoreError::NotFound { .. })
    ));
}
