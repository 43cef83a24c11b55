//! A tiny run goes through every phase with every connection on TLS: the coordinator and the learner
//! serve a certificate, the learner advertises an `https://` address, and every client trusts the
//! certificate through `--tls-ca`.

use std::time::Duration;

use hover_tests::logs::find as find_event;
use hover_tests::{LocalRun, TINY_CONFIG};

#[test]
fn tiny_run_completes_with_tls_on_every_connection() {
    let run = LocalRun::with_tls(TINY_CONFIG);
    let mut coordinator = run.coordinator();
    let mut learner = run.learner();
    let mut actor = run.actor(0);
    let logs = run.wait_until_completed(Duration::from_secs(150));
    for process in [&mut learner, &mut actor] {
        let status = process.wait_exit(Duration::from_secs(15));
        assert!(
            status.is_some_and(|s| s.success()),
            "{} did not exit cleanly: {status:?}{logs}",
            process.name
        );
    }
    coordinator.kill9();
    let learner_events = learner.events();
    let serving = find_event(&learner_events, "serving actors").unwrap_or_else(|| panic!("{logs}"));
    assert_eq!(
        serving.str("advertised"),
        Some(format!("https://127.0.0.1:{}", run.learner_port).as_str()),
        "{logs}"
    );
    let coordinator_events = coordinator.events();
    let listening = find_event(&coordinator_events, "listening").unwrap_or_else(|| panic!("{logs}"));
    assert_eq!(listening.str("scheme"), Some("https"), "{logs}");
}
