//! Forward kinematics: world poses and velocities of every body and keypoint from the root state and the
//! joint state. Pure functions of their arguments.

use crate::math::{DQuat, DVec3, Pose};
use crate::robot::RobotModel;

/// World-frame twist of a body's frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    pub linear: DVec3,
    pub angular: DVec3,
}

/// World pose of every body (indexed like `model.bodies`) for the root pose `root` (a unit rotation, as
/// the engines and clips give) and joint angles `q` (in `model.joints` order).
pub fn body_poses(model: &RobotModel, root: &Pose, q: &[f64]) -> Vec<Pose> {
    let mut poses = Vec::with_capacity(model.bodies.len());
    body_poses_into(model, root, q, &mut poses);
    poses
}

/// [`body_poses`] into `poses`, reusing its allocation (the per-step path).
pub fn body_poses_into(model: &RobotModel, root: &Pose, q: &[f64], poses: &mut Vec<Pose>) {
    assert_eq!(q.len(), model.num_joints(), "joint vector length");
    poses.clear();
    for body in &model.bodies {
        let pose = match body.parent {
            None => *root,
            Some(parent) => {
                let mut rotation = body.origin.rotation;
                if let Some(j) = body.joint {
                    rotation *= DQuat::from_axis_angle(model.joints[j].axis, q[j]);
                }
                // Products of unit quaternions, not renormalised: their norms stay one to rounding down
                // a robot's chains (tested), and a square root and a division per body would sit on the
                // chain's critical path.
                let parent = &poses[parent];
                Pose {
                    translation: parent.translation + parent.rotation * body.origin.translation,
                    rotation: parent.rotation * rotation,
                }
            }
        };
        poses.push(pose);
    }
}

/// World positions of the keypoints (in `model.keypoints` order) from body poses.
pub fn keypoint_positions(model: &RobotModel, poses: &[Pose]) -> Vec<DVec3> {
    model
        .keypoints
        .iter()
        .map(|k| poses[k.body].transform_point(k.offset))
        .collect()
}

/// World rotations of the keypoints (a keypoint turns with its body).
pub fn keypoint_rotations(model: &RobotModel, poses: &[Pose]) -> Vec<DQuat> {
    model.keypoints.iter().map(|k| poses[k.body].rotation).collect()
}

/// World twist of every body's frame origin, from the root twist and joint velocities `qd`.
pub fn body_twists(model: &RobotModel, poses: &[Pose], root: Twist, qd: &[f64]) -> Vec<Twist> {
    let mut twists = Vec::with_capacity(model.bodies.len());
    body_twists_into(model, poses, root, qd, &mut twists);
    twists
}

/// [`body_twists`] into `twists`, reusing its allocation (the per-step path).
pub fn body_twists_into(model: &RobotModel, poses: &[Pose], root: Twist, qd: &[f64], twists: &mut Vec<Twist>) {
    assert_eq!(qd.len(), model.num_joints(), "joint velocity length");
    twists.clear();
    for (i, body) in model.bodies.iter().enumerate() {
        let twist = match body.parent {
            None => root,
            Some(parent) => {
                let p = twists[parent];
                // A revolute joint turns the child about an axis through the child's origin, so the origin
                // moves only with the parent.
                let linear = p.linear + p.angular.cross(poses[i].translation - poses[parent].translation);
                let mut angular = p.angular;
                if let Some(j) = body.joint {
                    angular += poses[i].rotation * model.joints[j].axis * qd[j];
                }
                Twist { linear, angular }
            }
        };
        twists.push(twist);
    }
}

/// World linear velocities of the keypoints.
pub fn keypoint_velocities(model: &RobotModel, poses: &[Pose], twists: &[Twist]) -> Vec<DVec3> {
    model
        .keypoints
        .iter()
        .map(|k| {
            let t = twists[k.body];
            let arm = poses[k.body].rotation * k.offset;
            t.linear + t.angular.cross(arm)
        })
        .collect()
}

/// World axis and anchor point of every actuated joint (in `model.joints` order).
pub fn joint_axes(model: &RobotModel, poses: &[Pose]) -> Vec<(DVec3, DVec3)> {
    model
        .joints
        .iter()
        .map(|j| {
            let pose = poses[j.body];
            (pose.rotation * j.axis, pose.translation)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quat_from_rpy;

    fn random_q(model: &RobotModel, seed: u64) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        model
            .joints
            .iter()
            .map(|j| rng.random_range(j.lower..=j.upper))
            .collect()
    }

    #[test]
    fn zero_pose_matches_hand_computed_offsets() {
        let model = RobotModel::h1();
        let root = Pose::from_translation(DVec3::new(0.0, 0.0, 1.0));
        let poses = body_poses(&model, &root, &[0.0; 19]);
        let ankle = poses[model.body_index("left_ankle_link").unwrap()].translation;
        // pelvis → hip yaw (0, .0875, -.1742) → roll (.039468, 0, 0) → pitch (0, .11536, 0) → knee -.4 → ankle -.4
        let expected = DVec3::new(0.039468, 0.0875 + 0.11536, 1.0 - 0.1742 - 0.8);
        assert!((ankle - expected).length() < 1e-9, "{ankle}");
        let head = keypoint_positions(&model, &poses)[model.keypoint_index("head_keypoint").unwrap()];
        assert!((head - DVec3::new(0.0, 0.0, 1.75)).length() < 1e-9);
    }

    #[test]
    fn body_rotations_stay_unit_without_renormalising() {
        let model = RobotModel::h1();
        let root = Pose::new(DVec3::new(0.3, -0.2, 1.0), quat_from_rpy(0.3, -0.4, 2.0));
        for seed in 0..20 {
            for pose in body_poses(&model, &root, &random_q(&model, seed)) {
                assert!(
                    (pose.rotation.length() - 1.0).abs() < 1e-14,
                    "{}",
                    pose.rotation.length()
                );
            }
        }
    }

    #[test]
    fn knee_bend_moves_the_ankle_along_its_arc() {
        let model = RobotModel::h1();
        let mut q = vec![0.0; 19];
        q[model.joint_index("left_knee").unwrap()] = std::f64::consts::FRAC_PI_2;
        let poses = body_poses(&model, &Pose::IDENTITY, &q);
        let knee = poses[model.body_index("left_knee_link").unwrap()].translation;
        let ankle = poses[model.body_index("left_ankle_link").unwrap()].translation;
        // Positive knee about +y turns the shank's -z towards -x: the ankle goes behind the knee.
        assert!(
            (ankle - knee - DVec3::new(-0.4, 0.0, 0.0)).length() < 1e-9,
            "{}",
            ankle - knee
        );
    }

    #[test]
    fn twists_match_finite_differences() {
        let model = RobotModel::h1();
        let q0 = random_q(&model, 3);
        let qd: Vec<f64> = (0..19).map(|i| ((i as f64) * 0.37).sin()).collect();
        let root_twist = Twist {
            linear: DVec3::new(0.3, -0.2, 0.1),
            angular: DVec3::new(0.4, 0.1, -0.6),
        };
        let root0 = Pose::new(DVec3::new(0.1, 0.2, 1.0), quat_from_rpy(0.1, -0.2, 0.7));
        let dt = 1e-6;
        let root1 = Pose::new(
            root0.translation + root_twist.linear * dt,
            (DQuat::from_scaled_axis(root_twist.angular * dt) * root0.rotation).normalize(),
        );
        let q1: Vec<f64> = q0.iter().zip(&qd).map(|(q, v)| q + v * dt).collect();
        let p0 = body_poses(&model, &root0, &q0);
        let p1 = body_poses(&model, &root1, &q1);
        let twists = body_twists(&model, &p0, root_twist, &qd);
        for i in 0..model.bodies.len() {
            let fd_linear = (p1[i].translation - p0[i].translation) / dt;
            let fd_angular = crate::math::angular_velocity_between(p0[i].rotation, p1[i].rotation, dt);
            assert!((fd_linear - twists[i].linear).length() < 1e-4, "body {i} linear");
            assert!((fd_angular - twists[i].angular).length() < 1e-4, "body {i} angular");
        }
        let k0 = keypoint_positions(&model, &p0);
        let k1 = keypoint_positions(&model, &p1);
        let kv = keypoint_velocities(&model, &p0, &twists);
        for i in 0..k0.len() {
            assert!(((k1[i] - k0[i]) / dt - kv[i]).length() < 1e-4, "keypoint {i}");
        }
    }
}
