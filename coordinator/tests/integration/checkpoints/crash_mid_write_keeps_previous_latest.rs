//! A writer process killed with SIGKILL in the middle of writing a large checkpoint must leave the store
//! with the previous checkpoint as LATEST, intact.
//!
//! The test binary re-executes itself as the writer (selected by an environment variable); the writer
//! streams a large file through a reader that yields slowly, so the kill reliably lands mid-write.

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use hover_coordinator::checkpoints::{CheckpointStore, Retention};

use super::request;

const WRITER_ENV: &str = "HOVER_CHECKPOINT_CRASH_WRITER_DIR";
const TEST_NAME: &str =
    "checkpoints::crash_mid_write_keeps_previous_latest::killed_writer_never_yields_a_corrupt_latest";
const STARTED_MARKER: &str = "writer-started";
const SLICE_BYTES: usize = 256 * 1024;
/// 64 MiB at one slice per 20 ms: about 5 s of writing, far longer than the parent waits to kill.
const TOTAL_BYTES: usize = 64 << 20;

/// Yields `TOTAL_BYTES` in slices with a pause between them; touches a marker after the first slice.
struct SlowReader {
    remaining: usize,
    marker: PathBuf,
}

impl Read for SlowReader {
    fn read(&mut self, buffer: &mut [u8]) -> std::io::Result<usize> {
        if self.remaining == 0 {
            return Ok(0);
        }
        if self.remaining < TOTAL_BYTES {
            std::thread::sleep(Duration::from_millis(20));
        }
        let count = buffer.len().min(SLICE_BYTES).min(self.remaining);
        buffer[..count].fill(0xA5);
        self.remaining -= count;
        if self.remaining + count == TOTAL_BYTES {
            std::fs::write(&self.marker, b"")?;
        }
        Ok(count)
    }
}

fn act_as_writer(store_dir: &Path) {
    let (store, _) = CheckpointStore::open(store_dir, Retention::default()).unwrap();
    let marker = store_dir.parent().unwrap().join(STARTED_MARKER);
    let reader = SlowReader {
        remaining: TOTAL_BYTES,
        marker,
    };
    store
        .write_from_readers(
            &request("oracle", 2, false),
            vec![("policy.safetensors".to_string(), Box::new(reader))],
        )
        .unwrap();
}

#[test]
fn killed_writer_never_yields_a_corrupt_latest() {
    if let Some(dir) = std::env::var_os(WRITER_ENV) {
        act_as_writer(Path::new(&dir));
        return;
    }
    let workspace = tempfile::tempdir().unwrap();
    let store_dir = workspace.path().join("store");
    let (store, _) = CheckpointStore::open(&store_dir, Retention::default()).unwrap();
    let previous = store
        .write(&request("oracle", 1, false), &[("policy.safetensors", &[1u8; 100_000])])
        .unwrap();
    drop(store);

    let mut writer = Command::new(std::env::current_exe().unwrap())
        .args([TEST_NAME, "--exact", "--test-threads=1"])
        .env(WRITER_ENV, &store_dir)
        .spawn()
        .unwrap();
    let marker = workspace.path().join(STARTED_MARKER);
    let deadline = Instant::now() + Duration::from_secs(60);
    while !marker.exists() {
        assert!(Instant::now() < deadline, "the writer never started writing");
        assert!(writer.try_wait().unwrap().is_none(), "the writer exited before writing");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(50));
    writer.kill().unwrap();
    let status = writer.wait().unwrap();
    assert_eq!(
        status.signal(),
        Some(9),
        "the writer must die by SIGKILL mid-write, not finish: {status}"
    );

    let leftovers: Vec<_> = std::fs::read_dir(&store_dir)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().into_string().unwrap())
        .filter(|name| name.starts_with(".tmp-"))
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "the kill must land while the checkpoint is staged: {leftovers:?}"
    );

    let (store, recovery) = CheckpointStore::open(&store_dir, Retention::default()).unwrap();
    assert_eq!(recovery.removed_temporaries.len(), 1);
    assert_eq!(recovery.latest.as_deref(), Some(previous.id.as_str()));
    assert!(recovery.replaced_latest.is_none());
    let latest = store.read_latest().unwrap().unwrap();
    assert_eq!(latest.manifest, previous);
    assert_eq!(store.list().unwrap().checkpoints, vec![previous]);

    // The store keeps working after the crash.
    let next = store
        .write(&request("oracle", 2, false), &[("policy.safetensors", &[2u8; 10])])
        .unwrap();
    assert_eq!(store.latest_id().unwrap(), Some(next.id));
}
