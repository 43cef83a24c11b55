//! The pure-Rust forward pass of `hover_core::policy` equals the tch forward pass (max abs error ≤ 1e-5)
//! with the real H1 sizes, after an update so that the weights and the normaliser are not at their start.

use hover_core::policy::MlpPolicy;
use hover_learner::{
    DaggerConfig, DaggerDims, DaggerLearner, DeviceChoice, DistillationBatch, PpoConfig, PpoDims, PpoLearner,
    RolloutBatch,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOLERANCE: f32 = 1e-5;

/// Observations with per-element offsets and scales, a few far out so that the clip is exercised.
fn observations(rng: &mut ChaCha8Rng, rows: usize, width: usize) -> Vec<f32> {
    (0..rows * width)
        .map(|i| {
            let element = (i % width) as f32;
            let spread = 0.5 + (element % 7.0);
            let outlier = if rng.random_bool(0.01) { 40.0 } else { 1.0 };
            (element % 5.0 - 2.0) + spread * outlier * rng.random_range(-1.0f32..1.0)
        })
        .collect()
}

fn max_abs_error(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

#[test]
fn oracle_actor_mean_matches_tch_at_913_to_19() {
    let dims = PpoDims {
        observations: 913,
        critic_observations: 1000,
        actions: 19,
    };
    let config = PpoConfig {
        seed: 21,
        device: DeviceChoice::Cpu,
        ..PpoConfig::default()
    };
    let mut learner = PpoLearner::new(config, dims).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (steps, envs) = (2, 8);
    let samples = steps * envs;
    let batch_observations = observations(&mut rng, samples, dims.observations);
    let critic_observations = observations(&mut rng, samples, dims.critic_observations);
    let sample = learner.act(&batch_observations, &critic_observations, samples).unwrap();
    let batch = RolloutBatch {
        steps,
        envs,
        observations: batch_observations,
        critic_observations,
        rewards: sample.actions.chunks_exact(19).map(|a| -a[0] * a[0]).collect(),
        actions: sample.actions,
        log_probs: sample.log_probs,
        action_means: sample.action_means,
        action_stds: sample.action_stds,
        values: sample.values,
        terminated: vec![false; samples],
        truncated: vec![false; samples],
        final_values: vec![0.0; samples],
        last_values: vec![0.0; envs],
    };
    learner.update(&batch).unwrap();

    let policy = MlpPolicy::from_safetensors(&learner.export_acting_policy().unwrap()).unwrap();
    assert_eq!((policy.input_size(), policy.output_size()), (913, 19));
    let test_observations = observations(&mut rng, 64, dims.observations);
    let expected = learner.mean_actions(&test_observations, 64).unwrap();
    let found = policy.forward(&test_observations, 64).unwrap();
    let error = max_abs_error(&expected, &found);
    assert!(error <= TOLERANCE, "max abs error {error}");
    // Single rows take the matrix-vector path.
    let single = learner.mean_actions(&test_observations[..913], 1).unwrap();
    let error = max_abs_error(&single, &policy.forward(&test_observations[..913], 1).unwrap());
    assert!(error <= TOLERANCE, "batch 1: max abs error {error}");
    let log_std = hover_learner::tensor_util::to_f32_vec(learner.model().log_std()).unwrap();
    assert_eq!(policy.log_std(), Some(log_std.as_slice()));
    // The normaliser moved away from (0, 1), so the check covers it.
    assert!(policy.normalizer().mean().iter().any(|m| m.abs() > 0.5));
}

#[test]
fn student_matches_tch_at_1782_to_19() {
    let dims = DaggerDims {
        observations: 1782,
        actions: 19,
    };
    let config = DaggerConfig {
        seed: 22,
        device: DeviceChoice::Cpu,
        ..DaggerConfig::default()
    };
    let mut learner = DaggerLearner::new(config, dims).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let samples = 16;
    let batch = DistillationBatch {
        samples,
        observations: observations(&mut rng, samples, dims.observations),
        oracle_actions: (0..samples * 19).map(|_| rng.random_range(-1.0f32..1.0)).collect(),
    };
    learner.update(&batch).unwrap();

    let policy = MlpPolicy::from_safetensors(&learner.export_acting_policy().unwrap()).unwrap();
    assert_eq!(
        (policy.input_size(), policy.output_size(), policy.log_std()),
        (1782, 19, None)
    );
    let test_observations = observations(&mut rng, 64, dims.observations);
    let expected = learner.act(&test_observations, 64).unwrap();
    let found = policy.forward(&test_observations, 64).unwrap();
    let error = max_abs_error(&expected, &found);
    assert!(error <= TOLERANCE, "max abs error {error}");
    let single = learner.act(&test_observations[..1782], 1).unwrap();
    let error = max_abs_error(&single, &policy.forward(&test_observations[..1782], 1).unwrap());
    assert!(error <= TOLERANCE, "batch 1: max abs error {error}");
}
