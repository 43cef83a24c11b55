//! The HOVER domain, shared by every process: no physics engine, no libtorch, no I/O in hot paths.

pub mod kinematics;
pub mod math;
pub mod motion;
pub mod robot;
pub mod state;
