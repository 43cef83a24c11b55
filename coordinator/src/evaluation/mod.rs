//! `hover eval`: finding a checkpoint's acting policy and its run's environment, evaluating it with
//! [`hover_actor::eval`], and writing the results (`eval.json`) and a Markdown summary (`eval.md`).

mod files;
pub mod format;
mod run_config;
mod summary;

pub use files::{read_eval_file, resolve_policy, write_eval_outputs, EvalFile, Role, EVAL_JSON, EVAL_MARKDOWN};
pub use run_config::{find_run_config, motion_source_from_arg, RunEnvironment};
pub use summary::eval_markdown;

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum EvalFileError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
    #[error("{}: no policy found: expected a policy.safetensors file, a phase directory holding one, or a run directory with student/ or oracle/", path.display())]
    NoPolicy { path: PathBuf },
}
