//! Durable file writes, for every file a crash must not tear (checkpoints, run state, exports): the data
//! reaches the disk before the rename that publishes it, so a reader finds the old file or the new one.

use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The prefix of the temporary files [`replace_file`] leaves only when it is killed mid-write; a
/// directory's owner may delete such files on start.
pub const TEMPORARY_PREFIX: &str = ".tmp-";

/// Flushes a directory's entries (creations, renames) to disk.
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Writes `contents` to `path` and syncs it.
pub fn write_synced(path: &Path, contents: &[u8]) -> io::Result<()> {
    let mut file = File::create(path)?;
    file.write_all(contents)?;
    file.sync_all()
}

/// Replaces `path` atomically: writes a synced temporary file beside it (`.tmp-<name>-<pid>`), renames
/// it over `path`, then syncs the directory.
pub fn replace_file(path: &Path, contents: &[u8]) -> io::Result<()> {
    let (dir, temporary) = beside(path)?;
    let published = write_synced(&temporary, contents).and_then(|()| fs::rename(&temporary, path));
    if published.is_err() {
        let _ = fs::remove_file(&temporary);
    }
    published?;
    sync_dir(dir)
}

/// Creates the directory `out` holding `files` (name, contents) atomically: writes them into a synced
/// temporary directory beside `out` (`.tmp-<name>-<pid>`), renames it to `out` (which must not exist, or
/// be empty), then syncs the parent.
pub fn write_directory(out: &Path, files: &[(&str, &[u8])]) -> io::Result<()> {
    let (parent, temporary) = beside(out)?;
    fs::create_dir_all(parent)?;
    let staging = StagingDir::at(temporary)?;
    for (file_name, contents) in files {
        write_synced(&staging.path().join(file_name), contents)?;
    }
    staging.publish(out)
}

/// A directory filled under a temporary name (`.tmp-…`) and published by one rename once its files and
/// entries are synced; removed when dropped unpublished, so a failure leaves nothing behind (and a kill
/// leaves only a `.tmp-` entry).
pub struct StagingDir {
    path: PathBuf,
    published: bool,
}

impl StagingDir {
    /// A new empty staging directory in `parent` (created if missing), named `.tmp-<label>-<pid>`.
    pub fn create(parent: &Path, label: &str) -> io::Result<StagingDir> {
        fs::create_dir_all(parent)?;
        StagingDir::at(parent.join(format!("{TEMPORARY_PREFIX}{label}-{}", std::process::id())))
    }

    fn at(path: PathBuf) -> io::Result<StagingDir> {
        if path.exists() {
            fs::remove_dir_all(&path)?;
        }
        fs::create_dir(&path)?;
        Ok(StagingDir { path, published: false })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Syncs the directory, renames it to `out` (in the same parent; it must not exist, or be empty) and
    /// syncs the parent. The files in it must have been synced by their writer.
    pub fn publish(mut self, out: &Path) -> io::Result<()> {
        sync_dir(&self.path)?;
        fs::rename(&self.path, out)?;
        self.published = true;
        let parent = match out.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => parent,
            _ => Path::new("."),
        };
        sync_dir(parent)
    }
}

impl Drop for StagingDir {
    fn drop(&mut self) {
        if !self.published {
            let _ = fs::remove_dir_all(&self.path);
        }
    }
}

/// The directory holding `path` and the temporary that stands in for `path` there until it is published.
fn beside(path: &Path) -> io::Result<(&Path, PathBuf)> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "the path names no file or directory"))?;
    let dir = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let mut temporary = OsString::from(TEMPORARY_PREFIX);
    temporary.push(name);
    temporary.push(format!("-{}", std::process::id()));
    Ok((dir, dir.join(temporary)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replaced_file_holds_the_new_contents_and_no_temporary_is_left() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("state.json");
        replace_file(&path, b"old").unwrap();
        replace_file(&path, b"new").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![OsString::from("state.json")]);
    }

    #[test]
    fn a_failed_replace_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("target");
        fs::create_dir(&path).unwrap();
        fs::write(path.join("inside"), b"kept").unwrap();
        // A file cannot be renamed over a non-empty directory.
        assert!(replace_file(&path, b"new").is_err());
        assert_eq!(fs::read(path.join("inside")).unwrap(), b"kept");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_directory_appears_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("pulled");
        write_directory(&out, &[("a.bin", b"one"), ("b.bin", b"two")]).unwrap();
        assert_eq!(fs::read(out.join("a.bin")).unwrap(), b"one");
        assert_eq!(fs::read(out.join("b.bin")).unwrap(), b"two");
        // Into an existing, non-empty directory: refused, the old contents kept, no temporary left.
        assert!(write_directory(&out, &[("c.bin", b"three")]).is_err());
        assert!(!out.join("c.bin").exists());
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![OsString::from("pulled")]);
    }

    #[test]
    fn a_path_without_a_file_name_is_refused() {
        let error = replace_file(Path::new("/"), b"x").unwrap_err();
        assert_eq!(error.kind(), io::ErrorKind::InvalidInput);
    }
}
