//! Validation of trajectory chunks: every shape, byte length, flag and value is checked before the
//! learner reads a chunk, and the error names the field at fault. And a chunk's digest, its name in logs.

use std::collections::HashSet;

use tonic::Status;

use crate::tensor::element_count;
use crate::v1::{EnvSpec, Tensor, TrajectoryChunk};

/// What a phase needs in each chunk.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TrajectoryRequirements {
    /// Observation layouts that must be present (names of `EnvSpec.observations`).
    pub observations: Vec<String>,
    /// PPO needs log-probabilities and the action distribution (means and standard deviations).
    pub policy_gradient: bool,
}

/// A malformed trajectory chunk.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TrajectoryError {
    #[error("{field}: must be positive, is 0")]
    Zero { field: &'static str },
    #[error("{field}: missing")]
    Missing { field: String },
    #[error("{field}.shape: expected {expected:?}, got {actual:?}")]
    Shape {
        field: String,
        expected: Vec<u32>,
        actual: Vec<u32>,
    },
    #[error("{field}: expected {expected} bytes, got {actual}")]
    ByteLength { field: String, expected: u64, actual: u64 },
    #[error("{field}[{position}]: non-finite value {value}")]
    NonFinite {
        field: String,
        position: String,
        value: f32,
    },
    #[error("{field}[{position}]: standard deviation must be positive, is {value}")]
    NonPositive {
        field: String,
        position: String,
        value: f32,
    },
    #[error("{field}[{index}]: flag must be 0 or 1, is {value}")]
    Flag {
        field: &'static str,
        index: usize,
        value: u8,
    },
    #[error("{field}: observation {name:?} is not in the environment spec")]
    UnknownObservation { field: &'static str, name: String },
    #[error("{field}: observation {name:?} appears twice")]
    DuplicateObservation { field: &'static str, name: String },
    #[error("{field}: observation {name:?} is required in this phase but missing")]
    MissingObservation { field: &'static str, name: String },
    #[error("episodes[{index}].env_index: {env_index} is outside the chunk's {envs} environments")]
    EpisodeEnv { index: usize, env_index: u32, envs: u32 },
    #[error("episodes[{index}].{field}: non-finite value {value}")]
    EpisodeNonFinite { index: usize, field: String, value: f32 },
    #[error("env_gauges[{name:?}]: non-finite value {value}")]
    GaugeNonFinite { name: String, value: f64 },
    #[error("env_gauges: {count} gauges, at most {MAX_ENV_GAUGES}")]
    TooManyGauges { count: usize },
}

/// Gauges a chunk may carry (a curve column each).
pub const MAX_ENV_GAUGES: usize = 32;

impl From<TrajectoryError> for Status {
    fn from(error: TrajectoryError) -> Self {
        Status::invalid_argument(format!("trajectory chunk: {error}"))
    }
}

/// Checks `chunk` against the environment spec and the phase's requirements.
/// A chunk's name in logs: 16 hex digits of the sha256 of its producer, epoch, sequence, policy version
/// and sampled actions. Two chunks with the same digest are the same rollout (the actions are sampled).
pub fn chunk_digest(chunk: &TrajectoryChunk) -> String {
    use sha2::{Digest, Sha256};
    let mut hash = Sha256::new();
    hash.update(chunk.actor_id.as_bytes());
    hash.update([0]);
    for value in [
        chunk.epoch,
        chunk.sequence,
        chunk.policy_version,
        u64::from(chunk.env_offset),
    ] {
        hash.update(value.to_le_bytes());
    }
    if let Some(actions) = &chunk.actions {
        hash.update(&actions.data);
    }
    hover_core::hex::encode(&hash.finalize()[..8])
}

pub fn validate_trajectory_chunk(
    chunk: &TrajectoryChunk,
    spec: &EnvSpec,
    requirements: &TrajectoryRequirements,
) -> Result<(), TrajectoryError> {
    if chunk.steps == 0 {
        return Err(TrajectoryError::Zero { field: "steps" });
    }
    if chunk.envs == 0 {
        return Err(TrajectoryError::Zero { field: "envs" });
    }
    let (steps, envs) = (chunk.steps, chunk.envs);
    validate_observations("observations", &chunk.observations, &[steps, envs], spec, requirements)?;
    validate_observations(
        "bootstrap_observations",
        &chunk.bootstrap_observations,
        &[envs],
        spec,
        requirements,
    )?;

    let actions = [steps, envs, spec.action_size];
    let per_step = [steps, envs];
    validate_tensor("actions", required(chunk.actions.as_ref(), "actions")?, &actions)?;
    validate_tensor("rewards", required(chunk.rewards.as_ref(), "rewards")?, &per_step)?;
    let optional = [
        ("log_probs", chunk.log_probs.as_ref(), &per_step[..]),
        ("action_means", chunk.action_means.as_ref(), &actions[..]),
        ("action_stds", chunk.action_stds.as_ref(), &actions[..]),
    ];
    for (field, tensor, shape) in optional {
        match tensor {
            Some(tensor) => validate_tensor(field, tensor, shape)?,
            None if requirements.policy_gradient => {
                return Err(TrajectoryError::Missing {
                    field: field.to_string(),
                })
            }
            None => {}
        }
    }
    if let Some(stds) = &chunk.action_stds {
        if let Some((index, value)) = stds.values().enumerate().find(|(_, value)| *value <= 0.0) {
            return Err(TrajectoryError::NonPositive {
                field: "action_stds".to_string(),
                position: position(index, &actions),
                value,
            });
        }
    }
    let flag_count = steps as u64 * envs as u64;
    validate_flags("terminated", &chunk.terminated, flag_count)?;
    validate_flags("truncated", &chunk.truncated, flag_count)?;
    let truncations = chunk.truncated.iter().filter(|flag| **flag == 1).count() as u32;
    let no_requirements = TrajectoryRequirements::default();
    validate_observations(
        "final_observations",
        &chunk.final_observations,
        &[truncations],
        spec,
        &no_requirements,
    )?;
    validate_gauges(chunk)?;
    validate_episodes(chunk)
}

fn required<'a>(tensor: Option<&'a Tensor>, field: &str) -> Result<&'a Tensor, TrajectoryError> {
    tensor.ok_or_else(|| TrajectoryError::Missing {
        field: field.to_string(),
    })
}

fn validate_observations(
    field: &'static str,
    observations: &[Tensor],
    leading_shape: &[u32],
    spec: &EnvSpec,
    requirements: &TrajectoryRequirements,
) -> Result<(), TrajectoryError> {
    let mut seen = HashSet::new();
    for tensor in observations {
        let layout = spec
            .observation(&tensor.name)
            .ok_or_else(|| TrajectoryError::UnknownObservation {
                field,
                name: tensor.name.clone(),
            })?;
        if !seen.insert(tensor.name.as_str()) {
            return Err(TrajectoryError::DuplicateObservation {
                field,
                name: tensor.name.clone(),
            });
        }
        let mut shape = leading_shape.to_vec();
        shape.push(layout.size);
        validate_tensor(&format!("{field}[{:?}]", tensor.name), tensor, &shape)?;
    }
    if let Some(name) = requirements
        .observations
        .iter()
        .find(|name| !seen.contains(name.as_str()))
    {
        return Err(TrajectoryError::MissingObservation {
            field,
            name: name.clone(),
        });
    }
    Ok(())
}

/// Checks shape, byte length and finiteness of one tensor.
pub fn validate_tensor(field: &str, tensor: &Tensor, expected_shape: &[u32]) -> Result<(), TrajectoryError> {
    if tensor.shape != expected_shape {
        return Err(TrajectoryError::Shape {
            field: field.to_string(),
            expected: expected_shape.to_vec(),
            actual: tensor.shape.clone(),
        });
    }
    // The shape equals the expected one, whose product the caller bounded by the chunk's dimensions.
    let expected_bytes = element_count(expected_shape).unwrap_or(u64::MAX).saturating_mul(4);
    if tensor.data.len() as u64 != expected_bytes {
        return Err(TrajectoryError::ByteLength {
            field: field.to_string(),
            expected: expected_bytes,
            actual: tensor.data.len() as u64,
        });
    }
    if let Some((index, value)) = tensor.values().enumerate().find(|(_, value)| !value.is_finite()) {
        return Err(TrajectoryError::NonFinite {
            field: field.to_string(),
            position: position(index, expected_shape),
            value,
        });
    }
    Ok(())
}

fn validate_flags(field: &'static str, flags: &[u8], expected: u64) -> Result<(), TrajectoryError> {
    if flags.len() as u64 != expected {
        return Err(TrajectoryError::ByteLength {
            field: field.to_string(),
            expected,
            actual: flags.len() as u64,
        });
    }
    match flags.iter().enumerate().find(|(_, value)| **value > 1) {
        Some((index, &value)) => Err(TrajectoryError::Flag { field, index, value }),
        None => Ok(()),
    }
}

fn validate_gauges(chunk: &TrajectoryChunk) -> Result<(), TrajectoryError> {
    if chunk.env_gauges.len() > MAX_ENV_GAUGES {
        return Err(TrajectoryError::TooManyGauges {
            count: chunk.env_gauges.len(),
        });
    }
    match chunk.env_gauges.iter().find(|(_, value)| !value.is_finite()) {
        Some((name, value)) => Err(TrajectoryError::GaugeNonFinite {
            name: name.clone(),
            value: *value,
        }),
        None => Ok(()),
    }
}

fn validate_episodes(chunk: &TrajectoryChunk) -> Result<(), TrajectoryError> {
    for (index, episode) in chunk.episodes.iter().enumerate() {
        if episode.env_index >= chunk.envs {
            return Err(TrajectoryError::EpisodeEnv {
                index,
                env_index: episode.env_index,
                envs: chunk.envs,
            });
        }
        if !episode.total_reward.is_finite() {
            let field = "total_reward".to_string();
            return Err(TrajectoryError::EpisodeNonFinite {
                index,
                field,
                value: episode.total_reward,
            });
        }
        if let Some((term, value)) = episode.reward_terms.iter().find(|(_, value)| !value.is_finite()) {
            let field = format!("reward_terms[{term:?}]");
            return Err(TrajectoryError::EpisodeNonFinite {
                index,
                field,
                value: *value,
            });
        }
    }
    Ok(())
}

/// Row-major multi-index of flat `index` in `shape`, e.g. `3, 1, 17`.
fn position(mut index: usize, shape: &[u32]) -> String {
    let mut coordinates = vec![0usize; shape.len()];
    for (coordinate, &dim) in coordinates.iter_mut().zip(shape).rev() {
        let dim = (dim as usize).max(1);
        *coordinate = index % dim;
        index /= dim;
    }
    coordinates.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::v1::Layout;

    fn spec() -> EnvSpec {
        let layout = |name: &str, size| Layout {
            name: name.to_string(),
            size,
            slices: vec![],
        };
        EnvSpec {
            observations: vec![layout("student", 3), layout("teacher", 2)],
            action_size: 2,
            ..Default::default()
        }
    }

    fn tensor(name: &str, shape: &[u32]) -> Tensor {
        Tensor::from_f32(name, shape, &vec![0.25; shape.iter().product::<u32>() as usize]).unwrap()
    }

    fn chunk() -> TrajectoryChunk {
        TrajectoryChunk {
            steps: 2,
            envs: 3,
            observations: vec![tensor("student", &[2, 3, 3])],
            bootstrap_observations: vec![tensor("student", &[3, 3])],
            actions: Some(tensor("actions", &[2, 3, 2])),
            rewards: Some(tensor("rewards", &[2, 3])),
            terminated: vec![0; 6].into(),
            truncated: vec![1; 6].into(),
            ..Default::default()
        }
    }

    fn student_only() -> TrajectoryRequirements {
        TrajectoryRequirements {
            observations: vec!["student".to_string()],
            policy_gradient: false,
        }
    }

    #[test]
    fn distillation_chunk_without_policy_gradient_terms_is_valid() {
        assert_eq!(validate_trajectory_chunk(&chunk(), &spec(), &student_only()), Ok(()));
    }

    #[test]
    fn policy_gradient_phase_requires_log_probs() {
        let requirements = TrajectoryRequirements {
            policy_gradient: true,
            ..student_only()
        };
        let error = validate_trajectory_chunk(&chunk(), &spec(), &requirements).unwrap_err();
        assert_eq!(
            error,
            TrajectoryError::Missing {
                field: "log_probs".to_string()
            }
        );
    }

    #[test]
    fn observation_problems_name_the_observation() {
        let mut unknown = chunk();
        unknown.observations.push(tensor("privileged", &[2, 3, 1]));
        assert_eq!(
            validate_trajectory_chunk(&unknown, &spec(), &student_only())
                .unwrap_err()
                .to_string(),
            "observations: observation \"privileged\" is not in the environment spec"
        );
        let mut duplicate = chunk();
        duplicate.observations.push(tensor("student", &[2, 3, 3]));
        assert!(matches!(
            validate_trajectory_chunk(&duplicate, &spec(), &student_only()),
            Err(TrajectoryError::DuplicateObservation { .. })
        ));
        let needs_teacher = TrajectoryRequirements {
            observations: vec!["teacher".to_string()],
            policy_gradient: false,
        };
        assert_eq!(
            validate_trajectory_chunk(&chunk(), &spec(), &needs_teacher)
                .unwrap_err()
                .to_string(),
            "observations: observation \"teacher\" is required in this phase but missing"
        );
        let mut infinite = chunk();
        infinite.bootstrap_observations[0] = Tensor::from_f32(
            "student",
            &[3, 3],
            &[0.0, 0.0, 0.0, 0.0, f32::INFINITY, 0.0, 0.0, 0.0, 0.0],
        )
        .unwrap();
        assert_eq!(
            validate_trajectory_chunk(&infinite, &spec(), &student_only())
                .unwrap_err()
                .to_string(),
            "bootstrap_observations[\"student\"][1, 1]: non-finite value inf"
        );
    }

    #[test]
    fn empty_dimensions_and_short_flags_are_refused() {
        let mut no_steps = chunk();
        no_steps.steps = 0;
        assert_eq!(
            validate_trajectory_chunk(&no_steps, &spec(), &student_only()),
            Err(TrajectoryError::Zero { field: "steps" })
        );
        let mut short_flags = chunk();
        short_flags.truncated = vec![0; 5].into();
        assert_eq!(
            validate_trajectory_chunk(&short_flags, &spec(), &student_only())
                .unwrap_err()
                .to_string(),
            "truncated: expected 6 bytes, got 5"
        );
    }

    #[test]
    fn non_finite_or_too_many_gauges_are_refused_by_name() {
        let mut gauges = chunk();
        gauges.env_gauges.insert("Curriculum/penalty_scale".into(), 0.5);
        assert_eq!(validate_trajectory_chunk(&gauges, &spec(), &student_only()), Ok(()));
        gauges.env_gauges.insert("Env/non_finite_resets".into(), f64::NAN);
        assert_eq!(
            validate_trajectory_chunk(&gauges, &spec(), &student_only())
                .unwrap_err()
                .to_string(),
            "env_gauges[\"Env/non_finite_resets\"]: non-finite value NaN"
        );
        let mut many = chunk();
        many.env_gauges = (0..=MAX_ENV_GAUGES).map(|i| (format!("g{i}"), 0.0)).collect();
        assert_eq!(
            validate_trajectory_chunk(&many, &spec(), &student_only()),
            Err(TrajectoryError::TooManyGauges {
                count: MAX_ENV_GAUGES + 1
            })
        );
    }

    #[test]
    fn position_is_row_major() {
        assert_eq!(position(0, &[2, 3, 4]), "0, 0, 0");
        assert_eq!(position(4 * 3 + 5, &[2, 3, 4]), "1, 1, 1");
        assert_eq!(position(23, &[2, 3, 4]), "1, 2, 3");
    }
}
