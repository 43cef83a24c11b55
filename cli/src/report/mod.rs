//! `hover report`: the paper's Tables III and IV (generalist against each specialist, per mode, best in
//! bold) as Markdown and CSV, and radar charts like its Figures 3 (generalist against specialists) and
//! 4 (generalist against multi-mode RL) as PNG, from the `eval.json` files of `hover eval`.

mod canvas;
mod comparison;
mod radar;
mod tables;

pub use comparison::{Comparison, View};
pub use radar::{radar_multimode_png, radar_specialists_png};
pub use tables::{report_csv, report_markdown};

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("no generalist among the evaluations (evaluate one with `hover eval --role generalist`)")]
    NoGeneralist,
    #[error("{label}: a specialist must be evaluated in its own mode only, found modes {modes:?}")]
    SpecialistModes { label: String, modes: Vec<String> },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("encoding {name}: {message}")]
    Png { name: String, message: String },
}

/// The files `write_report` wrote.
#[derive(Clone, Debug)]
pub struct ReportFiles {
    pub markdown: PathBuf,
    pub csv: PathBuf,
    pub charts: Vec<PathBuf>,
}

/// Writes `report.md`, `report.csv`, `radar_specialists.png` and, with a multi-mode RL baseline,
/// `radar_multimode.png` into `out`.
pub fn write_report(comparison: &Comparison, out: &Path) -> Result<ReportFiles, ReportError> {
    let write = |name: &str, bytes: &[u8]| {
        let path = out.join(name);
        std::fs::write(&path, bytes).map_err(|source| ReportError::Io {
            path: path.clone(),
            source,
        })?;
        Ok::<PathBuf, ReportError>(path)
    };
    std::fs::create_dir_all(out).map_err(|source| ReportError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let png = |name: &str, result: Result<Vec<u8>, png::EncodingError>| {
        result.map_err(|e| ReportError::Png {
            name: name.into(),
            message: e.to_string(),
        })
    };
    let mut charts = vec![write(
        "radar_specialists.png",
        &png("radar_specialists.png", radar_specialists_png(comparison))?,
    )?];
    if !comparison.multimode.is_empty() {
        charts.push(write(
            "radar_multimode.png",
            &png("radar_multimode.png", radar_multimode_png(comparison))?,
        )?);
    }
    Ok(ReportFiles {
        markdown: write("report.md", report_markdown(comparison, &charts).as_bytes())?,
        csv: write("report.csv", report_csv(comparison).as_bytes())?,
        charts,
    })
}

#[cfg(test)]
mod tests;
