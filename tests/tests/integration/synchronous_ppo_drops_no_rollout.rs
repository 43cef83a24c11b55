//! With synchronous PPO (the default) an actor rolls out once per policy version and waits for the
//! next: every oracle update uses rollouts of the version it updates (policy lag 0) and no chunk is
//! dropped as stale. Asynchronous actors ran ahead of the learner and a third of the main job's
//! simulation was thrown away.

use std::time::Duration;

use hover_proto::RunStatus;
use hover_tests::{longer_config, run_status, wait_for, LocalRun};

fn oracle_curve_column(csv: &str, column: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let index = header
        .iter()
        .position(|c| *c == column)
        .unwrap_or_else(|| panic!("no {column} in {header:?}"));
    lines
        .map(|line| line.split(',').nth(index).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn regression_synchronous_ppo_uses_every_rollout_at_policy_lag_zero() {
    let run = LocalRun::new(&longer_config(12));
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    let _actor = run.actor(0);
    let done = wait_for(&run.address(), Duration::from_secs(150), |s| {
        matches!(run_status(s), RunStatus::Completed | RunStatus::Failed)
    });
    let logs = run.logs_text();
    let done = done.unwrap_or_else(|| panic!("the run did not finish in time{logs}"));
    assert_eq!(run_status(&done), RunStatus::Completed, "{logs}");

    let csv = std::fs::read_to_string(run.dir.path().join("learner/oracle_progress.csv")).unwrap();
    let lags = oracle_curve_column(&csv, "Perf/policy_lag");
    assert_eq!(lags.len(), 12, "{csv}");
    assert!(
        lags.iter().all(|&lag| lag == 0.0),
        "an update used an older version's rollout:\n{csv}"
    );
    let stale = oracle_curve_column(&csv, "Perf/stale_chunks");
    assert!(stale.iter().all(|&s| s == 0.0), "chunks were dropped as stale:\n{csv}");
}
