//! Episode ends: terminations (failure, or the reference motion running out) and the time-limit
//! truncation, which the learner bootstraps through rather than treating as terminal.

use serde::{Deserialize, Serialize};

use crate::command::CommandMask;
use crate::math::{DQuat, DVec3};
use crate::obs::projected_gravity;
use crate::robot::RobotModel;
use crate::validation::{check_finite, check_len, check_non_negative, check_positive, ValidationError};

/// What the end of the reference motion is to the learner.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionEnd {
    /// A terminal state: no value beyond it (the official HOVER code).
    #[default]
    Terminal,
    /// A truncation, bootstrapped with the critic's value like the time limit (OmniH2O). The critic does
    /// not see how much of the clip is left, so with random starts a terminal clip end gives identical
    /// states value targets that differ several-fold.
    Truncation,
}

/// How far tracked keypoints may drift from the reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistanceRule {
    /// Any tracked keypoint farther than the threshold (the official code in training).
    AnyKeypoint,
    /// The mean distance of the tracked keypoints (masked-off ones counting as 0) above the threshold
    /// (the official code in evaluation).
    MeanKeypoint,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerminationConfig {
    /// Terminate when |projected gravity x| exceeds this.
    pub gravity_x_threshold: f64,
    pub gravity_y_threshold: f64,
    /// A body other than a foot touching with a force norm above this (N) terminates.
    pub contact_force_threshold: f64,
    /// Metres.
    pub max_keypoint_distance: f64,
    pub distance_rule: DistanceRule,
    /// Episode time limit (s); reaching it truncates.
    pub episode_length_s: f64,
    /// Whether the reference running out terminates or truncates; either way the episode ends.
    pub motion_end: MotionEnd,
}

impl Default for TerminationConfig {
    fn default() -> Self {
        TerminationConfig {
            gravity_x_threshold: 0.7,
            gravity_y_threshold: 0.7,
            contact_force_threshold: 1.0,
            max_keypoint_distance: 0.5,
            distance_rule: DistanceRule::AnyKeypoint,
            episode_length_s: 20.0,
            motion_end: MotionEnd::Terminal,
        }
    }
}

impl TerminationConfig {
    pub fn validate(&self) -> Result<(), ValidationError> {
        check_non_negative("termination.gravity_x_threshold", self.gravity_x_threshold)?;
        check_non_negative("termination.gravity_y_threshold", self.gravity_y_threshold)?;
        check_non_negative("termination.contact_force_threshold", self.contact_force_threshold)?;
        check_positive("termination.max_keypoint_distance", self.max_keypoint_distance)?;
        check_positive("termination.episode_length_s", self.episode_length_s)
    }
}

/// The state the checks read.
#[derive(Clone, Copy, Debug)]
pub struct TerminationInput<'a> {
    pub root_rotation: DQuat,
    /// World-frame net contact force on every body, in `RobotModel::bodies` order.
    pub body_contact_forces: &'a [DVec3],
    pub robot_keypoints: &'a [DVec3],
    pub reference_keypoints: &'a [DVec3],
    /// Keypoints whose distance counts: the command mask's kinematic bits, or all for the oracle.
    pub tracked: &'a CommandMask,
    /// Time since the episode started (s).
    pub episode_time_s: f64,
    /// The reference motion has no frame left at this time.
    pub motion_ended: bool,
    /// The tracking-distance rule applies (it rests for a while after a push).
    pub check_distance: bool,
}

/// Which conditions hold at this step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EpisodeEnd {
    pub tilt: bool,
    pub undesired_contact: bool,
    pub motion_ended: bool,
    pub too_far: bool,
    /// The time limit: a truncation, not a termination.
    pub timeout: bool,
    /// The motion's end truncates instead of terminating ([`MotionEnd::Truncation`]).
    #[serde(default)]
    pub motion_end_truncates: bool,
}

impl EpisodeEnd {
    /// A failure, or the end of the motion where that is terminal.
    pub fn terminated(&self) -> bool {
        self.failed() || (self.motion_ended && !self.motion_end_truncates)
    }

    /// A failure (the termination penalty applies): terminated for any reason but the motion's end.
    pub fn failed(&self) -> bool {
        self.tilt || self.undesired_contact || self.too_far
    }

    /// Ended without terminating: at the time limit, or at a motion end that truncates.
    pub fn truncated(&self) -> bool {
        self.done() && !self.terminated()
    }

    pub fn done(&self) -> bool {
        self.failed() || self.motion_ended || self.timeout
    }
}

/// Termination checks resolved against a robot model.
#[derive(Clone, Debug)]
pub struct TerminationCheck {
    config: TerminationConfig,
    is_foot: Vec<bool>,
    num_keypoints: usize,
}

impl TerminationCheck {
    pub fn new(config: &TerminationConfig, model: &RobotModel) -> Result<TerminationCheck, ValidationError> {
        config.validate()?;
        let mut is_foot = vec![false; model.bodies.len()];
        for &f in &model.feet {
            is_foot[f] = true;
        }
        Ok(TerminationCheck {
            config: config.clone(),
            is_foot,
            num_keypoints: model.num_keypoints(),
        })
    }

    pub fn config(&self) -> &TerminationConfig {
        &self.config
    }

    pub fn check(&self, input: &TerminationInput) -> Result<EpisodeEnd, ValidationError> {
        let c = &self.config;
        check_len(
            "body_contact_forces",
            self.is_foot.len(),
            input.body_contact_forces.len(),
        )?;
        check_len("robot_keypoints", self.num_keypoints, input.robot_keypoints.len())?;
        check_len(
            "reference_keypoints",
            self.num_keypoints,
            input.reference_keypoints.len(),
        )?;
        if input.tracked.len() < self.num_keypoints {
            return Err(ValidationError::Length {
                field: "tracked".into(),
                expected: self.num_keypoints,
                actual: input.tracked.len(),
            });
        }
        if !input.root_rotation.is_finite() {
            return Err(ValidationError::invalid("root_rotation", "is not finite"));
        }
        for (field, points) in [
            ("body_contact_forces", input.body_contact_forces),
            ("robot_keypoints", input.robot_keypoints),
            ("reference_keypoints", input.reference_keypoints),
        ] {
            // A fold without an early exit vectorises; the point is looked for only on failure.
            if points.iter().fold(true, |finite, p| finite & p.is_finite()) {
                continue;
            }
            if let Some(i) = points.iter().position(|p| !p.is_finite()) {
                return Err(ValidationError::invalid(format!("{field}[{i}]"), "is not finite"));
            }
        }
        check_finite("episode_time_s", input.episode_time_s)?;
        let g = projected_gravity(input.root_rotation);
        let tilt = g.x.abs() > c.gravity_x_threshold || g.y.abs() > c.gravity_y_threshold;
        let undesired_contact = input
            .body_contact_forces
            .iter()
            .zip(&self.is_foot)
            .any(|(f, &foot)| !foot && f.length() > c.contact_force_threshold);
        let distances = input
            .robot_keypoints
            .iter()
            .zip(input.reference_keypoints)
            .enumerate()
            .map(|(i, (r, p))| if input.tracked.get(i) { r.distance(*p) } else { 0.0 });
        let too_far = input.check_distance
            && match c.distance_rule {
                DistanceRule::AnyKeypoint => distances.fold(0.0f64, f64::max) > c.max_keypoint_distance,
                DistanceRule::MeanKeypoint => {
                    distances.sum::<f64>() / self.num_keypoints.max(1) as f64 > c.max_keypoint_distance
                }
            };
        Ok(EpisodeEnd {
            tilt,
            undesired_contact,
            motion_ended: input.motion_ended,
            too_far,
            timeout: input.episode_time_s >= c.episode_length_s,
            motion_end_truncates: c.motion_end == MotionEnd::Truncation,
        })
    }
}

#[cfg(test)]
mod tests;
