//! A walking summary of a clip: how far the pelvis travels and how often the feet swap the lead.

use super::MotionClip;
use crate::robot::RobotModel;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitSummary {
    /// Horizontal pelvis displacement from the first frame to the last (m).
    pub travel: f64,
    /// Times the leading foot (the one further along the direction of travel) changes.
    pub lead_changes: usize,
    /// Times the higher foot changes (ignoring differences under 2 cm).
    pub lift_changes: usize,
}

/// Summarises the feet of `model` (its first two feet, left then right) over the clip.
pub fn gait_summary(model: &RobotModel, clip: &MotionClip) -> GaitSummary {
    let roots = &clip.frames().root_positions;
    let displacement = (*roots.last().expect("clips have frames") - roots[0]).truncate();
    let direction = displacement.try_normalize().unwrap_or(glam::DVec2::X);
    let feet: Vec<usize> = model
        .feet
        .iter()
        .filter_map(|&b| model.keypoints.iter().position(|k| k.body == b))
        .collect();
    let (mut lead_changes, mut lift_changes) = (0, 0);
    if let [left, right, ..] = feet[..] {
        let mut lead_sign = 0.0;
        let mut lift_sign = 0.0;
        for i in 0..clip.num_frames() {
            let k = clip.keypoint_positions(i);
            let ahead = (k[left] - k[right]).truncate().dot(direction);
            // A 3 cm dead band keeps jitter at the crossing from counting as a swap.
            if ahead.abs() > 0.03 {
                let sign = ahead.signum();
                lead_changes += (lead_sign != 0.0 && sign != lead_sign) as usize;
                lead_sign = sign;
            }
            let higher = k[left].z - k[right].z;
            if higher.abs() > 0.02 {
                let sign = higher.signum();
                lift_changes += (lift_sign != 0.0 && sign != lift_sign) as usize;
                lift_sign = sign;
            }
        }
    }
    GaitSummary {
        travel: displacement.length(),
        lead_changes,
        lift_changes,
    }
}
