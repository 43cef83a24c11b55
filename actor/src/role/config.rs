//! The part of the run configuration an actor reads: the environment, the motions and the rollout length.
//! The coordinator sends the whole run config (TOML); fields meant for other roles are ignored here.

use hover_core::motion::MotionSource;
use hover_core::schedule::Schedule;
use serde::{Deserialize, Serialize};

use super::ActorError;
use crate::env::{EnvConfig, ObservationSet};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct RolloutConfig {
    pub motions: MotionSource,
    pub schedule: Schedule,
    pub env: EnvConfig,
}

impl RolloutConfig {
    pub fn from_toml(text: &str) -> Result<RolloutConfig, ActorError> {
        toml::from_str(text).map_err(|e| ActorError::Config(e.to_string()))
    }
}

/// The observation set that writes exactly the named layouts (`teacher`, `critic`, `student`).
pub fn phase_observations(names: &[String]) -> Result<ObservationSet, ActorError> {
    let mut set = ObservationSet {
        teacher: false,
        critic: false,
        student: false,
        reference_action: false,
    };
    for name in names {
        match name.as_str() {
            "teacher" => set.teacher = true,
            "critic" => set.critic = true,
            "student" => set.student = true,
            "reference_action" => set.reference_action = true,
            other => {
                return Err(ActorError::Protocol(format!(
                    "phase requires unknown observation {other:?}"
                )))
            }
        }
    }
    Ok(set)
}
