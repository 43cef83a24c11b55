//! `layout.json`: everything a robot stack needs around the ONNX graph — the student observation's
//! slices (from `hover_core::obs::StudentLayout`, the one definition), the command's elements and
//! values, the mask, the history, the joint order with limits and gains, and how an action becomes a
//! joint target.

use hover_actor::env::EnvConfig;
use hover_core::command::CommandElement;
use hover_core::obs::{ObsLayout, StudentLayout, HISTORY_LENGTH};
use hover_core::robot::RobotModel;
use serde::Serialize;

/// The format name written into every `layout.json`.
pub const LAYOUT_FORMAT: &str = "hover-deploy-layout/1";

#[derive(Clone, Debug, Serialize)]
pub struct SliceTable {
    pub name: String,
    pub size: usize,
    pub slices: Vec<hover_core::obs::Slice>,
}

impl From<&ObsLayout> for SliceTable {
    fn from(layout: &ObsLayout) -> SliceTable {
        SliceTable {
            name: layout.name.clone(),
            size: layout.len(),
            slices: layout.slices.clone(),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct HistoryLayout {
    /// Past frames, newest first.
    pub frames: usize,
    /// Each frame: the proprioception slices, then the action of that step.
    pub frame_size: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct JointEntry {
    pub name: String,
    pub default_position: f64,
    pub lower: f64,
    pub upper: f64,
    pub velocity_limit: f64,
    pub effort_limit: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub lower_body: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct ActionLayout {
    pub size: usize,
    pub scale: f64,
    pub clip: f64,
    /// How the output becomes the PD target of joint j.
    pub target: &'static str,
    /// Seconds between actions.
    pub control_period_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ExportLayout {
    pub format: &'static str,
    pub robot: String,
    pub onnx_input: &'static str,
    pub onnx_output: &'static str,
    pub observation: SliceTable,
    pub proprioception: SliceTable,
    /// The `command` slice's values, one slice per element.
    pub command_values: SliceTable,
    /// The `mask` slice, one entry per element (1 = tracked).
    pub mask: SliceTable,
    /// Each element's kind, half, index and value range.
    pub command_elements: Vec<CommandElement>,
    pub history: HistoryLayout,
    pub joints: Vec<JointEntry>,
    pub action: ActionLayout,
    /// The command's conventions, as `hover_core::command::write_command` documents them.
    pub command_conventions: &'static str,
}

/// The layout of the student policy for `model` under the environment settings `env`.
pub fn export_layout(model: &RobotModel, env: &EnvConfig) -> ExportLayout {
    let student = StudentLayout::new(model);
    ExportLayout {
        format: LAYOUT_FORMAT,
        robot: model.name.clone(),
        onnx_input: super::onnx::INPUT,
        onnx_output: super::onnx::OUTPUT,
        observation: (&student.student).into(),
        proprioception: (&student.proprioception).into(),
        command_values: (&student.command.value_layout()).into(),
        mask: (&student.command.mask_layout()).into(),
        command_elements: student.command.elements.clone(),
        history: HistoryLayout {
            frames: HISTORY_LENGTH,
            frame_size: student.proprioception.len() + model.num_joints(),
        },
        joints: model
            .joints
            .iter()
            .map(|j| JointEntry {
                name: j.name.clone(),
                default_position: j.default_position,
                lower: j.lower,
                upper: j.upper,
                velocity_limit: j.velocity,
                effort_limit: j.effort,
                stiffness: j.stiffness,
                damping: j.damping,
                lower_body: j.lower_body,
            })
            .collect(),
        action: ActionLayout {
            size: model.num_joints(),
            scale: env.action_scale,
            clip: env.action_clip,
            target: "default_position[j] + scale * clamp(action[j], -clip, clip)",
            control_period_s: env.sim.control_dt(),
        },
        command_conventions: "keypoint: reference world position minus the robot root position, in the robot's \
            heading frame; joint: reference angle minus the robot's angle; root: reference linear velocity in the \
            reference root frame (x, y, z), reference roll, pitch, reference yaw minus robot yaw wrapped to \
            (-pi, pi], reference root height; masked elements are zero",
    }
}
