//! Leases, reassignment, duplicate submissions and the merge order, on results built from the units.

use hover_actor::eval::{table_modes, EvalConfig, EvalResults, ModeEvaluation, PolicyInput, Spread, SwitchEvaluation};
use hover_core::metrics::TrackingMetrics;

use super::*;

fn pool() -> EvalPool {
    EvalPool::new(7, "ckpt-1", "tiny", PolicyInput::Student, &EvalConfig::default()).unwrap()
}

/// Results shaped as `unit`'s (its modes and switches), as an actor would submit them.
fn results_of(pool: &EvalPool, unit: &str) -> String {
    let slot = pool.slots.iter().find(|s| s.unit.id == unit).unwrap();
    let results = EvalResults {
        label: "actor".into(),
        policy_input: PolicyInput::Student,
        clips: vec!["stand_0".into()],
        seeds: slot.unit.config.seeds.clone(),
        randomized: false,
        max_clip_seconds: None,
        modes: slot
            .unit
            .expected_modes
            .iter()
            .map(|mode| ModeEvaluation {
                mode: mode.clone(),
                tracked_keypoints: Vec::new(),
                summary: Spread::default(),
                seeds: Vec::new(),
            })
            .collect(),
        switches: slot
            .unit
            .expected_switches
            .iter()
            .map(|(from, to)| SwitchEvaluation {
                from: from.clone(),
                to: to.clone(),
                at_fraction: 0.5,
                window_s: 1.0,
                before_mean: TrackingMetrics::default(),
                before_spread: TrackingMetrics::default(),
                after_mean: TrackingMetrics::default(),
                after_spread: TrackingMetrics::default(),
                seeds: Vec::new(),
            })
            .collect(),
    };
    serde_json::to_string(&results).unwrap()
}

#[test]
fn a_student_has_a_unit_per_table_mode_then_per_switch() {
    let ids = pool().unit_ids();
    let mut expected: Vec<String> = table_modes().iter().map(|m| format!("mode-{}", m.name())).collect();
    expected.extend(["switch-0-exbody-h2o".into(), "switch-1-humanplus-omnih2o".into()]);
    assert_eq!(ids, expected);
}

#[test]
fn each_actor_gets_its_own_unit_and_asking_again_returns_the_same_lease() {
    let mut pool = pool();
    let a = pool.claim("actor-1").unwrap();
    let b = pool.claim("actor-2").unwrap();
    assert_ne!(a.unit, b.unit);
    assert_eq!(pool.claim("actor-1").unwrap(), a);
    let config: EvalConfig = serde_json::from_str(&a.config_json).unwrap();
    assert_eq!(config.modes.len(), 1);
}

#[test]
fn the_lease_of_a_dead_actor_is_reassigned() {
    let mut pool = pool();
    let dead = pool.claim("actor-1").unwrap();
    // Every other unit is taken by actor-2, so only a released lease can go to actor-3.
    while pool.claim("actor-2").is_some_and(|l| {
        let json = results_of(&pool, &l.unit);
        pool.submit("actor-2", 7, &l.unit, &json).unwrap() == Submitted::Accepted
    }) {}
    assert!(pool.claim("actor-3").is_none());
    let freed = pool.release_dead(|actor| actor != "actor-1");
    assert_eq!(freed, vec![(dead.unit.clone(), "actor-1".to_string())]);
    assert_eq!(pool.claim("actor-3").unwrap().unit, dead.unit);
    let json = results_of(&pool, &dead.unit);
    assert_eq!(
        pool.submit("actor-3", 7, &dead.unit, &json).unwrap(),
        Submitted::Accepted
    );
    assert!(pool.is_complete());
    let merged = pool.merge().unwrap();
    let by = merged.units.iter().find(|r| r.unit == dead.unit).unwrap();
    assert_eq!(by.actor, "actor-3");
}

#[test]
fn a_duplicate_submission_is_ignored_and_the_first_results_kept() {
    let mut pool = pool();
    let lease = pool.claim("actor-1").unwrap();
    let json = results_of(&pool, &lease.unit);
    assert_eq!(
        pool.submit("actor-1", 7, &lease.unit, &json).unwrap(),
        Submitted::Accepted
    );
    assert_eq!(
        pool.submit("actor-2", 7, &lease.unit, &json).unwrap(),
        Submitted::Duplicate {
            first_by: "actor-1".into()
        }
    );
    assert_eq!(pool.progress(), (1, 10));
}

#[test]
fn bad_submissions_are_refused_with_the_reason() {
    let mut pool = pool();
    let lease = pool.claim("actor-1").unwrap();
    let json = results_of(&pool, &lease.unit);
    let error = pool.submit("actor-1", 6, &lease.unit, &json).unwrap_err().to_string();
    assert!(error.contains("epoch 6") && error.contains("epoch 7"), "{error}");
    let error = pool.submit("actor-1", 7, "mode-walk", &json).unwrap_err().to_string();
    assert!(error.contains("mode-walk") && error.contains("mode-exbody"), "{error}");
    let error = pool
        .submit("actor-1", 7, &lease.unit, "{ not json")
        .unwrap_err()
        .to_string();
    assert!(error.contains("results_json") && error.contains("line 1"), "{error}");
    let other = results_of(&pool, "mode-head");
    let error = pool.submit("actor-1", 7, &lease.unit, &other).unwrap_err().to_string();
    assert!(error.contains("head"), "{error}");
    assert_eq!(pool.progress(), (0, 10));
}

#[test]
fn the_merge_waits_for_every_unit_and_keeps_table_order_then_switches() {
    let mut pool = pool();
    let ids = pool.unit_ids();
    // Submitted in reverse order, by two actors.
    for (i, unit) in ids.iter().rev().enumerate() {
        assert!(pool.merge().is_err());
        let json = results_of(&pool, unit);
        let actor = if i % 2 == 0 { "actor-1" } else { "actor-2" };
        pool.submit(actor, 7, unit, &json).unwrap();
    }
    let merged = pool.merge().unwrap();
    let modes: Vec<&str> = merged.file.results.modes.iter().map(|m| m.mode.as_str()).collect();
    let table: Vec<&str> = table_modes().iter().map(|m| m.name()).collect();
    assert_eq!(modes, table);
    let switches: Vec<(&str, &str)> = merged
        .file
        .results
        .switches
        .iter()
        .map(|s| (s.from.as_str(), s.to.as_str()))
        .collect();
    assert_eq!(switches, [("exbody", "h2o"), ("humanplus", "omnih2o")]);
    assert_eq!(merged.file.results.label, "tiny");
    assert_eq!(merged.checkpoint, "ckpt-1");
    let records: Vec<&str> = merged.units.iter().map(|r| r.unit.as_str()).collect();
    assert_eq!(records, ids.iter().map(String::as_str).collect::<Vec<_>>());
    // What `hover report` reads: the eval.json form, with the extra fields beside it.
    let json = serde_json::to_string(&merged).unwrap();
    let file: EvalFile = serde_json::from_str(&json).unwrap();
    assert_eq!(file, merged.file);
}
