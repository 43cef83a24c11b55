//! The boundary between the control loop and a robot, real or simulated.
//!
//! The loop calls [`RobotInterface::read_state`] and then [`RobotInterface::write_command`] once per
//! control period. A backend owns its transport (a robot SDK, a simulator) and its clock; it stamps each
//! state with the time the state was measured, on the same monotonic clock the loop reads, so that the
//! safety filter can tell a fresh state from a stale one.

use hover_core::state::RobotState;

/// A measured robot state and the time it was measured.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSample {
    pub state: RobotState,
    /// Seconds on the loop's monotonic clock.
    pub timestamp: f64,
}

/// What the robot's joint controllers are told to do until the next command.
#[derive(Clone, Debug, PartialEq)]
pub enum JointCommand {
    /// PD control to position targets: torque = stiffness · (target − q) − damping · q̇, per joint in
    /// `RobotModel::joints` order.
    Position {
        targets: Vec<f64>,
        stiffness: Vec<f64>,
        damping: Vec<f64>,
    },
    /// Zero stiffness, damping only: torque = −damping · q̇. The robot goes limp but is slowed down; the
    /// mode a robot falls back to when the controller cannot be trusted.
    Damping { damping: Vec<f64> },
}

impl JointCommand {
    /// The number of joints the command addresses.
    pub fn num_joints(&self) -> usize {
        match self {
            JointCommand::Position { targets, .. } => targets.len(),
            JointCommand::Damping { damping } => damping.len(),
        }
    }

    pub fn is_damping(&self) -> bool {
        matches!(self, JointCommand::Damping { .. })
    }
}

/// A robot the control loop can drive.
pub trait RobotInterface {
    type Error: std::error::Error + Send + Sync + 'static;

    /// The latest measured state. A backend that has no new measurement returns the last one with its
    /// original timestamp, so that the loop sees the data age, not a fresh-looking copy.
    fn read_state(&mut self) -> Result<StateSample, Self::Error>;

    /// Applies `command` until the next call. Implementations must not reinterpret a damping command as a
    /// position command.
    fn write_command(&mut self, command: &JointCommand) -> Result<(), Self::Error>;

    /// The joint torques (N·m) of the last period, if the backend measures them.
    fn efforts(&self) -> Option<&[f64]> {
        None
    }

    /// Puts the robot back in `state`, at rest: a simulator can, after a fall, so that one run measures
    /// every segment of a timeline. A real robot cannot and returns `Ok(false)`.
    fn restart(&mut self, _state: &RobotState) -> Result<bool, Self::Error> {
        Ok(false)
    }
}
