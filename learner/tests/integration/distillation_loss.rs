//! The DAgger losses ‖â − a‖² and ‖â − a‖ on hand-computed values.

use hover_learner::losses::distillation_loss;
use hover_learner::DistillationLoss;
use tch::{Kind, Tensor};

/// â − a = (1, 2) and (−3, −4): norms √5 and 5, squared norms 5 and 25.
fn errors() -> (Tensor, Tensor) {
    let predicted = Tensor::from_slice(&[1.0f32, 2.0, 0.0, 0.0]).reshape([2, 2]);
    let target = Tensor::from_slice(&[0.0f32, 0.0, 3.0, 4.0]).reshape([2, 2]);
    (predicted, target)
}

#[test]
fn distillation_loss_is_the_mean_squared_norm_of_the_action_error() {
    // Mean over the batch 15 (the elementwise MSE would be 7.5).
    let (predicted, target) = errors();
    let loss = distillation_loss(&predicted, &target, DistillationLoss::SquaredNorm).unwrap();
    assert_eq!(loss.double_value(&[]), 15.0);
}

#[test]
fn the_norm_loss_is_the_mean_norm_of_the_action_error() {
    let (predicted, target) = errors();
    let loss = distillation_loss(&predicted, &target, DistillationLoss::Norm).unwrap();
    let expected = (5f64.sqrt() + 5.0) / 2.0;
    assert!((loss.double_value(&[]) - expected).abs() < 1e-6, "{loss:?}");
}

#[test]
fn the_norm_loss_has_a_finite_gradient_where_the_student_matches_its_label() {
    // d‖e‖/dâ = e/‖e‖ is 0/0 at e = 0: the matched sample adds nothing, the other its unit direction / 2.
    let predicted = Tensor::from_slice(&[3.0f32, 4.0, 7.0, 7.0])
        .reshape([2, 2])
        .set_requires_grad(true);
    let target = Tensor::from_slice(&[0.0f32, 0.0, 7.0, 7.0]).reshape([2, 2]);
    distillation_loss(&predicted, &target, DistillationLoss::Norm)
        .unwrap()
        .backward();
    let gradient = Vec::<f32>::try_from(predicted.grad().to_kind(Kind::Float).flatten(0, 1)).unwrap();
    for (got, want) in gradient.iter().zip([0.3, 0.4, 0.0, 0.0]) {
        assert!((got - want).abs() < 1e-6, "{gradient:?}");
    }
}
