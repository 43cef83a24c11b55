//! kill -9 of the learner: restarted, it resumes from the newest checkpoint of the phase (optimiser,
//! normalisers, counters and generators come back with it), the iteration count continues from that
//! checkpoint and the training curve goes on instead of starting again.

use std::time::Duration;

use hover_proto::RunStatus;
use hover_tests::logs::find as find_event;
use hover_tests::{iteration, list_checkpoints, longer_config, phase_name, run_status, wait_for, LocalRun};

const ORACLE_ITERATIONS: u64 = 40;

#[test]
fn killed_learner_resumes_from_its_last_checkpoint() {
    // Long enough for the phase's iteration to be seen mid-way through the learner's heartbeats.
    let run = LocalRun::new(&longer_config(ORACLE_ITERATIONS));
    let _coordinator = run.coordinator();
    let mut learner = run.learner();
    let _actor = run.actor(0);
    let address = run.address();
    let reached = wait_for(&address, Duration::from_secs(60), |s| {
        phase_name(s) == "oracle" && iteration(s) >= 3
    });
    reached.unwrap_or_else(|| panic!("the oracle phase did not reach iteration 3{}", run.logs_text()));
    learner.kill9();

    let newest = list_checkpoints(&address)
        .iter()
        .filter(|m| m.phase == "oracle")
        .map(|m| m.iteration)
        .max()
        .expect("an oracle checkpoint before the kill");
    assert!(newest >= 2, "checkpoints every 2 iterations: newest {newest}");

    let restarted = run.learner();
    let done = wait_for(&address, Duration::from_secs(120), |s| {
        matches!(run_status(s), RunStatus::Completed | RunStatus::Failed)
    });
    let logs = run.logs_text();
    let done = done.unwrap_or_else(|| panic!("the run did not finish after the learner restart{logs}"));
    assert_eq!(run_status(&done), RunStatus::Completed, "{logs}");
    let events = restarted.events();
    let resumed = find_event(&events, "resuming from checkpoint").unwrap_or_else(|| panic!("no resume{logs}"));
    assert_eq!(resumed.str("phase"), Some("oracle"), "{logs}");
    assert_eq!(
        resumed.u64("iteration"),
        Some(newest),
        "resumed from iteration {newest}{logs}"
    );

    // The curve: the killed learner's rows 1..=k (k ≥ the checkpoint's iteration), then the restarted
    // learner's rows from the checkpoint's iteration + 1 to the end, never again from 1.
    let csv = std::fs::read_to_string(run.dir.path().join("learner/oracle_progress.csv")).unwrap();
    let iterations: Vec<u64> = csv
        .lines()
        .skip(1)
        .map(|line| line.split(',').next().unwrap().parse::<f64>().unwrap() as u64)
        .collect();
    let resumed_rows = (ORACLE_ITERATIONS - newest) as usize;
    assert!(iterations.len() >= resumed_rows, "{csv}");
    let (killed, resumed) = iterations.split_at(iterations.len() - resumed_rows);
    assert_eq!(
        resumed,
        (newest + 1..=ORACLE_ITERATIONS).collect::<Vec<_>>(),
        "the restarted learner continues from the checkpoint: {csv}"
    );
    assert_eq!(
        killed,
        (1..=killed.len() as u64).collect::<Vec<_>>(),
        "the killed learner's rows: {csv}"
    );
    assert!(
        killed.len() as u64 >= newest,
        "the checkpoint came before the kill: {csv}"
    );
    // The TensorBoard curve goes on in a second event file beside the first (TensorBoard reads the
    // directory as one run); the killed learner's file holds what it had flushed.
    let events = std::fs::read_dir(run.dir.path().join("learner/tb/oracle"))
        .unwrap()
        .count();
    assert_eq!(events, 2, "one event file per learner process");
}
