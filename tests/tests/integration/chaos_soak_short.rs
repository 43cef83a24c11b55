//! A short chaos soak (see `hover_tests::chaos`): 40 s of a random role SIGKILLed every 3 s on average in
//! a local run with two actors, the coordinator among them, some of its kills mid checkpoint write. The
//! run completes its phases and loses nothing. The ten-minute soak is `--example chaos_soak`.

use std::time::Duration;

use hover_tests::chaos::{soak, soak_config, SoakOptions};

#[test]
fn a_run_whose_roles_are_killed_at_random_completes_and_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let kill_window = Duration::from_secs(40);
    let options = SoakOptions {
        config: soak_config(kill_window),
        kill_window,
        mean_interval: Duration::from_secs(3),
        seed: 7,
        completion_timeout: Duration::from_secs(240),
        dir: dir.path().to_path_buf(),
    };
    let report = soak(&options).unwrap();
    let summary = report.summary();
    eprintln!("{summary}");
    let logs = hover_tests::logs_text(&dir.path().join("run").join("logs"));
    assert!(report.completed, "{summary}\n{logs}");
    assert!(report.kills_total() >= 5, "too few kills to test anything: {summary}");
    assert!(report.kills.contains_key("coordinator"), "{summary}");
    assert!(report.checkpoints_verified > 0, "{summary}");
    assert!(report.chunks_used > 0, "{summary}");
    assert_eq!(report.data_lost(), 0, "{summary}\n{logs}");
    assert_eq!(report.token_on_argv, 0, "{summary}");
}
