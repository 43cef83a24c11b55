//! The tables in the layout of the paper's Tables III (all metrics, all keypoints) and IV (keypoint
//! metrics over the mode's tracked keypoints), as Markdown and as CSV.

use std::fmt::Write;
use std::path::PathBuf;

use hover_actor::eval::{MetricColumn, METRIC_COLUMNS};
use hover_core::metrics::TrackingMetrics;

use super::comparison::{display_mode, Comparison, Row, View};
use hover_coordinator::evaluation::format::{cell, header_row, is_empty};
use hover_coordinator::evaluation::Role;

/// Modes of Table IV, reported on their tracked keypoints.
const TABLE_IV_MODES: [&str; 4] = ["left_hand", "right_hand", "two_hands", "head"];

fn mode_description(mode: &str) -> &'static str {
    match mode {
        "exbody" => "Upper: joint angle tracking, Lower: root tracking",
        "humanplus" => "Upper: joint angle tracking, Lower: joint angle and root tracking",
        "h2o" => {
            "Upper: kinematic position tracking (shoulders, elbows, hands), Lower: kinematic position tracking (ankles)"
        }
        "omnih2o" => "Upper: kinematic position tracking (head, hands), Lower: N/A",
        "left_hand" => "Upper: kinematic position tracking (left hand), Lower: N/A",
        "right_hand" => "Upper: kinematic position tracking (right hand), Lower: N/A",
        "two_hands" => "Upper: kinematic position tracking (both hands), Lower: N/A",
        "head" => "Upper: kinematic position tracking (head), Lower: N/A",
        _ => "",
    }
}

/// For each row, which of `columns` it is best in among `values` (rows × columns of means); nothing is
/// bold in a group of one.
fn best_marks(values: &[Vec<f64>], columns: &[&MetricColumn]) -> Vec<Vec<bool>> {
    let mut marks = vec![vec![false; columns.len()]; values.len()];
    if values.len() < 2 {
        return marks;
    }
    for (c, column) in columns.iter().enumerate() {
        let candidates = values.iter().map(|r| r[c]).filter(|v| v.is_finite());
        let best = if column.higher_is_better {
            candidates.fold(f64::NEG_INFINITY, f64::max)
        } else {
            candidates.fold(f64::INFINITY, f64::min)
        };
        for (r, row) in values.iter().enumerate() {
            marks[r][c] = row[c].is_finite() && (row[c] - best).abs() <= 1e-12 * best.abs().max(1.0);
        }
    }
    marks
}

/// One group of rows: cells with the best in bold, and how many columns the generalist wins.
fn group_rows(
    md: &mut String,
    rows: &[(String, &TrackingMetrics, &TrackingMetrics)],
    columns: &[&MetricColumn],
) -> Option<usize> {
    // A cell with nothing to average ("–") takes no part in the comparison.
    let values: Vec<Vec<f64>> = rows
        .iter()
        .map(|(_, mean, _)| {
            columns
                .iter()
                .map(|c| if is_empty(c, mean) { f64::NAN } else { (c.get)(mean) })
                .collect()
        })
        .collect();
    let marks = best_marks(&values, columns);
    for ((method, mean, spread), marks) in rows.iter().zip(&marks) {
        let cells: Vec<String> = columns
            .iter()
            .zip(marks)
            .map(|(c, &best)| cell(c, mean, spread, best))
            .collect();
        let _ = writeln!(md, "| {method} | {} |", cells.join(" | "));
    }
    let generalist = rows.iter().position(|(m, _, _)| m == "HOVER (Ours)")?;
    (rows.len() > 1).then(|| marks[generalist].iter().filter(|&&b| b).count())
}

fn empty_row(md: &mut String, method: &str, columns: usize) {
    let _ = writeln!(md, "| {method} | {} |", vec!["–"; columns].join(" | "));
}

/// The Markdown report: Table III and IV layouts, the charts, the generalist's mode switches and the
/// sources.
pub fn report_markdown(comparison: &Comparison, charts: &[PathBuf]) -> String {
    let view = comparison.view;
    let g = &comparison.generalist.results;
    let mut md = String::new();
    md.push_str("# HOVER evaluation report\n\n");
    let _ = writeln!(
        md,
        "{} clips, each played once from its start per mode; mean ±spread (population standard deviation) \
         over seeds {:?}; {} episodes; domain randomisation {}{}. **Bold**: best of its mode's rows in \
         that column.\n",
        g.clips.len(),
        g.seeds,
        match view {
            View::All => "all",
            View::Surviving => "surviving",
        },
        if g.randomized { "on" } else { "off" },
        g.max_clip_seconds
            .map(|s| format!("; at most {s} s of each clip"))
            .unwrap_or_default()
    );

    md.push_str("## Table III layout: all metrics, all keypoints\n\n");
    let all: Vec<&MetricColumn> = METRIC_COLUMNS.iter().collect();
    md.push_str(&header_row("Method", &all));
    if let Some(oracle) = comparison.oracle_row() {
        let (mean, spread) = oracle.all_keypoints(view);
        group_rows(&mut md, &[(oracle.method.clone(), mean, spread)], &all);
    }
    let mut wins = Vec::new();
    for mode in comparison.modes() {
        let _ = writeln!(
            md,
            "| **{} Mode** – {} |{}",
            display_mode(mode),
            mode_description(mode),
            " |".repeat(all.len())
        );
        let rows = comparison.group(mode);
        if comparison.specialist_row(mode).is_none() {
            empty_row(&mut md, &format!("{} (Specialist)", display_mode(mode)), all.len());
        }
        let cells: Vec<_> = rows
            .iter()
            .map(|r| {
                let (mean, spread) = r.all_keypoints(view);
                (r.method.clone(), mean, spread)
            })
            .collect();
        if let Some(n) = group_rows(&mut md, &cells, &all) {
            wins.push(format!("{}: {n}/{}", display_mode(mode), all.len()));
        }
        if comparison.generalist_row(mode).is_none() {
            empty_row(&mut md, "HOVER (Ours)", all.len());
        }
    }
    if !wins.is_empty() {
        let _ = writeln!(md, "\nColumns in which HOVER is best, per mode: {}.", wins.join(", "));
    }

    md.push_str("\n## Table IV layout: keypoint metrics over the mode's tracked keypoints\n\n");
    let keypoint: Vec<&MetricColumn> = METRIC_COLUMNS.iter().filter(|c| c.keypoint).collect();
    let names: Vec<String> = keypoint.iter().map(|c| format!("{}-mode ↓", c.header)).collect();
    let _ = writeln!(
        md,
        "| Method | {} |\n|---|{}",
        names.join(" | "),
        "---|".repeat(keypoint.len())
    );
    for mode in TABLE_IV_MODES {
        let _ = writeln!(
            md,
            "| **{} Mode** – {} |{}",
            display_mode(mode),
            mode_description(mode),
            " |".repeat(keypoint.len())
        );
        let rows: Vec<Row<'_>> = comparison.group(mode);
        if comparison.specialist_row(mode).is_none() {
            empty_row(&mut md, "Specialist", keypoint.len());
        }
        let cells: Vec<_> = rows
            .iter()
            .filter_map(|r| {
                r.tracked_keypoints(view).map(|(mean, spread)| {
                    let method = if r.method.ends_with("(Specialist)") {
                        "Specialist".to_string()
                    } else {
                        r.method.clone()
                    };
                    (method, mean, spread)
                })
            })
            .collect();
        group_rows(&mut md, &cells, &keypoint);
        if comparison.generalist_row(mode).is_none() {
            empty_row(&mut md, "HOVER (Ours)", keypoint.len());
        }
    }

    if !charts.is_empty() {
        md.push_str("\n## Radar charts (Figures 3 and 4 layouts)\n\n");
        md.push_str(
            "Each axis is an error scaled as (E_max − E) / (E_max − E_min) over the policies and modes of the \
             chart, drawn from 20 % (worst) to 100 % (best) of the radius: larger webs track better.\n\n",
        );
        for chart in charts {
            let name = chart.file_name().map(|n| n.to_string_lossy()).unwrap_or_default();
            let _ = writeln!(md, "![{name}]({name})\n");
        }
    }

    if !g.switches.is_empty() {
        md.push_str("## Mode switches (generalist)\n\n");
        md.push_str(
            "| Switch | Survive before | Survive after | E_g-mpjpe before | E_g-mpjpe after | E_mpjpe before | E_mpjpe after |\n\
             |---|---|---|---|---|---|---|\n",
        );
        for s in &g.switches {
            let c = |i: usize, mean, spread| cell(&METRIC_COLUMNS[i], mean, spread, false);
            let _ = writeln!(
                md,
                "| {} → {} at {:.0}%, ±{} s | {} | {} | {} | {} | {} | {} |",
                display_mode(&s.from),
                display_mode(&s.to),
                s.at_fraction * 100.0,
                s.window_s,
                c(0, &s.before_mean, &s.before_spread),
                c(0, &s.after_mean, &s.after_spread),
                c(1, &s.before_mean, &s.before_spread),
                c(1, &s.after_mean, &s.after_spread),
                c(2, &s.before_mean, &s.before_spread),
                c(2, &s.after_mean, &s.after_spread),
            );
        }
        md.push('\n');
    }

    md.push_str("## Sources\n\n| Role | Label | Policy | Modes | Clips | Seeds |\n|---|---|---|---|---|---|\n");
    let files = std::iter::once(&comparison.generalist)
        .chain(&comparison.specialists)
        .chain(&comparison.multimode)
        .chain(&comparison.oracle);
    for f in files {
        let modes: Vec<&str> = f.results.modes.iter().map(|m| m.mode.as_str()).collect();
        let _ = writeln!(
            md,
            "| {} | {} | `{}` | {} | {} | {:?} |",
            f.role.name(),
            f.results.label,
            f.policy,
            modes.join(", "),
            f.results.clips.len(),
            f.results.seeds
        );
    }
    md
}

/// Every row of both tables in every view present, one line each, with means and spreads.
pub fn report_csv(comparison: &Comparison) -> String {
    let mut csv = String::from("mode,method,role,label,view,keypoints,episodes,frames");
    for c in &METRIC_COLUMNS {
        let _ = write!(csv, ",{},{}_spread", c.key, c.key);
    }
    csv.push('\n');
    let mut line = |mode: &str,
                    row: &Row<'_>,
                    role: Role,
                    view: &str,
                    keypoints: &str,
                    mean: &TrackingMetrics,
                    spread: &TrackingMetrics| {
        let _ = write!(
            csv,
            "{mode},{},{},{},{view},{keypoints},{},{}",
            quote(&row.method),
            serde_json::to_value(role)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default(),
            quote(row.label),
            mean.episodes,
            mean.frames
        );
        for c in &METRIC_COLUMNS {
            let _ = write!(csv, ",{},{}", (c.get)(mean), (c.get)(spread));
        }
        csv.push('\n');
    };
    let mut emit = |mode: &str, row: Row<'_>, role: Role| {
        let s = &row.evaluation.summary;
        line(mode, &row, role, "all", "all", &s.mean.all, &s.spread.all);
        line(
            mode,
            &row,
            role,
            "surviving",
            "all",
            &s.mean.surviving,
            &s.spread.surviving,
        );
        if let (Some(m), Some(sp)) = (&s.mean.tracked_all, &s.spread.tracked_all) {
            line(mode, &row, role, "all", "tracked", m, sp);
        }
        if let (Some(m), Some(sp)) = (&s.mean.tracked_surviving, &s.spread.tracked_surviving) {
            line(mode, &row, role, "surviving", "tracked", m, sp);
        }
    };
    if let Some(row) = comparison.oracle_row() {
        emit("oracle", row, Role::Oracle);
    }
    for mode in comparison.modes() {
        if let Some(row) = comparison.specialist_row(mode) {
            emit(mode, row, Role::Specialist);
        }
        for row in comparison.multimode_rows(mode) {
            emit(mode, row, Role::MultimodeRl);
        }
        if let Some(row) = comparison.generalist_row(mode) {
            emit(mode, row, Role::Generalist);
        }
    }
    csv
}

fn quote(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}
