//! Training curves as CSV with rsl_rl's names, and the episode summary of an iteration.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use hover_actor::env::EpisodeStats;

use crate::TrainError;

/// A CSV file whose columns are fixed by its first row.
pub struct CsvLog {
    out: BufWriter<File>,
    columns: Vec<String>,
}

impl CsvLog {
    pub fn create(path: &Path, columns: &[&str]) -> Result<CsvLog, TrainError> {
        let io = |source| TrainError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut out = BufWriter::new(File::create(path).map_err(io)?);
        writeln!(out, "{}", columns.join(",")).map_err(io)?;
        Ok(CsvLog {
            out,
            columns: columns.iter().map(|c| c.to_string()).collect(),
        })
    }

    /// Continues the CSV at `path` when it exists with the same columns (a resumed run's curve goes on),
    /// else creates it.
    pub fn append(path: &Path, columns: &[&str]) -> Result<CsvLog, TrainError> {
        let header = columns.join(",");
        let existing = std::fs::read_to_string(path).ok();
        match existing.as_deref().and_then(|text| text.lines().next()) {
            Some(first) if first == header => {
                let file = std::fs::OpenOptions::new()
                    .append(true)
                    .open(path)
                    .map_err(|source| TrainError::Io {
                        path: path.to_path_buf(),
                        source,
                    })?;
                Ok(CsvLog {
                    out: BufWriter::new(file),
                    columns: columns.iter().map(|c| c.to_string()).collect(),
                })
            }
            _ => CsvLog::create(path, columns),
        }
    }

    /// Writes one row; `values` follow the columns' order.
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.columns.len());
        let cells: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
        writeln!(self.out, "{}", cells.join(","))?;
        self.out.flush()
    }
}

/// Means over the episodes that ended during an iteration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeSummary {
    pub episodes: usize,
    pub mean_return: f64,
    /// Policy steps.
    pub mean_length: f64,
    /// Fraction that ended without failure (motion end or time limit).
    pub survival: f64,
}

impl EpisodeSummary {
    pub fn of(episodes: &[EpisodeStats]) -> EpisodeSummary {
        if episodes.is_empty() {
            return EpisodeSummary::default();
        }
        let n = episodes.len() as f64;
        EpisodeSummary {
            episodes: episodes.len(),
            mean_return: episodes.iter().map(|e| e.episode_return).sum::<f64>() / n,
            mean_length: episodes.iter().map(|e| f64::from(e.length)).sum::<f64>() / n,
            survival: episodes.iter().filter(|e| e.survived()).count() as f64 / n,
        }
    }
}
