//! The robot simulated in rapier: one world per environment, the robot on a flat ground.
//!
//! The articulation is a rapier multibody (reduced coordinates: a free root and one revolute degree of
//! freedom per actuated joint), so joints never drift apart. Masses, centres of mass and full inertia
//! tensors, joint frames, axes, limits and effort limits come from the `RobotModel`; collision shapes are
//! the model's primitives. The simulator speaks the domain's f64 types and converts to rapier's f32 at its
//! boundary.

mod build;
mod config;
mod contacts;
mod convert;
mod error;
mod robot_sim;

pub use config::{Actuator, LimitRows, PhysicsParams, SimConfig};
pub use error::SimError;
pub use robot_sim::RobotSim;

#[cfg(test)]
mod tests;
