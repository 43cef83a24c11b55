//! `--set KEY=VALUE` on `hover coordinator serve` and `hover run --local`: a bad key or value fails
//! naming it, a new run saves the overridden config, and a resumed run refuses overrides that would
//! change its config.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Output, Stdio};

const TOKEN: &str = "0123456789abcdef0123456789abcdef";

fn hover() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_hover"));
    command.env("HOVER_LOG_FORMAT", "json");
    command
}

/// Whether a JSON log line is the event with this message.
fn is_event(line: &str, message: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(line).is_ok_and(|event| event["message"] == message)
}

fn serve(run_dir: &Path, overrides: &[&str]) -> Command {
    let mut command = hover();
    command
        .args([
            "coordinator",
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--token",
            TOKEN,
            "--run-dir",
        ])
        .arg(run_dir);
    for o in overrides {
        command.args(["--set", o]);
    }
    command
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Starts the coordinator, waits until it listens, and stops it.
fn serve_until_listening(mut command: Command) {
    let mut child = command.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let logs = BufReader::new(child.stderr.take().unwrap());
    let mut seen = Vec::new();
    let listening = logs.lines().map_while(Result::ok).any(|line| {
        seen.push(line.clone());
        is_event(&line, "listening")
    });
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(listening, "the coordinator did not start: {}", seen.join("\n"));
}

#[test]
fn serve_refuses_a_value_of_the_wrong_type_naming_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let output = serve(dir.path(), &["schedule.oracle_iterations=abc"]).output().unwrap();
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(message.contains("schedule.oracle_iterations=abc"), "{message}");
    assert!(!dir.path().join("config.toml").exists(), "a refused config was saved");
}

/// The learner's tables are checked at `serve` too: before, such a config was saved, the run failed only
/// when the learner joined, and the resumed run then refused the fix.
#[test]
fn regression_serve_refuses_a_bad_ppo_table_before_saving_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("bad_ppo.toml");
    std::fs::write(&config, "[ppo]\nlearning_rate = -0.001\n").unwrap();
    let run_dir = dir.path().join("run");
    let output = serve(&run_dir, &[]).arg("--config").arg(&config).output().unwrap();
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(message.contains("bad_ppo.toml"), "{message}");
    assert!(message.contains("learning_rate"), "{message}");
    assert!(!run_dir.join("config.toml").exists(), "a refused config was saved");

    let output = serve(&run_dir, &["dagger.num_mini_batches=0"]).output().unwrap();
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(message.contains("--set dagger.num_mini_batches=0"), "{message}");
    assert!(message.contains("num_mini_batches"), "{message}");
    assert!(!run_dir.join("config.toml").exists(), "a refused config was saved");
}

#[test]
fn serve_refuses_an_unknown_key_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let output = serve(dir.path(), &["env.num_envs=4", "schedule.oracle_iteration=5"])
        .output()
        .unwrap();
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(message.contains("schedule.oracle_iteration=5"), "{message}");
    assert!(message.contains("oracle_iteration"), "{message}");
}

#[test]
fn a_new_run_saves_the_overridden_config_and_a_resumed_one_refuses_changes() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("run.toml");
    std::fs::write(&config, "name = \"set-test\"\n[schedule]\noracle_iterations = 3\n").unwrap();
    let run_dir = dir.path().join("run");
    let mut first = serve(&run_dir, &["schedule.oracle_iterations=7", "env.num_envs=4"]);
    first.arg("--config").arg(&config);
    serve_until_listening(first);
    let saved: toml::Table = toml::from_str(&std::fs::read_to_string(run_dir.join("config.toml")).unwrap()).unwrap();
    assert_eq!(saved["name"].as_str(), Some("set-test"));
    assert_eq!(saved["schedule"]["oracle_iterations"].as_integer(), Some(7));
    assert_eq!(saved["env"]["num_envs"].as_integer(), Some(4));

    // The same overrides restart the same run.
    serve_until_listening(serve(&run_dir, &["schedule.oracle_iterations=7"]));

    let changed = serve(&run_dir, &["schedule.oracle_iterations=8"]).output().unwrap();
    assert!(!changed.status.success());
    let message = stderr(&changed);
    assert!(
        message.contains("schedule.oracle_iterations=8") && message.contains("resumed"),
        "{message}"
    );
}

#[test]
fn run_local_refuses_a_bad_override_before_starting_anything() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("run.toml");
    std::fs::write(&config, "[schedule]\noracle_iterations = 3\n").unwrap();
    let run_dir = dir.path().join("run");
    let output = hover()
        .args(["run", "--local", "--set", "schedule.oracle_iterations=abc", "--config"])
        .arg(&config)
        .arg("--run-dir")
        .arg(&run_dir)
        .output()
        .unwrap();
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(message.contains("schedule.oracle_iterations=abc"), "{message}");
    assert!(!run_dir.exists(), "children were prepared for a refused config");
}

#[test]
fn regression_one_field_of_a_randomisation_table_is_set_alone() {
    // Refused with "missing field `range` in `env.randomization.friction`" before a table the file
    // lacks started from its defaults.
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    serve_until_listening(serve(&run_dir, &["env.randomization.friction.enabled=false"]));
    let saved: toml::Table = toml::from_str(&std::fs::read_to_string(run_dir.join("config.toml")).unwrap()).unwrap();
    let friction = &saved["env"]["randomization"]["friction"];
    assert_eq!(friction["enabled"].as_bool(), Some(false));
    assert_eq!(friction["range"].as_array().map(Vec::len), Some(2), "{friction}");

    // The same command line restarts the same run.
    serve_until_listening(serve(&run_dir, &["env.randomization.friction.enabled=false"]));
}
