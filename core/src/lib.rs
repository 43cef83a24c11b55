//! The HOVER domain, shared by every process: no physics engine, no libtorch, no I/O in hot paths.

pub mod cache;
pub mod command;
pub mod durable;
pub mod file_names;
pub mod hex;
pub mod kinematics;
pub mod learning;
pub mod logging;
pub mod math;
pub mod metrics;
pub mod motion;
pub mod obs;
pub mod overrides;
pub mod policy;
pub mod randomization;
pub mod reward;
pub mod robot;
pub mod schedule;
pub mod skipped_tests;
pub mod state;
pub mod symmetric_noise;
pub mod termination;
pub mod validation;
