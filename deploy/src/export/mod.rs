//! Export of an acting policy for robot stacks: `model.onnx` (the normaliser and the MLP as one ONNX
//! graph), `policy.safetensors` (the weights in `hover_core::policy`'s format) and `layout.json` (what the
//! observation's slices hold, the command and mask layouts, the joint order and how actions become joint
//! targets), so that a stack in another language can build the observation and use the output.

pub mod layout;
pub mod onnx;
pub mod onnx_proto;

use std::path::{Path, PathBuf};

use hover_actor::env::EnvConfig;
use hover_core::policy::{PolicyError, PolicyWeights};
use hover_core::robot::RobotModel;

pub use layout::{export_layout, ExportLayout};

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("policy: {0}")]
    Policy(#[from] PolicyError),
    #[error("the policy takes {found} inputs; the student observation of this robot has {expected}")]
    InputSize { expected: usize, found: usize },
    #[error("the policy gives {found} actions; the robot has {expected} joints")]
    OutputSize { expected: usize, found: usize },
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("layout.json: {0}")]
    Json(#[from] serde_json::Error),
}

/// The files an export wrote.
#[derive(Clone, Debug)]
pub struct ExportedFiles {
    pub onnx: PathBuf,
    pub safetensors: PathBuf,
    pub layout: PathBuf,
}

pub const ONNX_FILE: &str = "model.onnx";
pub use hover_core::file_names::POLICY_FILE as SAFETENSORS_FILE;
pub const LAYOUT_FILE: &str = "layout.json";

/// Writes the three files of `weights` into `out` (created if missing). Each file is written to a
/// temporary name and renamed, so a reader never sees half a file.
pub fn export_policy(
    weights: &PolicyWeights,
    model: &RobotModel,
    env: &EnvConfig,
    out: &Path,
) -> Result<ExportedFiles, ExportError> {
    weights.validate()?;
    let layout = export_layout(model, env);
    if weights.input_size() != layout.observation.size {
        return Err(ExportError::InputSize {
            expected: layout.observation.size,
            found: weights.input_size(),
        });
    }
    if weights.output_size() != model.num_joints() {
        return Err(ExportError::OutputSize {
            expected: model.num_joints(),
            found: weights.output_size(),
        });
    }
    std::fs::create_dir_all(out).map_err(|source| ExportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let doc = format!(
        "HOVER student policy for robot '{}': {} → {} (see layout.json)",
        model.name,
        weights.input_size(),
        weights.output_size()
    );
    let files = ExportedFiles {
        onnx: out.join(ONNX_FILE),
        safetensors: out.join(SAFETENSORS_FILE),
        layout: out.join(LAYOUT_FILE),
    };
    write_atomically(&files.onnx, &onnx::onnx_bytes(weights, &doc))?;
    write_atomically(&files.safetensors, &weights.to_safetensors()?)?;
    write_atomically(&files.layout, serde_json::to_string_pretty(&layout)?.as_bytes())?;
    Ok(files)
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    hover_core::durable::replace_file(path, bytes).map_err(|source| ExportError::Io {
        path: path.display().to_string(),
        source,
    })
}
