//! Simulation of the robot in rapier, the vectorised HOVER environment, its evaluator and the rollout worker.
pub mod env;
pub mod eval;
pub mod role;
pub mod sim;
