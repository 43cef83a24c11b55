//! Checkpoint pull and verification, export, and the real-time policy runtime.
//!
//! The runtime's building blocks: the [`robot_interface`] a backend implements, the [`safety`] filter
//! between policy and robot, [`command_source`]s with per-element timeouts, named [`command_mode`]s and
//! a scripted [`timeline`] of them, loop [`timing`], and [`mcap_recorder`] recordings with their
//! [`recording_check`]. This crate never links libtorch: policies run through a pure-Rust forward pass.

pub mod command_mode;
pub mod command_source;
mod foxglove;
pub mod mcap_recorder;
pub mod recording_check;
pub mod robot_interface;
pub mod safety;
pub mod timeline;
pub mod timing;
