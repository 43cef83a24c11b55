//! Observations of the teacher, the critic and the student, built from explicit state by pure functions,
//! each with a layout of named slices.

mod history;
mod keypoints;
mod layout;
mod noise;
mod student;
mod teacher;
mod window;
mod write;

pub use history::ProprioHistory;
pub use keypoints::{KeypointStates, KeypointView};
pub use layout::{all_finite, ObsLayout, Slice};
pub use noise::ObsNoise;
pub use student::{projected_gravity, StudentInput, StudentLayout, HISTORY_LENGTH};
pub use teacher::{PrivilegedInput, TeacherInput, TeacherLayout};
pub use window::HistoryWindow;

/// The reference's next joint positions in default-pose action units, one element per joint: what the
/// environment adds to an oracle action taken around the reference to label the student's.
pub fn reference_action_layout(model: &crate::robot::RobotModel) -> ObsLayout {
    ObsLayout::from_lengths("reference_action", &[("joints", model.num_joints())])
}

#[cfg(test)]
mod tests;
