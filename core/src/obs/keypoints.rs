//! World-frame positions, rotations and velocities of the tracked keypoints, for the robot or a reference.

use crate::kinematics;
use crate::kinematics::Twist;
use crate::math::{DQuat, DVec3, Pose};
use crate::robot::RobotModel;
use crate::state::{MotionFrame, RobotState};
use crate::validation::{check_len, ValidationError};

/// Owned keypoint states, in `RobotModel::keypoints` order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KeypointStates {
    pub positions: Vec<DVec3>,
    pub rotations: Vec<DQuat>,
    pub linear_velocities: Vec<DVec3>,
    pub angular_velocities: Vec<DVec3>,
}

impl KeypointStates {
    /// By forward kinematics of a robot state.
    pub fn from_state(model: &RobotModel, state: &RobotState) -> KeypointStates {
        let poses = kinematics::body_poses(model, &state.root, &state.q);
        let twists = kinematics::body_twists(model, &poses, state.root_twist, &state.qd);
        KeypointStates::from_body_frames(model, &poses, &twists)
    }

    /// From the world poses and twists of every body (indexed like `model.bodies`).
    pub fn from_body_frames(model: &RobotModel, poses: &[Pose], twists: &[Twist]) -> KeypointStates {
        let mut states = KeypointStates::default();
        states.set_from_body_frames(model, poses, twists);
        states
    }

    /// [`from_body_frames`](Self::from_body_frames) in place, reusing the allocations (the per-step path).
    pub fn set_from_body_frames(&mut self, model: &RobotModel, poses: &[Pose], twists: &[Twist]) {
        let n = model.keypoints.len();
        self.positions.resize(n, DVec3::ZERO);
        self.rotations.resize(n, DQuat::IDENTITY);
        self.linear_velocities.resize(n, DVec3::ZERO);
        self.angular_velocities.resize(n, DVec3::ZERO);
        for (i, k) in model.keypoints.iter().enumerate() {
            let (pose, twist) = (poses[k.body], twists[k.body]);
            let arm = pose.rotation * k.offset;
            self.positions[i] = pose.translation + arm;
            self.rotations[i] = pose.rotation;
            self.linear_velocities[i] = twist.linear + twist.angular.cross(arm);
            self.angular_velocities[i] = twist.angular;
        }
    }

    pub fn view(&self) -> KeypointView<'_> {
        KeypointView {
            positions: &self.positions,
            rotations: &self.rotations,
            linear_velocities: &self.linear_velocities,
            angular_velocities: &self.angular_velocities,
        }
    }
}

/// Borrowed keypoint states.
#[derive(Clone, Copy, Debug)]
pub struct KeypointView<'a> {
    pub positions: &'a [DVec3],
    pub rotations: &'a [DQuat],
    pub linear_velocities: &'a [DVec3],
    pub angular_velocities: &'a [DVec3],
}

impl<'a> KeypointView<'a> {
    /// The reference keypoints of a motion frame.
    pub fn of_reference(frame: &'a MotionFrame) -> KeypointView<'a> {
        KeypointView {
            positions: &frame.keypoint_positions,
            rotations: &frame.keypoint_rotations,
            linear_velocities: &frame.keypoint_velocities,
            angular_velocities: &frame.keypoint_angular_velocities,
        }
    }

    /// Checks that every array holds `n` keypoints; `what` names the input in the error.
    pub fn check(&self, what: &str, n: usize) -> Result<(), ValidationError> {
        let lengths = [
            ("positions", self.positions.len()),
            ("rotations", self.rotations.len()),
            ("linear_velocities", self.linear_velocities.len()),
            ("angular_velocities", self.angular_velocities.len()),
        ];
        // The field's name is formatted only for the error: this runs for every observation written.
        match lengths.into_iter().find(|&(_, len)| len != n) {
            Some((field, len)) => check_len(&format!("{what}.{field}"), n, len),
            None => Ok(()),
        }
    }
}
