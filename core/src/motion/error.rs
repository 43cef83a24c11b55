//! The one error type of the motion module. Every variant names where the problem is: a file and a
//! line for text formats, a file and an array key for npz, a clip and a field for in-memory data.

use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// A text input (BVH, CSV, DeepMimic JSON, mapping TOML) is malformed at a line.
    #[error("{file}:{line}: {message}")]
    Parse { file: String, line: usize, message: String },
    /// A file is malformed somewhere a line number does not describe (an npz array, a JSON field).
    #[error("{file}: {message}")]
    Format { file: String, message: String },
    /// In-memory motion data is inconsistent (wrong sizes, non-finite values).
    #[error("clip '{clip}': {message}")]
    Invalid { clip: String, message: String },
    /// Retargeting cannot proceed (a mapping names a joint the skeleton lacks, ...).
    #[error("{file}: {message}")]
    Retarget { file: String, message: String },
    #[error("cannot read or write {file}: {error}")]
    Io { file: String, error: std::io::Error },
}

impl MotionError {
    pub(crate) fn parse(file: &str, line: usize, message: impl Into<String>) -> MotionError {
        MotionError::Parse {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }

    pub(crate) fn format(file: &str, message: impl Into<String>) -> MotionError {
        MotionError::Format {
            file: file.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn invalid(clip: &str, message: impl Into<String>) -> MotionError {
        MotionError::Invalid {
            clip: clip.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn io(file: &Path, error: std::io::Error) -> MotionError {
        MotionError::Io {
            file: file.display().to_string(),
            error,
        }
    }
}

/// Reads a whole text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String, MotionError> {
    std::fs::read_to_string(path).map_err(|e| MotionError::io(path, e))
}
