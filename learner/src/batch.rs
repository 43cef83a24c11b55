//! The plain-data batches the learner consumes, independent of any transport.

use crate::error::LearnerError;

/// Widths of the oracle's inputs and outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoDims {
    /// Actor (teacher) observation width, 913 for the H1 oracle.
    pub observations: usize,
    /// Critic (privileged) observation width.
    pub critic_observations: usize,
    /// Action width, 19 for the H1.
    pub actions: usize,
}

/// One PPO rollout: T steps × N environments, every field row-major `[T, N, …]`.
///
/// `log_probs`, `action_means` and `action_stds` are those of the behaviour policy that acted; `values`,
/// `final_values` and `last_values` come from the learner's critic ([`crate::PpoLearner::values`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RolloutBatch {
    /// T.
    pub steps: usize,
    /// N.
    pub envs: usize,
    /// `[T, N, observations]` actor observations o_t.
    pub observations: Vec<f32>,
    /// `[T, N, critic_observations]` critic observations.
    pub critic_observations: Vec<f32>,
    /// `[T, N, actions]` actions taken.
    pub actions: Vec<f32>,
    /// `[T, N]` log π_old(a_t | o_t).
    pub log_probs: Vec<f32>,
    /// `[T, N, actions]` behaviour policy mean.
    pub action_means: Vec<f32>,
    /// `[T, N, actions]` behaviour policy standard deviation.
    pub action_stds: Vec<f32>,
    /// `[T, N]` V(s_t).
    pub values: Vec<f32>,
    /// `[T, N]` r_t.
    pub rewards: Vec<f32>,
    /// `[T, N]` the step ended the episode in a terminal state.
    pub terminated: Vec<bool>,
    /// `[T, N]` the step ended the episode by a time limit (or end of data) without terminal state.
    pub truncated: Vec<bool>,
    /// `[T, N]` V(final observation) of truncated steps; any finite value elsewhere.
    pub final_values: Vec<f32>,
    /// `[N]` V(s_T) of the observation after the last step.
    pub last_values: Vec<f32>,
}

impl RolloutBatch {
    /// Samples in the batch, T·N.
    pub fn samples(&self) -> usize {
        self.steps * self.envs
    }

    /// Checks lengths against `dims` and that every number is finite.
    pub fn validate(&self, dims: &PpoDims) -> Result<(), LearnerError> {
        let samples = self.samples();
        if samples == 0 {
            return Err(LearnerError::Batch {
                field: "steps",
                reason: "batch holds no samples".into(),
            });
        }
        let floats: [(&'static str, &[f32], usize); 10] = [
            ("observations", &self.observations, samples * dims.observations),
            (
                "critic_observations",
                &self.critic_observations,
                samples * dims.critic_observations,
            ),
            ("actions", &self.actions, samples * dims.actions),
            ("log_probs", &self.log_probs, samples),
            ("action_means", &self.action_means, samples * dims.actions),
            ("action_stds", &self.action_stds, samples * dims.actions),
            ("values", &self.values, samples),
            ("rewards", &self.rewards, samples),
            ("final_values", &self.final_values, samples),
            ("last_values", &self.last_values, self.envs),
        ];
        for (field, values, expected) in floats {
            check_finite_field(field, values, expected)?;
        }
        if let Some(index) = self.action_stds.iter().position(|s| *s <= 0.0) {
            return Err(LearnerError::Batch {
                field: "action_stds",
                reason: format!("element {index} is not > 0"),
            });
        }
        for (field, flags) in [("terminated", &self.terminated), ("truncated", &self.truncated)] {
            check_length(field, flags.len(), samples)?;
        }
        Ok(())
    }
}

/// One DAgger batch: student observations and the oracle's mean actions at the same steps.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DistillationBatch {
    /// Samples (T·N).
    pub samples: usize,
    /// `[samples, observations]` student observations.
    pub observations: Vec<f32>,
    /// `[samples, actions]` oracle mean action on the teacher observation of the same step.
    pub oracle_actions: Vec<f32>,
}

impl DistillationBatch {
    /// Checks lengths against the student's widths and that every number is finite.
    pub fn validate(&self, observations: usize, actions: usize) -> Result<(), LearnerError> {
        if self.samples == 0 {
            return Err(LearnerError::Batch {
                field: "samples",
                reason: "batch holds no samples".into(),
            });
        }
        check_finite_field("observations", &self.observations, self.samples * observations)?;
        check_finite_field("oracle_actions", &self.oracle_actions, self.samples * actions)
    }
}

fn check_length(field: &'static str, found: usize, expected: usize) -> Result<(), LearnerError> {
    if found == expected {
        Ok(())
    } else {
        Err(LearnerError::Batch {
            field,
            reason: format!("has {found} elements, expected {expected}"),
        })
    }
}

fn check_finite_field(field: &'static str, values: &[f32], expected: usize) -> Result<(), LearnerError> {
    check_length(field, values.len(), expected)?;
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(LearnerError::Batch {
            field,
            reason: format!("element {index} is not finite"),
        }),
        None => Ok(()),
    }
}
