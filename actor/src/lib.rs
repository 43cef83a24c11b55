//! Simulation of the robot in rapier, the vectorised HOVER environment and the rollout worker.
pub mod sim;
