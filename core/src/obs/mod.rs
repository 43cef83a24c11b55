//! Observations of the teacher, the critic and the student, built from explicit state by pure functions,
//! each with a layout of named slices.

mod history;
mod keypoints;
mod layout;
mod noise;
mod student;
mod teacher;
mod write;

pub use history::ProprioHistory;
pub use keypoints::{KeypointStates, KeypointView};
pub use layout::{ObsLayout, Slice};
pub use noise::ObsNoise;
pub use student::{projected_gravity, StudentInput, StudentLayout, HISTORY_LENGTH};
pub use teacher::{PrivilegedInput, TeacherInput, TeacherLayout};

#[cfg(test)]
mod tests;
