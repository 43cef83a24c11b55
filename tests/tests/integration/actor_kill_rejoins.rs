//! kill -9 of an actor in the middle of a phase: the run goes on with the other actor, the restarted
//! actor registers again under its instance id and streams again, and the run finishes.

use std::time::Duration;

use hover_proto::{Role, RunStatus};
use hover_tests::{iteration, longer_config, phase_name, run_status, wait_for, LocalRun};

#[test]
fn killed_actor_restarts_and_rejoins_while_the_run_goes_on() {
    // Long enough for the phase's iteration to be seen mid-way through the learner's heartbeats.
    let run = LocalRun::new(&longer_config(40));
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    let mut first = run.actor(0);
    let _second = run.actor(1);
    let address = run.address();
    let timeout = Duration::from_secs(60);
    let started = wait_for(&address, timeout, |s| phase_name(s) == "oracle" && iteration(s) >= 2);
    started.unwrap_or_else(|| panic!("the oracle phase did not start{}", run.logs_text()));

    first.kill9();
    let killed_at = iteration(&hover_tests::status(&address).expect("status"));
    let went_on = wait_for(&address, timeout, |s| {
        iteration(s) >= killed_at + 2 || phase_name(s) != "oracle"
    });
    went_on.unwrap_or_else(|| panic!("the run stopped with one actor killed{}", run.logs_text()));

    let _restarted = run.actor(0);
    let rejoined = wait_for(&address, timeout, |s| {
        s.participants.iter().any(|p| {
            p.role() == Role::Actor
                && p.instance_id == "test-actor-0"
                && p.alive
                && p.stats.as_ref().is_some_and(|st| st.chunks_sent > 0)
        })
    });
    rejoined.unwrap_or_else(|| panic!("the restarted actor did not rejoin{}", run.logs_text()));
    let actors = rejoined_count(&address);
    assert_eq!(
        actors, 2,
        "the restarted actor keeps its registration (same instance id)"
    );

    let done = wait_for(&address, Duration::from_secs(120), |s| {
        matches!(run_status(s), RunStatus::Completed | RunStatus::Failed)
    });
    let done = done.unwrap_or_else(|| panic!("the run did not finish{}", run.logs_text()));
    assert_eq!(run_status(&done), RunStatus::Completed, "{}", run.logs_text());
}

fn rejoined_count(address: &str) -> usize {
    hover_tests::status(address)
        .map(|s| s.participants.iter().filter(|p| p.role() == Role::Actor).count())
        .unwrap_or(0)
}
