//! The evaluation phase shares its units among the run's actors: with two actors each evaluates some of
//! the eight modes and two switches, and the merged `evaluation.json` holds every mode in table order
//! and says who evaluated what; `hover report` reads it.

use std::collections::BTreeSet;
use std::process::Command;
use std::time::Duration;

use hover_actor::eval::table_modes;
use hover_tests::{binary, LocalRun, TINY_CONFIG};

#[test]
fn two_actors_share_the_evaluation_units_and_the_merge_holds_every_mode() {
    // Longer clips than the tiny default, so that one actor cannot finish every unit before the other
    // notices the phase change.
    let config = TINY_CONFIG.replace("max_clip_seconds = 0.4", "max_clip_seconds = 1.0");
    let run = LocalRun::new(&config);
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    let _actors = [run.actor(0), run.actor(1)];
    let logs = run.wait_until_completed(Duration::from_secs(240));

    let path = run.run_dir().join("evaluation.json");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let modes: Vec<&str> = json["results"]["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["mode"].as_str().unwrap())
        .collect();
    let table: Vec<&str> = table_modes().iter().map(|m| m.name()).collect();
    assert_eq!(modes, table, "{json}");
    let units = json["units"].as_array().unwrap();
    assert_eq!(units.len(), 10, "{json}");
    let actors: BTreeSet<&str> = units.iter().map(|u| u["actor"].as_str().unwrap()).collect();
    assert_eq!(actors.len(), 2, "both actors evaluate units: {units:?}{logs}");
    assert!(!json["checkpoint"].as_str().unwrap().is_empty());

    let report = run.dir.path().join("report");
    let output = Command::new(binary("hover"))
        .arg("report")
        .arg(&path)
        .arg("--out")
        .arg(&report)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let markdown = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(markdown.contains("ExBody") && markdown.contains("Head"), "{markdown}");
}
