//! The student's observation: proprioception, the masked command, the mask, the last action and a
//! history of proprioception and actions. For the H1:
//!
//! | slice                 | length | content                                                     |
//! |-----------------------|--------|-------------------------------------------------------------|
//! | joint_positions       | 19     | q − default q                                               |
//! | joint_velocities      | 19     | q̇                                                           |
//! | base_angular_velocity | 3      | root angular velocity in the root frame                     |
//! | projected_gravity     | 3      | world (0, 0, −1) in the root frame                          |
//! | command               | 95     | the masked command ([`crate::command::write_command`])      |
//! | mask                  | 49     | the mask as 0/1                                             |
//! | last_action           | 19     | the previous action                                         |
//! | history               | 1575   | 25 past frames of (proprioception 44, action 19), newest first |
//!
//! 44 + 95 + 49 + 19 + 1575 = 1782. The first four slices are the proprioception.

use crate::command::{write_masked_command, CommandInput, CommandLayout, CommandMask};
use crate::math::{DQuat, DVec3};
use crate::robot::RobotModel;
use crate::state::{MotionFrame, RobotState};
use crate::validation::{check_len, ValidationError};

use super::history::ProprioHistory;
use super::layout::ObsLayout;
use super::write::put_vec3;

/// Number of past frames the student sees (the paper's 25 steps).
pub const HISTORY_LENGTH: usize = 25;

#[derive(Clone, Debug, PartialEq)]
pub struct StudentLayout {
    pub student: ObsLayout,
    /// The proprioception alone (the first slices of the student layout and of each history frame).
    pub proprioception: ObsLayout,
    pub command: CommandLayout,
    history_length: usize,
    default_q: Vec<f64>,
}

/// What the student observes.
#[derive(Clone, Copy, Debug)]
pub struct StudentInput<'a> {
    pub robot: &'a RobotState,
    pub reference: &'a MotionFrame,
    pub mask: &'a CommandMask,
    pub last_action: &'a [f32],
    pub history: &'a ProprioHistory,
}

/// World gravity direction expressed in a body of rotation `rotation`.
pub fn projected_gravity(rotation: DQuat) -> DVec3 {
    rotation.conjugate() * DVec3::NEG_Z
}

impl StudentLayout {
    pub fn new(model: &RobotModel) -> StudentLayout {
        Self::with_history(model, HISTORY_LENGTH)
    }

    pub fn with_history(model: &RobotModel, history_length: usize) -> StudentLayout {
        let nj = model.num_joints();
        let command = CommandLayout::new(model);
        let proprio_parts = [
            ("joint_positions", nj),
            ("joint_velocities", nj),
            ("base_angular_velocity", 3),
            ("projected_gravity", 3),
        ];
        let proprioception = ObsLayout::from_lengths("proprioception", &proprio_parts);
        let frame_len = proprioception.len() + nj;
        let mut parts: Vec<(&str, usize)> = proprio_parts.to_vec();
        parts.extend([
            ("command", command.value_len()),
            ("mask", command.num_elements()),
            ("last_action", nj),
            ("history", history_length * frame_len),
        ]);
        StudentLayout {
            student: ObsLayout::from_lengths("student", &parts),
            proprioception,
            command,
            history_length,
            default_q: model.default_q(),
        }
    }

    /// A zero history of the right shape for this layout.
    pub fn new_history(&self) -> ProprioHistory {
        ProprioHistory::new(self.history_length, self.proprioception.len(), self.default_q.len())
    }

    /// Writes the proprioception (44 for the H1) of a robot state.
    pub fn write_proprioception(&self, robot: &RobotState, out: &mut [f32]) -> Result<(), ValidationError> {
        let nj = self.default_q.len();
        check_len("proprioception output", self.proprioception.len(), out.len())?;
        check_len("robot.q", nj, robot.q.len())?;
        check_len("robot.qd", nj, robot.qd.len())?;
        for ((dst, q), d) in out[..nj].iter_mut().zip(&robot.q).zip(&self.default_q) {
            *dst = (q - d) as f32;
        }
        for (dst, v) in out[nj..2 * nj].iter_mut().zip(&robot.qd) {
            *dst = *v as f32;
        }
        let inv = robot.root.rotation.conjugate();
        put_vec3(&mut out[2 * nj..2 * nj + 3], inv * robot.root_twist.angular);
        put_vec3(&mut out[2 * nj + 3..2 * nj + 6], projected_gravity(robot.root.rotation));
        self.proprioception.check_finite(out)
    }

    /// Writes the student observation (1782 for the H1).
    pub fn write_student(&self, input: &StudentInput, out: &mut [f32]) -> Result<(), ValidationError> {
        check_len("student output", self.student.len(), out.len())?;
        let nj = self.default_q.len();
        check_len(
            "history frame",
            self.proprioception.len() + nj,
            input.history.frame_len(),
        )?;
        let (head, history) = out.split_at_mut(self.head_len());
        let (proprio, rest) = head.split_at_mut(self.proprioception.len());
        self.write_proprioception(input.robot, proprio)?;
        self.write_head_after_proprioception(input.robot, input.reference, input.mask, input.last_action, rest)?;
        self.student.check_finite(head)?;
        input.history.write_newest_first(history)
    }

    /// Length of everything before the history (207 for the H1).
    pub fn head_len(&self) -> usize {
        self.student.len() - self.history_length * (self.proprioception.len() + self.default_q.len())
    }

    /// Writes the student observation's head, everything before the history: the proprioception (as
    /// [`write_proprioception`](Self::write_proprioception) wrote it for `robot`: the environment writes
    /// it once a step, for the history's frame too), the masked command, the mask and the last action (for
    /// a history kept in place, [`super::HistoryWindow`]).
    pub fn write_head(
        &self,
        proprioception: &[f32],
        robot: &RobotState,
        reference: &MotionFrame,
        mask: &CommandMask,
        last_action: &[f32],
        out: &mut [f32],
    ) -> Result<(), ValidationError> {
        check_len("student head output", self.head_len(), out.len())?;
        check_len("proprioception", self.proprioception.len(), proprioception.len())?;
        let (proprio, rest) = out.split_at_mut(self.proprioception.len());
        proprio.copy_from_slice(proprioception);
        self.write_head_after_proprioception(robot, reference, mask, last_action, rest)?;
        // The history's frames are finite (its keepers refuse any other), so only the head is checked.
        self.student.check_finite(out)
    }

    /// The head after its proprioception: the masked command, the mask and the last action.
    fn write_head_after_proprioception(
        &self,
        robot: &RobotState,
        reference: &MotionFrame,
        mask: &CommandMask,
        last_action: &[f32],
        out: &mut [f32],
    ) -> Result<(), ValidationError> {
        check_len("last_action", self.default_q.len(), last_action.len())?;
        let (command, rest) = out.split_at_mut(self.command.value_len());
        write_masked_command(&self.command, &CommandInput::new(robot, reference), mask, command)?;
        let (mask_out, last_action_out) = rest.split_at_mut(self.command.num_elements());
        mask.write_f32(mask_out)?;
        last_action_out.copy_from_slice(last_action);
        Ok(())
    }
}
