//! The input checks every engine applies before it touches its world: lengths, finiteness, and the
//! clamping of targets to the joint limits and of torque offsets to the efforts. A refused input leaves
//! the simulator as it was.

use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;

use super::SimError;

/// Refuses a state of the wrong length, with a non-finite value or a zero root rotation.
pub fn check_state(state: &RobotState, joints: usize) -> Result<(), SimError> {
    check_len("state.q", &state.q, joints)?;
    check_len("state.qd", &state.qd, joints)?;
    if !state.is_finite() {
        return Err(SimError::NotFinite {
            what: "state",
            index: first_non_finite(state),
        });
    }
    if state.root.rotation.length() < 1e-6 {
        return Err(SimError::ZeroRotation);
    }
    Ok(())
}

/// Writes `requested` into `targets`, clamped to each joint's limits, or refuses it untouched.
pub fn set_targets(model: &RobotModel, requested: &[f64], targets: &mut [f64]) -> Result<(), SimError> {
    check_values("targets", requested, model.num_joints())?;
    for ((target, &value), joint) in targets.iter_mut().zip(requested).zip(&model.joints) {
        *target = value.clamp(joint.lower, joint.upper);
    }
    Ok(())
}

/// Writes `requested` into `offsets`, clamped to ±effort, or refuses it untouched.
pub fn set_torque_offsets(model: &RobotModel, requested: &[f64], offsets: &mut [f64]) -> Result<(), SimError> {
    check_values("torque offsets", requested, model.num_joints())?;
    for ((offset, &value), joint) in offsets.iter_mut().zip(requested).zip(&model.joints) {
        *offset = value.clamp(-joint.effort, joint.effort);
    }
    Ok(())
}

/// Refuses a non-finite push.
pub fn check_push(v: DVec3) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SimError::NotFinite { what: "push", index: 0 })
    }
}

fn check_values(what: &'static str, values: &[f64], expected: usize) -> Result<(), SimError> {
    check_len(what, values, expected)?;
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SimError::NotFinite { what, index }),
        None => Ok(()),
    }
}

fn check_len(what: &'static str, values: &[f64], expected: usize) -> Result<(), SimError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(SimError::Length {
            what,
            expected,
            got: values.len(),
        })
    }
}

fn first_non_finite(state: &RobotState) -> usize {
    let root = [
        state.root.translation.to_array(),
        state.root_twist.linear.to_array(),
        state.root_twist.angular.to_array(),
    ];
    let rot = state.root.rotation.to_array();
    root.iter()
        .flatten()
        .chain(rot.iter())
        .chain(&state.q)
        .chain(&state.qd)
        .position(|v| !v.is_finite())
        .unwrap_or(0)
}
