//! Trajectory chunks from any number of actors into the learner's plain batches. Chunks of one batch
//! share their step count T; their environments are laid side by side, so a batch of chunks with
//! n₁, n₂, … environments is one `[T, n₁ + n₂ + …]` rollout.

use hover_learner::{DistillationBatch, LearnerError, PpoLearner, RolloutBatch};
use hover_proto::{Tensor, TrajectoryChunk};

/// `[T, n, w]` tensors of several chunks laid side by side along the environment axis.
fn side_by_side(parts: &[(Vec<f32>, usize)], steps: usize, width: usize) -> Vec<f32> {
    let total: usize = parts.iter().map(|(_, n)| n).sum();
    let mut out = Vec::with_capacity(steps * total * width);
    for t in 0..steps {
        for (values, n) in parts {
            out.extend_from_slice(&values[t * n * width..(t + 1) * n * width]);
        }
    }
    out
}

fn named<'a>(tensors: &'a [Tensor], name: &str) -> Result<&'a Tensor, String> {
    tensors
        .iter()
        .find(|t| t.name == name)
        .ok_or_else(|| format!("observation {name:?} missing"))
}

fn flags(bytes: &[u8]) -> Vec<bool> {
    bytes.iter().map(|b| *b == 1).collect()
}

/// A PPO batch from validated chunks, the policy's observations read from layout `input`; values come
/// from the learner's critic on arrival (the actors have no critic).
pub fn rollout_batch(
    chunks: &[TrajectoryChunk],
    learner: &PpoLearner,
    input: &str,
) -> Result<RolloutBatch, LearnerError> {
    let steps = chunks.first().map(|c| c.steps as usize).unwrap_or(0);
    let dims = *learner.dims();
    let bad = |reason: String| LearnerError::Batch {
        field: "trajectory chunk",
        reason,
    };
    let mut parts: [Vec<(Vec<f32>, usize)>; 9] = Default::default();
    let mut terminated = Vec::new();
    let mut truncated = Vec::new();
    let mut last_values = Vec::new();
    for chunk in chunks {
        let n = chunk.envs as usize;
        let tensor = |t: &Option<Tensor>, field: &str| {
            t.as_ref()
                .map(|t| t.to_f32_vec())
                .ok_or_else(|| bad(format!("{field} missing")))
        };
        let policy_observations = named(&chunk.observations, input).map_err(bad)?.to_f32_vec();
        let critic = named(&chunk.observations, "critic").map_err(bad)?.to_f32_vec();
        let values = learner.values(&critic, steps * n)?;
        let chunk_truncated = flags(&chunk.truncated);
        let mut final_values = vec![0.0; steps * n];
        let truncations: Vec<usize> = (0..steps * n).filter(|&i| chunk_truncated[i]).collect();
        if !truncations.is_empty() {
            let finals = named(&chunk.final_observations, "critic").map_err(bad)?.to_f32_vec();
            for (value, index) in learner
                .values(&finals, truncations.len())?
                .into_iter()
                .zip(&truncations)
            {
                final_values[*index] = value;
            }
        }
        let bootstrap = named(&chunk.bootstrap_observations, "critic")
            .map_err(bad)?
            .to_f32_vec();
        last_values.extend(learner.values(&bootstrap, n)?);
        let fields = [
            policy_observations,
            critic,
            tensor(&chunk.actions, "actions")?,
            tensor(&chunk.log_probs, "log_probs")?,
            tensor(&chunk.action_means, "action_means")?,
            tensor(&chunk.action_stds, "action_stds")?,
            values,
            tensor(&chunk.rewards, "rewards")?,
            final_values,
        ];
        for (part, values) in parts.iter_mut().zip(fields) {
            part.push((values, n));
        }
        terminated.push((chunk.terminated.iter().map(|b| f32::from(*b)).collect(), n));
        truncated.push((chunk_truncated.iter().map(|b| f32::from(u8::from(*b))).collect(), n));
    }
    let a = dims.actions;
    let widths = [dims.observations, dims.critic_observations, a, 1, a, a, 1, 1, 1];
    let [observations, critic_observations, actions, log_probs, action_means, action_stds, values, rewards, final_values] =
        std::array::from_fn(|i| side_by_side(&parts[i], steps, widths[i]));
    let to_flags = |v: Vec<f32>| v.into_iter().map(|f| f > 0.5).collect();
    Ok(RolloutBatch {
        steps,
        envs: chunks.iter().map(|c| c.envs as usize).sum(),
        observations,
        critic_observations,
        actions,
        log_probs,
        action_means,
        action_stds,
        values,
        rewards,
        terminated: to_flags(side_by_side(&terminated, steps, 1)),
        truncated: to_flags(side_by_side(&truncated, steps, 1)),
        final_values,
        last_values,
    })
}

/// A DAgger batch from validated chunks: the student's observations, labelled with the oracle's mean
/// action on the teacher observation of the same step, converted into the student's parametrisation.
pub fn distillation_batch(
    chunks: &[TrajectoryChunk],
    oracle: &PpoLearner,
    labels_of: &crate::LabelConversion,
) -> Result<DistillationBatch, LearnerError> {
    let mut batch = DistillationBatch::default();
    for chunk in chunks {
        let bad = |reason: String| LearnerError::Batch {
            field: "trajectory chunk",
            reason,
        };
        let rows = (chunk.steps * chunk.envs) as usize;
        let teacher = named(&chunk.observations, "teacher").map_err(bad)?.to_f32_vec();
        let student = named(&chunk.observations, "student").map_err(bad)?.to_f32_vec();
        let mut labels = oracle.mean_actions(&teacher, rows)?;
        let reference_action = if labels_of.needs_reference_action() {
            named(&chunk.observations, "reference_action")
                .map_err(bad)?
                .to_f32_vec()
        } else {
            Vec::new()
        };
        labels_of.apply(&mut labels, &reference_action).map_err(bad)?;
        batch.oracle_actions.extend(labels);
        batch.observations.extend(student);
        batch.samples += rows;
    }
    Ok(batch)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_lie_side_by_side_per_step() {
        // Two chunks of T = 2: one with 1 environment, one with 2; width 1.
        let a = (vec![10.0, 11.0], 1);
        let b = (vec![20.0, 21.0, 22.0, 23.0], 2);
        assert_eq!(side_by_side(&[a, b], 2, 1), vec![10.0, 20.0, 21.0, 11.0, 22.0, 23.0]);
    }
}
