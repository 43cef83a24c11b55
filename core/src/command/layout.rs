//! The command space, defined once: every element's name, kind, half and place in the value vector.
//!
//! For the H1 there are 49 elements (23 keypoints, 19 joints, 7 root terms) and 95 values (a keypoint is
//! 3 values, a joint or a root term 1).

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::obs::{ObsLayout, Slice};
use crate::robot::RobotModel;

/// Which half of the body an element commands (the paper's upper-body and lower-body regions).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Half {
    Upper,
    Lower,
}

/// The paper's three control modes: kinematic position, local joint angle and root tracking.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementKind {
    Kinematic,
    Joint,
    Root,
}

/// The 7 root terms, in command order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RootTerm {
    /// Reference root linear velocity in the reference root frame, x.
    LinearVelocityX,
    LinearVelocityY,
    LinearVelocityZ,
    /// Reference root roll.
    Roll,
    /// Reference root pitch.
    Pitch,
    /// Reference root yaw minus the robot's root yaw, wrapped to (-π, π].
    YawDelta,
    /// Reference root height (world z).
    Height,
}

impl RootTerm {
    pub const ALL: [RootTerm; 7] = [
        RootTerm::LinearVelocityX,
        RootTerm::LinearVelocityY,
        RootTerm::LinearVelocityZ,
        RootTerm::Roll,
        RootTerm::Pitch,
        RootTerm::YawDelta,
        RootTerm::Height,
    ];

    pub fn name(self) -> &'static str {
        match self {
            RootTerm::LinearVelocityX => "root_linear_velocity_x",
            RootTerm::LinearVelocityY => "root_linear_velocity_y",
            RootTerm::LinearVelocityZ => "root_linear_velocity_z",
            RootTerm::Roll => "root_roll",
            RootTerm::Pitch => "root_pitch",
            RootTerm::YawDelta => "root_yaw_delta",
            RootTerm::Height => "root_height",
        }
    }
}

/// Number of root terms in every command.
pub const NUM_ROOT_TERMS: usize = RootTerm::ALL.len();

/// One maskable element of the command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandElement {
    /// The keypoint's or joint's model name, or the root term's name.
    pub name: String,
    pub kind: ElementKind,
    pub half: Half,
    /// Index among the elements of its kind (keypoint index, joint index or root term index).
    pub index: usize,
    /// Where its values start in the command vector.
    pub value_start: usize,
    /// 3 for a keypoint, 1 otherwise.
    pub value_len: usize,
}

/// The command space of one robot: elements in order keypoints, joints, root terms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandLayout {
    pub elements: Vec<CommandElement>,
    pub num_keypoints: usize,
    pub num_joints: usize,
}

impl CommandLayout {
    /// The layout for `model`: its keypoints and joints (halves from their `lower_body` flags), then the
    /// root terms, which belong to the lower half.
    pub fn new(model: &RobotModel) -> CommandLayout {
        let half = |lower: bool| if lower { Half::Lower } else { Half::Upper };
        let mut elements = Vec::new();
        let mut value_start = 0;
        let mut push = |name: &str, kind, half, index, value_len| {
            elements.push(CommandElement {
                name: name.to_string(),
                kind,
                half,
                index,
                value_start,
                value_len,
            });
            value_start += value_len;
        };
        for (i, k) in model.keypoints.iter().enumerate() {
            push(&k.name, ElementKind::Kinematic, half(k.lower_body), i, 3);
        }
        for (i, j) in model.joints.iter().enumerate() {
            push(&j.name, ElementKind::Joint, half(j.lower_body), i, 1);
        }
        for (i, t) in RootTerm::ALL.iter().enumerate() {
            push(t.name(), ElementKind::Root, Half::Lower, i, 1);
        }
        CommandLayout {
            elements,
            num_keypoints: model.num_keypoints(),
            num_joints: model.num_joints(),
        }
    }

    /// Number of maskable elements (49 for the H1).
    pub fn num_elements(&self) -> usize {
        self.elements.len()
    }

    /// Length of the command vector (95 for the H1).
    pub fn value_len(&self) -> usize {
        3 * self.num_keypoints + self.num_joints + NUM_ROOT_TERMS
    }

    /// Element indices of the keypoints.
    pub fn keypoint_elements(&self) -> Range<usize> {
        0..self.num_keypoints
    }

    pub fn joint_elements(&self) -> Range<usize> {
        self.num_keypoints..self.num_keypoints + self.num_joints
    }

    pub fn root_elements(&self) -> Range<usize> {
        self.num_keypoints + self.num_joints..self.num_elements()
    }

    /// Value positions of the keypoints (3 per keypoint, x y z).
    pub fn keypoint_values(&self) -> Range<usize> {
        0..3 * self.num_keypoints
    }

    pub fn joint_values(&self) -> Range<usize> {
        let start = 3 * self.num_keypoints;
        start..start + self.num_joints
    }

    pub fn root_values(&self) -> Range<usize> {
        let start = 3 * self.num_keypoints + self.num_joints;
        start..start + NUM_ROOT_TERMS
    }

    /// Indices of the elements of one half and one kind (a "mode group" of the paper's sampler).
    pub fn group(&self, half: Half, kind: ElementKind) -> Vec<usize> {
        self.elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.half == half && e.kind == kind)
            .map(|(i, _)| i)
            .collect()
    }

    /// Index of the element named `name`.
    pub fn element_index(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name == name)
    }

    /// The mask's layout: one entry per element, named after it.
    pub fn mask_layout(&self) -> ObsLayout {
        ObsLayout::new(
            "mask",
            self.elements
                .iter()
                .enumerate()
                .map(|(i, e)| Slice::new(e.name.clone(), i, 1))
                .collect(),
        )
    }

    /// The command vector's layout: one slice per element, named after it.
    pub fn value_layout(&self) -> ObsLayout {
        ObsLayout::new(
            "command",
            self.elements
                .iter()
                .map(|e| Slice::new(e.name.clone(), e.value_start, e.value_len))
                .collect(),
        )
    }
}
