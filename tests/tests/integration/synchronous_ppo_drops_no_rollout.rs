//! With synchronous PPO (the default) an actor rolls out once per policy version and waits for the
//! next: every oracle update uses rollouts of the version it updates (policy lag 0) and no chunk is
//! dropped as stale. Asynchronous actors ran ahead of the learner and a third of the main job's
//! simulation was thrown away. DAgger takes chunks of any earlier student version (its labels are
//! recomputed on arrival), so it drops none either; it used to drop 6 % of the main job's chunks.

use std::time::Duration;

use hover_tests::{curve_column, longer_config, LocalRun};

#[test]
fn regression_synchronous_ppo_uses_every_rollout_at_policy_lag_zero() {
    let run = LocalRun::new(&longer_config(12));
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    let _actor = run.actor(0);
    run.wait_until_completed(Duration::from_secs(150));

    let oracle = run.dir.path().join("learner/oracle_progress.csv");
    let lags = curve_column(&oracle, "Perf/policy_lag");
    assert_eq!(lags.len(), 12, "{lags:?}");
    assert!(
        lags.iter().all(|&lag| lag == 0.0),
        "an update used an older version's rollout: {lags:?}"
    );
    for phase in ["oracle", "distill"] {
        let curve = run.dir.path().join(format!("learner/{phase}_progress.csv"));
        let stale = curve_column(&curve, "Perf/stale_chunks");
        assert!(
            stale.iter().all(|&s| s == 0.0),
            "{phase}: chunks were dropped as stale: {stale:?}"
        );
    }
}
