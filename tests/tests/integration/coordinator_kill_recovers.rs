//! kill -9 of the coordinator: restarted on the same run directory and address, it recovers the run
//! state (run id, epoch, phase) from disk; the learner and the actor reconnect and the run finishes.

use std::time::Duration;

use hover_proto::{Role, RunStatus};
use hover_tests::logs::find as find_event;
use hover_tests::{iteration, longer_config, phase_name, run_status, wait_for, LocalRun};

#[test]
fn killed_coordinator_recovers_the_run_and_participants_reconnect() {
    // The phase's iteration reaches the coordinator with the learner's heartbeats: the oracle phase must
    // last several of them to be seen mid-way, and 8 tiny iterations can pass between two.
    let run = LocalRun::new(&longer_config(40));
    let mut coordinator = run.coordinator();
    let _learner = run.learner();
    let _actor = run.actor(0);
    let address = run.address();
    let before = wait_for(&address, Duration::from_secs(60), |s| {
        phase_name(s) == "oracle" && iteration(s) >= 2
    });
    let before = before.unwrap_or_else(|| panic!("the oracle phase did not start{}", run.logs_text()));
    let run_before = before.run.clone().unwrap();
    coordinator.kill9();
    std::thread::sleep(Duration::from_millis(500));

    let restarted = run.coordinator();
    let recovered = wait_for(&address, Duration::from_secs(30), |s| {
        let alive = |role: Role| s.participants.iter().any(|p| p.role() == role && p.alive);
        alive(Role::Learner) && alive(Role::Actor)
    });
    let logs = run.logs_text();
    let recovered = recovered.unwrap_or_else(|| panic!("participants did not reconnect{logs}"));
    let run_after = recovered.run.clone().unwrap();
    assert_eq!(run_after.run_id, run_before.run_id, "the same run");
    // The recovered epoch is the one on disk: the same while the oracle phase goes on, one more if the
    // phase ended in the meantime.
    let moved_on = phase_name(&recovered) != "oracle";
    assert_eq!(run_after.epoch, run_before.epoch + u64::from(moved_on), "{logs}");
    let events = restarted.events();
    let recovered_event = find_event(&events, "recovered run").unwrap_or_else(|| panic!("no recovery logged{logs}"));
    assert_eq!(recovered_event.str("run"), Some(run_before.run_id.as_str()), "{logs}");

    let done = wait_for(&address, Duration::from_secs(120), |s| {
        matches!(run_status(s), RunStatus::Completed | RunStatus::Failed)
    });
    let done = done.unwrap_or_else(|| {
        panic!(
            "the run did not finish after the coordinator restart{}",
            run.logs_text()
        )
    });
    assert_eq!(run_status(&done), RunStatus::Completed, "{}", run.logs_text());
}

/// The coordinator's socket outlives it (its parent holds it and hands it to each incarnation), so a
/// client that connects while the coordinator is down waits in the socket's backlog and is served by the
/// next one; with a port probed, released and bound again it was refused, and another process could
/// take the port in between.
#[test]
fn regression_a_client_connecting_while_the_coordinator_restarts_is_served_not_refused() {
    let run = LocalRun::new(&longer_config(40));
    let mut coordinator = run.coordinator();
    let address = run.address();
    wait_for(&address, Duration::from_secs(60), |_| true)
        .unwrap_or_else(|| panic!("the coordinator did not come up{}", run.logs_text()));
    coordinator.kill9();
    let asking = {
        let address = address.clone();
        std::thread::spawn(move || hover_tests::status(&address))
    };
    std::thread::sleep(Duration::from_millis(500));
    let _restarted = run.coordinator();
    let reply = asking.join().unwrap();
    assert!(
        reply.is_some(),
        "the status request made while the coordinator was down was refused{}",
        run.logs_text()
    );
}
