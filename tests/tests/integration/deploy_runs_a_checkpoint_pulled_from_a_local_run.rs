//! The deployment path end to end: a tiny run on loopback, its student pulled from the live coordinator
//! with `hover-deploy pull` (sha256 and environment spec verified), exported, and run on the simulated H1
//! with the run's own settings (the checkpoint's `config.toml`) under a timeline of mode switches with an
//! MCAP recording.

use std::process::Command;
use std::time::Duration;

use hover_tests::{binary, list_checkpoints, LocalRun, TINY_CONFIG, TOKEN};

#[test]
fn student_of_a_local_run_is_pulled_exported_and_run() {
    let run = LocalRun::new(TINY_CONFIG);
    let mut coordinator = run.coordinator();
    let _learner = run.learner();
    let _actor = run.actor(0);
    run.wait_until_completed(Duration::from_secs(150));
    let student = list_checkpoints(&run.address())
        .into_iter()
        .find(|m| m.phase == "distill" && m.phase_end)
        .expect("a phase-end distill checkpoint");

    let deploy = binary("hover-deploy");
    let work = tempfile::tempdir().unwrap();
    let pulled = work.path().join("pulled");
    let pull = Command::new(&deploy)
        .args([
            "pull",
            "--coordinator",
            &run.address(),
            "--run",
            "tiny",
            "--checkpoint",
            &student.id,
        ])
        .arg("--out")
        .arg(&pulled)
        .env("HOVER_TOKEN", TOKEN)
        .output()
        .unwrap();
    assert!(
        pull.status.success(),
        "pull failed: {}",
        String::from_utf8_lossy(&pull.stderr)
    );
    assert!(pulled.join("policy.safetensors").is_file());
    assert!(
        pulled.join("config.toml").is_file(),
        "the checkpoint carries the run's config"
    );

    let exported = work.path().join("exported");
    let export = Command::new(&deploy)
        .arg("export")
        .arg("--policy")
        .arg(&pulled)
        .arg("--out")
        .arg(&exported)
        .output()
        .unwrap();
    assert!(
        export.status.success(),
        "export failed: {}",
        String::from_utf8_lossy(&export.stderr)
    );
    assert!(exported.join("model.onnx").is_file());

    let timeline = work.path().join("timeline.toml");
    std::fs::write(
        &timeline,
        "[[segment]]\nstart = 0.0\nmode = \"full\"\n\n[[segment]]\nstart = 0.5\nmode = \"omnih2o\"\n",
    )
    .unwrap();
    let recording = work.path().join("run.mcap");
    let deployed = Command::new(&deploy)
        .arg("run")
        .arg("--policy")
        .arg(&pulled)
        .args(["--clip", "stand_0", "--duration", "1"])
        .arg("--timeline")
        .arg(&timeline)
        .arg("--record")
        .arg(&recording)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&deployed.stdout);
    assert!(
        deployed.status.success(),
        "run failed: {}{stdout}",
        String::from_utf8_lossy(&deployed.stderr)
    );
    assert!(stdout.contains("omnih2o"), "{stdout}");
    assert!(
        stdout.contains("settings of") && stdout.contains("config.toml"),
        "deploy acts with the run's settings: {stdout}"
    );
    assert!(recording.is_file());
    coordinator.kill9();
}
