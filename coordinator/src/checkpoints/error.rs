use std::path::PathBuf;

/// Why a checkpoint store operation failed.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{field} {value:?}: {reason}")]
    InvalidName {
        field: &'static str,
        value: String,
        reason: &'static str,
    },
    #[error("a checkpoint needs at least one file")]
    NoFiles,
    #[error("checkpoint {id}: not found")]
    NotFound { id: String },
    #[error("checkpoint {id} is corrupt: {problem}")]
    Corrupt { id: String, problem: String },
}

impl StoreError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> StoreError {
        let path = path.into();
        move |source| StoreError::Io { path, source }
    }

    pub(crate) fn corrupt(id: &str, problem: impl Into<String>) -> StoreError {
        StoreError::Corrupt {
            id: id.to_string(),
            problem: problem.into(),
        }
    }
}
