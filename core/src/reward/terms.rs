//! The reward terms of the paper's Table II ("Reward designs for the oracle policy"), by group.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardGroup {
    Penalty,
    Regularization,
    Task,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardTerm {
    // Penalty.
    TorqueLimits,
    DofPositionLimits,
    DofVelocityLimits,
    Termination,
    // Regularisation.
    DofAcceleration,
    DofVelocity,
    LowerActionRate,
    UpperActionRate,
    Torque,
    FeetOrientation,
    FeetAirTime,
    FeetContactForce,
    Stumble,
    Slippage,
    InTheAir,
    MaxFeetHeight,
    /// Root tilt (official code's `penalize_orientation`; not in the paper's table).
    Orientation,
    // Task.
    TrackDofPosition,
    TrackDofVelocity,
    TrackBodyPosition,
    TrackVrKeypoints,
    TrackBodyRotation,
    TrackBodyVelocity,
    TrackBodyAngularVelocity,
    TrackRootVelocity,
    TrackRootRotation,
}

/// Number of reward terms.
pub const NUM_REWARD_TERMS: usize = RewardTerm::ALL.len();

impl RewardTerm {
    pub const ALL: [RewardTerm; 26] = [
        RewardTerm::TorqueLimits,
        RewardTerm::DofPositionLimits,
        RewardTerm::DofVelocityLimits,
        RewardTerm::Termination,
        RewardTerm::DofAcceleration,
        RewardTerm::DofVelocity,
        RewardTerm::LowerActionRate,
        RewardTerm::UpperActionRate,
        RewardTerm::Torque,
        RewardTerm::FeetOrientation,
        RewardTerm::FeetAirTime,
        RewardTerm::FeetContactForce,
        RewardTerm::Stumble,
        RewardTerm::Slippage,
        RewardTerm::InTheAir,
        RewardTerm::MaxFeetHeight,
        RewardTerm::Orientation,
        RewardTerm::TrackDofPosition,
        RewardTerm::TrackDofVelocity,
        RewardTerm::TrackBodyPosition,
        RewardTerm::TrackVrKeypoints,
        RewardTerm::TrackBodyRotation,
        RewardTerm::TrackBodyVelocity,
        RewardTerm::TrackBodyAngularVelocity,
        RewardTerm::TrackRootVelocity,
        RewardTerm::TrackRootRotation,
    ];

    /// Position in [`RewardTerm::ALL`] and in a [`super::RewardBreakdown`].
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            RewardTerm::TorqueLimits => "torque_limits",
            RewardTerm::DofPositionLimits => "dof_position_limits",
            RewardTerm::DofVelocityLimits => "dof_velocity_limits",
            RewardTerm::Termination => "termination",
            RewardTerm::DofAcceleration => "dof_acceleration",
            RewardTerm::DofVelocity => "dof_velocity",
            RewardTerm::LowerActionRate => "lower_action_rate",
            RewardTerm::UpperActionRate => "upper_action_rate",
            RewardTerm::Torque => "torque",
            RewardTerm::FeetOrientation => "feet_orientation",
            RewardTerm::FeetAirTime => "feet_air_time",
            RewardTerm::FeetContactForce => "feet_contact_force",
            RewardTerm::Stumble => "stumble",
            RewardTerm::Slippage => "slippage",
            RewardTerm::InTheAir => "in_the_air",
            RewardTerm::MaxFeetHeight => "max_feet_height",
            RewardTerm::Orientation => "orientation",
            RewardTerm::TrackDofPosition => "track_dof_position",
            RewardTerm::TrackDofVelocity => "track_dof_velocity",
            RewardTerm::TrackBodyPosition => "track_body_position",
            RewardTerm::TrackVrKeypoints => "track_vr_keypoints",
            RewardTerm::TrackBodyRotation => "track_body_rotation",
            RewardTerm::TrackBodyVelocity => "track_body_velocity",
            RewardTerm::TrackBodyAngularVelocity => "track_body_angular_velocity",
            RewardTerm::TrackRootVelocity => "track_root_velocity",
            RewardTerm::TrackRootRotation => "track_root_rotation",
        }
    }

    pub fn group(self) -> RewardGroup {
        use RewardTerm::*;
        match self {
            TorqueLimits | DofPositionLimits | DofVelocityLimits | Termination => RewardGroup::Penalty,
            TrackDofPosition
            | TrackDofVelocity
            | TrackBodyPosition
            | TrackVrKeypoints
            | TrackBodyRotation
            | TrackBodyVelocity
            | TrackBodyAngularVelocity
            | TrackRootVelocity
            | TrackRootRotation => RewardGroup::Task,
            _ => RewardGroup::Regularization,
        }
    }
}
