//! A flipped byte anywhere in an event file, or a file cut mid-record, is reported, never read as data.

use hover_train::tensorboard::{read_events, EventFileError, EventWriter};

fn written_file(dir: &std::path::Path) -> std::path::PathBuf {
    let mut writer = EventWriter::create(dir).unwrap();
    writer.scalars(1, &[("Loss/value_function", 0.5)]).unwrap();
    writer.scalars(2, &[("Loss/value_function", 0.25)]).unwrap();
    writer.path().to_path_buf()
}

#[test]
fn every_flipped_byte_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let path = written_file(dir.path());
    let clean = std::fs::read(&path).unwrap();
    assert_eq!(read_events(&path).unwrap().len(), 3);
    let corrupt = dir.path().join("corrupt");
    for index in 0..clean.len() {
        let mut bytes = clean.clone();
        bytes[index] ^= 0x10;
        std::fs::write(&corrupt, &bytes).unwrap();
        let error = read_events(&corrupt).expect_err(&format!("flipped byte {index} went unnoticed"));
        assert!(
            matches!(
                error,
                EventFileError::Checksum { .. } | EventFileError::Truncated { .. }
            ),
            "byte {index}: {error}"
        );
    }
}

#[test]
fn a_file_cut_mid_record_is_reported_as_truncated() {
    let dir = tempfile::tempdir().unwrap();
    let path = written_file(dir.path());
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
    let error = read_events(&path).unwrap_err();
    assert!(matches!(error, EventFileError::Truncated { .. }), "{error}");
    assert!(error.to_string().contains("truncated"), "{error}");
}
