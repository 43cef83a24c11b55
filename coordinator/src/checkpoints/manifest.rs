use serde::{Deserialize, Serialize};

/// One file of a checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ManifestFile {
    pub name: String,
    pub size: u64,
    /// Lower-case hex sha256 of the file.
    pub sha256: String,
}

/// `manifest.json` of a checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    pub id: String,
    pub run: String,
    pub phase: String,
    pub iteration: u64,
    /// Phase-end checkpoints survive retention.
    pub phase_end: bool,
    /// Total size of all files.
    pub size: u64,
    /// Lower-case hex sha256 of all files concatenated in order.
    pub sha256: String,
    pub created_unix_ms: i64,
    pub files: Vec<ManifestFile>,
}

impl From<&Manifest> for hover_proto::CheckpointMeta {
    fn from(manifest: &Manifest) -> Self {
        hover_proto::CheckpointMeta {
            id: manifest.id.clone(),
            run: manifest.run.clone(),
            phase: manifest.phase.clone(),
            iteration: manifest.iteration,
            size: manifest.size,
            sha256: manifest.sha256.clone(),
            created_unix_ms: manifest.created_unix_ms,
            files: manifest
                .files
                .iter()
                .map(|file| hover_proto::CheckpointFile {
                    name: file.name.clone(),
                    size: file.size,
                    sha256: file.sha256.clone(),
                })
                .collect(),
            phase_end: manifest.phase_end,
        }
    }
}
