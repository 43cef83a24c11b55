//! Helpers shared by the deploy tests.
#![allow(dead_code)]

pub mod first_order_robot;
pub mod policies;
pub mod teleop;

use hover_core::robot::RobotModel;
use hover_deploy::command_mode::runtime_layout;
use hover_deploy::command_source::CommandLayout;

/// The command layout of `hover_core::command` for `model`.
pub fn core_layout(model: &RobotModel) -> hover_core::command::CommandLayout {
    hover_core::command::CommandLayout::new(model)
}

/// The runtime's view of HOVER's 49-element command layout for `model`.
pub fn hover_layout(model: &RobotModel) -> CommandLayout {
    runtime_layout(&core_layout(model)).expect("core's layout is valid")
}
