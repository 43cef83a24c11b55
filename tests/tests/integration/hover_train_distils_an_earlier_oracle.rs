//! `hover-train --phases distill --oracle DIR` distils an oracle trained by an earlier run, and refuses
//! to start without one.

use std::process::Command;

use hover_tests::{binary, hover_train};

const TINY: [&str; 7] = [
    "env.num_envs=2",
    "schedule.steps_per_env=4",
    "schedule.oracle_iterations=2",
    "schedule.distill_iterations=3",
    "ppo.actor_hidden=[32]",
    "ppo.critic_hidden=[32]",
    "dagger.hidden=[32]",
];

#[test]
fn a_second_student_from_the_first_runs_oracle() {
    let dir = tempfile::tempdir().unwrap();
    let (first, second) = (dir.path().join("first"), dir.path().join("second"));
    hover_train(&first, &TINY, &["--phases", "oracle"]);
    assert!(!first.join("student").exists(), "--phases oracle distilled");

    let oracle = first.join("oracle");
    hover_train(
        &second,
        &TINY,
        &["--phases", "distill", "--oracle", oracle.to_str().unwrap()],
    );
    assert!(
        !second.join("oracle_progress.csv").exists(),
        "the oracle was trained again"
    );
    let rows = std::fs::read_to_string(second.join("distill_progress.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 3, "a header and one row per DAgger iteration");
    assert!(second.join("student").join("policy.safetensors").exists());
}

#[test]
fn distill_without_an_oracle_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(binary("hover-train"))
        .args(["--phases", "distill", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!output.status.success());
    let message = String::from_utf8_lossy(&output.stderr);
    assert!(message.contains("--oracle"), "{message}");
}
