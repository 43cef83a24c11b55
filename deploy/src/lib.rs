//! Checkpoint pull and verification, export, and the real-time policy runtime.
//!
//! The runtime: a [`robot_interface`] a backend implements (the simulated H1 in [`sim_robot`]), the
//! [`safety`] filter between policy and robot, [`command_source`]s with per-element timeouts (a
//! [`clip_player`], and a [`mixed_source`] that lets a teleoperator own some elements; sources send [`reference_command`] values), the [`command_mode`] masks of core's
//! named modes and a scripted [`timeline`] of them, the policy loop in [`runtime`] with its loop
//! [`timing`], and [`mcap_recorder`] recordings with their [`recording_check`]. This crate never links
//! libtorch: policies run through `hover_core::policy`'s pure-Rust forward pass.

pub mod clip_player;
pub mod command_mode;
pub mod command_source;
pub mod export;
mod foxglove;
pub mod mcap_recorder;
pub mod mixed_source;
pub mod policy_files;
pub mod pull;
pub mod recording_check;
pub mod reference_command;
pub mod robot_interface;
pub mod runtime;
pub mod safety;
pub mod sim_robot;
pub mod teleop;
pub mod timeline;
pub mod timing;
