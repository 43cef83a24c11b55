//! The store's durable file system steps (`hover_core::durable`), with its error type.

use std::path::Path;

use hover_core::durable;

use super::StoreError;

/// Flushes a directory's entries (creations, renames) to disk.
pub(crate) fn sync_dir(dir: &Path) -> Result<(), StoreError> {
    durable::sync_dir(dir).map_err(StoreError::io(dir))
}

/// Writes `contents` to `path` and syncs it.
pub(crate) fn write_synced(path: &Path, contents: &[u8]) -> Result<(), StoreError> {
    durable::write_synced(path, contents).map_err(StoreError::io(path))
}

/// Replaces `dir/target` atomically (a synced temporary file renamed over it, the directory synced).
pub(crate) fn replace_file(dir: &Path, target: &str, contents: &[u8]) -> Result<(), StoreError> {
    let destination = dir.join(target);
    durable::replace_file(&destination, contents).map_err(StoreError::io(&destination))
}
