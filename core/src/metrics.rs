//! Tracking metrics of the paper and the official evaluator, computed from recorded episodes.
//!
//! Positions are metres in and millimetres out for the keypoint errors (as the paper's tables); joint and
//! root-rotation errors are radians, root velocity m/s, root height m. Episode values are means over the
//! episode's frames; an aggregate over episodes weights every frame equally (the official evaluator
//! concatenates all frames), so long episodes count more than short ones.

use serde::{Deserialize, Serialize};

use crate::math::{rpy_from_quat, wrap_angle, DVec3, Pose};

/// One frame of a played-back episode: the robot and its reference.
#[derive(Clone, Debug)]
pub struct TrackedFrame {
    pub robot_root: Pose,
    pub reference_root: Pose,
    pub robot_keypoints: Vec<DVec3>,
    pub reference_keypoints: Vec<DVec3>,
    pub robot_q: Vec<f64>,
    pub reference_q: Vec<f64>,
    /// World-frame root linear velocities.
    pub robot_root_velocity: DVec3,
    pub reference_root_velocity: DVec3,
}

/// A played-back episode and how it ended.
#[derive(Clone, Debug)]
pub struct EpisodeRecord {
    pub frames: Vec<TrackedFrame>,
    /// True when the episode ended only because the motion ended.
    pub survived: bool,
}

/// Which keypoints and joints a metric looks at.
#[derive(Clone, Debug)]
pub struct MetricSelection {
    /// Keypoint indices to average over (all, or the mode's tracked ones).
    pub keypoints: Vec<usize>,
    pub upper_joints: Vec<usize>,
    pub lower_joints: Vec<usize>,
}

/// The paper's metrics over a set of episodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackingMetrics {
    pub episodes: usize,
    pub frames: usize,
    /// Fraction of episodes that ended only by motion end.
    pub survival: f64,
    pub g_mpjpe_mm: f64,
    pub mpjpe_mm: f64,
    pub acc_mm_per_frame2: f64,
    pub vel_mm_per_frame: f64,
    pub upper_joint_rad: f64,
    pub lower_joint_rad: f64,
    pub root_vel_m_per_s: f64,
    pub root_height_m: f64,
    pub root_roll_rad: f64,
    pub root_pitch_rad: f64,
    pub root_yaw_rad: f64,
}

/// Per-frame sums that aggregate by frame count.
#[derive(Default)]
struct Sums {
    frames: usize,
    accel_frames: usize,
    vel_frames: usize,
    g_mpjpe: f64,
    mpjpe: f64,
    acc: f64,
    vel: f64,
    upper: f64,
    lower: f64,
    root_vel: f64,
    root_h: f64,
    roll: f64,
    pitch: f64,
    yaw: f64,
}

fn mean_over<T>(indices: &[usize], f: impl Fn(usize) -> T) -> f64
where
    T: Into<f64>,
{
    if indices.is_empty() {
        return 0.0;
    }
    indices.iter().map(|&i| f(i).into()).sum::<f64>() / indices.len() as f64
}

/// Computes the metrics of `episodes` over `selection`.
pub fn tracking_metrics(episodes: &[&EpisodeRecord], selection: &MetricSelection) -> TrackingMetrics {
    let mut s = Sums::default();
    for episode in episodes {
        accumulate(&mut s, &episode.frames, selection);
    }
    let per = |sum: f64, n: usize| if n == 0 { 0.0 } else { sum / n as f64 };
    let survived = episodes.iter().filter(|e| e.survived).count();
    TrackingMetrics {
        episodes: episodes.len(),
        frames: s.frames,
        survival: per(survived as f64, episodes.len()),
        g_mpjpe_mm: per(s.g_mpjpe, s.frames) * 1000.0,
        mpjpe_mm: per(s.mpjpe, s.frames) * 1000.0,
        acc_mm_per_frame2: per(s.acc, s.accel_frames) * 1000.0,
        vel_mm_per_frame: per(s.vel, s.vel_frames) * 1000.0,
        upper_joint_rad: per(s.upper, s.frames),
        lower_joint_rad: per(s.lower, s.frames),
        root_vel_m_per_s: per(s.root_vel, s.frames),
        root_height_m: per(s.root_h, s.frames),
        root_roll_rad: per(s.roll, s.frames),
        root_pitch_rad: per(s.pitch, s.frames),
        root_yaw_rad: per(s.yaw, s.frames),
    }
}

fn accumulate(s: &mut Sums, frames: &[TrackedFrame], sel: &MetricSelection) {
    for f in frames {
        s.frames += 1;
        s.g_mpjpe += mean_over(&sel.keypoints, |k| {
            (f.robot_keypoints[k] - f.reference_keypoints[k]).length()
        });
        let (rr, fr) = (f.robot_root.translation, f.reference_root.translation);
        s.mpjpe += mean_over(&sel.keypoints, |k| {
            ((f.robot_keypoints[k] - rr) - (f.reference_keypoints[k] - fr)).length()
        });
        s.upper += mean_over(&sel.upper_joints, |j| (f.robot_q[j] - f.reference_q[j]).abs());
        s.lower += mean_over(&sel.lower_joints, |j| (f.robot_q[j] - f.reference_q[j]).abs());
        s.root_vel += (f.robot_root_velocity - f.reference_root_velocity).length();
        s.root_h += (rr.z - fr.z).abs();
        let (r1, p1, y1) = rpy_from_quat(f.robot_root.rotation);
        let (r2, p2, y2) = rpy_from_quat(f.reference_root.rotation);
        s.roll += wrap_angle(r1 - r2).abs();
        s.pitch += wrap_angle(p1 - p2).abs();
        s.yaw += wrap_angle(y1 - y2).abs();
    }
    // Finite differences per frame, as the evaluator: velocity = x[t+1] - x[t], acceleration =
    // x[t+2] - 2 x[t+1] + x[t], compared between robot and reference.
    for w in frames.windows(2) {
        s.vel_frames += 1;
        s.vel += mean_over(&sel.keypoints, |k| {
            ((w[1].robot_keypoints[k] - w[0].robot_keypoints[k])
                - (w[1].reference_keypoints[k] - w[0].reference_keypoints[k]))
                .length()
        });
    }
    for w in frames.windows(3) {
        s.accel_frames += 1;
        s.acc += mean_over(&sel.keypoints, |k| {
            let robot = w[2].robot_keypoints[k] - 2.0 * w[1].robot_keypoints[k] + w[0].robot_keypoints[k];
            let reference =
                w[2].reference_keypoints[k] - 2.0 * w[1].reference_keypoints[k] + w[0].reference_keypoints[k];
            (robot - reference).length()
        });
    }
}

/// The weight each frame of `episodes` carries in an aggregate (they sum to one).
pub fn frame_weights(episodes: &[&EpisodeRecord]) -> Vec<f64> {
    let total: usize = episodes.iter().map(|e| e.frames.len()).sum();
    if total == 0 {
        return Vec::new();
    }
    vec![1.0 / total as f64; total]
}

/// Metrics over all episodes and over the surviving ones only.
pub fn all_and_surviving(
    episodes: &[EpisodeRecord],
    selection: &MetricSelection,
) -> (TrackingMetrics, TrackingMetrics) {
    let all: Vec<&EpisodeRecord> = episodes.iter().collect();
    let surviving: Vec<&EpisodeRecord> = episodes.iter().filter(|e| e.survived).collect();
    (
        tracking_metrics(&all, selection),
        tracking_metrics(&surviving, selection),
    )
}

/// Mean and (population) standard deviation, for spreads over seeds.
pub fn mean_and_spread(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{quat_from_rpy, DQuat};

    fn frame(t: f64, offset: DVec3) -> TrackedFrame {
        let reference: Vec<DVec3> = (0..4).map(|k| DVec3::new(k as f64 * 0.1 + t * 0.5, 0.0, 1.0)).collect();
        let root = Pose::from_translation(DVec3::new(t * 0.5, 0.0, 1.0));
        TrackedFrame {
            robot_root: Pose::from_translation(root.translation + offset),
            reference_root: root,
            robot_keypoints: reference.iter().map(|p| *p + offset).collect(),
            reference_keypoints: reference,
            robot_q: vec![0.1, 0.2, 0.3],
            reference_q: vec![0.1, 0.2, 0.3],
            robot_root_velocity: DVec3::new(0.5, 0.0, 0.0),
            reference_root_velocity: DVec3::new(0.5, 0.0, 0.0),
        }
    }

    fn all_selection() -> MetricSelection {
        MetricSelection {
            keypoints: vec![0, 1, 2, 3],
            upper_joints: vec![2],
            lower_joints: vec![0, 1],
        }
    }

    #[test]
    fn constant_offset_of_10mm_gives_10mm_global_and_zero_relative() {
        let offset = DVec3::new(0.006, 0.008, 0.0);
        let episode = EpisodeRecord {
            frames: (0..30).map(|i| frame(i as f64 / 30.0, offset)).collect(),
            survived: true,
        };
        let m = tracking_metrics(&[&episode], &all_selection());
        assert!((m.g_mpjpe_mm - 10.0).abs() < 1e-9, "{}", m.g_mpjpe_mm);
        // The root carries the same offset, so root-relative error, velocity and acceleration errors vanish.
        assert!(m.mpjpe_mm.abs() < 1e-9 && m.vel_mm_per_frame.abs() < 1e-9 && m.acc_mm_per_frame2.abs() < 1e-9);
        assert!(m.root_height_m.abs() < 1e-12 && m.root_vel_m_per_s.abs() < 1e-12);
        assert_eq!(m.survival, 1.0);
    }

    #[test]
    fn a_fall_counts_as_a_failure() {
        let good = EpisodeRecord {
            frames: vec![frame(0.0, DVec3::ZERO)],
            survived: true,
        };
        let fell = EpisodeRecord {
            frames: vec![frame(0.0, DVec3::ZERO)],
            survived: false,
        };
        let (all, surviving) = all_and_surviving(&[good, fell], &all_selection());
        assert_eq!(all.survival, 0.5);
        assert_eq!(surviving.episodes, 1);
        assert_eq!(surviving.survival, 1.0);
    }

    #[test]
    fn frame_weights_sum_to_one_and_follow_length() {
        let short = EpisodeRecord {
            frames: vec![frame(0.0, DVec3::ZERO); 10],
            survived: true,
        };
        let long = EpisodeRecord {
            frames: vec![frame(0.0, DVec3::ZERO); 30],
            survived: true,
        };
        let w = frame_weights(&[&short, &long]);
        assert_eq!(w.len(), 40);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // A 20 mm offset in the long episode and none in the short one average to 15 mm by frames.
        let long_off = EpisodeRecord {
            frames: (0..30).map(|_| frame(0.0, DVec3::new(0.02, 0.0, 0.0))).collect(),
            survived: true,
        };
        let m = tracking_metrics(&[&short, &long_off], &all_selection());
        assert!((m.g_mpjpe_mm - 15.0).abs() < 1e-9, "{}", m.g_mpjpe_mm);
    }

    #[test]
    fn joint_root_and_rotation_errors_on_known_values() {
        let mut f = frame(0.0, DVec3::ZERO);
        f.robot_q = vec![0.2, 0.0, 0.6];
        f.robot_root = Pose::new(
            f.reference_root.translation + DVec3::new(0.0, 0.0, 0.05),
            quat_from_rpy(0.1, 0.0, -0.3),
        );
        f.reference_root.rotation = DQuat::IDENTITY;
        f.robot_root_velocity = DVec3::new(0.5, 0.3, 0.4);
        let m = tracking_metrics(
            &[&EpisodeRecord {
                frames: vec![f],
                survived: true,
            }],
            &all_selection(),
        );
        assert!((m.lower_joint_rad - 0.15).abs() < 1e-12); // (|0.2-0.1| + |0-0.2|) / 2
        assert!((m.upper_joint_rad - 0.3).abs() < 1e-12);
        assert!((m.root_height_m - 0.05).abs() < 1e-12);
        assert!((m.root_vel_m_per_s - 0.5).abs() < 1e-12); // |(0, 0.3, 0.4)|
        assert!((m.root_roll_rad - 0.1).abs() < 1e-9 && (m.root_yaw_rad - 0.3).abs() < 1e-9);
    }

    #[test]
    fn velocity_and_acceleration_errors_by_finite_differences() {
        // The robot's first keypoint jitters +1 mm on odd frames: velocity error 1 mm/frame on every
        // difference, acceleration error 2 mm/frame² on every second difference (only keypoint 0 selected).
        let frames: Vec<TrackedFrame> = (0..5)
            .map(|i| {
                let mut f = frame(0.0, DVec3::ZERO);
                if i % 2 == 1 {
                    f.robot_keypoints[0].x += 0.001;
                }
                f
            })
            .collect();
        let sel = MetricSelection {
            keypoints: vec![0],
            upper_joints: vec![],
            lower_joints: vec![],
        };
        let m = tracking_metrics(&[&EpisodeRecord { frames, survived: true }], &sel);
        assert!((m.vel_mm_per_frame - 1.0).abs() < 1e-9, "{}", m.vel_mm_per_frame);
        assert!((m.acc_mm_per_frame2 - 2.0).abs() < 1e-9, "{}", m.acc_mm_per_frame2);
    }

    #[test]
    fn tracked_keypoint_selection_averages_over_those_keypoints_only() {
        // Keypoint 2 is 30 mm off, the others exact: over all four the error is 7.5 mm, over {2} 30 mm.
        let mut f = frame(0.0, DVec3::ZERO);
        f.robot_keypoints[2].z += 0.03;
        let episode = EpisodeRecord {
            frames: vec![f],
            survived: true,
        };
        let all = tracking_metrics(&[&episode], &all_selection());
        let tracked = tracking_metrics(
            &[&episode],
            &MetricSelection {
                keypoints: vec![2],
                ..all_selection()
            },
        );
        assert!((all.g_mpjpe_mm - 7.5).abs() < 1e-9, "{}", all.g_mpjpe_mm);
        assert!((tracked.g_mpjpe_mm - 30.0).abs() < 1e-9, "{}", tracked.g_mpjpe_mm);
        assert!((tracked.mpjpe_mm - 30.0).abs() < 1e-9, "{}", tracked.mpjpe_mm);
    }

    #[test]
    fn spread_over_seeds() {
        let (m, s) = mean_and_spread(&[1.0, 3.0]);
        assert_eq!((m, s), (2.0, 1.0));
    }
}
