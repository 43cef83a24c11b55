//! A scripted timeline of command-mode switches, read from TOML:
//!
//! ```toml
//! end = 12.0            # optional: when the script stops (s)
//!
//! [[segment]]
//! start = 0.0
//! mode = "humanplus"
//!
//! [[segment]]
//! start = 4.0
//! mode = "left_hand"
//! ```
//!
//! Segments start at 0, in strictly increasing order; each lasts until the next one starts. Mode names
//! are those of [`NamedMode::name`], in any ASCII case.

use serde::Deserialize;
use toml::Spanned;

use hover_core::command::NamedMode;

/// Errors of a timeline file, each naming the file and, where it has one, the line and field.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TimelineError {
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}:{line}: {field}: {message}")]
    Invalid {
        file: String,
        line: usize,
        field: String,
        message: String,
    },
    #[error("{file}: {message}")]
    Empty { file: String, message: String },
}

/// One mode from its start time until the next segment's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Seconds from the start of the run.
    pub start: f64,
    pub mode: NamedMode,
}

/// Mode switches in time order.
#[derive(Clone, Debug, PartialEq)]
pub struct Timeline {
    segments: Vec<Segment>,
    end: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TimelineFile {
    end: Option<Spanned<f64>>,
    #[serde(default)]
    segment: Vec<SegmentFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentFile {
    start: Spanned<f64>,
    mode: Spanned<String>,
}

impl Timeline {
    /// Parses and validates a timeline; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Timeline, TimelineError> {
        let parsed: TimelineFile = toml::from_str(text).map_err(|e| TimelineError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        let invalid = |span: std::ops::Range<usize>, field: String, message: String| TimelineError::Invalid {
            file: file.to_string(),
            line: line_of(text, span.start),
            field,
            message,
        };
        if parsed.segment.is_empty() {
            return Err(TimelineError::Empty {
                file: file.to_string(),
                message: "no [[segment]]: a timeline needs at least one".into(),
            });
        }
        let mut segments: Vec<Segment> = Vec::with_capacity(parsed.segment.len());
        for (i, s) in parsed.segment.iter().enumerate() {
            let start = *s.start.get_ref();
            let field = format!("segment[{i}].start");
            if !start.is_finite() {
                return Err(invalid(s.start.span(), field, format!("{start} is not a finite time")));
            }
            match segments.last() {
                None if start != 0.0 => {
                    return Err(invalid(
                        s.start.span(),
                        field,
                        format!("the first segment must start at 0, not {start}"),
                    ))
                }
                Some(previous) if start <= previous.start => {
                    return Err(invalid(
                        s.start.span(),
                        field,
                        format!(
                            "{start} does not come after the previous segment's start {}",
                            previous.start
                        ),
                    ))
                }
                _ => {}
            }
            let name = s.mode.get_ref();
            let mode = NamedMode::from_name(name).ok_or_else(|| {
                let known = NamedMode::names();
                invalid(
                    s.mode.span(),
                    format!("segment[{i}].mode"),
                    format!("unknown mode '{name}'; known modes: {}", known.join(", ")),
                )
            })?;
            segments.push(Segment { start, mode });
        }
        let end = match parsed.end {
            None => None,
            Some(end) => {
                let value = *end.get_ref();
                let last = segments.last().expect("checked non-empty").start;
                if !(value.is_finite() && value > last) {
                    return Err(invalid(
                        end.span(),
                        "end".into(),
                        format!("{value} must be a finite time after the last segment's start {last}"),
                    ));
                }
                Some(value)
            }
        };
        Ok(Timeline { segments, end })
    }

    /// Reads a timeline file.
    pub fn from_file(path: &std::path::Path) -> Result<Timeline, TimelineError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| TimelineError::Parse {
            file: file.clone(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_toml_str(&text, &file)
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// When the script stops, if it says.
    pub fn end(&self) -> Option<f64> {
        self.end
    }

    /// The mode at `t` seconds: the last segment started at or before `t` (the first one for t < 0 or
    /// NaN); `None` at or after `end`.
    pub fn mode_at(&self, t: f64) -> Option<NamedMode> {
        if self.end.is_some_and(|end| t >= end) {
            return None;
        }
        let started = self.segments.partition_point(|s| s.start <= t);
        Some(self.segments[started.saturating_sub(1)].mode)
    }
}

/// The 1-based line of byte offset `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
