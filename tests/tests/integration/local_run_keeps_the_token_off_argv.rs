//! `hover run --local` hands the run token to its children in the environment: while the run is up, no
//! process's command line (`/proc/*/cmdline`, readable by every user) holds it, and the token file is
//! readable by its owner alone.

use std::os::unix::fs::PermissionsExt;
use std::time::{Duration, Instant};

use hover_tests::chaos::processes;
use hover_tests::{binary, Process, TINY_CONFIG};

/// The command lines of every process on the machine, arguments joined by spaces.
fn command_lines() -> Vec<String> {
    processes().into_iter().map(|p| p.command_line).collect()
}

/// Whether the coordinator of the run in `run_dir` is up, and a learner and an actor that connect to it
/// (the learner's output lies in the run directory; its coordinator address names the actor's).
fn roles_up(lines: &[String], run_dir: &str) -> bool {
    let coordinator = lines
        .iter()
        .any(|l| l.contains("coordinator serve") && l.contains(run_dir));
    let learner = lines
        .iter()
        .find(|l| l.contains("--instance-id learner") && l.contains(run_dir));
    let Some(address) = learner.and_then(|l| l.split(" --coordinator ").nth(1)?.split(' ').next()) else {
        return false;
    };
    let client = format!("--coordinator {address}");
    coordinator
        && lines
            .iter()
            .any(|l| l.contains(&client) && l.contains("--instance-id local-actor-0"))
}

#[test]
fn regression_the_run_token_is_on_no_command_line() {
    assert!(
        std::path::Path::new("/proc/self/cmdline").exists(),
        "this test reads /proc, which Linux provides"
    );
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("tiny.toml");
    std::fs::write(&config, TINY_CONFIG).unwrap();
    let run_dir = dir.path().join("run");
    let args: Vec<String> = ["run", "--local", "--config"]
        .map(String::from)
        .into_iter()
        .chain([
            config.display().to_string(),
            "--run-dir".into(),
            run_dir.display().to_string(),
        ])
        .collect();
    let mut hover = Process::spawn("hover", &binary("hover"), &args, dir.path());

    // Up: the token written and this run's three roles started (other tests' runs may be up too).
    let deadline = Instant::now() + Duration::from_secs(60);
    let token = loop {
        let token = std::fs::read_to_string(run_dir.join("token")).unwrap_or_default();
        if !token.is_empty() && roles_up(&command_lines(), &run_dir.display().to_string()) {
            break token;
        }
        assert!(
            Instant::now() < deadline,
            "the run did not start:\n{}",
            hover.log_text()
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    let holders: Vec<String> = command_lines().into_iter().filter(|l| l.contains(&token)).collect();
    let mode = std::fs::metadata(run_dir.join("token")).unwrap().permissions().mode() & 0o777;

    // SAFETY: signalling our own child; `hover` stops its roles in order on SIGTERM.
    unsafe {
        libc::kill(hover.child.id() as libc::pid_t, libc::SIGTERM);
    }
    hover.wait_exit(Duration::from_secs(30));

    assert!(holders.is_empty(), "the token is on command lines: {holders:?}");
    assert_eq!(mode, 0o600, "the token file's permissions");
}
