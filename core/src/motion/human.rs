//! A human (or any source) skeleton's motion as world joint positions per frame, in the source's own
//! axes and units. Every source format (BVH, DeepMimic) is read into this; retargeting reads only this.

use crate::math::DVec3;

#[derive(Clone, Debug, PartialEq)]
pub struct HumanMotion {
    /// Where the motion came from (a file path), for messages.
    pub source: String,
    pub joint_names: Vec<String>,
    /// Parent of each joint (`None` for the root), parents before children.
    pub parents: Vec<Option<usize>>,
    /// Time of each frame in seconds, increasing.
    pub times: Vec<f64>,
    /// `positions[frame][joint]`, world frame of the source.
    pub positions: Vec<Vec<DVec3>>,
    /// The motion is a cycle (DeepMimic `"Loop": "wrap"`).
    pub looping: bool,
}

impl HumanMotion {
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0) - self.times.first().copied().unwrap_or(0.0)
    }

    /// Joint positions at time `t` (seconds from the first frame), linearly interpolated, clamped to the
    /// ends.
    pub fn positions_at(&self, t: f64) -> Vec<DVec3> {
        let t = t + self.times[0];
        let upper = self.times.partition_point(|&x| x <= t);
        if upper == 0 {
            return self.positions[0].clone();
        }
        if upper >= self.times.len() {
            return self.positions[self.times.len() - 1].clone();
        }
        let (i0, i1) = (upper - 1, upper);
        let span = self.times[i1] - self.times[i0];
        let a = if span > 0.0 { (t - self.times[i0]) / span } else { 0.0 };
        self.positions[i0]
            .iter()
            .zip(&self.positions[i1])
            .map(|(p, q)| p.lerp(*q, a))
            .collect()
    }
}
