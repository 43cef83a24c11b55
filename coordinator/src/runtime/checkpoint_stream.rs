//! Checkpoints through the coordinator in bounded memory. An upload is checked frame by frame and
//! written to a staging file beside the store, then into the store; a pull verifies the stored files,
//! then streams them a chunk at a time, hashing what it sends. Disk work runs on blocking threads, never
//! on the async workers; memory holds a few chunks whatever the checkpoint's size.

use std::fs::{self, File};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use bytes::Bytes;
use hover_core::durable::TEMPORARY_PREFIX;
use hover_proto::transfer::{checkpoint_file_ranges, ChunkMessage, FileRange, Frame, Reassembler, Streamed};
use hover_proto::{CheckpointChunk, CheckpointHeader, CheckpointMeta, DataChunk, TransferTrailer};
use sha2::{Digest, Sha256};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::StreamExt;
use tonic::codegen::BoxStream;
use tonic::{Status, Streaming};

use super::service::{off_the_workers, store_status, Run};
use crate::checkpoints::Manifest;

/// Largest checkpoint accepted in an upload (bytes).
pub const MAX_CHECKPOINT_BYTES: u64 = 4 * 1024 * 1024 * 1024;
/// Frames a pull reads ahead of the client; with the chunk in hand, the pull's whole buffer.
const READ_AHEAD_FRAMES: usize = 2;
const HASH_BUFFER_BYTES: usize = 1 << 20;

/// Receives an upload and stores it; returns the stored checkpoint's metadata.
pub async fn receive(run: Arc<Run>, mut frames: Streaming<CheckpointChunk>) -> Result<CheckpointMeta, Status> {
    let dir = run.store.root().to_path_buf();
    let mut staged = off_the_workers(move || StagedPayload::create(&dir).map_err(internal)).await?;
    let mut reassembler = Reassembler::<CheckpointHeader>::streaming(MAX_CHECKPOINT_BYTES);
    while let Some(message) = frames.next().await {
        match reassembler.push_message_streaming(message?)? {
            Streamed::Header => {}
            Streamed::Data(data) => {
                staged = off_the_workers(move || {
                    staged.append(&data).map_err(internal)?;
                    Ok(staged)
                })
                .await?;
            }
            Streamed::Done(done) => return off_the_workers(move || store_staged(&run, &done.header, &staged)).await,
        }
    }
    Err(reassembler.ended_early().into())
}

/// Streams checkpoint `id` in frames of at most `chunk_bytes`, after verifying it: a checkpoint damaged
/// in the store is refused before a byte is sent, one that changes while it is sent ends in DATA_LOSS.
pub async fn send(run: Arc<Run>, id: String, chunk_bytes: usize) -> Result<BoxStream<CheckpointChunk>, Status> {
    let (manifest, payload) = off_the_workers(move || run.store.open_payload(&id).map_err(store_status)).await?;
    let (sender, receiver) = mpsc::channel(READ_AHEAD_FRAMES);
    tokio::task::spawn_blocking(move || send_payload(&manifest, payload, chunk_bytes.max(1), &sender));
    Ok(Box::pin(ReceiverStream::new(receiver)))
}

type FrameSender = mpsc::Sender<Result<CheckpointChunk, Status>>;

fn send_payload(manifest: &Manifest, mut payload: Box<dyn Read + Send>, chunk_bytes: usize, sender: &FrameSender) {
    // A failed send means the client went away: stop reading.
    let send = |frame: Result<CheckpointChunk, Status>| sender.blocking_send(frame).is_ok();
    let header = CheckpointHeader {
        meta: Some(CheckpointMeta::from(manifest)),
        total_size: manifest.size,
    };
    if !send(Ok(CheckpointChunk::from_frame(Frame::Header(header)))) {
        return;
    }
    let mut hasher = Sha256::new();
    let mut sent = 0u64;
    for sequence in 0u64.. {
        let data = match read_chunk(&mut payload, chunk_bytes) {
            Ok(data) if data.is_empty() => break,
            Ok(data) => data,
            Err(error) => {
                let status = Status::data_loss(format!("checkpoint {}: reading it failed: {error}", manifest.id));
                send(Err(status));
                return;
            }
        };
        hasher.update(&data);
        sent += data.len() as u64;
        let frame = Frame::Data(DataChunk {
            sequence,
            data: Bytes::from(data),
        });
        if !send(Ok(CheckpointChunk::from_frame(frame))) {
            return;
        }
    }
    let actual = hover_core::hex::encode(&hasher.finalize());
    let last = if sent == manifest.size && actual == manifest.sha256 {
        Ok(CheckpointChunk::from_frame(Frame::Trailer(TransferTrailer {
            sha256: actual,
        })))
    } else {
        Err(Status::data_loss(format!(
            "checkpoint {}: changed while it was sent ({sent} bytes hashing to {actual}; the manifest says {} \
             bytes, {})",
            manifest.id, manifest.size, manifest.sha256
        )))
    };
    send(last);
}

/// Up to `chunk_bytes` of `payload`: fewer only at its end, none after.
fn read_chunk(payload: &mut dyn Read, chunk_bytes: usize) -> std::io::Result<Vec<u8>> {
    let mut data = Vec::with_capacity(chunk_bytes);
    Read::take(payload, chunk_bytes as u64).read_to_end(&mut data)?;
    Ok(data)
}

/// An upload's payload on disk while it arrives; removed when dropped (a leftover of a crash starts
/// with the store's temporary prefix and is removed when the store opens).
struct StagedPayload {
    path: PathBuf,
    file: File,
    len: u64,
}

impl StagedPayload {
    fn create(dir: &Path) -> std::io::Result<StagedPayload> {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let name = format!(
            "{TEMPORARY_PREFIX}upload-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let path = dir.join(name);
        let file = File::options().write(true).create_new(true).open(&path)?;
        Ok(StagedPayload { path, file, len: 0 })
    }

    fn append(&mut self, data: &[u8]) -> std::io::Result<()> {
        self.file.write_all(data)?;
        self.len += data.len() as u64;
        Ok(())
    }

    /// The bytes of `range`, read from the start of the range.
    fn open_range(&self, range: &FileRange) -> std::io::Result<impl Read> {
        let mut file = File::open(&self.path)?;
        file.seek(SeekFrom::Start(range.start))?;
        Ok(file.take(range.end - range.start))
    }
}

impl Drop for StagedPayload {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

/// Checks every declared file of the staged payload (names, ranges, digests), then stores it. Nothing
/// reaches the store unless every file is as declared.
fn store_staged(run: &Run, header: &CheckpointHeader, staged: &StagedPayload) -> Result<CheckpointMeta, Status> {
    let meta = header
        .meta
        .clone()
        .ok_or_else(|| Status::invalid_argument("header.meta: missing"))?;
    let ranges = checkpoint_file_ranges(header, staged.len)?;
    for range in &ranges {
        range.check_sha256(hash_of(staged.open_range(range).map_err(internal)?).map_err(internal)?)?;
    }
    let mut files: Vec<(String, Box<dyn Read>)> = Vec::with_capacity(ranges.len());
    for range in &ranges {
        files.push((
            range.name.clone(),
            Box::new(staged.open_range(range).map_err(internal)?),
        ));
    }
    let stored = run.store_checkpoint_from(&meta, files).map_err(store_status)?;
    if stored.phase_end {
        run.phase_finished(&stored.phase)
            .map_err(|e| Status::internal(e.to_string()))?;
    }
    Ok(stored)
}

fn hash_of(mut reader: impl Read) -> std::io::Result<String> {
    let mut hasher = Sha256::new();
    let mut buffer = vec![0u8; HASH_BUFFER_BYTES];
    loop {
        let read = reader.read(&mut buffer)?;
        if read == 0 {
            return Ok(hover_core::hex::encode(&hasher.finalize()));
        }
        hasher.update(&buffer[..read]);
    }
}

fn internal(error: std::io::Error) -> Status {
    Status::internal(format!("checkpoint staging: {error}"))
}
