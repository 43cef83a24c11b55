//! Evaluation of every reward term from explicit inputs, and their weighted sum.

use serde::{Deserialize, Serialize};

use crate::math::{DQuat, DVec3};
use crate::obs::{all_finite, projected_gravity, KeypointView};
use crate::robot::RobotModel;
use crate::state::{MotionFrame, RobotState};
use crate::validation::{check_all_finite, check_len, check_positive, ValidationError};

use super::config::RewardConfig;
use super::feet::{FootEvent, FootState};
use super::terms::{RewardGroup, RewardTerm, NUM_REWARD_TERMS};

/// Everything one policy step's reward depends on.
#[derive(Clone, Copy, Debug)]
pub struct RewardInput<'a> {
    pub robot: &'a RobotState,
    /// Joint velocities at the previous policy step (for the acceleration term).
    pub previous_qd: &'a [f64],
    pub robot_keypoints: KeypointView<'a>,
    pub reference: &'a MotionFrame,
    /// Torques applied over the step (N·m), in joint order.
    pub torques: &'a [f64],
    pub action: &'a [f32],
    pub previous_action: &'a [f32],
    /// Per foot, in `RobotModel::feet` order.
    pub feet: &'a [FootState],
    /// From [`super::FeetTracker::update`] for this step.
    pub foot_events: &'a [FootEvent],
    /// The episode failed at this step ([`crate::termination::EpisodeEnd::failed`]): as in the official
    /// code, neither the time limit nor the reference motion's end is penalised.
    pub terminated: bool,
    /// Policy step (s).
    pub dt: f64,
}

/// Every term's raw value and its contribution to the reward, and the total.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardBreakdown {
    /// The unweighted term, by [`RewardTerm::index`].
    pub raw: [f64; NUM_REWARD_TERMS],
    /// `weight · raw · (penalty scale for penalty and regularisation terms) · (dt if scaled by dt)`.
    pub weighted: [f64; NUM_REWARD_TERMS],
    pub total: f64,
}

impl RewardBreakdown {
    pub fn raw(&self, term: RewardTerm) -> f64 {
        self.raw[term.index()]
    }

    pub fn weighted(&self, term: RewardTerm) -> f64 {
        self.weighted[term.index()]
    }

    /// (name, weighted value) pairs, for logging.
    pub fn named(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        RewardTerm::ALL.iter().map(|t| (t.name(), self.weighted[t.index()]))
    }
}

/// A reward configuration resolved against a robot model.
#[derive(Clone, Debug)]
pub struct RewardFunction {
    config: RewardConfig,
    torque_limits: Vec<f64>,
    velocity_limits: Vec<f64>,
    position_limits: Vec<(f64, f64)>,
    /// Joints whose action rate counts in the lower-body group.
    lower_action_rate: Vec<bool>,
    lower_keypoints: Vec<bool>,
    /// Whether each keypoint is one of the VR keypoints (head and hands).
    vr_keypoints: Vec<bool>,
    num_feet: usize,
    /// Each term's weight, by [`RewardTerm::index`], and whether the penalty scale applies to it.
    weights: [f64; NUM_REWARD_TERMS],
    penalty_scaled: [bool; NUM_REWARD_TERMS],
}

impl RewardFunction {
    pub fn new(config: &RewardConfig, model: &RobotModel) -> Result<RewardFunction, ValidationError> {
        config.validate()?;
        let l = &config.limits;
        let mut vr_keypoints = vec![false; model.num_keypoints()];
        for (i, name) in config.vr_keypoints.iter().enumerate() {
            let keypoint = model.keypoint_index(name).ok_or_else(|| {
                ValidationError::invalid(format!("reward.vr_keypoints[{i}]"), format!("no keypoint '{name}'"))
            })?;
            vr_keypoints[keypoint] = true;
        }
        let mut lower_action_rate: Vec<bool> = model.joints.iter().map(|j| j.lower_body).collect();
        for (i, name) in config.lower_action_rate_joints.iter().enumerate() {
            let joint = model.joint_index(name).ok_or_else(|| {
                ValidationError::invalid(
                    format!("reward.lower_action_rate_joints[{i}]"),
                    format!("no joint '{name}'"),
                )
            })?;
            lower_action_rate[joint] = true;
        }
        Ok(RewardFunction {
            lower_action_rate,
            config: config.clone(),
            torque_limits: model.joints.iter().map(|j| j.effort * l.torque_limit_scale).collect(),
            velocity_limits: model
                .joints
                .iter()
                .map(|j| j.velocity * l.velocity_limit_scale)
                .collect(),
            position_limits: model
                .joints
                .iter()
                .map(|j| {
                    let centre = 0.5 * (j.lower + j.upper);
                    let half = 0.5 * (j.upper - j.lower) * l.position_limit_scale;
                    (centre - half, centre + half)
                })
                .collect(),
            lower_keypoints: model.keypoints.iter().map(|k| k.lower_body).collect(),
            vr_keypoints,
            num_feet: model.feet.len(),
            weights: RewardTerm::ALL.map(|t| config.weights.get(t)),
            penalty_scaled: RewardTerm::ALL.map(|t| t.group() != RewardGroup::Task),
        })
    }

    pub fn config(&self) -> &RewardConfig {
        &self.config
    }

    /// Evaluates every term and the weighted sum with the given penalty scale (see
    /// [`super::PenaltyCurriculum`]; 1 for none).
    pub fn compute(&self, input: &RewardInput, penalty_scale: f64) -> Result<RewardBreakdown, ValidationError> {
        self.check(input)?;
        let raw = self.raw_terms(input);
        let mut weighted = [0.0; NUM_REWARD_TERMS];
        let dt_factor = if self.config.scale_by_dt { input.dt } else { 1.0 };
        for (i, w) in weighted.iter_mut().enumerate() {
            let group_scale = if self.penalty_scaled[i] { penalty_scale } else { 1.0 };
            *w = self.weights[i] * raw[i] * group_scale * dt_factor;
        }
        if let Some(term) = RewardTerm::ALL.into_iter().find(|t| !weighted[t.index()].is_finite()) {
            return Err(ValidationError::invalid(
                format!("reward term {}", term.name()),
                format!("{} is not finite (non-finite input)", raw[term.index()]),
            ));
        }
        Ok(RewardBreakdown {
            raw,
            weighted,
            total: weighted.iter().sum(),
        })
    }

    fn check(&self, input: &RewardInput) -> Result<(), ValidationError> {
        let nj = self.torque_limits.len();
        let nk = self.lower_keypoints.len();
        check_len("robot.q", nj, input.robot.q.len())?;
        check_len("robot.qd", nj, input.robot.qd.len())?;
        check_len("previous_qd", nj, input.previous_qd.len())?;
        check_len("reference.q", nj, input.reference.q.len())?;
        check_len("reference.qd", nj, input.reference.qd.len())?;
        check_len("torques", nj, input.torques.len())?;
        check_len("action", nj, input.action.len())?;
        check_len("previous_action", nj, input.previous_action.len())?;
        check_len("feet", self.num_feet, input.feet.len())?;
        check_len("foot_events", self.num_feet, input.foot_events.len())?;
        if !input.robot.is_finite() {
            return Err(ValidationError::invalid("robot", "the robot state is not finite"));
        }
        check_all_finite("previous_qd", input.previous_qd)?;
        check_all_finite("torques", input.torques)?;
        for (field, a) in [("action", input.action), ("previous_action", input.previous_action)] {
            if all_finite(a) {
                continue;
            }
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(ValidationError::invalid(format!("{field}[{i}]"), "is not finite"));
            }
        }
        for (i, f) in input.feet.iter().enumerate() {
            let finite = f.contact_force.is_finite()
                && f.linear_velocity.is_finite()
                && f.rotation.is_finite()
                && f.height.is_finite();
            if !finite {
                return Err(ValidationError::invalid(format!("feet[{i}]"), "is not finite"));
            }
        }
        for (i, e) in input.foot_events.iter().enumerate() {
            if !(e.last_air_time.is_finite() && e.max_height_in_air.is_finite()) {
                return Err(ValidationError::invalid(format!("foot_events[{i}]"), "is not finite"));
            }
        }
        let r = input.reference;
        let root_finite = r.root.translation.is_finite()
            && r.root.rotation.is_finite()
            && r.root_twist.linear.is_finite()
            && r.root_twist.angular.is_finite();
        if !root_finite {
            return Err(ValidationError::invalid("reference.root", "is not finite"));
        }
        check_all_finite("reference.q", &r.q)?;
        check_all_finite("reference.qd", &r.qd)?;
        input.robot_keypoints.check("robot_keypoints", nk)?;
        KeypointView::of_reference(input.reference).check("reference", nk)?;
        check_positive("dt", input.dt)
    }

    fn raw_terms(&self, input: &RewardInput) -> [f64; NUM_REWARD_TERMS] {
        let mut raw = [0.0; NUM_REWARD_TERMS];
        self.penalty_terms(input, &mut raw);
        self.regularization_terms(input, &mut raw);
        self.task_terms(input, &mut raw);
        raw
    }

    /// Limits and termination.
    fn penalty_terms(&self, input: &RewardInput, raw: &mut [f64; NUM_REWARD_TERMS]) {
        let robot = input.robot;
        let mut set = |term: RewardTerm, value: f64| raw[term.index()] = value;
        set(
            RewardTerm::TorqueLimits,
            input
                .torques
                .iter()
                .zip(&self.torque_limits)
                .map(|(t, lim)| (t.abs() - lim).max(0.0))
                .sum(),
        );
        set(
            RewardTerm::DofPositionLimits,
            robot
                .q
                .iter()
                .zip(&self.position_limits)
                .map(|(q, (lo, hi))| (lo - q).max(0.0) + (q - hi).max(0.0))
                .sum(),
        );
        set(
            RewardTerm::DofVelocityLimits,
            robot
                .qd
                .iter()
                .zip(&self.velocity_limits)
                .map(|(v, lim)| (v.abs() - lim).clamp(0.0, 1.0))
                .sum(),
        );
        set(RewardTerm::Termination, if input.terminated { 1.0 } else { 0.0 });
    }

    /// Smoothness, effort and foot behaviour.
    fn regularization_terms(&self, input: &RewardInput, raw: &mut [f64; NUM_REWARD_TERMS]) {
        let l = &self.config.limits;
        let robot = input.robot;
        let reference = input.reference;
        let mut set = |term: RewardTerm, value: f64| raw[term.index()] = value;
        set(
            RewardTerm::DofAcceleration,
            robot
                .qd
                .iter()
                .zip(input.previous_qd)
                .map(|(v, p)| ((v - p) / input.dt).powi(2))
                .sum(),
        );
        set(RewardTerm::DofVelocity, robot.qd.iter().map(|v| v * v).sum());
        // Both halves in one pass, each sum in joint order from −0.0 as an iterator's sum runs.
        let (mut lower_rate, mut upper_rate) = (-0.0, -0.0);
        for ((a, p), &lower) in input
            .action
            .iter()
            .zip(input.previous_action)
            .zip(&self.lower_action_rate)
        {
            let rate = ((a - p) as f64).powi(2);
            if lower {
                lower_rate += rate;
            } else {
                upper_rate += rate;
            }
        }
        set(RewardTerm::LowerActionRate, lower_rate);
        set(RewardTerm::UpperActionRate, upper_rate);
        set(RewardTerm::Torque, input.torques.iter().map(|t| t * t).sum());

        let feet = input.feet.iter().zip(input.foot_events);
        set(
            RewardTerm::FeetOrientation,
            input
                .feet
                .iter()
                .map(|f| projected_gravity(f.rotation).truncate().length())
                .sum(),
        );
        let reference_speed = reference.root_twist.linear.truncate().length();
        let air_time: f64 = input
            .foot_events
            .iter()
            .filter(|e| e.first_contact)
            .map(|e| e.last_air_time - l.target_air_time)
            .sum();
        set(
            RewardTerm::FeetAirTime,
            if reference_speed > l.air_time_min_reference_speed {
                air_time
            } else {
                0.0
            },
        );
        set(
            RewardTerm::FeetContactForce,
            input
                .feet
                .iter()
                .map(|f| (f.contact_force.length() - l.max_contact_force).max(0.0))
                .sum(),
        );
        let stumbles = input
            .feet
            .iter()
            .any(|f| f.contact_force.truncate().length() > l.stumble_ratio * f.contact_force.z.abs());
        set(RewardTerm::Stumble, if stumbles { 1.0 } else { 0.0 });
        set(
            RewardTerm::Slippage,
            feet.clone()
                .filter(|(_, e)| e.in_contact)
                .map(|(f, _)| f.linear_velocity.length())
                .sum(),
        );
        let all_in_air = !input.foot_events.is_empty() && input.foot_events.iter().all(|e| !e.in_contact);
        set(RewardTerm::InTheAir, if all_in_air { 1.0 } else { 0.0 });
        set(
            RewardTerm::MaxFeetHeight,
            input
                .foot_events
                .iter()
                .filter(|e| e.first_contact)
                .map(|e| (l.target_feet_height - e.max_height_in_air).max(0.0))
                .sum(),
        );
        set(
            RewardTerm::Orientation,
            projected_gravity(robot.root.rotation).truncate().length_squared(),
        );
    }

    /// Tracking of the reference: `exp(−error / σ)` terms.
    fn task_terms(&self, input: &RewardInput, raw: &mut [f64; NUM_REWARD_TERMS]) {
        let s = &self.config.sigmas;
        let robot = input.robot;
        let reference = input.reference;
        let mut set = |term: RewardTerm, value: f64| raw[term.index()] = value;
        set(
            RewardTerm::TrackDofPosition,
            (-mean_squared_difference(&reference.q, &robot.q) / s.dof_position).exp(),
        );
        set(
            RewardTerm::TrackDofVelocity,
            (-mean_squared_difference(&reference.qd, &robot.qd) / s.dof_velocity).exp(),
        );
        let robot_kp = &input.robot_keypoints;
        let (reference_positions, robot_positions) = (&reference.keypoint_positions, robot_kp.positions);
        let [lower, upper, vr] = self.keypoint_position_errors(reference_positions, robot_positions);
        set(
            RewardTerm::TrackBodyPosition,
            s.body_position_lower_weight * (-lower / s.body_position_lower).exp()
                + s.body_position_upper_weight * (-upper / s.body_position_upper).exp(),
        );
        set(RewardTerm::TrackVrKeypoints, (-vr / s.vr_keypoints).exp());
        let rotation_error = reference
            .keypoint_rotations
            .iter()
            .zip(robot_kp.rotations)
            .map(|(r, q)| angle_between(*r, *q).powi(2))
            .sum::<f64>()
            / robot_kp.rotations.len().max(1) as f64;
        set(RewardTerm::TrackBodyRotation, (-rotation_error / s.body_rotation).exp());
        let velocity_error = mean_squared_vec_difference(&reference.keypoint_velocities, robot_kp.linear_velocities);
        set(RewardTerm::TrackBodyVelocity, (-velocity_error / s.body_velocity).exp());
        let angular_error =
            mean_squared_vec_difference(&reference.keypoint_angular_velocities, robot_kp.angular_velocities);
        set(
            RewardTerm::TrackBodyAngularVelocity,
            (-angular_error / s.body_angular_velocity).exp(),
        );
        let root_velocity_error = (reference.root_twist.linear - robot.root_twist.linear).length_squared();
        set(
            RewardTerm::TrackRootVelocity,
            (-root_velocity_error / s.root_velocity).exp(),
        );
        let root_angle = angle_between(reference.root.rotation, robot.root.rotation);
        set(
            RewardTerm::TrackRootRotation,
            (-root_angle.powi(2) / s.root_rotation).exp(),
        );
    }

    /// The mean squared position error (over keypoints and axes) of the lower body's keypoints, the upper
    /// body's and the VR keypoints', in one pass.
    fn keypoint_position_errors(&self, reference: &[DVec3], robot: &[DVec3]) -> [f64; 3] {
        let (mut sums, mut counts) = ([0.0; 3], [0usize; 3]);
        for (i, (r, p)) in reference.iter().zip(robot).enumerate() {
            let squared = (*r - *p).length_squared();
            let half = if self.lower_keypoints[i] { 0 } else { 1 };
            sums[half] += squared;
            counts[half] += 1;
            if self.vr_keypoints[i] {
                sums[2] += squared;
                counts[2] += 1;
            }
        }
        std::array::from_fn(|g| mean_of(sums[g], 3 * counts[g]))
    }
}

fn mean_squared_difference(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64
}

/// Mean over the points and their 3 axes of the squared difference.
fn mean_squared_vec_difference(a: &[DVec3], b: &[DVec3]) -> f64 {
    let mut sum = 0.0;
    let mut count = 0usize;
    for (x, y) in a.iter().zip(b) {
        sum += (*x - *y).length_squared();
        count += 1;
    }
    mean_of(sum, 3 * count)
}

/// `sum / count`, and 0 for no values.
fn mean_of(sum: f64, count: usize) -> f64 {
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

/// The angle in [0, π] of the rotation `a · b⁻¹` between two unit quaternions: that product's scalar part is
/// their 4-vector dot product.
fn angle_between(a: DQuat, b: DQuat) -> f64 {
    2.0 * a.dot(b).abs().min(1.0).acos()
}
