//! `hover-train` and the distributed run (coordinator, learner, one actor, on loopback) run one phase
//! loop; only where the rollouts come from differs. The same tiny config both ways writes curves with
//! the same columns and checkpoints with the same contents. Synchronous PPO with one actor sees the very
//! rollouts `hover-train` sees (the actor's environments are seeded as the in-process ones), so the
//! oracle phase comes out bit for bit the same: every curve value but the wall-clock throughput, and the
//! learner's tensors. DAgger's actors do not wait for each version, so its values may differ.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use hover_tests::{binary, LocalRun, TINY_CONFIG};

fn header(csv: &Path) -> String {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    text.lines().next().unwrap_or_default().to_string()
}

/// The curve's rows without the columns that measure wall-clock time.
fn rows_without_timing(csv: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let columns: Vec<&str> = lines.next().unwrap().split(',').collect();
    let fps = columns
        .iter()
        .position(|c| *c == "Perf/total_fps")
        .expect("a throughput column");
    lines
        .map(|line| {
            line.split(',')
                .enumerate()
                .filter(|(i, _)| *i != fps)
                .map(|(_, v)| v.to_string())
                .collect()
        })
        .collect()
}

/// The store checkpoint `<run>/checkpoints/*-<phase>-<iteration>`.
fn store_checkpoint(run_dir: &Path, phase: &str, iteration: u64) -> PathBuf {
    let suffix = format!("-{phase}-{iteration:08}");
    std::fs::read_dir(run_dir.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_string_lossy().ends_with(&suffix))
        .unwrap_or_else(|| {
            panic!(
                "no {phase} checkpoint of iteration {iteration} in {}",
                run_dir.display()
            )
        })
}

/// Tensor names, dtypes and shapes of a safetensors file's header.
fn tensor_layout(path: &Path) -> Vec<(String, String)> {
    let bytes = std::fs::read(path).unwrap();
    let len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + len]).unwrap();
    let mut layout: Vec<(String, String)> = header
        .as_object()
        .unwrap()
        .iter()
        .filter(|(name, _)| *name != "__metadata__")
        .map(|(name, info)| (name.clone(), format!("{} {}", info["dtype"], info["shape"])))
        .collect();
    layout.sort();
    layout
}

#[test]
fn hover_train_and_the_distributed_run_train_the_same_loop() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("tiny.toml");
    std::fs::write(&config, TINY_CONFIG).unwrap();
    let local = dir.path().join("hover-train");
    let output = Command::new(binary("hover-train"))
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(&local)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "hover-train failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );

    let run = LocalRun::new(TINY_CONFIG);
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    let _actor = run.actor(0);
    run.wait_until_completed(Duration::from_secs(150));
    let distributed = run.dir.path().join("learner");

    for curve in ["oracle_progress.csv", "distill_progress.csv"] {
        assert_eq!(
            header(&local.join(curve)),
            header(&distributed.join(curve)),
            "{curve}: the columns differ"
        );
    }
    let (local_rows, distributed_rows) = (
        rows_without_timing(&local.join("oracle_progress.csv")),
        rows_without_timing(&distributed.join("oracle_progress.csv")),
    );
    assert_eq!(local_rows.len(), 3, "one row per oracle iteration");
    assert_eq!(local_rows, distributed_rows, "the oracle's curves differ");
    assert_eq!(
        rows_without_timing(&local.join("distill_progress.csv")).len(),
        rows_without_timing(&distributed.join("distill_progress.csv")).len(),
        "DAgger ran a different number of iterations"
    );

    let oracle = store_checkpoint(&run.run_dir(), "oracle", 3);
    let state = |dir: &Path| std::fs::read(dir.join("state.safetensors")).unwrap();
    assert!(
        state(&local.join("oracle")) == state(&oracle),
        "the oracle's learner state differs between hover-train and the distributed run"
    );
    let student = store_checkpoint(&run.run_dir(), "distill", 2);
    for file in ["state.safetensors", "policy.safetensors"] {
        assert_eq!(
            tensor_layout(&local.join("student").join(file)),
            tensor_layout(&student.join(file)),
            "student {file}: the tensors differ in name, type or shape"
        );
    }
}
