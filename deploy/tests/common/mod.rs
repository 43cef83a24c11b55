//! Helpers shared by the deploy tests.
#![allow(dead_code)]

pub mod first_order_robot;

use hover_core::robot::RobotModel;
use hover_deploy::command_mode::CommandMode;
use hover_deploy::command_source::{CommandElement, CommandLayout};

/// The seven root terms of HOVER's command.
pub const ROOT_TERMS: [&str; 7] = [
    "root_lin_vel_x",
    "root_lin_vel_y",
    "root_lin_vel_z",
    "root_roll",
    "root_pitch",
    "root_yaw_delta",
    "root_height",
];

/// A 49-element layout in HOVER's order (keypoints, joints, root terms) built from the model's names;
/// a stand-in for the layout table of `hover_core::command` in these tests.
pub fn hover_like_layout(model: &RobotModel) -> CommandLayout {
    let keypoints = model.keypoints.iter().map(|k| CommandElement {
        name: format!("keypoint.{}", k.name),
        width: 3,
    });
    let joints = model.joints.iter().map(|j| CommandElement {
        name: format!("joint.{}", j.name),
        width: 1,
    });
    let root = ROOT_TERMS.iter().map(|r| CommandElement {
        name: format!("root.{r}"),
        width: 1,
    });
    CommandLayout::new(keypoints.chain(joints).chain(root).collect()).expect("valid layout")
}

/// Mode masks by element name, for [`hover_like_layout`].
pub fn mask_by_name(model: &RobotModel, layout: &CommandLayout, mode: CommandMode) -> Vec<bool> {
    let upper_joint = |name: &str| {
        model
            .joints
            .iter()
            .any(|j| !j.lower_body && name == format!("joint.{}", j.name))
    };
    let keypoint = |name: &str, parts: &[&str]| name.starts_with("keypoint.") && parts.iter().any(|p| name.contains(p));
    layout
        .names()
        .map(|name| match mode {
            CommandMode::ExBody => upper_joint(name) || name.starts_with("root."),
            CommandMode::HumanPlus => name.starts_with("joint.") || name.starts_with("root."),
            CommandMode::H2O => keypoint(name, &["shoulder_roll", "elbow", "hand", "ankle"]),
            CommandMode::OmniH2O => keypoint(name, &["head", "hand"]),
            CommandMode::LeftHand => keypoint(name, &["left_hand"]),
            CommandMode::RightHand => keypoint(name, &["right_hand"]),
            CommandMode::TwoHands => keypoint(name, &["left_hand", "right_hand"]),
            CommandMode::Head => keypoint(name, &["head"]),
            CommandMode::Full => true,
        })
        .collect()
}
