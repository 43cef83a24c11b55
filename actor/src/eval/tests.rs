//! Evaluation on the built-in motions with seeded random policies, clips cut short to stay fast.

use std::sync::Arc;

use hover_core::command::NamedMode;
use hover_core::motion::{builtin, MotionLibrary};
use hover_core::obs::{StudentLayout, TeacherLayout};
use hover_core::policy::{DenseWeights, MlpPolicy, PolicyWeights};
use hover_core::robot::RobotModel;
use rand::{Rng, SeedableRng};

use super::*;

/// A seeded random MLP `[inputs] -> 16 -> [19]` with small weights (so the robot stays near its
/// default pose), a unit normaliser and a log std.
fn random_policy(inputs: usize, seed: u64) -> MlpPolicy {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut dense = |inputs: usize, outputs: usize, scale: f32| DenseWeights {
        inputs,
        outputs,
        weight: (0..inputs * outputs).map(|_| rng.random_range(-scale..scale)).collect(),
        bias: vec![0.0; outputs],
    };
    let layers = vec![dense(inputs, 16, 0.01), dense(16, 19, 0.1)];
    MlpPolicy::from_weights(PolicyWeights {
        layers,
        normalizer_mean: vec![0.0; inputs],
        normalizer_var: vec![1.0; inputs],
        obs_clip: 5.0,
        obs_epsilon: 1e-8,
        log_std: Some(vec![0.0; 19]),
    })
    .unwrap()
}

/// The first two built-in clips.
fn two_clips() -> Arc<MotionLibrary> {
    let mut library = MotionLibrary::new();
    for clip in builtin::library().clips().iter().take(2) {
        library.push(clip.clone()).unwrap();
    }
    Arc::new(library)
}

fn short_config(modes: Vec<NamedMode>, seeds: Vec<u64>) -> EvalConfig {
    EvalConfig {
        modes,
        seeds,
        max_clip_seconds: Some(0.4),
        switch_window_s: 0.1,
        ..EvalConfig::default()
    }
}

fn student_width(model: &RobotModel) -> usize {
    StudentLayout::new(model).student.len()
}

#[test]
fn a_student_gets_one_row_per_mode_with_every_clip_played_once_per_seed() {
    let model = RobotModel::h1();
    let policy = random_policy(student_width(&model), 1);
    let config = short_config(vec![NamedMode::ExBody, NamedMode::LeftHand], vec![3, 4]);
    let results = evaluate("random", &policy, &model, two_clips(), &config).unwrap();
    assert_eq!(results.policy_input, PolicyInput::Student);
    let names: Vec<&str> = results.modes.iter().map(|m| m.mode.as_str()).collect();
    assert_eq!(names, ["exbody", "left_hand"]);
    for mode in &results.modes {
        assert_eq!(mode.seeds.len(), 2);
        for seed in &mode.seeds {
            assert_eq!(seed.episodes.len(), 2);
            // 0.4 s at 50 Hz: at most 20 recorded frames, one per policy step from the clip's start.
            assert!(
                seed.episodes.iter().all(|e| e.frames >= 1 && e.frames <= 20),
                "{:?}",
                seed.episodes
            );
            assert_eq!(seed.metrics.all.episodes, 2);
            let frames: usize = seed.episodes.iter().map(|e| e.frames).sum();
            assert_eq!(seed.metrics.all.frames, frames);
        }
        assert!(mode.summary.mean.all.g_mpjpe_mm.is_finite() && mode.summary.mean.all.g_mpjpe_mm > 0.0);
    }
    // ExBody commands no keypoint, so it has no tracked-keypoint view; the left hand has one keypoint.
    assert!(results.modes[0].summary.mean.tracked_all.is_none());
    assert_eq!(results.modes[1].tracked_keypoints, ["left_hand_keypoint"]);
    assert!(results.modes[1].summary.mean.tracked_all.is_some());
    // Without randomisation the seeds see the same physics, so their metrics agree exactly.
    let exbody = &results.modes[0];
    assert_eq!(exbody.seeds[0].metrics, exbody.seeds[1].metrics);
    assert_eq!(exbody.summary.spread.all.g_mpjpe_mm, 0.0);
}

#[test]
fn evaluation_is_deterministic_and_round_trips_through_json() {
    let model = RobotModel::h1();
    let policy = random_policy(student_width(&model), 2);
    let config = short_config(vec![NamedMode::H2o], vec![0]);
    let a = evaluate("a", &policy, &model, two_clips(), &config).unwrap();
    let b = evaluate("a", &policy, &model, two_clips(), &config).unwrap();
    assert_eq!(a, b);
    // Exact floats need serde_json's `float_roundtrip` (enabled for this crate's tests and the CLI).
    let json = serde_json::to_string(&a).unwrap();
    let back: EvalResults = serde_json::from_str(&json).unwrap();
    assert_eq!(back, a);
}

#[test]
fn plays_run_in_batches_give_the_same_results_without_randomisation() {
    let model = RobotModel::h1();
    let policy = random_policy(student_width(&model), 6);
    let config = short_config(vec![NamedMode::TwoHands, NamedMode::HumanPlus], vec![0]);
    let at_once = evaluate("p", &policy, &model, two_clips(), &config).unwrap();
    let batched = evaluate("p", &policy, &model, two_clips(), &EvalConfig { max_envs: 3, ..config }).unwrap();
    // The f32 policy's rounding depends on the batch it runs in (matrix-vector below 5 rows, GEMM
    // above), so batches agree to rounding rather than bit for bit.
    for (a, b) in at_once.modes.iter().zip(&batched.modes) {
        let (a, b) = (&a.summary.mean.all, &b.summary.mean.all);
        assert_eq!((a.episodes, a.frames, a.survival), (b.episodes, b.frames, b.survival));
        for column in &METRIC_COLUMNS {
            let (x, y) = ((column.get)(a), (column.get)(b));
            assert!((x - y).abs() <= 1e-4 * x.abs().max(1e-3), "{}: {x} vs {y}", column.key);
        }
    }
}

#[test]
fn a_teacher_policy_is_evaluated_once_as_the_oracle_on_all_keypoints() {
    let model = RobotModel::h1();
    let teacher = TeacherLayout::new(&model).unwrap().teacher.len();
    let policy = random_policy(teacher, 3);
    let config = short_config(vec![NamedMode::ExBody, NamedMode::H2o], vec![0]);
    let bytes = {
        // Through the published format, as the runtime hands it over.
        let weights = PolicyWeights {
            layers: vec![DenseWeights {
                inputs: teacher,
                outputs: 19,
                weight: vec![0.0; teacher * 19],
                bias: vec![0.0; 19],
            }],
            normalizer_mean: vec![0.0; teacher],
            normalizer_var: vec![1.0; teacher],
            obs_clip: 5.0,
            obs_epsilon: 1e-8,
            log_std: None,
        };
        weights.to_safetensors().unwrap()
    };
    let from_bytes = evaluate_policy_bytes("oracle", &bytes, &model, two_clips(), &config).unwrap();
    assert_eq!(from_bytes.policy_input, PolicyInput::Teacher);
    let results = evaluate("oracle", &policy, &model, two_clips(), &config).unwrap();
    assert_eq!(results.modes.len(), 1);
    assert_eq!(results.modes[0].mode, "oracle");
    assert_eq!(results.modes[0].tracked_keypoints.len(), model.num_keypoints());
    assert!(results.switches.is_empty(), "switches are for students");
    // Tracked keypoints are all keypoints, so the tracked view equals the full one.
    let m = &results.modes[0].summary.mean;
    assert_eq!(m.tracked_all.as_ref().unwrap().g_mpjpe_mm, m.all.g_mpjpe_mm);
}

#[test]
fn switches_are_measured_before_and_after_the_switch() {
    let model = RobotModel::h1();
    let policy = random_policy(student_width(&model), 4);
    let mut config = short_config(vec![NamedMode::Head], vec![0]);
    config.switches = vec![SwitchScript {
        from: NamedMode::ExBody,
        to: NamedMode::H2o,
        at_fraction: 0.5,
    }];
    let results = evaluate("random", &policy, &model, two_clips(), &config).unwrap();
    assert_eq!(results.switches.len(), 1);
    let s = &results.switches[0];
    assert_eq!((s.from.as_str(), s.to.as_str()), ("exbody", "h2o"));
    let seed = &s.seeds[0];
    // Two clips before the switch; a 0.1 s window is 5 frames at 50 Hz.
    assert_eq!(seed.before.episodes, 2);
    assert!(seed.before.frames <= 10);
    assert!(seed.after.episodes as f64 == seed.before.survival * 2.0);
    assert!(seed.after.frames <= 10);
}

#[test]
fn mismatched_policies_and_configs_are_rejected_with_the_reason() {
    let model = RobotModel::h1();
    let wrong = random_policy(100, 5);
    let e = evaluate("x", &wrong, &model, two_clips(), &EvalConfig::default()).unwrap_err();
    assert!(e.to_string().contains("takes 100 inputs"), "{e}");
    let policy = random_policy(student_width(&model), 5);
    let mut nothing = short_config(vec![], vec![0]);
    nothing.switches.clear();
    let e = evaluate("x", &policy, &model, two_clips(), &nothing).unwrap_err();
    assert!(e.to_string().contains("modes"), "{e}");
    let e = evaluate(
        "x",
        &policy,
        &model,
        two_clips(),
        &short_config(vec![NamedMode::Head], vec![]),
    )
    .unwrap_err();
    assert!(e.to_string().contains("seeds"), "{e}");
    let e = evaluate(
        "x",
        &policy,
        &model,
        Arc::new(MotionLibrary::new()),
        &EvalConfig::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
}

#[test]
fn units_evaluated_apart_merge_into_the_whole_evaluation() {
    let model = RobotModel::h1();
    let policy = random_policy(student_width(&model), 7);
    let mut whole = short_config(vec![NamedMode::Head, NamedMode::ExBody], vec![0]);
    whole.switches.truncate(1);
    let units = split_units(&whole, PolicyInput::Student);
    let ids: Vec<&str> = units.iter().map(|u| u.id.as_str()).collect();
    assert_eq!(ids, ["mode-head", "mode-exbody", "switch-0-exbody-h2o"]);
    let parts: Vec<EvalResults> = units
        .iter()
        .map(|u| evaluate("p", &policy, &model, two_clips(), &u.config).unwrap())
        .collect();
    let pairs: Vec<(&EvalUnit, &EvalResults)> = units.iter().zip(&parts).collect();
    let merged = merge_units("merged", &pairs).unwrap();
    let at_once = evaluate("merged", &policy, &model, two_clips(), &whole).unwrap();
    let names = |r: &EvalResults| r.modes.iter().map(|m| m.mode.clone()).collect::<Vec<_>>();
    assert_eq!(names(&merged), names(&at_once));
    assert_eq!(merged.switches.len(), 1);
    // Plays run in smaller batches apart, so they agree to the f32 policy's rounding.
    for (a, b) in merged.modes.iter().zip(&at_once.modes) {
        let (a, b) = (&a.summary.mean.all, &b.summary.mean.all);
        assert_eq!((a.episodes, a.frames, a.survival), (b.episodes, b.frames, b.survival));
        for column in &METRIC_COLUMNS {
            let (x, y) = ((column.get)(a), (column.get)(b));
            assert!((x - y).abs() <= 1e-4 * x.abs().max(1e-3), "{}: {x} vs {y}", column.key);
        }
    }
    let (a, b) = (&merged.switches[0].after_mean, &at_once.switches[0].after_mean);
    assert_eq!((a.episodes, a.frames), (b.episodes, b.frames));

    // A unit's results must be its own, and units must agree.
    let error = units[0].check(&parts[1]).unwrap_err().to_string();
    assert!(error.contains("mode-head") && error.contains("exbody"), "{error}");
    let mut other_clips = parts[1].clone();
    other_clips.clips.pop();
    let error = merge_units("m", &[(&units[0], &parts[0]), (&units[1], &other_clips)])
        .unwrap_err()
        .to_string();
    assert!(error.contains("clips"), "{error}");
}

#[test]
fn a_teacher_is_one_oracle_unit() {
    let units = split_units(&EvalConfig::default(), PolicyInput::Teacher);
    assert_eq!(units.len(), 1);
    assert_eq!(units[0].id, "oracle");
    assert!(units[0].config.switches.is_empty());
}

#[test]
fn the_phase_section_sets_seeds_clip_length_and_switches() {
    let section = EvalPhaseConfig {
        seeds: 2,
        max_clip_seconds: Some(0.5),
        switches: false,
        ..EvalPhaseConfig::default()
    };
    let config = section.eval_config(&crate::env::EnvConfig::default()).unwrap();
    assert_eq!(config.seeds, [0, 1]);
    assert_eq!(config.modes, table_modes());
    assert!(config.switches.is_empty());
    assert_eq!(split_units(&config, PolicyInput::Student).len(), 8);
    let bad = EvalPhaseConfig {
        seeds: 0,
        ..EvalPhaseConfig::default()
    };
    let error = bad
        .eval_config(&crate::env::EnvConfig::default())
        .unwrap_err()
        .to_string();
    assert!(error.contains("seeds"), "{error}");
}
