//! Observation layouts as tables of named slices, for every process that reads or writes a vector.

use std::fmt::Write as _;
use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::validation::ValidationError;

/// A named run of consecutive entries of a vector.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Slice {
    pub name: String,
    pub start: usize,
    pub len: usize,
}

impl Slice {
    pub fn new(name: impl Into<String>, start: usize, len: usize) -> Slice {
        Slice {
            name: name.into(),
            start,
            len,
        }
    }

    pub fn range(&self) -> Range<usize> {
        self.start..self.start + self.len
    }
}

/// The layout of one vector: its slices in order, covering it without gaps.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObsLayout {
    pub name: String,
    pub slices: Vec<Slice>,
}

impl ObsLayout {
    pub fn new(name: impl Into<String>, slices: Vec<Slice>) -> ObsLayout {
        ObsLayout {
            name: name.into(),
            slices,
        }
    }

    /// Consecutive slices of the given names and lengths.
    pub fn from_lengths(name: impl Into<String>, parts: &[(&str, usize)]) -> ObsLayout {
        let mut start = 0;
        let slices = parts
            .iter()
            .map(|&(n, len)| {
                let s = Slice::new(n, start, len);
                start += len;
                s
            })
            .collect();
        ObsLayout::new(name, slices)
    }

    /// Total length of the vector.
    pub fn len(&self) -> usize {
        self.slices.last().map_or(0, |s| s.start + s.len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn slice(&self, name: &str) -> Option<&Slice> {
        self.slices.iter().find(|s| s.name == name)
    }

    /// The entries of the slice `name`.
    pub fn range(&self, name: &str) -> Option<Range<usize>> {
        self.slice(name).map(Slice::range)
    }

    /// Errors on the first non-finite entry of `values`, naming its slice; non-finite inputs show up here.
    pub fn check_finite(&self, values: &[f32]) -> Result<(), ValidationError> {
        // A fold without an early exit vectorises; the position is looked for only on failure.
        if all_finite(values) {
            return Ok(());
        }
        let Some(i) = values.iter().position(|v| !v.is_finite()) else {
            return Ok(());
        };
        let place = match self.slices.iter().find(|s| s.range().contains(&i)) {
            Some(s) => format!("{}[{}]", s.name, i - s.start),
            None => format!("[{i}]"),
        };
        Err(ValidationError::invalid(
            format!("{} observation {place}", self.name),
            format!("{} is not finite (non-finite input)", values[i]),
        ))
    }

    /// A Markdown table (name, offset, length) for documentation and logs.
    pub fn to_markdown(&self) -> String {
        let mut out = format!("| {} | offset | length |\n|---|---|---|\n", self.name);
        for s in &self.slices {
            let _ = writeln!(out, "| {} | {} | {} |", s.name, s.start, s.len);
        }
        let _ = writeln!(out, "| total | | {} |", self.len());
        out
    }
}

/// Whether every value is finite, without an early exit (so that it vectorises: every observation
/// written is checked).
pub fn all_finite(values: &[f32]) -> bool {
    values.iter().fold(true, |finite, v| finite & v.is_finite())
}
