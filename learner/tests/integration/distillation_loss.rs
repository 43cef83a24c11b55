//! The DAgger loss ‖â − a‖² on hand-computed values.

use hover_learner::losses::distillation_loss;
use tch::Tensor;

#[test]
fn distillation_loss_is_the_mean_squared_norm_of_the_action_error() {
    // â − a = (1, 2) and (−3, −4): squared norms 5 and 25, mean over the batch 15
    // (the elementwise MSE would be 7.5).
    let predicted = Tensor::from_slice(&[1.0f32, 2.0, 0.0, 0.0]).reshape([2, 2]);
    let target = Tensor::from_slice(&[0.0f32, 0.0, 3.0, 4.0]).reshape([2, 2]);
    let loss = distillation_loss(&predicted, &target).unwrap();
    assert_eq!(loss.double_value(&[]), 15.0);
}
