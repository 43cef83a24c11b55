//! `hover run --local` ends with what the user ran it for: the evaluation's survival and E_mpjpe per
//! mode, and the commands that open the report, the curves and the deployable student (it used to end
//! on a status block whose last line was the evaluation checkpoint's id).

use std::time::Duration;

use hover_tests::{binary, Process, TINY_CONFIG};

#[test]
fn a_completed_local_run_prints_its_evaluation_and_what_to_open_next() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("tiny.toml");
    std::fs::write(&config, TINY_CONFIG).unwrap();
    let run_dir = dir.path().join("run");
    let args: Vec<String> = vec![
        "run".into(),
        "--local".into(),
        "--config".into(),
        config.display().to_string(),
        "--run-dir".into(),
        run_dir.display().to_string(),
    ];
    let mut hover = Process::spawn("hover", &binary("hover"), &args, dir.path());
    let status = hover.wait_exit(Duration::from_secs(180));
    let output = hover.log_text();
    assert!(status.is_some_and(|s| s.success()), "{status:?}\n{output}");

    let table_start = output
        .find("evaluation of checkpoint")
        .unwrap_or_else(|| panic!("{output}"));
    let table = &output[table_start..];
    for mode in hover_actor::eval::table_modes().iter().map(|m| m.name()) {
        let line = table
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{mode} ")))
            .unwrap_or_else(|| panic!("no {mode} row:\n{table}"));
        assert!(line.contains(" %") && line.contains(" mm"), "{line}");
    }
    let report = format!("hover report {}/evaluation.json", run_dir.display());
    assert!(table.contains(&report), "{table}");
    assert!(table.contains("tensorboard --logdir"), "{table}");
    let student = table
        .lines()
        .find_map(|l| l.strip_prefix("the student:  hover-deploy run --policy "))
        .unwrap_or_else(|| panic!("no student command:\n{table}"));
    assert!(
        std::path::Path::new(student.trim())
            .join("policy.safetensors")
            .is_file(),
        "{student}"
    );
}
