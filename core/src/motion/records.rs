//! A clip's frames as sampling reads them: one contiguous record per frame, frame after frame.
//!
//! An environment samples its reference every policy step, right after the physics engine's steps have
//! evicted the clip from the caches. Frame-major records make that sample read two neighbouring records
//! (2.6 KB each for the H1, on one or two pages) instead of two places in each of a dozen arrays.

use crate::kinematics::Twist;
use crate::math::{DQuat, DVec3, Pose};

// A record's layout, in f64s: the root's position (3), rotation (4), linear and angular velocity (3 + 3),
// the joint angles and velocities (one per joint each), then the keypoints' positions, linear and angular
// velocities (3 per keypoint each) and rotations (4 per keypoint).
const ROOT_POSITION: usize = 0;
const ROOT_ROTATION: usize = 3;
const ROOT_LINEAR_VELOCITY: usize = 7;
const ROOT_ANGULAR_VELOCITY: usize = 10;
const JOINTS: usize = 13;

/// The records of every frame of a clip.
#[derive(Clone, Debug)]
pub(super) struct FrameRecords {
    num_joints: usize,
    num_keypoints: usize,
    data: Vec<f64>,
}

/// One frame's record.
#[derive(Clone, Copy, Debug)]
pub(super) struct FrameRecord<'a> {
    num_joints: usize,
    num_keypoints: usize,
    values: &'a [f64],
}

/// What one frame holds: its pose and joint angles, their velocities, and its keypoints' states.
pub(super) struct FrameSample<'a> {
    pub root: Pose,
    pub root_twist: Twist,
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub keypoint_positions: &'a [DVec3],
    pub keypoint_rotations: &'a [DQuat],
    pub keypoint_velocities: &'a [DVec3],
    pub keypoint_angular_velocities: &'a [DVec3],
}

fn record_len(num_joints: usize, num_keypoints: usize) -> usize {
    JOINTS + 2 * num_joints + 13 * num_keypoints
}

impl FrameRecords {
    pub fn with_capacity(num_joints: usize, num_keypoints: usize, frames: usize) -> FrameRecords {
        FrameRecords {
            num_joints,
            num_keypoints,
            data: Vec::with_capacity(frames * record_len(num_joints, num_keypoints)),
        }
    }

    /// Appends the next frame's record; its slices have the joints' and keypoints' lengths.
    pub fn push(&mut self, frame: &FrameSample) {
        let start = self.data.len();
        let d = &mut self.data;
        d.extend(frame.root.translation.to_array());
        d.extend(frame.root.rotation.to_array());
        d.extend(frame.root_twist.linear.to_array());
        d.extend(frame.root_twist.angular.to_array());
        d.extend(frame.q);
        d.extend(frame.qd);
        for points in [
            frame.keypoint_positions,
            frame.keypoint_velocities,
            frame.keypoint_angular_velocities,
        ] {
            d.extend(points.iter().flat_map(|p| p.to_array()));
        }
        d.extend(frame.keypoint_rotations.iter().flat_map(|q| q.to_array()));
        debug_assert_eq!(d.len() - start, self.record_len());
    }

    pub fn get(&self, frame: usize) -> FrameRecord<'_> {
        let len = self.record_len();
        FrameRecord {
            num_joints: self.num_joints,
            num_keypoints: self.num_keypoints,
            values: &self.data[frame * len..(frame + 1) * len],
        }
    }

    fn record_len(&self) -> usize {
        record_len(self.num_joints, self.num_keypoints)
    }
}

impl<'a> FrameRecord<'a> {
    /// The record's values, for a cache hint.
    pub fn values(&self) -> &'a [f64] {
        self.values
    }

    pub fn root(&self) -> Pose {
        Pose::new(
            DVec3::from_slice(&self.values[ROOT_POSITION..]),
            DQuat::from_slice(&self.values[ROOT_ROTATION..]),
        )
    }

    pub fn root_twist(&self) -> Twist {
        Twist {
            linear: DVec3::from_slice(&self.values[ROOT_LINEAR_VELOCITY..]),
            angular: DVec3::from_slice(&self.values[ROOT_ANGULAR_VELOCITY..]),
        }
    }

    pub fn q(&self) -> &'a [f64] {
        &self.values[JOINTS..JOINTS + self.num_joints]
    }

    pub fn qd(&self) -> &'a [f64] {
        &self.values[JOINTS + self.num_joints..JOINTS + 2 * self.num_joints]
    }

    pub fn keypoint_positions(&self) -> &'a [DVec3] {
        self.points(0)
    }

    pub fn keypoint_velocities(&self) -> &'a [DVec3] {
        self.points(1)
    }

    pub fn keypoint_angular_velocities(&self) -> &'a [DVec3] {
        self.points(2)
    }

    pub fn keypoint_rotations(&self) -> &'a [DQuat] {
        let start = self.keypoints_start() + 9 * self.num_keypoints;
        bytemuck::cast_slice(&self.values[start..start + 4 * self.num_keypoints])
    }

    /// The `block`th array of keypoint vectors (positions, linear, angular velocities).
    fn points(&self, block: usize) -> &'a [DVec3] {
        let start = self.keypoints_start() + 3 * block * self.num_keypoints;
        bytemuck::cast_slice(&self.values[start..start + 3 * self.num_keypoints])
    }

    fn keypoints_start(&self) -> usize {
        JOINTS + 2 * self.num_joints
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_reads_back_what_was_pushed() {
        let (nj, k) = (3, 2);
        let q = [0.1, 0.2, 0.3];
        let qd = [-1.0, -2.0, -3.0];
        let positions = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)];
        let rotations = [DQuat::from_rotation_x(0.5), DQuat::from_rotation_z(-0.25)];
        let velocities = [DVec3::X, DVec3::Y];
        let angular = [DVec3::Z, DVec3::NEG_X];
        let frame = |scale: f64| FrameSample {
            root: Pose::new(DVec3::new(7.0, 8.0, scale), DQuat::from_rotation_y(0.1 * scale)),
            root_twist: Twist {
                linear: DVec3::new(scale, 0.0, 0.0),
                angular: DVec3::new(0.0, 0.0, -scale),
            },
            q: &q,
            qd: &qd,
            keypoint_positions: &positions,
            keypoint_rotations: &rotations,
            keypoint_velocities: &velocities,
            keypoint_angular_velocities: &angular,
        };
        let mut records = FrameRecords::with_capacity(nj, k, 2);
        records.push(&frame(1.0));
        records.push(&frame(2.0));
        for (i, scale) in [(0, 1.0), (1, 2.0)] {
            let (r, expected) = (records.get(i), frame(scale));
            assert_eq!(r.root(), expected.root);
            assert_eq!(r.root_twist(), expected.root_twist);
            assert_eq!((r.q(), r.qd()), (&q[..], &qd[..]));
            assert_eq!(r.keypoint_positions(), positions);
            assert_eq!(r.keypoint_rotations(), rotations);
            assert_eq!(r.keypoint_velocities(), velocities);
            assert_eq!(r.keypoint_angular_velocities(), angular);
            assert_eq!(r.values().len(), 13 + 2 * nj + 13 * k);
        }
    }
}
