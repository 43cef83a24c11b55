//! The loss terms of PPO and DAgger and the diagonal-Gaussian quantities they use.

use tch::{Kind, Tensor};

use crate::config::DistillationLoss;
use crate::error::LearnerError;

const HALF_LOG_TWO_PI: f64 = 0.918_938_533_204_672_7;

/// PPO's clipped surrogate (to minimise): mean over samples of max(−Â·ρ, −Â·clip(ρ, 1 − ε, 1 + ε)).
pub fn clipped_surrogate_loss(ratio: &Tensor, advantages: &Tensor, clip: f64) -> Result<Tensor, LearnerError> {
    let unclipped = advantages.f_neg()?.f_mul(ratio)?;
    let clipped = advantages.f_neg()?.f_mul(&ratio.f_clamp(1.0 - clip, 1.0 + clip)?)?;
    Ok(unclipped.f_maximum(&clipped)?.f_mean(Kind::Float)?)
}

/// The value loss: with clipping, mean of max((V − R)², (V_old + clip(V − V_old, ±ε) − R)²);
/// without, mean of (V − R)².
pub fn value_loss(
    values: &Tensor,
    old_values: &Tensor,
    returns: &Tensor,
    clip: f64,
    clipped: bool,
) -> Result<Tensor, LearnerError> {
    let unclipped = values.f_sub(returns)?.f_square()?;
    if !clipped {
        return Ok(unclipped.f_mean(Kind::Float)?);
    }
    let clipped_values = old_values.f_add(&values.f_sub(old_values)?.f_clamp(-clip, clip)?)?;
    let clipped_loss = clipped_values.f_sub(returns)?.f_square()?;
    Ok(unclipped.f_maximum(&clipped_loss)?.f_mean(Kind::Float)?)
}

/// DAgger's loss, averaged over samples (`[batch, actions]` inputs): ‖â − a‖², the squared Euclidean
/// norm of the action error summed over action elements (`actions` times the elementwise MSE), or
/// ‖â − a‖ itself.
pub fn distillation_loss(predicted: &Tensor, target: &Tensor, kind: DistillationLoss) -> Result<Tensor, LearnerError> {
    let squared_norms =
        predicted
            .f_sub(target)?
            .f_square()?
            .f_sum_dim_intlist([1i64].as_slice(), false, Kind::Float)?;
    let per_sample = match kind {
        DistillationLoss::SquaredNorm => squared_norms,
        // The floor keeps the gradient finite (zero) where the student already matches its label.
        DistillationLoss::Norm => squared_norms.f_clamp_min(1e-12)?.f_sqrt()?,
    };
    Ok(per_sample.f_mean(Kind::Float)?)
}

/// log N(a; μ, exp(log σ)) summed over action elements, `[batch]`.
pub fn gaussian_log_prob(actions: &Tensor, mean: &Tensor, log_std: &Tensor) -> Result<Tensor, LearnerError> {
    let z = actions.f_sub(mean)?.f_div(&log_std.f_exp()?)?;
    let per_element = z
        .f_square()?
        .f_mul_scalar(-0.5)?
        .f_sub(log_std)?
        .f_sub_scalar(HALF_LOG_TWO_PI)?;
    Ok(per_element.f_sum_dim_intlist([-1i64].as_slice(), false, Kind::Float)?)
}

/// Entropy of the diagonal Gaussian summed over action elements (independent of the state).
pub fn gaussian_entropy(log_std: &Tensor) -> Result<Tensor, LearnerError> {
    Ok(log_std.f_add_scalar(0.5 + HALF_LOG_TWO_PI)?.f_sum(Kind::Float)?)
}

/// KL(old ‖ new) of diagonal Gaussians summed over action elements and averaged over samples, as rsl_rl
/// computes it for the adaptive learning rate.
pub fn gaussian_kl(
    old_mean: &Tensor,
    old_std: &Tensor,
    new_mean: &Tensor,
    new_std: &Tensor,
) -> Result<Tensor, LearnerError> {
    let log_ratio = new_std.f_div(old_std)?.f_add_scalar(1e-5)?.f_log()?;
    let spread = old_std.f_square()?.f_add(&old_mean.f_sub(new_mean)?.f_square()?)?;
    let scaled = spread.f_div(&new_std.f_square()?.f_mul_scalar(2.0)?)?;
    let per_element = log_ratio.f_add(&scaled)?.f_sub_scalar(0.5)?;
    Ok(per_element
        .f_sum_dim_intlist([-1i64].as_slice(), false, Kind::Float)?
        .f_mean(Kind::Float)?)
}

/// Scales the gradients of `parameters` so that their global L2 norm is at most `max_norm`
/// (as `torch.nn.utils.clip_grad_norm_`), returning the norm before clipping.
pub fn clip_gradient_norm(parameters: &[&Tensor], max_norm: f64) -> Result<f64, LearnerError> {
    let _guard = tch::no_grad_guard();
    let grads: Vec<Tensor> = parameters.iter().map(|p| p.grad()).filter(|g| g.defined()).collect();
    if grads.is_empty() {
        return Ok(0.0);
    }
    let squares = grads
        .iter()
        .map(|g| g.f_square()?.f_sum(Kind::Float).map_err(LearnerError::from))
        .collect::<Result<Vec<_>, _>>()?;
    let total = Tensor::f_stack(&squares, 0)?.f_sum(Kind::Float)?.f_sqrt()?;
    let norm = total.f_double_value(&[])?;
    let coefficient = max_norm / (norm + 1e-6);
    if coefficient < 1.0 {
        for mut grad in grads {
            let _ = grad.f_mul_scalar_(coefficient)?;
        }
    }
    Ok(norm)
}
