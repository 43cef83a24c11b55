//! Durable file system steps: data reaches the disk before the rename that publishes it.

use std::fs::{self, File};
use std::io::Write;
use std::path::Path;

use super::StoreError;

/// Flushes a directory's entries (creations, renames) to disk.
pub(crate) fn sync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir)
        .and_then(|handle| handle.sync_all())
        .map_err(StoreError::io(dir))
}

/// Writes `contents` to `path` and syncs it.
pub(crate) fn write_synced(path: &Path, contents: &[u8]) -> Result<(), StoreError> {
    let mut file = File::create(path).map_err(StoreError::io(path))?;
    file.write_all(contents)
        .and_then(|()| file.sync_all())
        .map_err(StoreError::io(path))
}

/// Replaces `target` atomically: writes a synced temporary file next to it, renames it over `target`,
/// then syncs the directory.
pub(crate) fn replace_file(dir: &Path, target: &str, contents: &[u8]) -> Result<(), StoreError> {
    let temporary = dir.join(format!(".tmp-{target}-{}", std::process::id()));
    write_synced(&temporary, contents)?;
    let destination = dir.join(target);
    fs::rename(&temporary, &destination).map_err(StoreError::io(&destination))?;
    sync_dir(dir)
}
