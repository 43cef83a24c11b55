//! Training curves with rsl_rl's names, as CSV and as TensorBoard scalars, and the episode summary of
//! an iteration.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use hover_actor::env::EpisodeStats;

use crate::tensorboard::EventWriter;
use crate::TrainError;

/// The directory of a run's TensorBoard event files, beside its CSV curves; one subdirectory per phase,
/// which TensorBoard shows as one run each.
pub const TENSORBOARD_DIR: &str = "tb";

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

/// One phase's curve: a row per iteration in `<phase>_progress.csv` and the same values as scalars in
/// `tb/<phase>/events.out.tfevents.*`, both flushed after every row. The first column is the iteration,
/// which is the events' step.
pub struct ProgressLog {
    csv: CsvLog,
    csv_path: PathBuf,
    events: EventWriter,
    tags: Vec<Option<String>>,
}

impl ProgressLog {
    /// A new curve in `dir` (an existing CSV is replaced).
    pub fn create(dir: &Path, phase: &str, columns: &[&str]) -> Result<ProgressLog, TrainError> {
        ProgressLog::open(dir, phase, columns, CsvLog::create)
    }

    /// Continues the curve in `dir` (a resumed phase): the CSV when its columns are the same, and a new
    /// event file beside the earlier ones.
    pub fn append(dir: &Path, phase: &str, columns: &[&str]) -> Result<ProgressLog, TrainError> {
        ProgressLog::open(dir, phase, columns, CsvLog::append)
    }

    fn open(
        dir: &Path,
        phase: &str,
        columns: &[&str],
        open_csv: fn(&Path, &[&str]) -> Result<CsvLog, TrainError>,
    ) -> Result<ProgressLog, TrainError> {
        debug_assert_eq!(columns.first(), Some(&"iteration"));
        let csv_path = dir.join(format!("{phase}_progress.csv"));
        Ok(ProgressLog {
            csv: open_csv(&csv_path, columns)?,
            csv_path,
            events: EventWriter::create(&dir.join(TENSORBOARD_DIR).join(phase))?,
            tags: columns.iter().map(|c| tensorboard_tag(c).map(str::to_string)).collect(),
        })
    }

    /// Writes one row; `values` follow the columns' order, the first being the iteration.
    pub fn row(&mut self, values: &[f64]) -> Result<(), TrainError> {
        self.csv.row(values).map_err(|source| TrainError::Io {
            path: self.csv_path.clone(),
            source,
        })?;
        let step = values.first().copied().unwrap_or(0.0) as i64;
        let scalars: Vec<(&str, f64)> = self
            .tags
            .iter()
            .zip(values)
            .filter_map(|(tag, value)| tag.as_deref().map(|tag| (tag, *value)))
            .collect();
        self.events.scalars(step, &scalars).map_err(|source| TrainError::Io {
            path: self.events.path().to_path_buf(),
            source,
        })
    }
}

/// The TensorBoard tag of a CSV column: the same rsl_rl name, except the approximate KL, which rsl_rl's
/// TensorBoard files show under `Loss/`; the iteration is the step, not a scalar.
pub fn tensorboard_tag(column: &str) -> Option<&str> {
    match column {
        "iteration" => None,
        "Policy/mean_kl" => Some("Loss/kl"),
        other => Some(other),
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
