//! Number formatting shared by `eval.md` and the report's tables: the paper's style, value ± spread.

use hover_actor::eval::MetricColumn;
use hover_core::metrics::TrackingMetrics;

/// A value with three significant digits (at least one decimal below 100), as the paper's tables.
pub fn significant(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let magnitude = if v == 0.0 { 0 } else { v.abs().log10().floor() as i32 };
    let decimals = (2 - magnitude).clamp(0, 6) as usize;
    format!("{v:.decimals$}")
}

/// The value of `column`: survival as a percentage, the rest with three significant digits.
pub fn value(column: &MetricColumn, m: &TrackingMetrics) -> String {
    let v = (column.get)(m);
    if column.key == "survival" {
        format!("{:.1}%", v * 100.0)
    } else {
        significant(v)
    }
}

/// `value ±spread`, in bold when `best`; `–` where there is nothing to average (no episode, or no
/// frame for a tracking error: e.g. the surviving episodes when none survived).
pub fn cell(column: &MetricColumn, mean: &TrackingMetrics, spread: &TrackingMetrics, best: bool) -> String {
    if is_empty(column, mean) {
        return "–".into();
    }
    let s = (column.get)(spread);
    let spread = if column.key == "survival" {
        format!("{:.3}", s * 100.0)
    } else {
        format!("{s:.3}")
    };
    let text = format!("{} ±{spread}", value(column, mean));
    if best {
        format!("**{text}**")
    } else {
        text
    }
}

/// A Markdown header row and separator for `first` and the columns' names with their directions.
pub fn header_row(first: &str, columns: &[&MetricColumn]) -> String {
    let names: Vec<String> = columns
        .iter()
        .map(|c| format!("{} {}", c.header, if c.higher_is_better { "↑" } else { "↓" }))
        .collect();
    format!(
        "| {first} | {} |\n|---|{}\n",
        names.join(" | "),
        "---|".repeat(columns.len())
    )
}

/// Whether `m` has nothing to average for `column` (no episode for survival, no frame for an error).
pub fn is_empty(column: &MetricColumn, m: &TrackingMetrics) -> bool {
    if column.key == "survival" {
        m.episodes == 0
    } else {
        m.frames == 0
    }
}
