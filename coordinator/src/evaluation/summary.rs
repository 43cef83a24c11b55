//! The Markdown summary of one evaluation (`eval.md`).

use std::fmt::Write;

use hover_actor::eval::METRIC_COLUMNS;
use hover_core::metrics::TrackingMetrics;

use super::format::{cell, header_row};
use super::EvalFile;

/// Every mode's metrics (all episodes, all keypoints; then tracked keypoints) and the switches.
pub fn eval_markdown(file: &EvalFile) -> String {
    let r = &file.results;
    let mut md = String::new();
    let _ = writeln!(md, "# Evaluation: {} ({})\n", r.label, file.role.name());
    let _ = writeln!(
        md,
        "Policy `{}` on the {:?} observation; {} clips played once each from their start; seeds {:?}; \
         domain randomisation {}; {}.\n",
        file.policy,
        r.policy_input,
        r.clips.len(),
        r.seeds,
        if r.randomized { "on" } else { "off" },
        match r.max_clip_seconds {
            Some(s) => format!("at most {s} s of each clip"),
            None => "whole clips".into(),
        }
    );
    for (title, pick) in [
        (
            "All episodes, all keypoints",
            (|m: &hover_actor::eval::MetricSet| Some(&m.all)) as fn(&_) -> Option<&TrackingMetrics>,
        ),
        ("Surviving episodes, all keypoints", |m| Some(&m.surviving)),
        ("All episodes, the mode's tracked keypoints", |m| m.tracked_all.as_ref()),
    ] {
        let _ = writeln!(md, "## {title}\n");
        md.push_str(&header_row("Mode", &METRIC_COLUMNS.iter().collect::<Vec<_>>()));
        for mode in &r.modes {
            let (Some(mean), Some(spread)) = (pick(&mode.summary.mean), pick(&mode.summary.spread)) else {
                continue;
            };
            let cells: Vec<String> = METRIC_COLUMNS.iter().map(|c| cell(c, mean, spread, false)).collect();
            let _ = writeln!(md, "| {} | {} |", mode.mode, cells.join(" | "));
        }
        md.push('\n');
    }
    if !r.switches.is_empty() {
        md.push_str("## Mode switches\n\n");
        md.push_str(
            "Windows of the given length before and after each switch (all keypoints). Survival before: \
             clips still running at the switch; after: of those, the ones that did not fail in the window.\n\n",
        );
        md.push_str(
            "| Switch | at | window (s) | Survive before | Survive after | E_g-mpjpe before | E_g-mpjpe after \
             | E_mpjpe before | E_mpjpe after | E_upper-j before | E_upper-j after |\n",
        );
        md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for s in &r.switches {
            let pair = |column: usize| {
                let c = &METRIC_COLUMNS[column];
                (
                    cell(c, &s.before_mean, &s.before_spread, false),
                    cell(c, &s.after_mean, &s.after_spread, false),
                )
            };
            let (sb, sa) = pair(0);
            let (gb, ga) = pair(1);
            let (mb, ma) = pair(2);
            let (ub, ua) = pair(5);
            let _ = writeln!(
                md,
                "| {} → {} | {:.0}% | {} | {sb} | {sa} | {gb} | {ga} | {mb} | {ma} | {ub} | {ua} |",
                s.from,
                s.to,
                s.at_fraction * 100.0,
                s.window_s
            );
        }
        md.push('\n');
    }
    md.push_str(
        "## Episodes per clip (first seed)\n\n| Mode | survived | ended early (clip: reason) |\n|---|---|---|\n",
    );
    for mode in &r.modes {
        if let Some(seed) = mode.seeds.first() {
            let survived = seed.episodes.iter().filter(|e| e.survived).count();
            let failed: Vec<String> = seed
                .episodes
                .iter()
                .filter(|e| !e.survived)
                .map(|e| format!("{}: {}", e.clip, e.end))
                .collect();
            let _ = writeln!(
                md,
                "| {} | {survived}/{} | {} |",
                mode.mode,
                seed.episodes.len(),
                failed.join(", ")
            );
        }
    }
    md
}
