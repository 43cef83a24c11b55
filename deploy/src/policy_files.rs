//! Finding and reading a deployable policy: a `policy.safetensors` file, or a phase directory of a run
//! (`RUN/student/`) that holds one, and the training environment's settings from the run's resolved
//! `config.toml` next to it (action scale and clip, physics), so that deployment acts as training did.

use std::path::{Path, PathBuf};

use hover_actor::env::EnvConfig;
use hover_core::file_names::RUN_CONFIG_FILE;
use hover_core::policy::{MlpPolicy, PolicyError};

/// The acting policy's file name inside a phase directory.
pub use hover_core::file_names::POLICY_FILE;

#[derive(Debug, thiserror::Error)]
pub enum PolicyFileError {
    #[error("{path}: cannot read: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("{path}: {source}")]
    Policy { path: String, source: PolicyError },
    #[error("{path}: {message}")]
    Config { path: String, message: String },
}

/// A policy read from disk, and the environment settings of the run it came from.
pub struct LoadedPolicy {
    pub policy: MlpPolicy,
    pub file: PathBuf,
    /// The raw bytes, as read (for export and checksums).
    pub bytes: Vec<u8>,
    /// The run's environment settings, when the policy sits in a run directory; defaults otherwise.
    pub env: EnvConfig,
    /// The run configuration the settings were read from, if any.
    pub run_config: Option<PathBuf>,
}

/// The policy file `path` names: the file itself, or `path/policy.safetensors` for a directory.
pub fn policy_file(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.join(POLICY_FILE)
    } else {
        path.to_path_buf()
    }
}

/// Reads a policy and, where there is one, the environment section of its run configuration:
/// `config.toml` beside the policy (a pulled checkpoint), or in the directory above (a run directory as
/// `hover-train` writes it).
pub fn load_policy(path: &Path) -> Result<LoadedPolicy, PolicyFileError> {
    let file = policy_file(path);
    let shown = file.display().to_string();
    let bytes = std::fs::read(&file).map_err(|source| PolicyFileError::Read {
        path: shown.clone(),
        source,
    })?;
    let policy =
        MlpPolicy::from_safetensors(&bytes).map_err(|source| PolicyFileError::Policy { path: shown, source })?;
    let beside = file.parent();
    let above = beside.and_then(Path::parent);
    let run_config = [beside, above]
        .into_iter()
        .flatten()
        .map(|dir| dir.join(RUN_CONFIG_FILE))
        .find(|p| p.is_file());
    let env = match &run_config {
        Some(config) => read_env_config(config)?,
        None => EnvConfig::default(),
    };
    Ok(LoadedPolicy {
        policy,
        file,
        bytes,
        env,
        run_config,
    })
}

/// The `[env]` table of a run configuration (defaults for what it leaves out), read by the one
/// run-config parser: the file is checked whole, as the coordinator checked it at `serve`.
pub fn read_env_config(path: &Path) -> Result<EnvConfig, PolicyFileError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| PolicyFileError::Read {
        path: shown.clone(),
        source,
    })?;
    let config = hover_config::RunConfig::parse(&text, &shown, &[]).map_err(|e| PolicyFileError::Config {
        path: shown,
        message: e.to_string(),
    })?;
    Ok(config.env)
}
