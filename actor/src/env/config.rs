//! The environment's configuration: the simulation, rewards, terminations, masks, randomisation.

use hover_core::command::MaskConfig;
use hover_core::randomization::RandomizationConfig;
use hover_core::reward::RewardConfig;
use hover_core::termination::TerminationConfig;
use serde::{Deserialize, Serialize};

use crate::sim::SimConfig;

/// Which observations the environment writes each step; a phase asks only for those it needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationSet {
    pub teacher: bool,
    pub critic: bool,
    pub student: bool,
}

impl Default for ObservationSet {
    fn default() -> Self {
        ObservationSet {
            teacher: true,
            critic: true,
            student: true,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    pub num_envs: usize,
    pub seed: u64,
    /// Joint target = default pose + `action_scale` · action (HOVER: 0.25).
    pub action_scale: f64,
    /// Actions are clipped to ±`action_clip` before use, as rsl_rl and the official code do.
    pub action_clip: f64,
    /// Episodes start at a random time of a random clip (reference state initialisation); otherwise at
    /// the clip's start.
    pub random_start: bool,
    pub observations: ObservationSet,
    /// The tracking-distance termination looks only at the keypoints the episode's mask commands (the
    /// student's view); otherwise at all of them (the oracle's).
    pub track_masked_keypoints_only: bool,
    pub sim: SimConfig,
    pub rewards: RewardConfig,
    pub termination: TerminationConfig,
    pub masks: MaskConfig,
    pub randomization: RandomizationConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            num_envs: 16,
            seed: 0,
            action_scale: 0.25,
            action_clip: 100.0,
            random_start: true,
            observations: ObservationSet::default(),
            track_masked_keypoints_only: false,
            sim: SimConfig::default(),
            rewards: RewardConfig::default(),
            termination: TerminationConfig::default(),
            masks: MaskConfig::default(),
            randomization: RandomizationConfig::default(),
        }
    }
}
