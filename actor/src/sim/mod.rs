//! The robot simulated on a flat ground, one world per environment, by one of two engines behind the
//! [`Simulator`] trait: rapier ([`RobotSim`], the default) or MuJoCo (`MujocoSim`, the `mujoco` cargo
//! feature, on the MJCF that [`mjcf`] generates from the same model).
//!
//! In rapier the articulation is a multibody (reduced coordinates: a free root and one revolute degree of
//! freedom per actuated joint), so joints never drift apart. Masses, centres of mass and full inertia
//! tensors, joint frames, axes, limits and effort limits come from the `RobotModel`; collision shapes are
//! the model's primitives. The simulator speaks the domain's f64 types and converts to rapier's f32 at its
//! boundary.

mod build;
mod config;
mod contacts;
mod convert;
mod engine;
mod error;
mod inputs;
pub mod mjcf;
#[cfg(feature = "mujoco")]
mod mujoco_sim;
mod robot_sim;

pub use config::{Actuator, GroundPairs, LimitRows, PhysicsParams, SimConfig, GROUND_PAIR_MARGIN};
pub use engine::{simulator, Engine, Simulator};
pub use error::SimError;
#[cfg(feature = "mujoco")]
pub use mujoco_sim::MujocoSim;
pub use robot_sim::RobotSim;

#[cfg(test)]
mod tests;
