//! The clipped surrogate and the clipped value loss on hand-computed values.

use hover_learner::losses::{clipped_surrogate_loss, value_loss};
use tch::Tensor;

fn value(t: &Tensor) -> f64 {
    t.double_value(&[])
}

#[test]
fn surrogate_takes_the_pessimistic_clipped_term() {
    // ε = 0.2; per sample max(−Â·ρ, −Â·clip(ρ, 0.8, 1.2)):
    //   ρ = 0.5, Â =  1: max(−0.5, −0.8) = −0.5  (below the clip range the unclipped term is kept for Â > 0)
    //   ρ = 1.0, Â = −1: max( 1.0,  1.0) =  1.0
    //   ρ = 1.5, Â =  1: max(−1.5, −1.2) = −1.2  (gains beyond 1 + ε are cut)
    //   ρ = 1.5, Â = −1: max( 1.5,  1.2) =  1.5  (losses are never cut)
    // mean = (−0.5 + 1 − 1.2 + 1.5) / 4 = 0.2
    let ratio = Tensor::from_slice(&[0.5f32, 1.0, 1.5, 1.5]);
    let advantages = Tensor::from_slice(&[1.0f32, -1.0, 1.0, -1.0]);
    let loss = clipped_surrogate_loss(&ratio, &advantages, 0.2).unwrap();
    assert!((value(&loss) - 0.2).abs() < 1e-6, "{}", value(&loss));
}

#[test]
fn value_loss_is_clipped_around_the_behaviour_values() {
    // ε = 0.2, V = (1, 1), V_old = (0, 0), R = (0, 1); clipped V = 0 + clip(1, ±0.2) = 0.2.
    //   sample 0: max((1 − 0)², (0.2 − 0)²) = max(1, 0.04) = 1
    //   sample 1: max((1 − 1)², (0.2 − 1)²) = max(0, 0.64) = 0.64
    // clipped mean = 0.82; unclipped mean = (1 + 0) / 2 = 0.5
    let values = Tensor::from_slice(&[1.0f32, 1.0]);
    let old_values = Tensor::from_slice(&[0.0f32, 0.0]);
    let returns = Tensor::from_slice(&[0.0f32, 1.0]);
    let clipped = value_loss(&values, &old_values, &returns, 0.2, true).unwrap();
    let unclipped = value_loss(&values, &old_values, &returns, 0.2, false).unwrap();
    assert!((value(&clipped) - 0.82).abs() < 1e-6, "{}", value(&clipped));
    assert!((value(&unclipped) - 0.5).abs() < 1e-6, "{}", value(&unclipped));
}
