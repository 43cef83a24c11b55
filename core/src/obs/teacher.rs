//! The oracle's (teacher's) observation and the critic's, after the official HOVER code.
//!
//! Everything is expressed in the robot's heading frame (world turned by the root's yaw), so the policy
//! does not depend on where the robot faces. For the H1 (23 keypoints, 19 joints):
//!
//! | slice                      | length | content                                                    |
//! |----------------------------|--------|------------------------------------------------------------|
//! | body_positions             | 66     | keypoints 1.. minus the root position                      |
//! | body_rotations             | 138    | tan-norm of every keypoint's rotation                      |
//! | body_linear_velocities     | 69     | keypoint linear velocities                                 |
//! | body_angular_velocities    | 69     | keypoint angular velocities                                |
//! | diff_positions             | 69     | reference minus robot keypoint positions                   |
//! | diff_rotations             | 138    | tan-norm of (reference · robot⁻¹), in the heading frame    |
//! | diff_linear_velocities     | 69     | reference minus robot keypoint linear velocities           |
//! | diff_angular_velocities    | 69     | reference minus robot keypoint angular velocities          |
//! | reference_positions        | 69     | reference keypoints minus the robot root position          |
//! | reference_rotations        | 138    | tan-norm of the reference keypoint rotations               |
//! | last_action                | 19     | the previous action                                        |
//!
//! 342 + 552 + 19 = 913. The critic appends privileged slices (74 for the H1, 987 in all):
//!
//! | slice                | length | content                                                  |
//! |----------------------|--------|----------------------------------------------------------|
//! | friction_scale       | 1      | ground friction multiplier                               |
//! | mass_scales          | 20     | mass multiplier per body                                 |
//! | torso_com_offset     | 3      | torso centre-of-mass offset (m, torso frame)             |
//! | kp_scales, kd_scales | 19, 19 | PD gain multipliers per joint                            |
//! | control_delay_steps  | 1      | physics steps of control delay                           |
//! | torque_noise_scale   | 1      | torque noise amplitude (fraction of effort)              |
//! | feet_contact_forces  | 6      | net contact force per foot, heading frame                |
//! | root_height          | 1      | root z                                                   |
//! | root_linear_velocity | 3      | root linear velocity in the root frame                   |

use crate::math::{DVec3, HeadingTurn, Pose};
use crate::randomization::EpisodeRandomization;
use crate::robot::RobotModel;
use crate::validation::{check_len, ValidationError};

use super::keypoints::KeypointView;
use super::layout::ObsLayout;
use super::write::Cursor;

/// The teacher's and critic's layouts for one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct TeacherLayout {
    pub teacher: ObsLayout,
    pub critic: ObsLayout,
    num_keypoints: usize,
    num_joints: usize,
    num_bodies: usize,
    num_feet: usize,
}

/// What the teacher observes.
#[derive(Clone, Copy, Debug)]
pub struct TeacherInput<'a> {
    /// The robot's root (pelvis) pose; its yaw defines the heading frame.
    pub robot_root: &'a Pose,
    pub robot: KeypointView<'a>,
    /// The reference keypoints (the frame the robot is asked to reach next).
    pub reference: KeypointView<'a>,
    pub last_action: &'a [f32],
}

/// What the critic sees beyond the teacher's observation: the episode's physical parameters and the
/// contact state, none of which the deployed robot can measure.
#[derive(Clone, Copy, Debug)]
pub struct PrivilegedInput<'a> {
    pub randomization: &'a EpisodeRandomization,
    /// World-frame net contact force on each foot, in `RobotModel::feet` order.
    pub feet_contact_forces: &'a [DVec3],
    pub robot_root: &'a Pose,
    /// World-frame root linear velocity.
    pub root_linear_velocity: DVec3,
}

impl TeacherLayout {
    /// Errors unless keypoint 0 is the root body's origin, which the body-position slice leaves out.
    pub fn new(model: &RobotModel) -> Result<TeacherLayout, ValidationError> {
        match model.keypoints.first() {
            Some(k) if k.body == 0 && k.offset == DVec3::ZERO => {}
            _ => {
                return Err(ValidationError::invalid(
                    "keypoints[0]",
                    "the first keypoint must be the root body's origin",
                ))
            }
        }
        let n = model.num_keypoints();
        let nj = model.num_joints();
        let nb = model.bodies.len();
        let nf = model.feet.len();
        let teacher_parts = [
            ("body_positions", 3 * (n - 1)),
            ("body_rotations", 6 * n),
            ("body_linear_velocities", 3 * n),
            ("body_angular_velocities", 3 * n),
            ("diff_positions", 3 * n),
            ("diff_rotations", 6 * n),
            ("diff_linear_velocities", 3 * n),
            ("diff_angular_velocities", 3 * n),
            ("reference_positions", 3 * n),
            ("reference_rotations", 6 * n),
            ("last_action", nj),
        ];
        let privileged_parts = [
            ("friction_scale", 1),
            ("mass_scales", nb),
            ("torso_com_offset", 3),
            ("kp_scales", nj),
            ("kd_scales", nj),
            ("control_delay_steps", 1),
            ("torque_noise_scale", 1),
            ("feet_contact_forces", 3 * nf),
            ("root_height", 1),
            ("root_linear_velocity", 3),
        ];
        let critic_parts: Vec<(&str, usize)> = teacher_parts.iter().chain(&privileged_parts).copied().collect();
        Ok(TeacherLayout {
            teacher: ObsLayout::from_lengths("teacher", &teacher_parts),
            critic: ObsLayout::from_lengths("critic", &critic_parts),
            num_keypoints: n,
            num_joints: nj,
            num_bodies: nb,
            num_feet: nf,
        })
    }

    /// Writes the teacher observation (length `self.teacher.len()`, 913 for the H1).
    pub fn write_teacher(&self, input: &TeacherInput, out: &mut [f32]) -> Result<(), ValidationError> {
        self.fill_teacher(input, out)?;
        self.teacher.check_finite(out)
    }

    /// [`write_teacher`](Self::write_teacher) without the finiteness check (the critic checks its whole
    /// observation once).
    fn fill_teacher(&self, input: &TeacherInput, out: &mut [f32]) -> Result<(), ValidationError> {
        check_len("teacher output", self.teacher.len(), out.len())?;
        let n = self.num_keypoints;
        input.robot.check("robot", n)?;
        input.reference.check("reference", n)?;
        check_len("last_action", self.num_joints, input.last_action.len())?;

        let root = input.robot_root;
        let turn = HeadingTurn::of(root.rotation);
        let robot = &input.robot;
        let reference = &input.reference;
        let mut c = Cursor::new(out);
        for p in &robot.positions[1..] {
            c.vec3(turn.apply(*p - root.translation));
        }
        for q in robot.rotations {
            c.put(&turn.tan_norm(*q));
        }
        for v in robot.linear_velocities {
            c.vec3(turn.apply(*v));
        }
        for w in robot.angular_velocities {
            c.vec3(turn.apply(*w));
        }
        for (r, p) in reference.positions.iter().zip(robot.positions) {
            c.vec3(turn.apply(*r - *p));
        }
        for (r, q) in reference.rotations.iter().zip(robot.rotations) {
            c.put(&turn.relative_tan_norm(*r, *q));
        }
        for (r, v) in reference.linear_velocities.iter().zip(robot.linear_velocities) {
            c.vec3(turn.apply(*r - *v));
        }
        for (r, w) in reference.angular_velocities.iter().zip(robot.angular_velocities) {
            c.vec3(turn.apply(*r - *w));
        }
        for r in reference.positions {
            c.vec3(turn.apply(*r - root.translation));
        }
        for r in reference.rotations {
            c.put(&turn.tan_norm(*r));
        }
        c.take(self.num_joints).copy_from_slice(input.last_action);
        debug_assert_eq!(c.position(), self.teacher.len());
        Ok(())
    }

    /// Writes the critic observation: the teacher's, then the privileged slices.
    pub fn write_critic(
        &self,
        input: &TeacherInput,
        privileged: &PrivilegedInput,
        out: &mut [f32],
    ) -> Result<(), ValidationError> {
        check_len("critic output", self.critic.len(), out.len())?;
        let (teacher, rest) = out.split_at_mut(self.teacher.len());
        self.fill_teacher(input, teacher)?;
        let dr = privileged.randomization;
        check_len("randomization.mass_scales", self.num_bodies, dr.mass_scales.len())?;
        check_len("randomization.kp_scales", self.num_joints, dr.kp_scales.len())?;
        check_len("randomization.kd_scales", self.num_joints, dr.kd_scales.len())?;
        check_len(
            "feet_contact_forces",
            self.num_feet,
            privileged.feet_contact_forces.len(),
        )?;
        let root = privileged.robot_root;
        let turn = HeadingTurn::of(root.rotation);
        let mut c = Cursor::new(rest);
        c.take(1)[0] = dr.friction_scale as f32;
        for (dst, s) in c.take(self.num_bodies).iter_mut().zip(&dr.mass_scales) {
            *dst = *s as f32;
        }
        c.vec3(dr.torso_com_offset);
        for (dst, s) in c.take(self.num_joints).iter_mut().zip(&dr.kp_scales) {
            *dst = *s as f32;
        }
        for (dst, s) in c.take(self.num_joints).iter_mut().zip(&dr.kd_scales) {
            *dst = *s as f32;
        }
        c.take(1)[0] = dr.control_delay_steps as f32;
        c.take(1)[0] = dr.torque_noise_scale as f32;
        for f in privileged.feet_contact_forces {
            c.vec3(turn.apply(*f));
        }
        c.take(1)[0] = root.translation.z as f32;
        c.vec3(root.rotation.conjugate() * privileged.root_linear_velocity);
        debug_assert_eq!(c.position() + self.teacher.len(), self.critic.len());
        self.critic.check_finite(out)
    }
}
