//! Receiving a checkpoint stream straight into a directory of files, in bounded memory: each data chunk
//! is written to the file it belongs to as it arrives (the header's file list says where each file
//! starts), each file is hashed as it is written and checked against its declared sha256 once complete,
//! and the whole payload against the trailer's. Memory holds one chunk, whatever the checkpoint's size.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use tokio_stream::{Stream, StreamExt};
use tonic::Status;

use crate::transfer::{checkpoint_file_ranges, FileRange, Reassembled, Reassembler, Streamed, TransferError};
use crate::v1::{CheckpointChunk, CheckpointHeader};

/// Receives a checkpoint from `stream` into `dir` (an existing, empty directory the caller publishes or
/// removes): one file per entry of the header's file list, every size and sha256 checked. Returns the
/// header and the payload's sha256 (the payload itself is on disk, not in the result).
pub async fn receive_checkpoint_files<S>(
    mut stream: S,
    max_total_bytes: u64,
    dir: &Path,
) -> Result<Reassembled<CheckpointHeader>, TransferError>
where
    S: Stream<Item = Result<CheckpointChunk, Status>> + Unpin,
{
    let mut reassembler = Reassembler::<CheckpointHeader>::streaming(max_total_bytes);
    let mut files: Option<FilesWriter> = None;
    while let Some(message) = stream.next().await {
        let message = message.map_err(|status| TransferError::Stream {
            code: status.code(),
            message: status.message().to_string(),
        })?;
        match reassembler.push_message_streaming(message)? {
            Streamed::Header => {
                let header = reassembler.header().ok_or(TransferError::NoHeader)?;
                let ranges = checkpoint_file_ranges(header, header.total_size)?;
                files = Some(FilesWriter::new(dir, ranges)?);
            }
            Streamed::Data(data) => match files.as_mut() {
                Some(files) => files.write(&data)?,
                None => return Err(TransferError::NoHeader),
            },
            Streamed::Done(done) => {
                if let Some(files) = files {
                    files.finish()?;
                }
                return Ok(done);
            }
        }
    }
    Err(reassembler.ended_early())
}

/// The payload's bytes routed into the files they belong to, in order.
struct FilesWriter {
    dir: PathBuf,
    ranges: std::vec::IntoIter<FileRange>,
    current: Option<OpenFile>,
}

struct OpenFile {
    range: FileRange,
    path: PathBuf,
    file: File,
    hasher: Sha256,
    written: u64,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> TransferError + '_ {
    move |error| TransferError::Io {
        path: path.display().to_string(),
        message: error.to_string(),
    }
}

impl FilesWriter {
    fn new(dir: &Path, ranges: Vec<FileRange>) -> Result<FilesWriter, TransferError> {
        let mut writer = FilesWriter {
            dir: dir.to_path_buf(),
            ranges: ranges.into_iter(),
            current: None,
        };
        writer.advance()?;
        Ok(writer)
    }

    /// Closes every complete file and opens the next one that still expects bytes.
    fn advance(&mut self) -> Result<(), TransferError> {
        loop {
            match &self.current {
                Some(open) if open.written < open.range.end - open.range.start => return Ok(()),
                Some(_) => {
                    let done = self.current.take().expect("matched as present");
                    done.file.sync_all().map_err(io_error(&done.path))?;
                    done.range
                        .check_sha256(hover_core::hex::encode(&done.hasher.finalize()))?;
                }
                None => {}
            }
            let Some(range) = self.ranges.next() else {
                return Ok(());
            };
            // The names were checked to be plain file names by `checkpoint_file_ranges`.
            let path = self.dir.join(&range.name);
            let file = File::options()
                .write(true)
                .create_new(true)
                .open(&path)
                .map_err(io_error(&path))?;
            self.current = Some(OpenFile {
                range,
                path,
                file,
                hasher: Sha256::new(),
                written: 0,
            });
        }
    }

    fn write(&mut self, mut data: &[u8]) -> Result<(), TransferError> {
        while !data.is_empty() {
            // The reassembler refuses bytes beyond the declared size, which the ranges cover exactly.
            let Some(open) = self.current.as_mut() else {
                return Err(TransferError::UndeclaredBytes {
                    files_total: 0,
                    payload: data.len() as u64,
                });
            };
            let room = (open.range.end - open.range.start - open.written) as usize;
            let (part, rest) = data.split_at(room.min(data.len()));
            open.file.write_all(part).map_err(io_error(&open.path))?;
            open.hasher.update(part);
            open.written += part.len() as u64;
            data = rest;
            self.advance()?;
        }
        Ok(())
    }

    fn finish(mut self) -> Result<(), TransferError> {
        self.advance()?;
        match self.current {
            Some(open) => Err(TransferError::Truncated {
                received: open.range.start + open.written,
                declared: open.range.end,
            }),
            None => hover_core::durable::sync_dir(&self.dir).map_err(io_error(&self.dir)),
        }
    }
}

#[cfg(test)]
mod tests {
    use bytes::Bytes;

    use super::*;
    use crate::transfer::{describe_files, split};
    use crate::v1::CheckpointMeta;

    /// A checkpoint of three files (one empty) as `(header, payload)`.
    fn checkpoint(files: &[(&str, &[u8])]) -> (CheckpointHeader, Bytes) {
        let payload: Vec<u8> = files.iter().flat_map(|(_, data)| data.iter().copied()).collect();
        let header = CheckpointHeader {
            meta: Some(CheckpointMeta {
                id: "c".into(),
                files: describe_files(files.iter().copied()),
                ..Default::default()
            }),
            total_size: payload.len() as u64,
        };
        (header, Bytes::from(payload))
    }

    fn frames(header: CheckpointHeader, payload: Bytes, chunk_bytes: usize) -> Vec<Result<CheckpointChunk, Status>> {
        split::<CheckpointChunk>(header, payload, chunk_bytes).map(Ok).collect()
    }

    #[tokio::test]
    async fn chunks_that_straddle_files_land_in_their_files() {
        let big: Vec<u8> = (0..10_000u32).map(|i| (i % 251) as u8).collect();
        let files: [(&str, &[u8]); 3] = [("policy.safetensors", &big), ("empty", b""), ("env_spec.pb", b"spec")];
        let (header, payload) = checkpoint(&files);
        let dir = tempfile::tempdir().unwrap();
        // 333-byte chunks: most cross a file boundary somewhere, one spans the empty file.
        let stream = tokio_stream::iter(frames(header, payload.clone(), 333));
        let done = receive_checkpoint_files(stream, 1 << 20, dir.path()).await.unwrap();
        assert_eq!(done.sha256, crate::transfer::sha256_hex(&payload));
        assert!(done.payload.is_empty(), "the payload stays on disk");
        for (name, data) in files {
            assert_eq!(std::fs::read(dir.path().join(name)).unwrap(), data, "{name}");
        }
    }

    #[tokio::test]
    async fn a_file_whose_bytes_differ_from_its_declared_hash_is_refused() {
        let (mut header, payload) = checkpoint(&[("a", b"first file"), ("b", b"second")]);
        header.meta.as_mut().unwrap().files[1].sha256 = crate::transfer::sha256_hex(b"other!");
        let dir = tempfile::tempdir().unwrap();
        let stream = tokio_stream::iter(frames(header, payload, 4));
        let error = receive_checkpoint_files(stream, 1 << 20, dir.path()).await.unwrap_err();
        assert!(
            matches!(error, TransferError::FileShaMismatch { ref name, .. } if name == "b"),
            "{error}"
        );
    }

    #[tokio::test]
    async fn a_stream_that_ends_early_is_refused() {
        let (header, payload) = checkpoint(&[("a", b"0123456789")]);
        let mut frames = frames(header, payload, 3);
        frames.truncate(frames.len() - 2);
        let dir = tempfile::tempdir().unwrap();
        let error = receive_checkpoint_files(tokio_stream::iter(frames), 1 << 20, dir.path())
            .await
            .unwrap_err();
        assert!(matches!(error, TransferError::Truncated { .. }), "{error}");
    }
}
