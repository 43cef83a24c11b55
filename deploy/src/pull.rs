//! Pulling a checkpoint from the coordinator (`ListCheckpoints`, then `PullCheckpoint`) for deployment,
//! verified before anything is written:
//!
//! - the transfer: header first, chunks in sequence, the declared size, the trailer's sha256 of the whole
//!   payload (`hover_proto::transfer::reassemble`);
//! - the manifest: the payload's sha256 equals the checkpoint's (as listed and as in the header), each
//!   file's size and sha256 (`receive_checkpoint_files`, which writes each file as its bytes arrive);
//! - the environment: the checkpoint's `env_spec.pb` (a `hover.v1.EnvSpec`) matches this robot's student
//!   observation, command layout, joints and action size, field by field;
//! - the policy: `policy.safetensors` loads and takes the student observation.
//!
//! The files are written into a staging directory beside `out` as they arrive, synced, and renamed to
//! `out` once all of the above holds, so `out` either holds a complete verified checkpoint or does not
//! exist, and memory holds one chunk whatever the checkpoint's size.

use std::path::{Path, PathBuf};

use hover_core::durable::StagingDir;
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;
use hover_proto::auth::{AttachBearer, TokenError};
use hover_proto::limits::MessageLimits;
use hover_proto::receive_files::receive_checkpoint_files;
use hover_proto::transfer::TransferError;
use hover_proto::transport::coordinator_client;
use hover_proto::v1::{CheckpointMeta, EnvSpec};
use hover_proto::v1::{ListCheckpointsRequest, PullCheckpointRequest};
use prost::Message;
use serde::Serialize;
use tonic::transport::Channel;

pub use hover_core::file_names::ENV_SPEC_FILE;
/// The checkpoint file holding the acting policy.
pub use hover_core::file_names::POLICY_FILE;
/// The description `pull` writes beside the files.
pub const PULLED_FILE: &str = "checkpoint.json";

#[derive(Debug, thiserror::Error)]
pub enum PullError {
    #[error("bearer token: {0}")]
    Token(#[from] TokenError),
    #[error("coordinator refused {call} ({code:?}): {message}")]
    Rpc {
        call: &'static str,
        code: tonic::Code,
        message: String,
    },
    #[error("run '{run}' has no checkpoint '{wanted}' (it has: {available})")]
    NotFound {
        run: String,
        wanted: String,
        available: String,
    },
    #[error("checkpoint transfer: {0}")]
    Transfer(#[from] TransferError),
    #[error("checkpoint {id}: {field}: listed {listed}, received {received}")]
    ManifestMismatch {
        id: String,
        field: &'static str,
        listed: String,
        received: String,
    },
    #[error("checkpoint {id} has no {file}: it cannot be deployed")]
    MissingFile { id: String, file: &'static str },
    #[error("checkpoint {id}: {ENV_SPEC_FILE} is not a hover.v1.EnvSpec: {message}")]
    BadEnvSpec { id: String, message: String },
    #[error("checkpoint {id} was trained for another environment (checkpoint != this deployment): {}", .differences.join("; "))]
    EnvSpecMismatch { id: String, differences: Vec<String> },
    #[error("checkpoint {id}: {POLICY_FILE}: {message}")]
    BadPolicy { id: String, message: String },
    #[error("checkpoint {id}: file name {name:?} is not a plain file name")]
    BadFileName { id: String, name: String },
    #[error("this deployment's environment spec: {0}")]
    Spec(String),
    #[error("{path} already exists; pull into a new directory")]
    OutExists { path: String },
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
}

/// Which checkpoint of a run to pull.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CheckpointChoice {
    /// The coordinator's latest, if it belongs to the run; otherwise the run's newest.
    Latest,
    Id(String),
}

impl CheckpointChoice {
    /// `latest` or an id.
    pub fn parse(text: &str) -> CheckpointChoice {
        if text == "latest" {
            CheckpointChoice::Latest
        } else {
            CheckpointChoice::Id(text.to_string())
        }
    }
}

/// What to pull and where.
#[derive(Clone, Debug)]
pub struct PullRequest {
    pub run: String,
    pub checkpoint: CheckpointChoice,
    pub out: PathBuf,
    /// The largest checkpoint accepted (bytes).
    pub max_bytes: u64,
}

/// A pulled checkpoint, as described in `checkpoint.json`.
#[derive(Clone, Debug, Serialize)]
pub struct PulledCheckpoint {
    pub id: String,
    pub run: String,
    pub phase: String,
    pub iteration: u64,
    pub size: u64,
    pub sha256: String,
    pub files: Vec<PulledFile>,
    pub dir: PathBuf,
}

#[derive(Clone, Debug, Serialize)]
pub struct PulledFile {
    pub name: String,
    pub size: u64,
    pub sha256: String,
}

/// The environment spec a deployment of the student on `model` needs: the robot, joints and action
/// size, the student observation and the command layout. The configuration hash is left empty: it names
/// training settings (rewards, randomisation) that do not change what the policy reads or writes.
pub fn deployment_env_spec(model: &RobotModel) -> Result<EnvSpec, PullError> {
    let spec = hover_actor::role::env_spec(model, &hover_actor::env::EnvConfig::default())
        .map_err(|e| PullError::Spec(e.to_string()))?;
    Ok(deployment_view(&spec))
}

/// The part of a spec a deployment depends on: the student observation only, no configuration hash.
pub fn deployment_view(spec: &EnvSpec) -> EnvSpec {
    EnvSpec {
        observations: spec
            .observations
            .iter()
            .filter(|l| l.name == "student")
            .cloned()
            .collect(),
        config_hash: String::new(),
        ..spec.clone()
    }
}

fn rpc_error(call: &'static str) -> impl Fn(tonic::Status) -> PullError {
    move |status| PullError::Rpc {
        call,
        code: status.code(),
        message: status.message().to_string(),
    }
}

/// Pulls, verifies and writes a checkpoint over `channel`, authenticating with `token`.
pub async fn pull_checkpoint(
    channel: Channel,
    token: &str,
    request: &PullRequest,
    expected: &EnvSpec,
) -> Result<PulledCheckpoint, PullError> {
    if request.out.exists() {
        return Err(PullError::OutExists {
            path: request.out.display().to_string(),
        });
    }
    let limits = MessageLimits::default();
    let mut client = coordinator_client(channel, AttachBearer::new(token)?, limits);
    let listing = client
        .list_checkpoints(ListCheckpointsRequest {
            run: request.run.clone(),
        })
        .await
        .map_err(rpc_error("ListCheckpoints"))?
        .into_inner();
    let listed = choose(
        &request.run,
        &request.checkpoint,
        &listing.checkpoints,
        &listing.latest_id,
    )?;
    let stream = client
        .pull_checkpoint(PullCheckpointRequest { id: listed.id.clone() })
        .await
        .map_err(rpc_error("PullCheckpoint"))?
        .into_inner();
    // The files go straight to disk in a staging directory beside `out`, which is renamed to `out` only
    // once everything below has been checked: memory holds one chunk whatever the checkpoint's size.
    let (parent, name) = parent_and_name(&request.out)?;
    let staging = StagingDir::create(parent, &name).map_err(io_error(&request.out))?;
    let received = receive_checkpoint_files(stream, request.max_bytes, staging.path()).await?;
    let id = listed.id.clone();
    let meta = received.header.meta.clone().unwrap_or_default();
    let mismatch = |field, listed: String, received: String| PullError::ManifestMismatch {
        id: id.clone(),
        field,
        listed,
        received,
    };
    if meta.id != listed.id {
        return Err(mismatch("id", listed.id.clone(), meta.id));
    }
    for (field, claimed) in [("listed sha256", &listed.sha256), ("header sha256", &meta.sha256)] {
        if !claimed.eq_ignore_ascii_case(&received.sha256) {
            return Err(mismatch(field, claimed.clone(), received.sha256.clone()));
        }
    }
    // The receiver refused names that climb out of the directory; none may replace our description.
    if let Some(file) = meta.files.iter().find(|f| f.name == PULLED_FILE) {
        return Err(PullError::BadFileName {
            id: id.clone(),
            name: file.name.clone(),
        });
    }
    let file = |name: &'static str| {
        if !meta.files.iter().any(|f| f.name == name) {
            return Err(PullError::MissingFile {
                id: id.clone(),
                file: name,
            });
        }
        let path = staging.path().join(name);
        std::fs::read(&path).map_err(io_error(&path))
    };
    let spec = EnvSpec::decode(file(ENV_SPEC_FILE)?.as_slice()).map_err(|e| PullError::BadEnvSpec {
        id: id.clone(),
        message: e.to_string(),
    })?;
    let differences = deployment_view(&spec).diff(&deployment_view(expected));
    if !differences.is_empty() {
        return Err(PullError::EnvSpecMismatch {
            id: id.clone(),
            differences,
        });
    }
    let policy = MlpPolicy::from_safetensors(&file(POLICY_FILE)?).map_err(|e| PullError::BadPolicy {
        id: id.clone(),
        message: e.to_string(),
    })?;
    let student_size = expected.observation("student").map_or(0, |l| l.size as usize);
    if policy.input_size() != student_size {
        return Err(PullError::BadPolicy {
            id: id.clone(),
            message: format!(
                "takes {} inputs, the student observation has {student_size}",
                policy.input_size()
            ),
        });
    }
    let pulled = PulledCheckpoint {
        id: meta.id.clone(),
        run: meta.run.clone(),
        phase: meta.phase.clone(),
        iteration: meta.iteration,
        size: meta.size,
        sha256: received.sha256.clone(),
        files: meta
            .files
            .iter()
            .map(|f| PulledFile {
                name: f.name.clone(),
                size: f.size,
                sha256: f.sha256.clone(),
            })
            .collect(),
        dir: request.out.clone(),
    };
    let description = serde_json::to_vec_pretty(&pulled).expect("plain data encodes");
    let described = staging.path().join(PULLED_FILE);
    hover_core::durable::write_synced(&described, &description).map_err(io_error(&described))?;
    staging.publish(&request.out).map_err(io_error(&request.out))?;
    Ok(pulled)
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> PullError + '_ {
    move |source| PullError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The directory `out` goes into, and `out`'s own name (for its staging directory's).
fn parent_and_name(out: &Path) -> Result<(&Path, String), PullError> {
    let name = out.file_name().ok_or_else(|| PullError::Io {
        path: out.display().to_string(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "names no directory"),
    })?;
    let parent = match out.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    Ok((parent, name.to_string_lossy().into_owned()))
}

/// The listed checkpoint `choice` names in `run`.
fn choose<'a>(
    run: &str,
    choice: &CheckpointChoice,
    checkpoints: &'a [CheckpointMeta],
    latest_id: &str,
) -> Result<&'a CheckpointMeta, PullError> {
    let of_run: Vec<&CheckpointMeta> = checkpoints.iter().filter(|c| c.run == run).collect();
    let found = match choice {
        CheckpointChoice::Id(id) => of_run.iter().find(|c| &c.id == id).copied(),
        CheckpointChoice::Latest => of_run
            .iter()
            .find(|c| c.id == latest_id)
            .or_else(|| of_run.iter().max_by_key(|c| (c.created_unix_ms, c.iteration)))
            .copied(),
    };
    found.ok_or_else(|| PullError::NotFound {
        run: run.to_string(),
        wanted: match choice {
            CheckpointChoice::Latest => "latest".into(),
            CheckpointChoice::Id(id) => id.clone(),
        },
        available: if of_run.is_empty() {
            "none".into()
        } else {
            of_run.iter().map(|c| c.id.as_str()).collect::<Vec<_>>().join(", ")
        },
    })
}
