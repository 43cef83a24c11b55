//! A reference motion clip of the robot: root pose and joint angles per frame, with everything the
//! imitation task reads derived once at load (keypoint poses by forward kinematics, velocities by
//! smoothed finite differences), and sampling at any time by interpolation.

use super::records::{FrameRecords, FrameSample};
use super::MotionError;
use crate::cache::prefetch;
use crate::kinematics::{self, Twist};
use crate::math::{angular_velocity_between, slerp_near, DQuat, DVec3, Pose};
use crate::robot::RobotModel;
use crate::state::MotionFrame;

/// How well a retargeted clip fits its source motion: distances between the robot's mapped points and
/// their targets (the scaled human points, moved by the mapping's rest offsets and limb lengths),
/// measured as solved, before the clip is moved vertically onto the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitReport {
    /// Mean over frames and matched points of the keypoint position error (mm).
    pub mean_error_mm: f64,
    /// Largest keypoint position error of any frame (mm).
    pub max_error_mm: f64,
    /// Frames in which at least one joint ended at a limit it would otherwise have passed.
    pub clamped_frames: usize,
}

/// The per-frame source data of a clip, before derivation.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipFrames {
    pub root_positions: Vec<DVec3>,
    pub root_rotations: Vec<DQuat>,
    /// Joint angles, one `Vec` of `model.num_joints()` per frame.
    pub joint_positions: Vec<Vec<f64>>,
}

/// A robot motion clip. Frames are evenly spaced at `fps`. A looping clip continues from its last frame
/// to its first; otherwise sampling holds the end frames.
#[derive(Clone, Debug)]
pub struct MotionClip {
    pub name: String,
    pub fps: f64,
    pub looping: bool,
    /// Relative probability of drawing this clip for an episode.
    pub weight: f64,
    pub fit: Option<FitReport>,
    frames: ClipFrames,
    /// Every frame with what is derived of it, as sampling reads it.
    records: FrameRecords,
}

impl MotionClip {
    /// Validates the frames (sizes, finite values, unit quaternions) and derives keypoints and velocities.
    pub fn new(
        model: &RobotModel,
        name: impl Into<String>,
        fps: f64,
        looping: bool,
        mut frames: ClipFrames,
    ) -> Result<MotionClip, MotionError> {
        let name = name.into();
        validate(model, &name, fps, &frames)?;
        make_quaternions_continuous(&mut frames.root_rotations);
        let n = frames.root_positions.len();
        let dt = 1.0 / fps;
        let neighbours = |i: usize| -> (usize, usize, f64) {
            if n == 1 {
                (0, 0, 1.0)
            } else if looping {
                ((i + n - 1) % n, (i + 1) % n, 2.0 * dt)
            } else {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (a, b, (b - a) as f64 * dt)
            }
        };
        let mut root_linear = Vec::with_capacity(n);
        let mut root_angular = Vec::with_capacity(n);
        let mut joint_velocities = Vec::with_capacity(n);
        for i in 0..n {
            let (a, b, span) = neighbours(i);
            root_linear.push((frames.root_positions[b] - frames.root_positions[a]) / span);
            root_angular.push(angular_velocity_between(
                frames.root_rotations[a],
                frames.root_rotations[b],
                span,
            ));
            let qa = &frames.joint_positions[a];
            let qb = &frames.joint_positions[b];
            joint_velocities.push(qa.iter().zip(qb).map(|(x, y)| (y - x) / span).collect::<Vec<f64>>());
        }
        // Central differences of mocap-rate data still carry jitter; a [1 2 1]/4 pass removes most of it.
        let root_linear = smooth(&root_linear, looping, |a, b, c| (a + 2.0 * b + c) / 4.0);
        let root_angular = smooth(&root_angular, looping, |a, b, c| (a + 2.0 * b + c) / 4.0);
        let joint_velocities = smooth(&joint_velocities, looping, |a, b, c| {
            a.iter()
                .zip(b)
                .zip(c)
                .map(|((x, y), z)| (x + 2.0 * y + z) / 4.0)
                .collect()
        });

        let mut records = FrameRecords::with_capacity(model.num_joints(), model.num_keypoints(), n);
        for i in 0..n {
            let root = Pose::new(frames.root_positions[i], frames.root_rotations[i]);
            let poses = kinematics::body_poses(model, &root, &frames.joint_positions[i]);
            let twist = Twist {
                linear: root_linear[i],
                angular: root_angular[i],
            };
            let twists = kinematics::body_twists(model, &poses, twist, &joint_velocities[i]);
            let angular: Vec<DVec3> = model.keypoints.iter().map(|kp| twists[kp.body].angular).collect();
            records.push(&FrameSample {
                root,
                root_twist: twist,
                q: &frames.joint_positions[i],
                qd: &joint_velocities[i],
                keypoint_positions: &kinematics::keypoint_positions(model, &poses),
                keypoint_rotations: &kinematics::keypoint_rotations(model, &poses),
                keypoint_velocities: &kinematics::keypoint_velocities(model, &poses, &twists),
                keypoint_angular_velocities: &angular,
            });
        }
        Ok(MotionClip {
            name,
            fps,
            looping,
            weight: 1.0,
            fit: None,
            frames,
            records,
        })
    }

    pub fn num_frames(&self) -> usize {
        self.frames.root_positions.len()
    }

    /// Seconds covered: a looping clip includes the step from its last frame back to its first.
    pub fn duration(&self) -> f64 {
        let steps = if self.looping {
            self.num_frames()
        } else {
            self.num_frames() - 1
        };
        steps as f64 / self.fps
    }

    pub fn frames(&self) -> &ClipFrames {
        &self.frames
    }

    /// World keypoint positions of frame `i`, in `model.keypoints` order.
    pub fn keypoint_positions(&self, i: usize) -> &[DVec3] {
        self.records.get(i).keypoint_positions()
    }

    pub fn keypoint_rotations(&self, i: usize) -> &[DQuat] {
        self.records.get(i).keypoint_rotations()
    }

    pub fn joint_velocities(&self, i: usize) -> &[f64] {
        self.records.get(i).qd()
    }

    pub fn root_twist(&self, i: usize) -> Twist {
        self.records.get(i).root_twist()
    }

    /// The two frames around time `t` and the blend between them. Looping clips wrap, others clamp.
    fn bracket(&self, t: f64) -> (usize, usize, f64) {
        let n = self.num_frames();
        if n == 1 || !t.is_finite() {
            return (0, 0, 0.0);
        }
        let t = if self.looping {
            t.rem_euclid(self.duration())
        } else {
            t.clamp(0.0, self.duration())
        };
        let x = t * self.fps;
        let i0 = (x.floor() as usize).min(n - 1);
        let alpha = (x - i0 as f64).clamp(0.0, 1.0);
        let i1 = if self.looping {
            (i0 + 1) % n
        } else {
            (i0 + 1).min(n - 1)
        };
        (i0, i1, alpha)
    }

    /// The reference at time `t` seconds: positions and velocities interpolated linearly, rotations by
    /// slerp.
    pub fn sample(&self, t: f64) -> MotionFrame {
        let mut frame = MotionFrame {
            root: Pose::IDENTITY,
            root_twist: Twist::default(),
            q: Vec::new(),
            qd: Vec::new(),
            keypoint_positions: Vec::new(),
            keypoint_rotations: Vec::new(),
            keypoint_velocities: Vec::new(),
            keypoint_angular_velocities: Vec::new(),
        };
        self.sample_into(t, &mut frame);
        frame
    }

    /// The joint positions alone at time `t` (interpolated as in [`sample`](Self::sample)): what a
    /// target around the reference needs each policy step, without the keypoints.
    pub fn joint_positions_into(&self, t: f64, out: &mut Vec<f64>) {
        let (i0, i1, a) = self.bracket(t);
        lerp_into(out, self.records.get(i0).q(), self.records.get(i1).q(), a);
    }

    /// Starts loading what [`sample_into`](Self::sample_into) at `t` reads (see
    /// [`crate::cache::prefetch`]).
    pub fn prefetch(&self, t: f64) {
        let (i0, i1, _) = self.bracket(t);
        prefetch(self.records.get(i0).values());
        if i1 != i0 {
            prefetch(self.records.get(i1).values());
        }
    }

    /// [`sample`](Self::sample) into an existing frame, reusing its allocations (the per-step path).
    pub fn sample_into(&self, t: f64, out: &mut MotionFrame) {
        let (i0, i1, a) = self.bracket(t);
        let (f0, f1) = (self.records.get(i0), self.records.get(i1));
        let (root0, root1) = (f0.root(), f1.root());
        out.root = Pose::new(
            root0.translation.lerp(root1.translation, a),
            slerp_near(root0.rotation, root1.rotation, a),
        );
        let (twist0, twist1) = (f0.root_twist(), f1.root_twist());
        out.root_twist = Twist {
            linear: twist0.linear.lerp(twist1.linear, a),
            angular: twist0.angular.lerp(twist1.angular, a),
        };
        lerp_into(&mut out.q, f0.q(), f1.q(), a);
        lerp_into(&mut out.qd, f0.qd(), f1.qd(), a);
        // Sized once, then written in place: no capacity check per element on the per-step path.
        let vec_lerp = |out: &mut Vec<DVec3>, x: &[DVec3], y: &[DVec3]| {
            out.resize(x.len(), DVec3::ZERO);
            for ((dst, x), y) in out.iter_mut().zip(x).zip(y) {
                *dst = x.lerp(*y, a);
            }
        };
        vec_lerp(
            &mut out.keypoint_positions,
            f0.keypoint_positions(),
            f1.keypoint_positions(),
        );
        vec_lerp(
            &mut out.keypoint_velocities,
            f0.keypoint_velocities(),
            f1.keypoint_velocities(),
        );
        vec_lerp(
            &mut out.keypoint_angular_velocities,
            f0.keypoint_angular_velocities(),
            f1.keypoint_angular_velocities(),
        );
        let (x, y) = (f0.keypoint_rotations(), f1.keypoint_rotations());
        out.keypoint_rotations.resize(x.len(), DQuat::IDENTITY);
        for ((dst, x), y) in out.keypoint_rotations.iter_mut().zip(x).zip(y) {
            *dst = slerp_near(*x, *y, a);
        }
    }
}

fn lerp_into(out: &mut Vec<f64>, a: &[f64], b: &[f64], t: f64) {
    out.resize(a.len(), 0.0);
    for ((dst, x), y) in out.iter_mut().zip(a).zip(b) {
        *dst = x + (y - x) * t;
    }
}

fn smooth<T: Clone>(values: &[T], looping: bool, blend: impl Fn(&T, &T, &T) -> T) -> Vec<T> {
    let n = values.len();
    (0..n)
        .map(|i| {
            let (a, b) = if looping {
                ((i + n - 1) % n, (i + 1) % n)
            } else {
                (i.saturating_sub(1), (i + 1).min(n - 1))
            };
            blend(&values[a], &values[i], &values[b])
        })
        .collect()
}

/// Flips quaternion signs so that neighbours lie in the same hemisphere (slerp and differences then
/// take the short way).
fn make_quaternions_continuous(rotations: &mut [DQuat]) {
    for i in 0..rotations.len() {
        // Leave unit quaternions bit-exact so that a file round trip reproduces them.
        if (rotations[i].length_squared() - 1.0).abs() > 1e-14 {
            rotations[i] = rotations[i].normalize();
        }
        if i > 0 && rotations[i].dot(rotations[i - 1]) < 0.0 {
            rotations[i] = -rotations[i];
        }
    }
}

fn validate(model: &RobotModel, name: &str, fps: f64, f: &ClipFrames) -> Result<(), MotionError> {
    let err = |m: String| Err(MotionError::invalid(name, m));
    if !(fps.is_finite() && fps > 0.0) {
        return err(format!("fps must be a positive number, got {fps}"));
    }
    let n = f.root_positions.len();
    if n == 0 {
        return err("the clip has no frames".into());
    }
    if f.root_rotations.len() != n || f.joint_positions.len() != n {
        return err(format!(
            "frame counts disagree: {n} root positions, {} root rotations, {} joint vectors",
            f.root_rotations.len(),
            f.joint_positions.len()
        ));
    }
    for i in 0..n {
        if !f.root_positions[i].is_finite() {
            return err(format!("frame {i}: root position is not finite"));
        }
        let q = f.root_rotations[i];
        if !q.is_finite() || (q.length() - 1.0).abs() > 1e-3 {
            return err(format!("frame {i}: root rotation {q} is not a unit quaternion"));
        }
        let joints = &f.joint_positions[i];
        if joints.len() != model.num_joints() {
            return err(format!(
                "frame {i}: {} joint angles, the robot has {}",
                joints.len(),
                model.num_joints()
            ));
        }
        if let Some(j) = joints.iter().position(|v| !v.is_finite()) {
            return err(format!("frame {i}: joint '{}' is not finite", model.joints[j].name));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swing_clip(model: &RobotModel, looping: bool) -> MotionClip {
        let n = 30;
        let knee = model.joint_index("left_knee").unwrap();
        let frames = ClipFrames {
            root_positions: (0..n).map(|i| DVec3::new(0.1 * i as f64, 0.0, 1.0)).collect(),
            root_rotations: (0..n).map(|i| DQuat::from_rotation_z(0.02 * i as f64)).collect(),
            joint_positions: (0..n)
                .map(|i| {
                    let mut q = model.default_q();
                    q[knee] = 0.5 + 0.01 * i as f64;
                    q
                })
                .collect(),
        };
        MotionClip::new(model, "swing", 30.0, looping, frames).unwrap()
    }

    #[test]
    fn sampling_at_frame_times_returns_the_frames() {
        let model = RobotModel::h1();
        let clip = swing_clip(&model, false);
        for i in [0, 7, 29] {
            let f = clip.sample(i as f64 / 30.0);
            assert!((f.root.translation - clip.frames().root_positions[i]).length() < 1e-9);
            assert_eq!(f.q, clip.frames().joint_positions[i]);
            assert_eq!(f.keypoint_positions, clip.keypoint_positions(i));
        }
    }

    #[test]
    fn sampling_between_frames_interpolates() {
        let model = RobotModel::h1();
        let clip = swing_clip(&model, false);
        let f = clip.sample(2.5 / 30.0);
        assert!((f.root.translation.x - 0.25).abs() < 1e-9);
        assert!((crate::math::yaw(f.root.rotation) - 0.05).abs() < 1e-9);
        let knee = model.joint_index("left_knee").unwrap();
        assert!((f.q[knee] - 0.525).abs() < 1e-9);
        // Velocities come from finite differences: 3 m/s forward, 0.3 rad/s knee, 0.6 rad/s yaw.
        assert!((f.root_twist.linear.x - 3.0).abs() < 1e-9);
        assert!((f.qd[knee] - 0.3).abs() < 1e-9);
        assert!((f.root_twist.angular.z - 0.6).abs() < 1e-9);
    }

    #[test]
    fn non_looping_clips_hold_their_ends_and_looping_clips_wrap() {
        let model = RobotModel::h1();
        let held = swing_clip(&model, false);
        assert!((held.duration() - 29.0 / 30.0).abs() < 1e-12);
        assert_eq!(held.sample(100.0).q, held.frames().joint_positions[29]);
        assert_eq!(held.sample(-1.0).q, held.frames().joint_positions[0]);
        let looped = swing_clip(&model, true);
        assert!((looped.duration() - 1.0).abs() < 1e-12);
        let a = looped.sample(0.2);
        let b = looped.sample(0.2 + 3.0 * looped.duration());
        assert!((a.root.translation - b.root.translation).length() < 1e-9);
    }

    #[test]
    fn keypoint_velocities_agree_with_keypoint_motion() {
        let model = RobotModel::h1();
        let clip = swing_clip(&model, false);
        let i = 10;
        let f = clip.sample(i as f64 / 30.0);
        for (k, v) in f.keypoint_velocities.iter().enumerate() {
            let fd = (clip.keypoint_positions(i + 1)[k] - clip.keypoint_positions(i - 1)[k]) * 15.0;
            assert!((fd - *v).length() < 0.02, "keypoint {k}: {v} vs {fd}");
        }
    }

    #[test]
    fn invalid_frames_are_rejected_with_the_field() {
        let model = RobotModel::h1();
        let mut frames = swing_clip(&model, false).frames().clone();
        frames.joint_positions[3][4] = f64::NAN;
        let err = MotionClip::new(&model, "bad", 30.0, false, frames.clone()).unwrap_err();
        assert!(err.to_string().contains("frame 3: joint 'left_ankle'"), "{err}");
        frames.joint_positions[3] = vec![0.0; 5];
        let err = MotionClip::new(&model, "bad", 30.0, false, frames).unwrap_err();
        assert!(err.to_string().contains("5 joint angles"), "{err}");
        let empty = ClipFrames {
            root_positions: vec![],
            root_rotations: vec![],
            joint_positions: vec![],
        };
        assert!(MotionClip::new(&model, "e", 30.0, false, empty).is_err());
    }
}
