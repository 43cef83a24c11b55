//! What command sources send, and how it becomes the reference the student's observation is written from.
//!
//! Sources send reference quantities in the world, independent of the robot: a keypoint element holds
//! the keypoint's world position (3 values), a joint element the target angle, and the root elements the
//! reference root's linear velocity in its own frame (x, y, z), its roll, pitch, its yaw (in the element
//! named `root_yaw_delta`, since the command subtracts the robot's yaw itself) and its height. The
//! runtime turns the buffer's latest values back into a [`MotionFrame`] and hands it to
//! `hover_core::obs::StudentLayout::write_student`, so the observation is written by the very function
//! training used; masked elements are zeroed there.

use hover_core::command::{CommandLayout, ElementKind, RootTerm};
use hover_core::kinematics::Twist;
use hover_core::math::{quat_from_rpy, rpy_from_quat, DQuat, DVec3, Pose};
use hover_core::state::{MotionFrame, RobotState};

use crate::command_source::ElementSample;

/// Appends one sample per command element, with the values of reference frame `frame`.
pub fn reference_samples(layout: &CommandLayout, frame: &MotionFrame, timestamp: f64, out: &mut Vec<ElementSample>) {
    let (roll, pitch, yaw) = rpy_from_quat(frame.root.rotation);
    let local_velocity = frame.root.rotation.conjugate() * frame.root_twist.linear;
    for (element, e) in layout.elements.iter().enumerate() {
        let values = match e.kind {
            ElementKind::Kinematic => {
                let p = frame.keypoint_positions[e.index];
                vec![p.x, p.y, p.z]
            }
            ElementKind::Joint => vec![frame.q[e.index]],
            ElementKind::Root => vec![match RootTerm::ALL[e.index] {
                RootTerm::LinearVelocityX => local_velocity.x,
                RootTerm::LinearVelocityY => local_velocity.y,
                RootTerm::LinearVelocityZ => local_velocity.z,
                RootTerm::Roll => roll,
                RootTerm::Pitch => pitch,
                RootTerm::YawDelta => yaw,
                RootTerm::Height => frame.root.translation.z,
            }],
        };
        out.push(ElementSample {
            element,
            timestamp,
            values,
        });
    }
}

/// The reference frame that command `values` (flat, in `layout`'s order, as the command buffer gives
/// them) describe, for a robot in `robot`. Only what the command reads is filled in: keypoint positions,
/// joint angles, the root's rotation, height and velocity; the root's horizontal position is the robot's
/// (the command never reads it), every other field is zero.
pub fn reference_frame(layout: &CommandLayout, values: &[f64], robot: &RobotState) -> MotionFrame {
    let value = |start: usize| values.get(start).copied().unwrap_or(0.0);
    let mut root_terms = [0.0; RootTerm::ALL.len()];
    let mut q = vec![0.0; layout.num_joints];
    let mut keypoints = vec![DVec3::ZERO; layout.num_keypoints];
    for e in &layout.elements {
        let v = e.value_start;
        match e.kind {
            ElementKind::Kinematic => keypoints[e.index] = DVec3::new(value(v), value(v + 1), value(v + 2)),
            ElementKind::Joint => q[e.index] = value(v),
            ElementKind::Root => root_terms[e.index] = value(v),
        }
    }
    let term = |t: RootTerm| root_terms[RootTerm::ALL.iter().position(|&x| x == t).expect("a root term")];
    let rotation = quat_from_rpy(term(RootTerm::Roll), term(RootTerm::Pitch), term(RootTerm::YawDelta));
    let local_velocity = DVec3::new(
        term(RootTerm::LinearVelocityX),
        term(RootTerm::LinearVelocityY),
        term(RootTerm::LinearVelocityZ),
    );
    let translation = DVec3::new(
        robot.root.translation.x,
        robot.root.translation.y,
        term(RootTerm::Height),
    );
    let n = layout.num_keypoints;
    MotionFrame {
        root: Pose::new(translation, rotation),
        root_twist: Twist {
            linear: rotation * local_velocity,
            angular: DVec3::ZERO,
        },
        qd: vec![0.0; q.len()],
        q,
        keypoint_positions: keypoints,
        keypoint_rotations: vec![DQuat::IDENTITY; n],
        keypoint_velocities: vec![DVec3::ZERO; n],
        keypoint_angular_velocities: vec![DVec3::ZERO; n],
    }
}
