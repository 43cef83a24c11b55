//! The environment and motions of the run a checkpoint came from, read from its resolved
//! `config.toml` (written by `hover-train`). Only the `env` and `motions` tables are read, so this
//! crate needs neither the learner nor its configuration types.

use std::path::{Path, PathBuf};

use hover_actor::env::EnvConfig;
use hover_core::motion::MotionSource;

use super::EvalFileError;

/// `builtin` or a library file path, as `--motions` takes it (every clip of it).
pub fn motion_source_from_arg(text: &str) -> MotionSource {
    match text {
        "builtin" => MotionSource::default(),
        path => MotionSource::File {
            path: PathBuf::from(path),
            include: Vec::new(),
        },
    }
}

/// The parts of a run configuration evaluation needs.
#[derive(Clone, Debug, PartialEq)]
pub struct RunEnvironment {
    pub env: EnvConfig,
    pub motions: MotionSource,
}

impl RunEnvironment {
    /// The defaults: the built-in motions and the default environment.
    pub fn defaults() -> RunEnvironment {
        RunEnvironment {
            env: EnvConfig::default(),
            motions: MotionSource::default(),
        }
    }

    /// Reads the `env` and `motions` tables of a run configuration file.
    pub fn read(path: &Path) -> Result<RunEnvironment, EvalFileError> {
        let format = |message: String| EvalFileError::Format {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|source| EvalFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut table: toml::Table = toml::from_str(&text).map_err(|e| format(e.to_string()))?;
        let env = match table.remove("env") {
            Some(value) => value
                .try_into()
                .map_err(|e: toml::de::Error| format(format!("env: {e}")))?,
            None => EnvConfig::default(),
        };
        let motions = match table.remove("motions") {
            Some(value) => value
                .try_into()
                .map_err(|e: toml::de::Error| format(format!("motions: {e}")))?,
            None => MotionSource::default(),
        };
        Ok(RunEnvironment { env, motions })
    }
}

/// The `config.toml` of the run that `policy` belongs to: next to it, or one or two directories up
/// (`RUN/student/policy.safetensors` → `RUN/config.toml`).
pub fn find_run_config(policy: &Path) -> Option<PathBuf> {
    policy
        .ancestors()
        .skip(1)
        .take(3)
        .map(|dir| dir.join(hover_core::file_names::RUN_CONFIG_FILE))
        .find(|p| p.is_file())
}
