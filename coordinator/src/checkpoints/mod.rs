//! The coordinator's checkpoint store.
//!
//! Layout of a store directory:
//!
//! ```text
//! <root>/<id>/manifest.json   id, run, phase, iteration, size, sha256, created time, files (name, size, sha256)
//! <root>/<id>/<file>...       the checkpoint's files
//! <root>/LATEST               the id of the newest complete checkpoint
//! <root>/.tmp-*               work in progress; removed when the store is opened
//! ```
//!
//! A checkpoint is written into a temporary directory, every file and the directory are synced, and the
//! directory is renamed into place; only then is `LATEST` replaced (itself through a synced temporary file
//! and a rename). A crash at any point therefore leaves either the previous or the new checkpoint as
//! `LATEST`, never a partial one.

pub(crate) mod durable;
mod error;
mod manifest;
mod names;
mod store;

pub use error::StoreError;
pub use manifest::{Manifest, ManifestFile};
pub use store::{Checkpoint, CheckpointRequest, CheckpointStore, DamagedCheckpoint, Listing, Recovery, Retention};
