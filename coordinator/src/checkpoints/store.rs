use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

use hover_core::durable::TEMPORARY_PREFIX;
use sha2::{Digest, Sha256};

use super::durable::{replace_file, sync_dir, write_synced};
use super::names::{check_file_name, check_name, MANIFEST_FILE};
use super::{Manifest, ManifestFile, StoreError};

const LATEST_FILE: &str = "LATEST";
const COPY_BUFFER_BYTES: usize = 1 << 20;

/// Which checkpoints survive: the newest `keep_last`, every phase-end checkpoint, and the latest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Retention {
    pub keep_last: usize,
}

impl Default for Retention {
    fn default() -> Self {
        Self { keep_last: 5 }
    }
}

/// What a new checkpoint is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CheckpointRequest {
    pub run: String,
    pub phase: String,
    pub iteration: u64,
    pub phase_end: bool,
}

/// A checkpoint read back and verified against its manifest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checkpoint {
    pub manifest: Manifest,
    /// File names and contents, in manifest order.
    pub files: Vec<(String, Vec<u8>)>,
}

impl Checkpoint {
    /// The contents of file `name`.
    pub fn file(&self, name: &str) -> Option<&[u8]> {
        self.files
            .iter()
            .find(|(file, _)| file == name)
            .map(|(_, data)| data.as_slice())
    }

    /// All files concatenated in manifest order (the payload of a checkpoint transfer).
    pub fn payload(&self) -> Vec<u8> {
        self.files.iter().flat_map(|(_, data)| data.iter().copied()).collect()
    }
}

/// A checkpoint directory whose manifest cannot be read.
#[derive(Debug)]
pub struct DamagedCheckpoint {
    pub id: String,
    pub error: StoreError,
}

/// The store's checkpoints, oldest first.
#[derive(Debug, Default)]
pub struct Listing {
    pub checkpoints: Vec<Manifest>,
    pub damaged: Vec<DamagedCheckpoint>,
}

/// What opening the store repaired.
#[derive(Debug, Default)]
pub struct Recovery {
    /// Leftovers of interrupted writes, removed.
    pub removed_temporaries: Vec<PathBuf>,
    /// `LATEST` after recovery.
    pub latest: Option<String>,
    /// Set when `LATEST` was missing or pointed at a missing or corrupt checkpoint: why it was replaced.
    pub replaced_latest: Option<String>,
}

/// A directory of checkpoints, written atomically and read back verified.
#[derive(Debug)]
pub struct CheckpointStore {
    root: PathBuf,
    retention: Retention,
    /// Serialises writers within this process (sequence allocation, `LATEST`, retention).
    write_lock: Mutex<()>,
}

impl CheckpointStore {
    /// Opens (creating if needed) the store at `root` and recovers from interrupted writes: temporary
    /// entries are removed and a `LATEST` that is missing, dangling or corrupt falls back to the newest
    /// checkpoint that verifies.
    pub fn open(root: impl Into<PathBuf>, retention: Retention) -> Result<(Self, Recovery), StoreError> {
        let root = root.into();
        fs::create_dir_all(&root).map_err(StoreError::io(&root))?;
        let store = Self {
            root,
            retention,
            write_lock: Mutex::new(()),
        };
        let mut recovery = Recovery {
            removed_temporaries: store.remove_temporaries()?,
            ..Recovery::default()
        };
        let (latest, replaced_latest) = store.recover_latest()?;
        recovery.latest = latest;
        recovery.replaced_latest = replaced_latest;
        Ok((store, recovery))
    }

    /// The store directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Writes a checkpoint of in-memory files, makes it `LATEST` and applies retention.
    pub fn write(&self, request: &CheckpointRequest, files: &[(&str, &[u8])]) -> Result<Manifest, StoreError> {
        let readers = files
            .iter()
            .map(|(name, data)| (name.to_string(), Box::new(*data) as Box<dyn Read + '_>));
        self.write_from_readers(request, readers.collect())
    }

    /// Writes a checkpoint whose files are read from `files` (streamed, never held whole in memory), makes
    /// it `LATEST` and applies retention.
    pub fn write_from_readers(
        &self,
        request: &CheckpointRequest,
        files: Vec<(String, Box<dyn Read + '_>)>,
    ) -> Result<Manifest, StoreError> {
        check_name("run", &request.run)?;
        check_name("phase", &request.phase)?;
        if files.is_empty() {
            return Err(StoreError::NoFiles);
        }
        for (index, (name, _)) in files.iter().enumerate() {
            check_file_name(name)?;
            if files[..index].iter().any(|(other, _)| other == name) {
                return Err(StoreError::InvalidName {
                    field: "file name",
                    value: name.clone(),
                    reason: "appears twice",
                });
            }
        }
        let _guard = self.write_lock.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let id = format!(
            "{:06}-{}-{:08}",
            self.next_sequence()?,
            request.phase,
            request.iteration
        );
        let staging = self.root.join(format!("{TEMPORARY_PREFIX}{id}-{}", std::process::id()));
        fs::create_dir(&staging).map_err(StoreError::io(&staging))?;
        let manifest = match write_staged(&staging, &id, request, files) {
            Ok(manifest) => manifest,
            Err(error) => {
                // Best effort: a leftover is also removed at the next open.
                let _ = fs::remove_dir_all(&staging);
                return Err(error);
            }
        };
        let destination = self.root.join(&id);
        fs::rename(&staging, &destination).map_err(StoreError::io(&destination))?;
        sync_dir(&self.root)?;
        self.set_latest(&id)?;
        self.apply_retention(&id)?;
        Ok(manifest)
    }

    /// All checkpoints, oldest first, with those whose manifest cannot be read listed apart. Only
    /// manifests are read; use [`CheckpointStore::read`] or [`CheckpointStore::verify`] to check data.
    pub fn list(&self) -> Result<Listing, StoreError> {
        let mut listing = Listing::default();
        for id in self.checkpoint_ids()? {
            match self.read_manifest(&id) {
                Ok(manifest) => listing.checkpoints.push(manifest),
                Err(error) => listing.damaged.push(DamagedCheckpoint { id, error }),
            }
        }
        Ok(listing)
    }

    /// The id `LATEST` points at.
    pub fn latest_id(&self) -> Result<Option<String>, StoreError> {
        let path = self.root.join(LATEST_FILE);
        match fs::read_to_string(&path) {
            Ok(contents) => Ok(Some(contents.trim().to_string()).filter(|id| !id.is_empty())),
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(StoreError::Io { path, source }),
        }
    }

    /// Reads checkpoint `id` and verifies every file's size and sha256 and the checkpoint's sha256.
    pub fn read(&self, id: &str) -> Result<Checkpoint, StoreError> {
        let manifest = self.read_manifest(id)?;
        let dir = self.root.join(id);
        let mut whole = Sha256::new();
        let mut files = Vec::with_capacity(manifest.files.len());
        for entry in &manifest.files {
            let data = read_verified_file(id, &dir, entry)?;
            whole.update(&data);
            files.push((entry.name.clone(), data));
        }
        let total: u64 = files.iter().map(|(_, data)| data.len() as u64).sum();
        check_whole(id, &manifest, total, hex(&whole.finalize()))?;
        Ok(Checkpoint { manifest, files })
    }

    /// The checkpoint `LATEST` points at, verified.
    pub fn read_latest(&self) -> Result<Option<Checkpoint>, StoreError> {
        self.latest_id()?.map(|id| self.read(&id)).transpose()
    }

    /// Verifies checkpoint `id` as [`CheckpointStore::read`] does and returns its manifest, reading each
    /// file in blocks: memory stays bounded whatever the checkpoint's size.
    pub fn verify(&self, id: &str) -> Result<Manifest, StoreError> {
        let manifest = self.read_manifest(id)?;
        let dir = self.root.join(id);
        let mut whole = Sha256::new();
        let mut buffer = vec![0u8; COPY_BUFFER_BYTES];
        for entry in &manifest.files {
            check_listed_name(id, entry)?;
            let mut file = File::open(dir.join(&entry.name)).map_err(|error| unreadable(id, entry, error))?;
            let mut own = Sha256::new();
            let mut size = 0u64;
            loop {
                let read = file.read(&mut buffer).map_err(|error| unreadable(id, entry, error))?;
                if read == 0 {
                    break;
                }
                own.update(&buffer[..read]);
                whole.update(&buffer[..read]);
                size += read as u64;
            }
            check_file(id, entry, size, hex(&own.finalize()))?;
        }
        let total: u64 = manifest.files.iter().map(|entry| entry.size).sum();
        check_whole(id, &manifest, total, hex(&whole.finalize()))?;
        Ok(manifest)
    }

    /// The payload of checkpoint `id` (its files concatenated in manifest order) as a reader, after
    /// [`CheckpointStore::verify`]: a sender streams it without holding it, and hashes what it sends,
    /// since the files could still change under it.
    pub fn open_payload(&self, id: &str) -> Result<(Manifest, Box<dyn Read + Send>), StoreError> {
        let manifest = self.verify(id)?;
        let dir = self.root.join(id);
        let mut payload: Box<dyn Read + Send> = Box::new(std::io::empty());
        for entry in &manifest.files {
            let file = File::open(dir.join(&entry.name)).map_err(|error| unreadable(id, entry, error))?;
            payload = Box::new(payload.chain(file.take(entry.size)));
        }
        Ok((manifest, payload))
    }

    fn read_manifest(&self, id: &str) -> Result<Manifest, StoreError> {
        check_name("checkpoint id", id)?;
        let dir = self.root.join(id);
        if !dir.is_dir() {
            return Err(StoreError::NotFound { id: id.to_string() });
        }
        let path = dir.join(MANIFEST_FILE);
        let text = fs::read_to_string(&path)
            .map_err(|error| StoreError::corrupt(id, format!("{MANIFEST_FILE}: cannot be read: {error}")))?;
        let manifest: Manifest = serde_json::from_str(&text)
            .map_err(|error| StoreError::corrupt(id, format!("{MANIFEST_FILE}: invalid: {error}")))?;
        if manifest.id != id {
            return Err(StoreError::corrupt(
                id,
                format!("{MANIFEST_FILE}: id is {:?}", manifest.id),
            ));
        }
        Ok(manifest)
    }

    /// Checkpoint directory names, oldest first (ids start with their sequence number).
    fn checkpoint_ids(&self) -> Result<Vec<String>, StoreError> {
        let mut ids: Vec<(u64, String)> = Vec::new();
        for entry in fs::read_dir(&self.root).map_err(StoreError::io(&self.root))? {
            let entry = entry.map_err(StoreError::io(&self.root))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some(sequence) = sequence_of(&name).filter(|_| entry.path().is_dir()) {
                ids.push((sequence, name));
            }
        }
        ids.sort();
        Ok(ids.into_iter().map(|(_, id)| id).collect())
    }

    fn next_sequence(&self) -> Result<u64, StoreError> {
        let last = self.checkpoint_ids()?.iter().filter_map(|id| sequence_of(id)).max();
        Ok(last.map_or(1, |sequence| sequence + 1))
    }

    fn set_latest(&self, id: &str) -> Result<(), StoreError> {
        replace_file(&self.root, LATEST_FILE, format!("{id}\n").as_bytes())
    }

    fn remove_temporaries(&self) -> Result<Vec<PathBuf>, StoreError> {
        let mut removed = Vec::new();
        for entry in fs::read_dir(&self.root).map_err(StoreError::io(&self.root))? {
            let entry = entry.map_err(StoreError::io(&self.root))?;
            if !entry.file_name().to_string_lossy().starts_with(TEMPORARY_PREFIX) {
                continue;
            }
            let path = entry.path();
            let result = if path.is_dir() {
                fs::remove_dir_all(&path)
            } else {
                fs::remove_file(&path)
            };
            result.map_err(StoreError::io(&path))?;
            removed.push(path);
        }
        if !removed.is_empty() {
            sync_dir(&self.root)?;
        }
        Ok(removed)
    }

    /// Keeps `LATEST` if it verifies; otherwise points it at the newest checkpoint that does.
    fn recover_latest(&self) -> Result<(Option<String>, Option<String>), StoreError> {
        let ids = self.checkpoint_ids()?;
        let reason = match self.latest_id()? {
            None if ids.is_empty() => return Ok((None, None)),
            None => "LATEST is missing".to_string(),
            Some(id) => match self.verify(&id) {
                Ok(_) => return Ok((Some(id), None)),
                Err(error) => format!("LATEST pointed at {id}: {error}"),
            },
        };
        let newest_verified = ids.into_iter().rev().find(|id| self.verify(id).is_ok());
        match &newest_verified {
            Some(id) => self.set_latest(id)?,
            None => {
                let path = self.root.join(LATEST_FILE);
                if path.exists() {
                    fs::remove_file(&path).map_err(StoreError::io(&path))?;
                    sync_dir(&self.root)?;
                }
            }
        }
        Ok((newest_verified, Some(reason)))
    }

    /// Removes checkpoints outside the retention set. Removal renames first, so that a crash mid-removal
    /// leaves a temporary (cleared at open) rather than a half-deleted checkpoint.
    fn apply_retention(&self, latest: &str) -> Result<(), StoreError> {
        let checkpoints = self.list()?.checkpoints;
        let keep_from = checkpoints.len().saturating_sub(self.retention.keep_last);
        for (index, manifest) in checkpoints.iter().enumerate() {
            if index >= keep_from || manifest.phase_end || manifest.id == latest {
                continue;
            }
            let doomed = self.root.join(format!("{TEMPORARY_PREFIX}removed-{}", manifest.id));
            let source = self.root.join(&manifest.id);
            fs::rename(&source, &doomed).map_err(StoreError::io(&source))?;
            sync_dir(&self.root)?;
            fs::remove_dir_all(&doomed).map_err(StoreError::io(&doomed))?;
        }
        Ok(())
    }
}

/// Writes the files and the manifest into `staging` and syncs them all, the directory included.
fn write_staged(
    staging: &Path,
    id: &str,
    request: &CheckpointRequest,
    files: Vec<(String, Box<dyn Read + '_>)>,
) -> Result<Manifest, StoreError> {
    let mut whole = Sha256::new();
    let mut entries = Vec::with_capacity(files.len());
    for (name, mut reader) in files {
        let path = staging.join(&name);
        let mut file = File::create(&path).map_err(StoreError::io(&path))?;
        let mut hasher = Sha256::new();
        let mut size = 0u64;
        let mut buffer = vec![0u8; COPY_BUFFER_BYTES];
        loop {
            let count = reader.read(&mut buffer).map_err(StoreError::io(&path))?;
            if count == 0 {
                break;
            }
            file.write_all(&buffer[..count]).map_err(StoreError::io(&path))?;
            hasher.update(&buffer[..count]);
            whole.update(&buffer[..count]);
            size += count as u64;
        }
        file.sync_all().map_err(StoreError::io(&path))?;
        entries.push(ManifestFile {
            name,
            size,
            sha256: hex(&hasher.finalize()),
        });
    }
    let manifest = Manifest {
        id: id.to_string(),
        run: request.run.clone(),
        phase: request.phase.clone(),
        iteration: request.iteration,
        phase_end: request.phase_end,
        size: entries.iter().map(|entry| entry.size).sum(),
        sha256: hex(&whole.finalize()),
        created_unix_ms: unix_ms_now(),
        files: entries,
    };
    let json = serde_json::to_vec_pretty(&manifest).map_err(|error| StoreError::Io {
        path: staging.join(MANIFEST_FILE),
        source: std::io::Error::other(error),
    })?;
    write_synced(&staging.join(MANIFEST_FILE), &json)?;
    sync_dir(staging)?;
    Ok(manifest)
}

fn read_verified_file(id: &str, dir: &Path, entry: &ManifestFile) -> Result<Vec<u8>, StoreError> {
    check_listed_name(id, entry)?;
    let data = fs::read(dir.join(&entry.name)).map_err(|error| unreadable(id, entry, error))?;
    check_file(id, entry, data.len() as u64, hex(&Sha256::digest(&data)))?;
    Ok(data)
}

fn check_listed_name(id: &str, entry: &ManifestFile) -> Result<(), StoreError> {
    check_file_name(&entry.name).map_err(|error| StoreError::corrupt(id, format!("{MANIFEST_FILE}: {error}")))
}

fn unreadable(id: &str, entry: &ManifestFile, error: std::io::Error) -> StoreError {
    StoreError::corrupt(id, format!("file {}: cannot be read: {error}", entry.name))
}

/// Refuses a file whose size or digest differs from its manifest entry.
fn check_file(id: &str, entry: &ManifestFile, size: u64, actual: String) -> Result<(), StoreError> {
    if size != entry.size {
        let kind = if size < entry.size { "truncated" } else { "too long" };
        let problem = format!(
            "file {}: {size} bytes, manifest says {} ({kind})",
            entry.name, entry.size
        );
        return Err(StoreError::corrupt(id, problem));
    }
    if actual != entry.sha256 {
        let problem = format!(
            "file {}: sha256 is {actual}, manifest says {} (altered)",
            entry.name, entry.sha256
        );
        return Err(StoreError::corrupt(id, problem));
    }
    Ok(())
}

/// Refuses a checkpoint whose files' total or concatenated digest differs from its manifest.
fn check_whole(id: &str, manifest: &Manifest, total: u64, actual: String) -> Result<(), StoreError> {
    if total != manifest.size {
        return Err(StoreError::corrupt(
            id,
            format!("files hold {total} bytes, manifest.size says {}", manifest.size),
        ));
    }
    if actual != manifest.sha256 {
        let problem = format!(
            "checkpoint sha256 is {actual}, manifest.sha256 says {}",
            manifest.sha256
        );
        return Err(StoreError::corrupt(id, problem));
    }
    Ok(())
}

/// The sequence number a checkpoint id starts with (`000042-...`).
fn sequence_of(id: &str) -> Option<u64> {
    let (digits, _) = id.split_once('-')?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

fn hex(digest: &[u8]) -> String {
    hover_core::hex::encode(digest)
}

fn unix_ms_now() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |elapsed| elapsed.as_millis() as i64)
}
