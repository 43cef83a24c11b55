//! What the PPO phase's policy observes, so that the same loop trains the oracle (the teacher
//! observation with the whole reference) and the paper's RL baselines from scratch: a specialist (the
//! student observation under one mode's fixed mask, `env.masks.sampler = { kind = "fixed", mode = … }`)
//! and multi-mode RL (the student observation under the distillation's random masks).

use hover_actor::env::{EnvConfig, ObservationSet, StepBuffers, VecEnv};
use serde::{Deserialize, Serialize};

/// The policy input of the PPO phase.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolicyObservation {
    /// The oracle: teacher observation (913 for the H1).
    #[default]
    Teacher,
    /// A baseline: student observation (1782), proprioception and the masked command.
    Student,
}

/// The `[oracle]` table of a run configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OracleConfig {
    pub observation: PolicyObservation,
}

impl PolicyObservation {
    /// The environment of the PPO phase: the critic always, and the policy's observation. A student
    /// terminates on the distance of its commanded keypoints only, as in distillation.
    pub fn configure(self, env: &mut EnvConfig) {
        env.observations = ObservationSet {
            teacher: self == PolicyObservation::Teacher,
            critic: true,
            student: self == PolicyObservation::Student,
            reference_action: false,
        };
        if self == PolicyObservation::Student {
            env.track_masked_keypoints_only = true;
            *env = env.clone().for_student_policy();
        }
    }

    /// The policy's observation width in `env`.
    pub fn width(self, env: &VecEnv) -> usize {
        match self {
            PolicyObservation::Teacher => env.teacher_layout().teacher.len(),
            PolicyObservation::Student => env.student_layout().student.len(),
        }
    }

    /// The policy's observations in `buffers`.
    pub fn of(self, buffers: &StepBuffers) -> &[f32] {
        match self {
            PolicyObservation::Teacher => &buffers.teacher,
            PolicyObservation::Student => &buffers.student,
        }
    }
}
