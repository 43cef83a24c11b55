//! Reward weights, sigmas and limits. Weights default to the paper's Table II; sigmas and limits, which
//! the paper does not give, to the official HOVER code.

use serde::{Deserialize, Serialize};

use crate::validation::{check_finite, check_non_negative, check_positive, ValidationError};

use super::curriculum::PenaltyCurriculumConfig;
use super::terms::RewardTerm;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    pub weights: RewardWeights,
    pub sigmas: RewardSigmas,
    pub limits: RewardLimits,
    /// Keypoints of the VR three-point term (head and hands).
    pub vr_keypoints: Vec<String>,
    /// Multiply each weighted term by the policy step (legged_gym's convention). The official HOVER
    /// Isaac Lab code sums unscaled terms, so this is off by default.
    pub scale_by_dt: bool,
    /// Joints of the upper body whose action rate counts in the lower-body group instead. None by
    /// default: the groups follow the model's halves (the torso is upper body there, as in the command's
    /// masks); the official code puts `torso_joint` in the lower group.
    pub lower_action_rate_joints: Vec<String>,
    pub penalty_curriculum: PenaltyCurriculumConfig,
}

/// Weights of the paper's Table II. Where the official code differs the paper wins, and the code's value
/// is noted. The paper's "body position" (80) is split as in the code into the extended-body term (30)
/// and the VR three-point term (50).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardWeights {
    pub torque_limits: f64,
    pub dof_position_limits: f64,
    pub dof_velocity_limits: f64,
    pub termination: f64,
    pub dof_acceleration: f64,
    pub dof_velocity: f64,
    pub lower_action_rate: f64,
    pub upper_action_rate: f64,
    pub torque: f64,
    pub feet_orientation: f64,
    pub feet_air_time: f64,
    pub feet_contact_force: f64,
    /// Code: −1000.
    pub stumble: f64,
    /// Code: −37.5.
    pub slippage: f64,
    pub in_the_air: f64,
    /// Code: −2500.
    pub max_feet_height: f64,
    /// Not in the paper's table; the code uses −200.
    pub orientation: f64,
    pub track_dof_position: f64,
    pub track_dof_velocity: f64,
    pub track_body_position: f64,
    pub track_vr_keypoints: f64,
    /// Not weighted in the official code's scales.
    pub track_body_rotation: f64,
    pub track_body_velocity: f64,
    pub track_body_angular_velocity: f64,
    /// Not in the official code; defined here as `exp(−‖Δv_root‖² / σ)`.
    pub track_root_velocity: f64,
    /// Not in the official code; defined here as `exp(−angle(root, reference root)² / σ)`.
    pub track_root_rotation: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            torque_limits: -2.0,
            dof_position_limits: -125.0,
            dof_velocity_limits: -50.0,
            termination: -250.0,
            dof_acceleration: -1.1e-5,
            dof_velocity: -4e-3,
            lower_action_rate: -3.0,
            upper_action_rate: -0.625,
            torque: -1e-4,
            feet_orientation: -62.5,
            feet_air_time: 1000.0,
            feet_contact_force: -0.75,
            stumble: -1250.0,
            slippage: -75.0,
            in_the_air: -200.0,
            max_feet_height: -3000.0,
            orientation: 0.0,
            track_dof_position: 32.0,
            track_dof_velocity: 16.0,
            track_body_position: 30.0,
            track_vr_keypoints: 50.0,
            track_body_rotation: 20.0,
            track_body_velocity: 8.0,
            track_body_angular_velocity: 8.0,
            track_root_velocity: 100.0,
            track_root_rotation: 20.0,
        }
    }
}

impl RewardWeights {
    pub fn get(&self, term: RewardTerm) -> f64 {
        use RewardTerm::*;
        match term {
            TorqueLimits => self.torque_limits,
            DofPositionLimits => self.dof_position_limits,
            DofVelocityLimits => self.dof_velocity_limits,
            Termination => self.termination,
            DofAcceleration => self.dof_acceleration,
            DofVelocity => self.dof_velocity,
            LowerActionRate => self.lower_action_rate,
            UpperActionRate => self.upper_action_rate,
            Torque => self.torque,
            FeetOrientation => self.feet_orientation,
            FeetAirTime => self.feet_air_time,
            FeetContactForce => self.feet_contact_force,
            Stumble => self.stumble,
            Slippage => self.slippage,
            InTheAir => self.in_the_air,
            MaxFeetHeight => self.max_feet_height,
            Orientation => self.orientation,
            TrackDofPosition => self.track_dof_position,
            TrackDofVelocity => self.track_dof_velocity,
            TrackBodyPosition => self.track_body_position,
            TrackVrKeypoints => self.track_vr_keypoints,
            TrackBodyRotation => self.track_body_rotation,
            TrackBodyVelocity => self.track_body_velocity,
            TrackBodyAngularVelocity => self.track_body_angular_velocity,
            TrackRootVelocity => self.track_root_velocity,
            TrackRootRotation => self.track_root_rotation,
        }
    }
}

/// Sigmas of the exponential task terms `exp(−error / σ)`, where error is a mean of squares.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardSigmas {
    pub dof_position: f64,
    pub dof_velocity: f64,
    pub body_position_lower: f64,
    pub body_position_upper: f64,
    pub vr_keypoints: f64,
    pub body_rotation: f64,
    pub body_velocity: f64,
    pub body_angular_velocity: f64,
    pub root_velocity: f64,
    pub root_rotation: f64,
    /// Weights of the lower and upper halves within the body-position term.
    pub body_position_lower_weight: f64,
    pub body_position_upper_weight: f64,
}

impl Default for RewardSigmas {
    fn default() -> Self {
        RewardSigmas {
            dof_position: 0.5,
            dof_velocity: 1.0,
            body_position_lower: 0.5,
            body_position_upper: 0.03,
            vr_keypoints: 0.03,
            body_rotation: 0.1,
            body_velocity: 10.0,
            body_angular_velocity: 10.0,
            root_velocity: 1.0,
            root_rotation: 0.1,
            body_position_lower_weight: 0.5,
            body_position_upper_weight: 1.0,
        }
    }
}

/// Thresholds of the penalty and regularisation terms (official code values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardLimits {
    /// Torques above this fraction of the effort limit are penalised.
    pub torque_limit_scale: f64,
    /// Joint speeds above this fraction of the velocity limit are penalised (each joint's excess clipped
    /// to 1 rad/s).
    pub velocity_limit_scale: f64,
    /// Fraction of the joint range, about its centre, outside which positions are penalised.
    pub position_limit_scale: f64,
    /// Foot contact force norm above which the contact-force term grows (N).
    pub max_contact_force: f64,
    /// A foot touches the ground when its contact force norm exceeds this (N).
    pub contact_threshold: f64,
    /// Air time rewarded above this at touchdown (s).
    pub target_air_time: f64,
    /// Feet lifted less than this during a step are penalised at touchdown (m).
    pub target_feet_height: f64,
    /// The air-time term counts only while the reference root moves faster than this horizontally (m/s).
    pub air_time_min_reference_speed: f64,
    /// A foot stumbles when its horizontal contact force exceeds this multiple of the vertical.
    pub stumble_ratio: f64,
}

impl Default for RewardLimits {
    fn default() -> Self {
        RewardLimits {
            torque_limit_scale: 0.85,
            velocity_limit_scale: 0.85,
            position_limit_scale: 1.0,
            max_contact_force: 500.0,
            contact_threshold: 1.0,
            target_air_time: 0.25,
            target_feet_height: 0.25,
            air_time_min_reference_speed: 0.1,
            stumble_ratio: 5.0,
        }
    }
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            weights: RewardWeights::default(),
            sigmas: RewardSigmas::default(),
            limits: RewardLimits::default(),
            vr_keypoints: ["left_hand_keypoint", "right_hand_keypoint", "head_keypoint"]
                .map(String::from)
                .to_vec(),
            scale_by_dt: false,
            lower_action_rate_joints: Vec::new(),
            penalty_curriculum: PenaltyCurriculumConfig::default(),
        }
    }
}

impl RewardConfig {
    pub fn validate(&self) -> Result<(), ValidationError> {
        for term in RewardTerm::ALL {
            check_finite(&format!("reward.weights.{}", term.name()), self.weights.get(term))?;
        }
        let s = &self.sigmas;
        for (name, v) in [
            ("dof_position", s.dof_position),
            ("dof_velocity", s.dof_velocity),
            ("body_position_lower", s.body_position_lower),
            ("body_position_upper", s.body_position_upper),
            ("vr_keypoints", s.vr_keypoints),
            ("body_rotation", s.body_rotation),
            ("body_velocity", s.body_velocity),
            ("body_angular_velocity", s.body_angular_velocity),
            ("root_velocity", s.root_velocity),
            ("root_rotation", s.root_rotation),
        ] {
            check_positive(&format!("reward.sigmas.{name}"), v)?;
        }
        check_finite("reward.sigmas.body_position_lower_weight", s.body_position_lower_weight)?;
        check_finite("reward.sigmas.body_position_upper_weight", s.body_position_upper_weight)?;
        let l = &self.limits;
        for (name, v) in [
            ("torque_limit_scale", l.torque_limit_scale),
            ("velocity_limit_scale", l.velocity_limit_scale),
            ("position_limit_scale", l.position_limit_scale),
            ("max_contact_force", l.max_contact_force),
            ("contact_threshold", l.contact_threshold),
            ("target_air_time", l.target_air_time),
            ("target_feet_height", l.target_feet_height),
            ("air_time_min_reference_speed", l.air_time_min_reference_speed),
            ("stumble_ratio", l.stumble_ratio),
        ] {
            check_non_negative(&format!("reward.limits.{name}"), v)?;
        }
        self.penalty_curriculum.validate()
    }
}
