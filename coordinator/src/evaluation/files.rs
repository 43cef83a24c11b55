//! The files of an evaluation: which policy to load, and the JSON and Markdown it writes.

use hover_core::file_names::POLICY_FILE;
use std::path::{Path, PathBuf};

use hover_actor::eval::EvalResults;
use serde::{Deserialize, Serialize};

use super::{eval_markdown, EvalFileError};

pub const EVAL_JSON: &str = "eval.json";
pub const EVAL_MARKDOWN: &str = "eval.md";

/// What a policy is in the comparison of the paper's tables and figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// HOVER's distilled student.
    Generalist,
    /// PPO from scratch on one mode's fixed mask.
    Specialist,
    /// PPO from scratch with the distillation's random masks.
    MultimodeRl,
    /// The teacher.
    Oracle,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Generalist => "HOVER (generalist)",
            Role::Specialist => "Specialist",
            Role::MultimodeRl => "Multi-mode RL",
            Role::Oracle => "Oracle",
        }
    }
}

/// `eval.json`: one policy's evaluation and where it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalFile {
    pub role: Role,
    /// The policy file evaluated.
    pub policy: String,
    pub results: EvalResults,
}

/// The policy file of `path`: the file itself, `path/policy.safetensors`, or for a run directory its
/// student's (else its oracle's) policy.
pub fn resolve_policy(path: &Path) -> Result<PathBuf, EvalFileError> {
    if path.is_file() {
        return Ok(path.to_path_buf());
    }
    [
        path.join(POLICY_FILE),
        path.join("student").join(POLICY_FILE),
        path.join("oracle").join(POLICY_FILE),
    ]
    .into_iter()
    .find(|p| p.is_file())
    .ok_or_else(|| EvalFileError::NoPolicy {
        path: path.to_path_buf(),
    })
}

/// Writes `eval.json` and `eval.md` into `dir` (created if needed).
pub fn write_eval_outputs(dir: &Path, file: &EvalFile) -> Result<(), EvalFileError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| EvalFileError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let json = serde_json::to_string_pretty(file).map_err(|e| EvalFileError::Format {
        path: dir.join(EVAL_JSON),
        message: e.to_string(),
    })?;
    let json_path = dir.join(EVAL_JSON);
    std::fs::write(&json_path, json).map_err(io(&json_path))?;
    let md_path = dir.join(EVAL_MARKDOWN);
    std::fs::write(&md_path, eval_markdown(file)).map_err(io(&md_path))
}

/// Reads an `eval.json`, given it or the directory holding it.
pub fn read_eval_file(path: &Path) -> Result<EvalFile, EvalFileError> {
    let file = if path.is_dir() {
        path.join(EVAL_JSON)
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|source| EvalFileError::Io {
        path: file.clone(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| EvalFileError::Format {
        path: file,
        message: e.to_string(),
    })
}
