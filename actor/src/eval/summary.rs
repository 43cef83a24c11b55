//! The metric columns of the paper's tables, and means and spreads over seeds.

use hover_core::metrics::{mean_and_spread, TrackingMetrics};

/// One metric of [`TrackingMetrics`]: its key, its table header, and how to read and write it.
#[derive(Clone, Copy)]
pub struct MetricColumn {
    /// Short machine name (CSV header).
    pub key: &'static str,
    /// The paper's name.
    pub header: &'static str,
    pub unit: &'static str,
    /// Survival is better high; every error is better low.
    pub higher_is_better: bool,
    /// A metric over keypoints, which has a tracked-keypoint variant (Table IV).
    pub keypoint: bool,
    pub get: fn(&TrackingMetrics) -> f64,
    pub set: fn(&mut TrackingMetrics, f64),
}

macro_rules! column {
    ($key:literal, $header:literal, $unit:literal, $higher:literal, $keypoint:literal, $field:ident) => {
        MetricColumn {
            key: $key,
            header: $header,
            unit: $unit,
            higher_is_better: $higher,
            keypoint: $keypoint,
            get: |m| m.$field,
            set: |m, v| m.$field = v,
        }
    };
}

/// The twelve columns of Table III, in its order.
pub const METRIC_COLUMNS: [MetricColumn; 12] = [
    column!("survival", "Survive", "%", true, false, survival),
    column!("g_mpjpe", "E_g-mpjpe", "mm", false, true, g_mpjpe_mm),
    column!("mpjpe", "E_mpjpe", "mm", false, true, mpjpe_mm),
    column!("acc", "E_acc", "mm/frame²", false, true, acc_mm_per_frame2),
    column!("vel", "E_vel", "mm/frame", false, true, vel_mm_per_frame),
    column!("upper_j", "E_upper-j", "rad", false, false, upper_joint_rad),
    column!("lower_j", "E_lower-j", "rad", false, false, lower_joint_rad),
    column!("root_vel", "E_root-vel", "m/s", false, false, root_vel_m_per_s),
    column!("root_h", "E_root-h", "m", false, false, root_height_m),
    column!("root_r", "E_root-r", "rad", false, false, root_roll_rad),
    column!("root_p", "E_root-p", "rad", false, false, root_pitch_rad),
    column!("root_y", "E_root-y", "rad", false, false, root_yaw_rad),
];

/// Field-wise mean and spread (population standard deviation) of `values`; counts are averaged too.
pub fn mean_and_spread_of(values: &[&TrackingMetrics]) -> (TrackingMetrics, TrackingMetrics) {
    let mut mean = TrackingMetrics::default();
    let mut spread = TrackingMetrics::default();
    for column in &METRIC_COLUMNS {
        let column_values: Vec<f64> = values.iter().map(|m| (column.get)(m)).collect();
        let (m, s) = mean_and_spread(&column_values);
        (column.set)(&mut mean, m);
        (column.set)(&mut spread, s);
    }
    let n = values.len().max(1);
    mean.episodes = values.iter().map(|m| m.episodes).sum::<usize>() / n;
    mean.frames = values.iter().map(|m| m.frames).sum::<usize>() / n;
    (mean, spread)
}
