//! The command vector: what the reference motion asks of the robot, expressed relative to the robot.
//!
//! Conventions (those of the official HOVER student observation):
//! - keypoint: reference keypoint world position minus the robot's root position, rotated into the
//!   robot's heading frame (the world turned by the robot root's yaw);
//! - joint: reference joint angle minus the robot's joint angle (the student also sees its own angles,
//!   so this carries the same information as the absolute target while staying centred on zero);
//! - root: reference root linear velocity in the reference root frame, reference roll and pitch, the yaw
//!   of the reference root minus the robot's, and the reference root height. Angles are in (−π, π]
//!   (the official code takes them modulo 2π, which makes a small negative roll about 2π).

use crate::math::{roll_pitch, HeadingTurn, Pose};
use crate::obs::all_finite;
use crate::state::{MotionFrame, RobotState};
use crate::validation::{check_len, ValidationError};

use super::layout::CommandLayout;
use super::mask::CommandMask;

/// What the command depends on: the robot's root and joint angles, and the reference frame.
#[derive(Clone, Copy, Debug)]
pub struct CommandInput<'a> {
    pub robot_root: &'a Pose,
    pub robot_q: &'a [f64],
    pub reference: &'a MotionFrame,
}

impl<'a> CommandInput<'a> {
    /// The command input for a robot state and a reference frame.
    pub fn new(robot: &'a RobotState, reference: &'a MotionFrame) -> CommandInput<'a> {
        CommandInput {
            robot_root: &robot.root,
            robot_q: &robot.q,
            reference,
        }
    }
}

/// Writes the full (unmasked) command into `out` (length `layout.value_len()`).
pub fn write_command(layout: &CommandLayout, input: &CommandInput, out: &mut [f32]) -> Result<(), ValidationError> {
    check_len("command output", layout.value_len(), out.len())?;
    check_len("robot_q", layout.num_joints, input.robot_q.len())?;
    let reference = input.reference;
    check_len("reference.q", layout.num_joints, reference.q.len())?;
    check_len(
        "reference.keypoint_positions",
        layout.num_keypoints,
        reference.keypoint_positions.len(),
    )?;

    let root = input.robot_root;
    let turn = HeadingTurn::of(root.rotation);
    let keypoints = &mut out[layout.keypoint_values()];
    for (dst, p) in keypoints.chunks_exact_mut(3).zip(&reference.keypoint_positions) {
        let local = turn.apply(*p - root.translation);
        dst.copy_from_slice(&[local.x as f32, local.y as f32, local.z as f32]);
    }
    for (dst, (r, q)) in out[layout.joint_values()]
        .iter_mut()
        .zip(reference.q.iter().zip(input.robot_q))
    {
        *dst = (r - q) as f32;
    }
    let velocity = reference.root.rotation.conjugate() * reference.root_twist.linear;
    let (roll, pitch) = roll_pitch(reference.root.rotation);
    let root_terms = [
        velocity.x,
        velocity.y,
        velocity.z,
        roll,
        pitch,
        turn.relative_yaw(reference.root.rotation),
        reference.root.translation.z,
    ];
    for (dst, v) in out[layout.root_values()].iter_mut().zip(root_terms) {
        *dst = v as f32;
    }
    check_finite_command(layout, out)
}

/// Errors on the first element with a non-finite value, naming it.
fn check_finite_command(layout: &CommandLayout, values: &[f32]) -> Result<(), ValidationError> {
    // One pass that vectorises; the element is looked for only on failure.
    if all_finite(values) {
        return Ok(());
    }
    for e in &layout.elements {
        let v = &values[e.value_start..e.value_start + e.value_len];
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(ValidationError::invalid(
                format!("command element {}", e.name),
                format!("{x} is not finite (non-finite robot state or reference)"),
            ));
        }
    }
    Ok(())
}

/// Zeroes the values of every masked-off element of a command vector.
pub fn apply_mask(layout: &CommandLayout, mask: &CommandMask, command: &mut [f32]) -> Result<(), ValidationError> {
    check_len("command", layout.value_len(), command.len())?;
    check_len("mask", layout.num_elements(), mask.len())?;
    // By the layout's value ranges, as `write_command` writes them, rather than by its element records, and
    // by selects rather than branches: the student's observation masks its command every step, and an
    // episode's mask is a random draw that no branch predictor learns.
    let bits = mask.as_slice();
    let (keypoint_bits, scalar_bits) = bits.split_at(layout.num_keypoints.min(bits.len()));
    let masked = |value: f32, on: bool| if on { value } else { 0.0 };
    for (values, &on) in command[layout.keypoint_values()].chunks_exact_mut(3).zip(keypoint_bits) {
        for value in values {
            *value = masked(*value, on);
        }
    }
    let scalars = layout.joint_values().start..layout.root_values().end;
    for (value, &on) in command[scalars].iter_mut().zip(scalar_bits) {
        *value = masked(*value, on);
    }
    Ok(())
}

/// Writes the masked command: [`write_command`] then [`apply_mask`].
pub fn write_masked_command(
    layout: &CommandLayout,
    input: &CommandInput,
    mask: &CommandMask,
    out: &mut [f32],
) -> Result<(), ValidationError> {
    write_command(layout, input, out)?;
    apply_mask(layout, mask, out)
}
