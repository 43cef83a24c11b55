//! The states that every part of the system exchanges: the simulated robot's and a reference motion's
//! at one instant. Positions in metres, angles in radians, velocities in the world frame.

use crate::kinematics::{self, Twist};
use crate::math::{DQuat, DVec3, Pose};
use crate::robot::RobotModel;
use crate::validation::all_finite_f64;

/// The generalised state of the floating-base robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotState {
    /// Pelvis pose in the world.
    pub root: Pose,
    /// Pelvis twist in the world frame.
    pub root_twist: Twist,
    /// Joint angles in `RobotModel::joints` order.
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
}

impl RobotState {
    /// Standing in the default pose at the spawn height, at rest.
    pub fn default_standing(model: &RobotModel) -> RobotState {
        RobotState {
            root: Pose::from_translation(DVec3::new(0.0, 0.0, model.spawn_height)),
            root_twist: Twist::default(),
            q: model.default_q(),
            qd: vec![0.0; model.num_joints()],
        }
    }

    pub fn is_finite(&self) -> bool {
        self.root.translation.is_finite()
            && self.root.rotation.is_finite()
            && self.root_twist.linear.is_finite()
            && self.root_twist.angular.is_finite()
            && all_finite_f64(&self.q)
            && all_finite_f64(&self.qd)
    }
}

/// A reference motion at one instant: what the robot is asked to track.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionFrame {
    pub root: Pose,
    /// World-frame root twist.
    pub root_twist: Twist,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// World positions of the keypoints, in `RobotModel::keypoints` order.
    pub keypoint_positions: Vec<DVec3>,
    pub keypoint_rotations: Vec<DQuat>,
    pub keypoint_velocities: Vec<DVec3>,
    pub keypoint_angular_velocities: Vec<DVec3>,
}

impl MotionFrame {
    /// The frame for a robot state, its keypoints from forward kinematics.
    pub fn from_state(model: &RobotModel, state: &RobotState) -> MotionFrame {
        let poses = kinematics::body_poses(model, &state.root, &state.q);
        let twists = kinematics::body_twists(model, &poses, state.root_twist, &state.qd);
        MotionFrame {
            root: state.root,
            root_twist: state.root_twist,
            q: state.q.clone(),
            qd: state.qd.clone(),
            keypoint_positions: kinematics::keypoint_positions(model, &poses),
            keypoint_rotations: kinematics::keypoint_rotations(model, &poses),
            keypoint_velocities: kinematics::keypoint_velocities(model, &poses, &twists),
            keypoint_angular_velocities: model.keypoints.iter().map(|k| twists[k.body].angular).collect(),
        }
    }

    pub fn robot_state(&self) -> RobotState {
        RobotState {
            root: self.root,
            root_twist: self.root_twist,
            q: self.q.clone(),
            qd: self.qd.clone(),
        }
    }

    /// [`robot_state`](Self::robot_state) into an existing state, reusing its allocations.
    pub fn robot_state_into(&self, out: &mut RobotState) {
        out.root = self.root;
        out.root_twist = self.root_twist;
        out.q.clone_from(&self.q);
        out.qd.clone_from(&self.qd);
    }
}
