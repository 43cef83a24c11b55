//! Radar charts like the paper's Figures 3 (generalist against each mode's specialist) and 4
//! (generalist against multi-mode RL): one panel per mode, each axis an error scaled over the chart's
//! policies and modes so that a larger web is better.

use hover_core::metrics::TrackingMetrics;

use super::canvas::{Canvas, Rgb};
use super::comparison::{display_mode, Comparison};

/// Side of one mode's square panel, in pixels.
pub const RADAR_PANEL: u32 = 360;
/// Panels per row and rows: the eight table modes.
pub const RADAR_COLUMNS: u32 = 4;
pub const RADAR_ROWS: u32 = 2;
const TITLE_BAND: u32 = 50;
const LEGEND_BAND: u32 = 50;
/// Radius fraction at which the worst value of an axis is drawn (the best is at the full radius).
const WORST_RADIUS: f64 = 0.2;

const GREEN: Rgb = [34, 139, 34];
const BLUE: Rgb = [30, 90, 200];
const PURPLE: Rgb = [128, 60, 170];
const GRID: Rgb = [205, 205, 205];
const INK: Rgb = [30, 30, 30];

struct Axis {
    label: &'static str,
    error: fn(&TrackingMetrics) -> f64,
}

fn root_rotation(m: &TrackingMetrics) -> f64 {
    (m.root_roll_rad + m.root_pitch_rad + m.root_yaw_rad) / 3.0
}

const UPPER_JOINT: Axis = Axis {
    label: "upper joint",
    error: |m| m.upper_joint_rad,
};
const LOWER_JOINT: Axis = Axis {
    label: "lower joint",
    error: |m| m.lower_joint_rad,
};
const GLOBAL_POSITION: Axis = Axis {
    label: "global pos",
    error: |m| m.g_mpjpe_mm,
};
const LOCAL_POSITION: Axis = Axis {
    label: "local pos",
    error: |m| m.mpjpe_mm,
};
const ROOT_VELOCITY: Axis = Axis {
    label: "root vel",
    error: |m| m.root_vel_m_per_s,
};
const ROOT_ROTATION: Axis = Axis {
    label: "root rot",
    error: root_rotation,
};

/// Figure 3's metrics: joints, global and local body positions, root velocity and rotation.
const SPECIALIST_AXES: [Axis; 6] = [
    UPPER_JOINT,
    LOWER_JOINT,
    GLOBAL_POSITION,
    LOCAL_POSITION,
    ROOT_VELOCITY,
    ROOT_ROTATION,
];

/// Figure 4's metrics: root orientation, upper joints, local and global body positions.
const MULTIMODE_AXES: [Axis; 4] = [ROOT_ROTATION, UPPER_JOINT, LOCAL_POSITION, GLOBAL_POSITION];

/// One policy's metrics per mode (None where it has no evaluation of that mode).
struct Series<'a> {
    name: String,
    color: Rgb,
    per_mode: Vec<Option<&'a TrackingMetrics>>,
}

/// Figure 3: the generalist (green) against each mode's specialist (blue).
pub fn radar_specialists_png(comparison: &Comparison) -> Result<Vec<u8>, png::EncodingError> {
    let modes = comparison.modes();
    let view = comparison.view;
    let specialists = Series {
        name: "Specialists".into(),
        color: BLUE,
        per_mode: modes
            .iter()
            .map(|m| comparison.specialist_row(m).map(|r| r.all_keypoints(view).0))
            .collect(),
    };
    let generalist = generalist_series(comparison);
    radar(
        "Generalist vs specialists",
        &SPECIALIST_AXES,
        &[specialists, generalist],
        &modes,
    )
}

/// Figure 4: the generalist (green) against the first multi-mode RL baseline (purple).
pub fn radar_multimode_png(comparison: &Comparison) -> Result<Vec<u8>, png::EncodingError> {
    let modes = comparison.modes();
    let view = comparison.view;
    let baseline = Series {
        name: comparison.multimode.first().map_or_else(
            || "Multi-mode RL".into(),
            |f| format!("Multi-mode RL ({})", f.results.label),
        ),
        color: PURPLE,
        per_mode: modes
            .iter()
            .map(|m| comparison.multimode_rows(m).first().map(|r| r.all_keypoints(view).0))
            .collect(),
    };
    radar(
        "HOVER vs multi-mode RL",
        &MULTIMODE_AXES,
        &[baseline, generalist_series(comparison)],
        &modes,
    )
}

fn generalist_series(comparison: &Comparison) -> Series<'_> {
    Series {
        name: "HOVER (generalist)".into(),
        color: GREEN,
        per_mode: comparison
            .modes()
            .iter()
            .map(|m| comparison.generalist_row(m).map(|r| r.all_keypoints(comparison.view).0))
            .collect(),
    }
}

fn radar(title: &str, axes: &[Axis], series: &[Series<'_>], modes: &[&str]) -> Result<Vec<u8>, png::EncodingError> {
    let width = RADAR_COLUMNS * RADAR_PANEL;
    let height = TITLE_BAND + RADAR_ROWS * RADAR_PANEL + LEGEND_BAND;
    let mut canvas = Canvas::new(width, height, [255, 255, 255]);
    canvas.text_centered(f64::from(width) / 2.0, 14.0, title, 3, INK);

    // Each axis is scaled over every policy and mode of the chart.
    let ranges: Vec<(f64, f64)> = axes
        .iter()
        .map(|axis| {
            let values = series
                .iter()
                .flat_map(|s| s.per_mode.iter().flatten().map(|m| (axis.error)(m)))
                .filter(|v| v.is_finite());
            values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
        })
        .collect();
    let score = |axis: usize, e: f64| {
        let (lo, hi) = ranges[axis];
        if hi > lo {
            (hi - e) / (hi - lo)
        } else {
            1.0
        }
    };

    for (panel, mode) in modes.iter().enumerate() {
        let col = panel as u32 % RADAR_COLUMNS;
        let row = panel as u32 / RADAR_COLUMNS;
        let cx = f64::from(col * RADAR_PANEL) + f64::from(RADAR_PANEL) / 2.0;
        let cy = f64::from(TITLE_BAND + row * RADAR_PANEL) + f64::from(RADAR_PANEL) / 2.0 + 12.0;
        let radius = f64::from(RADAR_PANEL) * 0.3;
        let point = |axis: usize, r: f64| {
            let angle = -std::f64::consts::FRAC_PI_2 + axis as f64 * std::f64::consts::TAU / axes.len() as f64;
            (cx + r * angle.cos(), cy + r * angle.sin())
        };
        canvas.text_centered(cx, cy - radius - 52.0, display_mode(mode), 2, INK);
        for ring in 1..=5 {
            let r = radius * f64::from(ring) / 5.0;
            let ring_points: Vec<_> = (0..axes.len()).map(|a| point(a, r)).collect();
            canvas.polygon_outline(&ring_points, 1.0, GRID);
        }
        for (a, axis) in axes.iter().enumerate() {
            canvas.line((cx, cy), point(a, radius), 1.0, GRID);
            // A label on a horizontal axis sits above its end, clear of the web and of the next panel.
            let (lx, ly) = point(a, radius + 18.0);
            let horizontal = (ly - cy).abs() < 1.0;
            let (lx, ly) = if horizontal { point(a, radius) } else { (lx, ly) };
            canvas.text_centered(lx, ly - if horizontal { 16.0 } else { 4.0 }, axis.label, 1, INK);
        }
        for s in series {
            let Some(metrics) = s.per_mode[panel] else {
                continue;
            };
            let web: Vec<_> = axes
                .iter()
                .enumerate()
                .map(|(a, axis)| {
                    let v = score(a, (axis.error)(metrics));
                    let v = if v.is_finite() { v } else { 0.0 };
                    point(a, radius * (WORST_RADIUS + (1.0 - WORST_RADIUS) * v))
                })
                .collect();
            canvas.fill_polygon(&web, s.color, 0.22);
            canvas.polygon_outline(&web, 2.0, s.color);
        }
    }

    let legend_y = f64::from(TITLE_BAND + RADAR_ROWS * RADAR_PANEL) + 16.0;
    let mut x = 40.0;
    for s in series {
        canvas.fill_polygon(
            &[
                (x, legend_y),
                (x + 24.0, legend_y),
                (x + 24.0, legend_y + 16.0),
                (x, legend_y + 16.0),
            ],
            s.color,
            0.8,
        );
        canvas.text(x + 34.0, legend_y, &s.name, 2, INK);
        x += 34.0 + s.name.len() as f64 * 16.0 + 60.0;
    }
    canvas.to_png()
}
