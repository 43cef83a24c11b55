//! Mutation fuzzing of every parser that reads bytes from outside the process: robot and motion files,
//! policies, run configs and timelines, the wire messages of every role, and MCAP recordings.
//!
//! [`targets`] names each parser with valid seeds; [`mutate`] derives inputs from them; [`run`] feeds
//! them in, counts what was accepted and catches every panic as a crash. The same loop runs bounded in
//! CI (`tests/bounded_pass.rs`) and for as long as asked from the `hover-fuzz` binary.

pub mod mutate;
pub mod run;
pub mod targets;

pub use run::{exercise, fuzz, Budget, Crash, Report};
pub use targets::{all, by_name, Target};
