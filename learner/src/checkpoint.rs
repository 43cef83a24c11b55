//! Learner checkpoints: one safetensors file of every tensor and counter, and a JSON manifest naming
//! format, learner kind, tensor list, the safetensors file's sha256, the resolved config and the widths.

use std::collections::BTreeMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use tch::{Device, Kind, Tensor};

use crate::adam::Adam;
use crate::config::AdamConfig;
use crate::error::{CheckpointError, LearnerError};
use crate::rng::{LearnerRng, RNG_STATE_BYTES};
use crate::tensor_util::to_f32_vec;

/// `format` of the manifest.
pub const CHECKPOINT_FORMAT: &str = "hover-learner-checkpoint";
/// `format_version` of the manifest this code reads and writes.
pub const CHECKPOINT_FORMAT_VERSION: u32 = 1;
/// File name of the manifest in a checkpoint directory.
pub const MANIFEST_FILE: &str = "manifest.json";
/// File name of the tensors in a checkpoint directory.
pub const TENSORS_FILE: &str = "state.safetensors";

/// One entry of the manifest's tensor list.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensorEntry {
    /// Tensor name.
    pub name: String,
    /// safetensors dtype (`F32`, `F64`, `I64`, `U8`).
    pub dtype: String,
    /// Shape.
    pub shape: Vec<usize>,
}

/// The manifest (`manifest.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointManifest {
    /// Always [`CHECKPOINT_FORMAT`].
    pub format: String,
    /// Always [`CHECKPOINT_FORMAT_VERSION`].
    pub format_version: u32,
    /// `ppo` or `dagger`.
    pub kind: String,
    /// Updates done when saved.
    pub iteration: u64,
    /// Lowercase hex sha256 of the safetensors bytes.
    pub tensors_sha256: String,
    /// Every tensor, sorted by name.
    pub tensors: Vec<TensorEntry>,
    /// The resolved learner config.
    pub config: serde_json::Value,
    /// Network widths.
    pub dims: serde_json::Value,
}

/// A checkpoint in memory: manifest and safetensors bytes (what travels to the checkpoint store).
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The manifest.
    pub manifest: CheckpointManifest,
    /// The safetensors file.
    pub tensors: Vec<u8>,
}

impl Checkpoint {
    /// Writes `manifest.json` and `state.safetensors` into `dir` (created if absent), each through a
    /// temporary file and a rename, tensors first, so a crash never leaves a manifest without its tensors.
    pub fn write_to_dir(&self, dir: &Path) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(|source| CheckpointError::Io {
            path: dir.to_owned(),
            source,
        })?;
        let manifest = serde_json::to_vec_pretty(&self.manifest).map_err(|source| CheckpointError::Manifest {
            path: dir.join(MANIFEST_FILE),
            source,
        })?;
        write_atomically(&dir.join(TENSORS_FILE), &self.tensors)?;
        write_atomically(&dir.join(MANIFEST_FILE), &manifest)
    }

    /// Reads and verifies a checkpoint directory.
    pub fn read_from_dir(dir: &Path) -> Result<Self, CheckpointError> {
        Self::read_with_manifest(dir, MANIFEST_FILE)
    }

    /// Reads and verifies a checkpoint whose manifest in `dir` is named `manifest_file` (a checkpoint
    /// store keeps its own `manifest.json` beside the learner's).
    pub fn read_with_manifest(dir: &Path, manifest_file: &str) -> Result<Self, CheckpointError> {
        let manifest_path = dir.join(manifest_file);
        let manifest_bytes = read(&manifest_path)?;
        let manifest: CheckpointManifest =
            serde_json::from_slice(&manifest_bytes).map_err(|source| CheckpointError::Manifest {
                path: manifest_path,
                source,
            })?;
        let tensors = read(&dir.join(TENSORS_FILE))?;
        let checkpoint = Self { manifest, tensors };
        checkpoint.verify()?;
        Ok(checkpoint)
    }

    /// Checks format, version, sha256 and that the tensor list matches the safetensors header.
    pub fn verify(&self) -> Result<(), CheckpointError> {
        let manifest = &self.manifest;
        if manifest.format != CHECKPOINT_FORMAT || manifest.format_version != CHECKPOINT_FORMAT_VERSION {
            return Err(CheckpointError::Format {
                expected: format!("{CHECKPOINT_FORMAT} v{CHECKPOINT_FORMAT_VERSION}"),
                found: format!("{} v{}", manifest.format, manifest.format_version),
            });
        }
        let found = sha256_hex(&self.tensors);
        if found != manifest.tensors_sha256 {
            return Err(CheckpointError::Checksum {
                expected: manifest.tensors_sha256.clone(),
                found,
            });
        }
        let stored = tensor_list(&SafeTensors::deserialize(&self.tensors)?);
        if stored != manifest.tensors {
            let manifest_names: Vec<&str> = manifest.tensors.iter().map(|t| t.name.as_str()).collect();
            let stored_names: Vec<&str> = stored.iter().map(|t| t.name.as_str()).collect();
            return Err(CheckpointError::TensorList(format!(
                "manifest {manifest_names:?}, file {stored_names:?}"
            )));
        }
        Ok(())
    }

    /// The learner's config and widths recorded in the manifest.
    pub(crate) fn config_and_dims<C: DeserializeOwned, D: DeserializeOwned>(&self) -> Result<(C, D), CheckpointError> {
        let config =
            serde_json::from_value(self.manifest.config.clone()).map_err(|e| CheckpointError::Config(e.to_string()))?;
        let dims =
            serde_json::from_value(self.manifest.dims.clone()).map_err(|e| CheckpointError::Config(e.to_string()))?;
        Ok((config, dims))
    }

    /// Checks that this checkpoint holds a learner of `kind`.
    pub(crate) fn expect_kind(&self, kind: &'static str) -> Result<(), CheckpointError> {
        if self.manifest.kind == kind {
            Ok(())
        } else {
            Err(CheckpointError::Kind {
                expected: kind,
                found: self.manifest.kind.clone(),
            })
        }
    }
}

/// Collects named tensors and counters, then encodes them as a [`Checkpoint`].
#[derive(Debug, Default)]
pub(crate) struct CheckpointWriter {
    entries: BTreeMap<String, (Dtype, Vec<usize>, Vec<u8>)>,
}

impl CheckpointWriter {
    /// An f32 tensor (any device).
    pub fn tensor(&mut self, name: &str, tensor: &Tensor) -> Result<(), LearnerError> {
        let shape = tensor.size().iter().map(|&d| d as usize).collect();
        let bytes = to_f32_vec(tensor)?.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.entries.insert(name.to_owned(), (Dtype::F32, shape, bytes));
        Ok(())
    }

    /// f64 values `[len]`.
    pub fn f64s(&mut self, name: &str, values: &[f64]) {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.entries
            .insert(name.to_owned(), (Dtype::F64, vec![values.len()], bytes));
    }

    /// One counter, stored as I64 `[1]`.
    pub fn counter(&mut self, name: &str, value: u64) {
        self.entries.insert(
            name.to_owned(),
            (Dtype::I64, vec![1], (value as i64).to_le_bytes().to_vec()),
        );
    }

    /// A generator state, stored as U8 `[56]`.
    pub fn rng(&mut self, name: &str, rng: &LearnerRng) {
        self.entries.insert(
            name.to_owned(),
            (Dtype::U8, vec![RNG_STATE_BYTES], rng.to_bytes().to_vec()),
        );
    }

    /// Parameters under their names, each with its Adam moments (`adam.m.NAME`, `adam.v.NAME`), and
    /// Adam's step count.
    pub fn parameters_with_moments(
        &mut self,
        names: &[String],
        parameters: &[&Tensor],
        optimizer: &Adam,
    ) -> Result<(), LearnerError> {
        for (index, (name, parameter)) in names.iter().zip(parameters).enumerate() {
            self.tensor(name, parameter)?;
            self.tensor(&format!("adam.m.{name}"), &optimizer.first_moments()[index])?;
            self.tensor(&format!("adam.v.{name}"), &optimizer.second_moments()[index])?;
        }
        self.counter("adam.step", optimizer.step_count());
        Ok(())
    }

    /// Encodes everything with its manifest, which records the learner's resolved config and widths.
    pub fn finish(
        self,
        kind: &str,
        iteration: u64,
        config: &impl Serialize,
        dims: &impl Serialize,
    ) -> Result<Checkpoint, CheckpointError> {
        let config = serde_json::to_value(config).map_err(|e| CheckpointError::Config(e.to_string()))?;
        let dims = serde_json::to_value(dims).map_err(|e| CheckpointError::Config(e.to_string()))?;
        let views = self
            .entries
            .iter()
            .map(|(name, (dtype, shape, bytes))| Ok((name.as_str(), TensorView::new(*dtype, shape.clone(), bytes)?)))
            .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()?;
        let tensors = safetensors::serialize(views, None)?;
        let tensor_entries = tensor_list(&SafeTensors::deserialize(&tensors)?);
        let manifest = CheckpointManifest {
            format: CHECKPOINT_FORMAT.to_owned(),
            format_version: CHECKPOINT_FORMAT_VERSION,
            kind: kind.to_owned(),
            iteration,
            tensors_sha256: sha256_hex(&tensors),
            tensors: tensor_entries,
            config,
            dims,
        };
        Ok(Checkpoint { manifest, tensors })
    }
}

/// Typed access to a verified checkpoint's tensors.
pub(crate) struct CheckpointReader<'a> {
    tensors: SafeTensors<'a>,
}

impl<'a> CheckpointReader<'a> {
    /// Opens a checkpoint that was verified (or verifies it now).
    pub fn new(checkpoint: &'a Checkpoint) -> Result<Self, CheckpointError> {
        checkpoint.verify()?;
        Ok(Self {
            tensors: SafeTensors::deserialize(&checkpoint.tensors)?,
        })
    }

    fn view(&self, name: &str, dtype: Dtype, shape: &[usize]) -> Result<TensorView<'a>, CheckpointError> {
        let view = self
            .tensors
            .tensor(name)
            .map_err(|_| CheckpointError::MissingTensor(name.to_owned()))?;
        if view.dtype() != dtype || view.shape() != shape {
            return Err(CheckpointError::TensorMismatch {
                name: name.to_owned(),
                expected: format!("{dtype:?} {shape:?}"),
                found: format!("{:?} {:?}", view.dtype(), view.shape()),
            });
        }
        Ok(view)
    }

    /// An f32 tensor of `shape` on `device`.
    pub fn tensor(&self, name: &str, shape: &[usize], device: Device) -> Result<Tensor, LearnerError> {
        let view = self.view(name, Dtype::F32, shape)?;
        let values: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let dims: Vec<i64> = shape.iter().map(|&d| d as i64).collect();
        Ok(Tensor::from_slice(&values)
            .f_reshape(dims.as_slice())?
            .f_to_kind(Kind::Float)?
            .f_to_device(device)?)
    }

    /// f64 values `[len]`.
    pub fn f64s(&self, name: &str, len: usize) -> Result<Vec<f64>, CheckpointError> {
        let view = self.view(name, Dtype::F64, &[len])?;
        Ok(view
            .data()
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8-byte chunk")))
            .collect())
    }

    /// A counter.
    pub fn counter(&self, name: &str) -> Result<u64, CheckpointError> {
        let view = self.view(name, Dtype::I64, &[1])?;
        let value = i64::from_le_bytes(view.data().try_into().expect("8 bytes of an I64 [1] tensor"));
        u64::try_from(value).map_err(|_| CheckpointError::TensorMismatch {
            name: name.to_owned(),
            expected: "a counter ≥ 0".to_owned(),
            found: value.to_string(),
        })
    }

    /// Parameters saved by [`CheckpointWriter::parameters_with_moments`], set into `parameters` (which
    /// give the expected shapes), and the Adam optimiser they were trained with.
    pub fn parameters_with_moments(
        &self,
        names: &[String],
        shapes: &[Vec<usize>],
        parameters: Vec<&mut Tensor>,
        adam: AdamConfig,
        device: Device,
    ) -> Result<Adam, LearnerError> {
        let mut first_moments = Vec::with_capacity(names.len());
        let mut second_moments = Vec::with_capacity(names.len());
        for ((name, shape), parameter) in names.iter().zip(shapes).zip(parameters) {
            *parameter = self.tensor(name, shape, device)?.set_requires_grad(true);
            first_moments.push(self.tensor(&format!("adam.m.{name}"), shape, device)?);
            second_moments.push(self.tensor(&format!("adam.v.{name}"), shape, device)?);
        }
        Ok(Adam::from_state(
            adam,
            first_moments,
            second_moments,
            self.counter("adam.step")?,
        ))
    }

    /// A generator state.
    pub fn rng(&self, name: &str) -> Result<LearnerRng, CheckpointError> {
        let view = self.view(name, Dtype::U8, &[RNG_STATE_BYTES])?;
        let bytes: &[u8; RNG_STATE_BYTES] = view.data().try_into().expect("56 bytes of a U8 [56] tensor");
        Ok(LearnerRng::from_bytes(bytes))
    }
}

fn tensor_list(tensors: &SafeTensors<'_>) -> Vec<TensorEntry> {
    let mut entries: Vec<TensorEntry> = tensors
        .iter()
        .map(|(name, view)| TensorEntry {
            name: name.to_owned(),
            dtype: format!("{:?}", view.dtype()),
            shape: view.shape().to_vec(),
        })
        .collect();
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    entries
}

fn sha256_hex(bytes: &[u8]) -> String {
    hover_core::hex::encode(&Sha256::digest(bytes))
}

fn read(path: &Path) -> Result<Vec<u8>, CheckpointError> {
    std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_owned(),
        source,
    })
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    hover_core::durable::replace_file(path, bytes).map_err(|source| CheckpointError::Io {
        path: path.to_owned(),
        source,
    })
}
