//! Sampling from the oracle's diagonal Gaussian policy on the actor, with the log-probability the learner's
//! PPO expects (`hover_learner::losses::gaussian_log_prob`, summed over action elements).

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const HALF_LOG_TWO_PI: f32 = 0.918_938_5;

/// log N(action | mean, exp(log_std)) summed over the elements of one action.
pub fn gaussian_log_prob(action: &[f32], mean: &[f32], log_std: &[f32]) -> f32 {
    action
        .iter()
        .zip(mean)
        .zip(log_std)
        .map(|((a, m), s)| {
            let z = (a - m) / s.exp();
            -0.5 * z * z - s - HALF_LOG_TWO_PI
        })
        .sum()
}

/// A seeded source of Gaussian actions.
pub struct GaussianSampler {
    rng: ChaCha8Rng,
}

impl GaussianSampler {
    pub fn new(seed: u64) -> GaussianSampler {
        GaussianSampler {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Samples `means.len()` actions (rows of `log_std.len()`), returning actions and per-row log-probabilities.
    pub fn sample(&mut self, means: &[f32], log_std: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let width = log_std.len().max(1);
        let actions: Vec<f32> = means
            .iter()
            .enumerate()
            .map(|(i, m)| m + log_std[i % width].exp() * standard_normal(&mut self.rng))
            .collect();
        let log_probs = actions
            .chunks(width)
            .zip(means.chunks(width))
            .map(|(a, m)| gaussian_log_prob(a, m, log_std))
            .collect();
        (actions, log_probs)
    }
}

/// A standard normal sample by Box–Muller (the learner's `LearnerRng::standard_normal` does the same).
fn standard_normal(rng: &mut impl Rng) -> f32 {
    // 1 − u lies in (0, 1], so the logarithm is finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_prob_of_the_mean_is_the_density_peak() {
        let log_std = [0.0f32, 0.5];
        let at_mean = gaussian_log_prob(&[1.0, 2.0], &[1.0, 2.0], &log_std);
        let expected = -(0.0 + 0.5) - 2.0 * HALF_LOG_TWO_PI;
        assert!((at_mean - expected).abs() < 1e-6);
        assert!(gaussian_log_prob(&[1.5, 2.0], &[1.0, 2.0], &log_std) < at_mean);
    }

    #[test]
    fn samples_have_the_policy_spread() {
        let mut sampler = GaussianSampler::new(3);
        let log_std = [0.7f32.ln()];
        let (actions, _) = sampler.sample(&vec![0.0; 20_000], &log_std);
        let var = actions.iter().map(|a| a * a).sum::<f32>() / actions.len() as f32;
        assert!((var.sqrt() - 0.7).abs() < 0.02, "std {}", var.sqrt());
    }
}
