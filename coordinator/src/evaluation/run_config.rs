//! The environment and motions of the run a checkpoint came from, read from its resolved
//! `config.toml` (written by `hover-train` and the learner) with the run config's own parser.

use std::path::{Path, PathBuf};

use hover_actor::env::EnvConfig;
use hover_config::RunConfig;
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

    /// The `env` and `motions` of a run configuration file, read by the one run-config parser (the file
    /// is checked whole, as the coordinator checked it at `serve`).
    pub fn read(path: &Path) -> Result<RunEnvironment, EvalFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| EvalFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let config = RunConfig::parse(&text, &path.display().to_string(), &[]).map_err(|e| EvalFileError::Format {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(RunEnvironment {
            env: config.env,
            motions: config.motions,
        })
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
