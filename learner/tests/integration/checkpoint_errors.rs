//! Corrupt, truncated and mismatched checkpoints give typed errors.

use crate::common::{small_ppo_config, temporary_dir, SMALL_DIMS};
use hover_learner::checkpoint::{MANIFEST_FILE, TENSORS_FILE};
use hover_learner::{Checkpoint, CheckpointError, DaggerLearner, LearnerError, PpoLearner};

fn saved_checkpoint() -> Checkpoint {
    PpoLearner::new(small_ppo_config(1), SMALL_DIMS)
        .unwrap()
        .checkpoint()
        .unwrap()
}

#[test]
fn flipped_byte_fails_the_checksum() {
    let mut checkpoint = saved_checkpoint();
    let middle = checkpoint.tensors.len() / 2;
    checkpoint.tensors[middle] ^= 0x40;
    assert!(matches!(checkpoint.verify(), Err(CheckpointError::Checksum { .. })));
    assert!(matches!(
        PpoLearner::from_checkpoint(&checkpoint),
        Err(LearnerError::Checkpoint(CheckpointError::Checksum { .. }))
    ));
}

#[test]
fn truncated_tensor_file_on_disk_is_detected() {
    let dir = temporary_dir("truncated");
    saved_checkpoint().write_to_dir(&dir).unwrap();
    let path = dir.join(TENSORS_FILE);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    assert!(matches!(
        Checkpoint::read_from_dir(&dir),
        Err(CheckpointError::Checksum { .. })
    ));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn truncated_tensors_with_matching_hash_are_not_safetensors() {
    let mut checkpoint = saved_checkpoint();
    checkpoint.tensors.truncate(checkpoint.tensors.len() - 10);
    checkpoint.manifest.tensors_sha256 = {
        use sha2::Digest;
        hover_core::hex::encode(&sha2::Sha256::digest(&checkpoint.tensors))
    };
    assert!(matches!(checkpoint.verify(), Err(CheckpointError::Safetensors(_))));
}

#[test]
fn malformed_or_missing_manifest_names_the_file() {
    let dir = temporary_dir("manifest");
    assert!(
        matches!(Checkpoint::read_from_dir(&dir), Err(CheckpointError::Io { path, .. }) if path.ends_with(MANIFEST_FILE))
    );
    saved_checkpoint().write_to_dir(&dir).unwrap();
    std::fs::write(dir.join(MANIFEST_FILE), b"{\"format\": ").unwrap();
    assert!(
        matches!(Checkpoint::read_from_dir(&dir), Err(CheckpointError::Manifest { path, .. }) if path.ends_with(MANIFEST_FILE))
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn other_format_version_is_rejected() {
    let mut checkpoint = saved_checkpoint();
    checkpoint.manifest.format_version = 2;
    assert!(matches!(checkpoint.verify(), Err(CheckpointError::Format { .. })));
}

#[test]
fn ppo_checkpoint_is_not_a_dagger_checkpoint() {
    let err = DaggerLearner::from_checkpoint(&saved_checkpoint()).unwrap_err();
    assert!(
        matches!(
            err,
            LearnerError::Checkpoint(CheckpointError::Kind { expected: "dagger", .. })
        ),
        "{err}"
    );
}

#[test]
fn widths_that_do_not_match_the_tensors_are_rejected() {
    let mut checkpoint = saved_checkpoint();
    checkpoint.manifest.dims["observations"] = serde_json::json!(7);
    let err = PpoLearner::from_checkpoint(&checkpoint).unwrap_err();
    assert!(
        matches!(&err, LearnerError::Checkpoint(CheckpointError::TensorMismatch { name, .. }) if name == "actor.layers.0.weight"),
        "{err}"
    );
}

#[test]
fn tensor_list_that_differs_from_the_manifest_is_rejected() {
    let mut checkpoint = saved_checkpoint();
    checkpoint.manifest.tensors.pop();
    assert!(matches!(checkpoint.verify(), Err(CheckpointError::TensorList(_))));
}

#[test]
fn invalid_stored_config_is_rejected() {
    let mut checkpoint = saved_checkpoint();
    checkpoint.manifest.config["gamma"] = serde_json::json!(3.0);
    let err = PpoLearner::from_checkpoint(&checkpoint).unwrap_err();
    assert!(matches!(err, LearnerError::Config { field: "gamma", .. }), "{err}");
}
