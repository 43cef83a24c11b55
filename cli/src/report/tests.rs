//! The report from hand-made evaluations with known values.

use hover_actor::eval::{table_modes, EvalResults, MetricSet, ModeEvaluation, PolicyInput, Spread};
use hover_core::metrics::TrackingMetrics;

use super::radar::{RADAR_COLUMNS, RADAR_PANEL, RADAR_ROWS};
use super::*;
use hover_coordinator::evaluation::{EvalFile, Role};

fn metrics(error_scale: f64) -> TrackingMetrics {
    TrackingMetrics {
        episodes: 4,
        frames: 400,
        survival: 1.0 / error_scale.max(1.0),
        g_mpjpe_mm: 100.0 * error_scale,
        mpjpe_mm: 50.0 * error_scale,
        acc_mm_per_frame2: 2.0 * error_scale,
        vel_mm_per_frame: 5.0 * error_scale,
        upper_joint_rad: 0.15 * error_scale,
        lower_joint_rad: 0.2 * error_scale,
        root_vel_m_per_s: 0.4 * error_scale,
        root_height_m: 0.06 * error_scale,
        root_roll_rad: 0.06 * error_scale,
        root_pitch_rad: 0.08 * error_scale,
        root_yaw_rad: 0.3 * error_scale,
    }
}

fn mode_evaluation(mode: &str, error_scale: f64, tracked: bool) -> ModeEvaluation {
    let set = |m: TrackingMetrics| MetricSet {
        all: m.clone(),
        surviving: m.clone(),
        tracked_all: tracked.then(|| m.clone()),
        tracked_surviving: tracked.then_some(m),
    };
    ModeEvaluation {
        mode: mode.into(),
        tracked_keypoints: Vec::new(),
        summary: Spread {
            mean: set(metrics(error_scale)),
            spread: set(metrics(0.01)),
        },
        seeds: Vec::new(),
    }
}

fn eval_file(role: Role, label: &str, modes: &[&str], error_scale: f64) -> EvalFile {
    EvalFile {
        role,
        policy: format!("{label}/policy.safetensors"),
        results: EvalResults {
            label: label.into(),
            policy_input: PolicyInput::Student,
            clips: vec!["a".into(), "b".into()],
            seeds: vec![0, 1],
            randomized: false,
            max_clip_seconds: None,
            modes: modes
                .iter()
                .map(|m| mode_evaluation(m, error_scale, !matches!(*m, "exbody" | "humanplus")))
                .collect(),
            switches: Vec::new(),
        },
    }
}

/// A generalist at half the specialists' errors, a specialist per mode and a multi-mode baseline.
fn comparison() -> Comparison {
    let modes: Vec<&str> = table_modes().iter().map(|m| m.name()).collect();
    let mut files = vec![eval_file(Role::Generalist, "hover", &modes, 1.0)];
    for mode in &modes {
        files.push(eval_file(Role::Specialist, &format!("spec_{mode}"), &[mode], 2.0));
    }
    files.push(eval_file(Role::MultimodeRl, "mmrl", &modes, 3.0));
    Comparison::new(files, View::All).unwrap()
}

#[test]
fn markdown_has_every_mode_row_and_bold_marks_the_best() {
    let md = report_markdown(&comparison(), &[]);
    for name in [
        "ExBody",
        "HumanPlus",
        "H2O",
        "OmniH2O",
        "Left Hand",
        "Right Hand",
        "Two Hands",
        "Head",
    ] {
        assert!(md.contains(&format!("| **{name} Mode** –")), "no {name} group");
        assert!(
            md.contains(&format!("| {name} (Specialist) |")),
            "no {name} specialist row"
        );
    }
    // Eight Table III groups plus four Table IV groups, each with a generalist row.
    assert_eq!(md.matches("| HOVER (Ours) |").count(), 12);
    // The generalist has the lower errors: its E_g-mpjpe is bold, the specialist's (200) is not.
    assert!(
        md.contains("| HOVER (Ours) | **100.0% ±100.000** | **100 ±1.000** | **50.0 ±0.500** |"),
        "{md}"
    );
    assert!(md.contains("| 200 ±1.000 |"));
    assert!(!md.contains("**200"));
    assert!(md.contains("Columns in which HOVER is best, per mode: ExBody: 12/12"));
}

#[test]
fn a_view_without_frames_reads_as_a_dash_not_a_zero_error() {
    let mut c = comparison();
    let fell = |m: &mut TrackingMetrics| {
        *m = TrackingMetrics {
            episodes: 0,
            ..TrackingMetrics::default()
        }
    };
    for mode in &mut c.generalist.results.modes {
        fell(&mut mode.summary.mean.surviving);
    }
    c.view = View::Surviving;
    let md = report_markdown(&c, &[]);
    assert!(md.contains("| HOVER (Ours) | – | – | – |"), "{md}");
    // The empty generalist takes no part: the specialist (errors 2×) beats multi-mode RL (3×).
    assert!(
        md.contains("| ExBody (Specialist) | **50.0% ±100.000** | **200 ±1.000** |"),
        "{md}"
    );
}

#[test]
fn csv_has_a_line_per_row_and_view() {
    let csv = report_csv(&comparison());
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("mode,method,role,label,view,keypoints,episodes,frames,survival,survival_spread"));
    // 8 modes × 3 policies × 2 views, plus the tracked views of the 6 keypoint modes × 3 × 2.
    assert_eq!(lines.len() - 1, 8 * 3 * 2 + 6 * 3 * 2);
    assert!(lines
        .iter()
        .any(|l| l.starts_with("h2o,HOVER (Ours),generalist,hover,all,tracked,4,400,1,")));
}

#[test]
fn radar_pngs_decode_with_the_expected_size_and_the_policies_colours() {
    let c = comparison();
    for bytes in [radar_specialists_png(&c).unwrap(), radar_multimode_png(&c).unwrap()] {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut pixels).unwrap();
        assert_eq!(
            (info.width, info.height),
            (RADAR_COLUMNS * RADAR_PANEL, 50 + RADAR_ROWS * RADAR_PANEL + 50)
        );
        assert_eq!(info.color_type, png::ColorType::Rgb);
        let has = |rgb: [u8; 3]| pixels.chunks_exact(3).any(|p| p == rgb);
        assert!(has([34, 139, 34]), "the generalist's outline is drawn");
        assert!(has([255, 255, 255]) && has([30, 30, 30]), "background and text");
    }
}

#[test]
fn write_report_writes_markdown_csv_and_charts() {
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(&comparison(), dir.path()).unwrap();
    assert_eq!(files.charts.len(), 2);
    let md = std::fs::read_to_string(&files.markdown).unwrap();
    assert!(md.contains("![radar_specialists.png](radar_specialists.png)"));
    assert!(files.csv.is_file());
}

#[test]
fn a_specialist_with_several_modes_or_no_generalist_is_an_error() {
    let two = eval_file(Role::Specialist, "spec", &["exbody", "h2o"], 1.0);
    let general = eval_file(Role::Generalist, "hover", &["exbody"], 1.0);
    let e = Comparison::new(vec![general, two], View::All).err().unwrap();
    assert!(e.to_string().contains("own mode only"), "{e}");
    let e = Comparison::new(vec![eval_file(Role::Specialist, "s", &["h2o"], 1.0)], View::All)
        .err()
        .unwrap();
    assert!(e.to_string().contains("no generalist"), "{e}");
}
