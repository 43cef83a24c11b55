//! `hover eval` then `hover report`: policies written in the published format are evaluated on the
//! built-in motions (clips cut to 0.1 s to stay fast) and compared in a report with every mode row.

use std::path::Path;
use std::process::Command;

use hover_core::obs::StudentLayout;
use hover_core::policy::{DenseWeights, PolicyWeights};
use hover_core::robot::RobotModel;

/// A linear student policy whose actions are `bias` whatever it sees.
fn write_constant_policy(path: &Path, bias: f32) {
    let inputs = StudentLayout::new(&RobotModel::h1()).student.len();
    let weights = PolicyWeights {
        layers: vec![DenseWeights {
            inputs,
            outputs: 19,
            weight: vec![0.0; inputs * 19],
            bias: vec![bias; 19],
        }],
        normalizer_mean: vec![0.0; inputs],
        normalizer_var: vec![1.0; inputs],
        obs_clip: 5.0,
        obs_epsilon: 1e-8,
        log_std: None,
    };
    std::fs::write(path, weights.to_safetensors().unwrap()).unwrap();
}

fn hover(args: &[&str], paths: &[&Path]) -> String {
    let output = Command::new(env!("CARGO_BIN_EXE_hover"))
        .args(args)
        .args(paths)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "hover {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}

#[test]
fn eval_then_report_fills_every_mode_row_and_draws_the_charts() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_constant_policy(&d.join("generalist.safetensors"), 0.0);
    write_constant_policy(&d.join("specialist.safetensors"), 0.05);
    let quick = ["--max-clip-seconds", "0.1", "--seeds", "2"];

    let mut args = vec!["eval", "--label", "generalist"];
    args.extend(quick);
    args.extend(["--checkpoint"]);
    let stdout = hover(
        &args,
        &[&d.join("generalist.safetensors"), Path::new("--out"), &d.join("eval_g")],
    );
    assert!(
        stdout.contains("two_hands") && stdout.contains("wrote eval.json"),
        "{stdout}"
    );
    let summary = std::fs::read_to_string(d.join("eval_g/eval.md")).unwrap();
    assert!(
        summary.contains("## Mode switches") && summary.contains("exbody → h2o"),
        "{summary}"
    );

    let mut specialists = Vec::new();
    for mode in [
        "exbody",
        "humanplus",
        "h2o",
        "omnih2o",
        "left_hand",
        "right_hand",
        "two_hands",
        "head",
    ] {
        let out = d.join(format!("eval_{mode}"));
        let mut args = vec!["eval", "--role", "specialist", "--no-switches", "--modes", mode];
        args.extend(["--max-clip-seconds", "0.1"]);
        args.push("--checkpoint");
        hover(&args, &[&d.join("specialist.safetensors"), Path::new("--out"), &out]);
        specialists.push(out);
    }

    let generalist = d.join("eval_g");
    let mut inputs: Vec<&Path> = vec![&generalist];
    inputs.extend(specialists.iter().map(|p| p.as_path()));
    let report = d.join("report");
    inputs.extend([Path::new("--out"), &report]);
    hover(&["report"], &inputs);
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    for name in [
        "ExBody",
        "HumanPlus",
        "H2O",
        "OmniH2O",
        "Left Hand",
        "Right Hand",
        "Two Hands",
        "Head",
    ] {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| {name} (Specialist) |")))
            .unwrap_or_else(|| panic!("no {name} row in\n{md}"));
        assert!(!row.contains('–'), "{name}'s specialist row is empty: {row}");
    }
    assert!(md.contains("**"), "best values are bold");
    let csv = std::fs::read_to_string(report.join("report.csv")).unwrap();
    assert!(csv.lines().count() > 16);
    let png = std::fs::read(report.join("radar_specialists.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn eval_names_a_missing_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_hover"))
        .args(["eval", "--checkpoint"])
        .arg(dir.path().join("nothing"))
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("no policy found"));
}

#[test]
fn eval_in_another_engine_writes_both_engines_side_by_side() {
    if !hover_actor::sim::Engine::Mujoco.is_available() {
        hover_core::skipped_tests::report_skip(
            "eval_in_another_engine_writes_both_engines_side_by_side",
            "built without the `mujoco` feature (scripts/test.sh turns it on)",
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_constant_policy(&d.join("student.safetensors"), 0.0);
    let stdout = hover(
        &[
            "eval",
            "--max-clip-seconds",
            "0.1",
            "--modes",
            "h2o,head",
            "--engine",
            "mujoco",
            "--checkpoint",
        ],
        &[&d.join("student.safetensors"), Path::new("--out"), &d.join("eval")],
    );
    assert!(
        stdout.contains("mujoco  h2o") && stdout.contains("rapier  h2o"),
        "{stdout}"
    );
    let table = std::fs::read_to_string(d.join("eval/sim2sim.md")).unwrap();
    assert!(
        table.contains("| survival rapier | survival mujoco |") && table.contains("| head |"),
        "{table}"
    );
    assert!(d.join("eval/eval.json").is_file() && d.join("eval/rapier/eval.json").is_file());
}
