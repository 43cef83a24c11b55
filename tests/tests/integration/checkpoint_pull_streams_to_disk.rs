//! `hover checkpoints pull` writes a checkpoint's files as their bytes arrive: pulling a 192 MiB
//! checkpoint, its peak resident memory stays far below the checkpoint's size. Before, the pull
//! reassembled the whole payload in memory and then split it into files, holding it twice over.

use std::process::{Command, Stdio};
use std::time::Duration;

use hover_proto::transfer::sha256_hex;
use hover_tests::{binary, unrepeating_bytes, upload_checkpoint, wait_for, LocalRun, TINY_CONFIG, TOKEN};

const CHECKPOINT_BYTES: usize = 192 << 20;

/// Waits for `child` and returns (whether it succeeded, its peak resident memory in bytes), read from
/// `/proc` every few milliseconds while it runs (the kernel's own high-water mark, `VmHWM`; a rusage
/// from `wait4` would also count the test process's memory the child had between fork and exec).
fn wait_with_peak_memory(mut child: std::process::Child) -> (bool, u64) {
    let mut peak = 0;
    loop {
        let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap_or_default();
        let high_water = status
            .lines()
            .find_map(|line| line.strip_prefix("VmHWM:"))
            .and_then(|value| value.trim().trim_end_matches("kB").trim().parse::<u64>().ok());
        peak = peak.max(high_water.unwrap_or(0) * 1024);
        if let Some(exit) = child.try_wait().unwrap() {
            return (exit.success(), peak);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn regression_a_pulled_checkpoint_goes_to_disk_without_being_held_whole() {
    let run = LocalRun::new(TINY_CONFIG);
    let _coordinator = run.coordinator();
    let address = run.address();
    wait_for(&address, Duration::from_secs(30), |_| true)
        .unwrap_or_else(|| panic!("no coordinator{}", run.logs_text()));
    let data = unrepeating_bytes(CHECKPOINT_BYTES);
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let stored = runtime.block_on(upload_checkpoint(
        &address,
        1,
        &[("big.bin", data.clone()), ("small.json", b"{}".to_vec())],
    ));

    let out = run.dir.path().join("pulled");
    let pull = Command::new(binary("hover"))
        .args([
            "checkpoints",
            "pull",
            "--coordinator",
            &address,
            "--id",
            &stored.id,
            "--out",
        ])
        .arg(&out)
        .env("HOVER_TOKEN", TOKEN)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let (succeeded, peak) = wait_with_peak_memory(pull);
    assert!(succeeded, "the pull failed{}", run.logs_text());
    assert!(peak > 0, "no memory figure was read while the pull ran");
    eprintln!("peak resident memory of the pull: {} MiB", peak >> 20);
    let dir = out.join(&stored.id);
    assert_eq!(
        sha256_hex(&std::fs::read(dir.join("big.bin")).unwrap()),
        sha256_hex(&data)
    );
    assert_eq!(std::fs::read(dir.join("small.json")).unwrap(), b"{}");
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .filter(|name| name != stored.id.as_str())
        .collect();
    assert!(leftovers.is_empty(), "left beside the checkpoint: {leftovers:?}");
    assert!(
        peak < CHECKPOINT_BYTES as u64 / 2,
        "the pull's peak resident memory was {} MiB for a {} MiB checkpoint",
        peak >> 20,
        CHECKPOINT_BYTES >> 20
    );
}
