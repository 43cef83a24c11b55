//! Simulation of the robot in rapier, the vectorised HOVER environment and the rollout worker.
pub mod env;
pub mod role;
pub mod sim;
