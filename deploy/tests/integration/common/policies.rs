//! Seeded random-weight policies of the student's shape.

use hover_core::policy::{DenseWeights, MlpPolicy, PolicyWeights};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// An MLP `inputs → hidden… → outputs` with weights uniform in ±`scale`/√fan-in and a non-trivial
/// normaliser (mean and variance drawn too), so that every part of the forward pass matters.
pub fn random_weights(seed: u64, inputs: usize, hidden: &[usize], outputs: usize, scale: f32) -> PolicyWeights {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut widths = vec![inputs];
    widths.extend_from_slice(hidden);
    widths.push(outputs);
    let layers = widths
        .windows(2)
        .map(|w| {
            let bound = scale / (w[0] as f32).sqrt();
            DenseWeights {
                inputs: w[0],
                outputs: w[1],
                weight: (0..w[0] * w[1]).map(|_| rng.random_range(-bound..bound)).collect(),
                bias: (0..w[1]).map(|_| rng.random_range(-0.1..0.1)).collect(),
            }
        })
        .collect();
    PolicyWeights {
        layers,
        normalizer_mean: (0..inputs).map(|_| rng.random_range(-0.2..0.2)).collect(),
        normalizer_var: (0..inputs).map(|_| rng.random_range(0.5..2.0)).collect(),
        obs_clip: 5.0,
        obs_epsilon: 1e-8,
        log_std: Some(vec![-1.0; outputs]),
    }
}

pub fn random_policy(seed: u64, inputs: usize, hidden: &[usize], outputs: usize, scale: f32) -> MlpPolicy {
    MlpPolicy::from_weights(random_weights(seed, inputs, hidden, outputs, scale)).expect("valid weights")
}
