//! Chunked transfer of payloads larger than one message (policies, checkpoints).
//!
//! A transfer is a stream of frames: exactly one header first (declaring the payload's total size), then
//! data chunks with sequence numbers 0, 1, 2, ..., then one trailer with the sha256 of the whole payload.
//! [`split`] produces such a stream; [`Reassembler`] (or [`reassemble`] for a gRPC stream) checks it.

use bytes::{Bytes, BytesMut};
use hover_core::hex;
use sha2::{Digest, Sha256};
use tokio_stream::{Stream, StreamExt};
use tonic::Status;

use crate::v1::{
    checkpoint_chunk, policy_chunk, CheckpointChunk, CheckpointFile, CheckpointHeader, PolicyChunk, PolicyHeader,
};
use crate::v1::{DataChunk, TransferTrailer};

/// One frame of a transfer, independent of the message type that carries it.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame<H> {
    Header(H),
    Data(DataChunk),
    Trailer(TransferTrailer),
}

/// A header that declares the size of the payload that follows.
pub trait DeclaresSize {
    /// Declared payload size in bytes.
    fn total_size(&self) -> u64;
}

/// A stream message made of transfer frames (a `oneof part { header, data, trailer }`).
pub trait ChunkMessage: Sized {
    type Header: DeclaresSize;
    /// `None` when the message carries no part at all.
    fn into_frame(self) -> Option<Frame<Self::Header>>;
    fn from_frame(frame: Frame<Self::Header>) -> Self;
}

/// Why a transfer was refused. Each message names the frame or field at fault.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TransferError {
    #[error("transfer frame {index}: message has no `part` (expected header, data or trailer)")]
    EmptyFrame { index: u64 },
    #[error("transfer frame {index}: expected the header first, got a {got} frame")]
    MissingHeader { index: u64, got: &'static str },
    #[error("transfer frame {index}: a second header")]
    DuplicateHeader { index: u64 },
    #[error("header.total_size: declared {declared} bytes exceeds the bound of {max} bytes")]
    DeclaredSizeTooLarge { declared: u64, max: u64 },
    #[error("data.sequence: expected {expected}, got {got} (out of order, duplicated or missing chunk)")]
    OutOfOrder { expected: u64, got: u64 },
    #[error("data chunk {sequence}: payload would reach {received} bytes, more than the declared {declared}")]
    ExceedsDeclaredSize {
        sequence: u64,
        received: u64,
        declared: u64,
    },
    #[error("trailer: payload has {received} bytes, the header declared {declared}")]
    SizeMismatch { received: u64, declared: u64 },
    #[error("trailer.sha256: declared {declared:?}, payload hashes to {actual}")]
    ShaMismatch { declared: String, actual: String },
    #[error("transfer frame {index}: frame after the trailer")]
    FrameAfterTrailer { index: u64 },
    #[error("transfer ended before its trailer ({received} of {declared} bytes received)")]
    Truncated { received: u64, declared: u64 },
    #[error("transfer ended before its header")]
    NoHeader,
    #[error("meta.files[{name:?}]: ends at byte {end}, beyond the {payload}-byte payload")]
    FileOutsidePayload { name: String, end: u64, payload: u64 },
    #[error("meta.files[{name:?}].sha256: declared {declared:?}, file hashes to {actual}")]
    FileShaMismatch {
        name: String,
        declared: String,
        actual: String,
    },
    #[error("meta.files[{name:?}]: not a plain file name (empty, `.`, `..`, a path separator or NUL)")]
    UnsafeFileName { name: String },
    #[error("meta.id {id:?}: not a plain directory name (empty, `.`, `..`, a path separator or NUL)")]
    UnsafeCheckpointId { id: String },
    #[error("meta.files[{name:?}]: named twice")]
    DuplicateFileName { name: String },
    #[error("meta.files: files cover {files_total} bytes of a {payload}-byte payload")]
    UndeclaredBytes { files_total: u64, payload: u64 },
    #[error("transfer stream failed ({code:?}): {message}")]
    Stream { code: tonic::Code, message: String },
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

impl From<TransferError> for Status {
    fn from(error: TransferError) -> Self {
        match error {
            TransferError::DeclaredSizeTooLarge { .. } => Status::resource_exhausted(error.to_string()),
            TransferError::ShaMismatch { .. } | TransferError::FileShaMismatch { .. } => {
                Status::data_loss(error.to_string())
            }
            TransferError::Stream { code, message } => Status::new(code, message),
            TransferError::Io { .. } => Status::internal(error.to_string()),
            _ => Status::invalid_argument(error.to_string()),
        }
    }
}

/// Lower-case hex sha256 of `data`.
pub fn sha256_hex(data: &[u8]) -> String {
    hex::encode(&Sha256::digest(data))
}

/// Splits `payload` into header, data chunks of at most `chunk_bytes` (zero-copy slices) and trailer.
/// The header's declared size must equal `payload.len()`; an empty payload gives no data chunk.
pub fn split<M: ChunkMessage>(header: M::Header, payload: Bytes, chunk_bytes: usize) -> impl Iterator<Item = M> {
    debug_assert_eq!(
        header.total_size(),
        payload.len() as u64,
        "header must declare the payload size"
    );
    let chunk_bytes = chunk_bytes.max(1);
    let trailer = TransferTrailer {
        sha256: sha256_hex(&payload),
    };
    let chunk_count = payload.len().div_ceil(chunk_bytes);
    let data = (0..chunk_count).map(move |index| {
        let start = index * chunk_bytes;
        let end = (start + chunk_bytes).min(payload.len());
        Frame::Data(DataChunk {
            sequence: index as u64,
            data: payload.slice(start..end),
        })
    });
    std::iter::once(Frame::Header(header))
        .chain(data)
        .chain(std::iter::once(Frame::Trailer(trailer)))
        .map(M::from_frame)
}

/// A payload whose size and sha256 were verified.
#[derive(Debug, Clone, PartialEq)]
pub struct Reassembled<H> {
    pub header: H,
    pub payload: Bytes,
    /// Lower-case hex sha256 of the payload (equal to the trailer's).
    pub sha256: String,
}

/// Checks frames one at a time and accumulates the payload, bounded by `max_total_bytes`.
pub struct Reassembler<H> {
    max_total_bytes: u64,
    header: Option<H>,
    declared: u64,
    next_sequence: u64,
    frames_seen: u64,
    /// Payload bytes checked so far.
    received: u64,
    /// The payload, unless streaming.
    buffer: Option<BytesMut>,
    hasher: Sha256,
    finished: bool,
}

/// What one frame brought to a streaming [`Reassembler`].
#[derive(Debug, Clone, PartialEq)]
pub enum Streamed<H> {
    /// The header, accepted (read it with [`Reassembler::header`]).
    Header,
    /// The next checked slice of the payload, in order.
    Data(Bytes),
    /// The trailer: size and sha256 verified; the payload is empty (the caller kept the data).
    Done(Reassembled<H>),
}

impl<H: DeclaresSize> Reassembler<H> {
    /// Accepts payloads of at most `max_total_bytes`.
    pub fn new(max_total_bytes: u64) -> Self {
        Self {
            max_total_bytes,
            header: None,
            declared: 0,
            next_sequence: 0,
            frames_seen: 0,
            received: 0,
            buffer: Some(BytesMut::new()),
            hasher: Sha256::new(),
            finished: false,
        }
    }

    /// Checks frames as [`Reassembler::new`] does without keeping the payload: each checked data chunk is
    /// handed back by [`Reassembler::push_streaming`], so a receiver writes it out and holds one chunk.
    pub fn streaming(max_total_bytes: u64) -> Self {
        Self {
            buffer: None,
            ..Self::new(max_total_bytes)
        }
    }

    /// The header, once received.
    pub fn header(&self) -> Option<&H> {
        self.header.as_ref()
    }

    /// Feeds one frame; returns the verified payload after the trailer.
    pub fn push(&mut self, frame: Frame<H>) -> Result<Option<Reassembled<H>>, TransferError> {
        Ok(match self.push_streaming(frame)? {
            Streamed::Done(done) => Some(done),
            Streamed::Header | Streamed::Data(_) => None,
        })
    }

    /// Feeds one frame and says what it brought: the header, a checked slice of the payload, or the
    /// verified end (with the payload, unless the reassembler is [`Reassembler::streaming`]).
    pub fn push_streaming(&mut self, frame: Frame<H>) -> Result<Streamed<H>, TransferError> {
        let index = self.frames_seen;
        self.frames_seen += 1;
        if self.finished {
            return Err(TransferError::FrameAfterTrailer { index });
        }
        match (frame, self.header.is_some()) {
            (Frame::Header(header), false) => self.accept_header(header).map(|()| Streamed::Header),
            (Frame::Header(_), true) => Err(TransferError::DuplicateHeader { index }),
            (Frame::Data(_), false) => Err(TransferError::MissingHeader { index, got: "data" }),
            (Frame::Trailer(_), false) => Err(TransferError::MissingHeader { index, got: "trailer" }),
            (Frame::Data(chunk), true) => self.accept_data(chunk).map(Streamed::Data),
            (Frame::Trailer(trailer), true) => self.finish(trailer).map(Streamed::Done),
        }
    }

    /// Feeds one message; a message without a part is refused.
    pub fn push_message<M: ChunkMessage<Header = H>>(
        &mut self,
        message: M,
    ) -> Result<Option<Reassembled<H>>, TransferError> {
        let frame = self.frame_of(message)?;
        self.push(frame)
    }

    /// [`Reassembler::push_streaming`] for one message; a message without a part is refused.
    pub fn push_message_streaming<M: ChunkMessage<Header = H>>(
        &mut self,
        message: M,
    ) -> Result<Streamed<H>, TransferError> {
        let frame = self.frame_of(message)?;
        self.push_streaming(frame)
    }

    fn frame_of<M: ChunkMessage<Header = H>>(&self, message: M) -> Result<Frame<H>, TransferError> {
        message.into_frame().ok_or(TransferError::EmptyFrame {
            index: self.frames_seen,
        })
    }

    /// The error to report when the stream ends before the trailer.
    pub fn ended_early(&self) -> TransferError {
        match self.header {
            None => TransferError::NoHeader,
            Some(_) => TransferError::Truncated {
                received: self.received,
                declared: self.declared,
            },
        }
    }

    fn accept_header(&mut self, header: H) -> Result<(), TransferError> {
        let declared = header.total_size();
        if declared > self.max_total_bytes {
            return Err(TransferError::DeclaredSizeTooLarge {
                declared,
                max: self.max_total_bytes,
            });
        }
        // Reserving the declared size up front is safe: it is already bounded.
        if let Some(buffer) = self.buffer.as_mut() {
            buffer.reserve(declared as usize);
        }
        self.declared = declared;
        self.header = Some(header);
        Ok(())
    }

    fn accept_data(&mut self, chunk: DataChunk) -> Result<Bytes, TransferError> {
        if chunk.sequence != self.next_sequence {
            return Err(TransferError::OutOfOrder {
                expected: self.next_sequence,
                got: chunk.sequence,
            });
        }
        let received = self.received + chunk.data.len() as u64;
        if received > self.declared {
            return Err(TransferError::ExceedsDeclaredSize {
                sequence: chunk.sequence,
                received,
                declared: self.declared,
            });
        }
        self.hasher.update(&chunk.data);
        if let Some(buffer) = self.buffer.as_mut() {
            buffer.extend_from_slice(&chunk.data);
        }
        self.received = received;
        self.next_sequence += 1;
        Ok(chunk.data)
    }

    fn finish(&mut self, trailer: TransferTrailer) -> Result<Reassembled<H>, TransferError> {
        self.finished = true;
        let received = self.received;
        if received != self.declared {
            return Err(TransferError::SizeMismatch {
                received,
                declared: self.declared,
            });
        }
        let actual = hex::encode(&std::mem::take(&mut self.hasher).finalize());
        if !trailer.sha256.eq_ignore_ascii_case(&actual) {
            return Err(TransferError::ShaMismatch {
                declared: trailer.sha256,
                actual,
            });
        }
        let header = self.header.take().ok_or(TransferError::NoHeader)?;
        Ok(Reassembled {
            header,
            payload: self.buffer.take().map(BytesMut::freeze).unwrap_or_default(),
            sha256: actual,
        })
    }
}

/// Reads a whole transfer from a gRPC stream (e.g. `request.into_inner()` of a client-streaming call, or
/// the response stream of a server-streaming call) and verifies it.
pub async fn reassemble<M, S>(mut stream: S, max_total_bytes: u64) -> Result<Reassembled<M::Header>, TransferError>
where
    M: ChunkMessage,
    S: Stream<Item = Result<M, Status>> + Unpin,
{
    let mut reassembler = Reassembler::new(max_total_bytes);
    while let Some(message) = stream.next().await {
        let message = message.map_err(|status| TransferError::Stream {
            code: status.code(),
            message: status.message().to_string(),
        })?;
        if let Some(done) = reassembler.push_message(message)? {
            return Ok(done);
        }
    }
    Err(reassembler.ended_early())
}

impl DeclaresSize for CheckpointHeader {
    fn total_size(&self) -> u64 {
        self.total_size
    }
}

impl DeclaresSize for PolicyHeader {
    fn total_size(&self) -> u64 {
        self.total_size
    }
}

impl ChunkMessage for CheckpointChunk {
    type Header = CheckpointHeader;

    fn into_frame(self) -> Option<Frame<CheckpointHeader>> {
        Some(match self.part? {
            checkpoint_chunk::Part::Header(header) => Frame::Header(header),
            checkpoint_chunk::Part::Data(data) => Frame::Data(data),
            checkpoint_chunk::Part::Trailer(trailer) => Frame::Trailer(trailer),
        })
    }

    fn from_frame(frame: Frame<CheckpointHeader>) -> Self {
        let part = match frame {
            Frame::Header(header) => checkpoint_chunk::Part::Header(header),
            Frame::Data(data) => checkpoint_chunk::Part::Data(data),
            Frame::Trailer(trailer) => checkpoint_chunk::Part::Trailer(trailer),
        };
        Self { part: Some(part) }
    }
}

impl ChunkMessage for PolicyChunk {
    type Header = PolicyHeader;

    fn into_frame(self) -> Option<Frame<PolicyHeader>> {
        Some(match self.part? {
            policy_chunk::Part::Header(header) => Frame::Header(header),
            policy_chunk::Part::Data(data) => Frame::Data(data),
            policy_chunk::Part::Trailer(trailer) => Frame::Trailer(trailer),
        })
    }

    fn from_frame(frame: Frame<PolicyHeader>) -> Self {
        let part = match frame {
            Frame::Header(header) => policy_chunk::Part::Header(header),
            Frame::Data(data) => policy_chunk::Part::Data(data),
            Frame::Trailer(trailer) => policy_chunk::Part::Trailer(trailer),
        };
        Self { part: Some(part) }
    }
}

/// Whether `name` is safe to join to a directory the receiver chose: one path component, no climbing
/// out, nothing a file system treats specially.
pub fn is_plain_name(name: &str) -> bool {
    !(name.is_empty() || name == "." || name == ".." || name.contains(['/', '\\', '\0']))
}

/// The id of a pulled checkpoint, which a puller uses as a directory name: refused unless it is a plain
/// name.
pub fn checkpoint_dir_name(header: &CheckpointHeader) -> Result<&str, TransferError> {
    let id = header.meta.as_ref().map(|meta| meta.id.as_str()).unwrap_or_default();
    if is_plain_name(id) {
        Ok(id)
    } else {
        Err(TransferError::UnsafeCheckpointId { id: id.to_string() })
    }
}

/// Splits a checkpoint payload (the files of `header.meta.files` concatenated in order) back into files,
/// checking each file's size and sha256 against the metadata, and that every file name is a plain name
/// named once (the sender chose them; the receiver joins them to its own directory).
pub fn unpack_checkpoint_files(
    header: &CheckpointHeader,
    payload: &Bytes,
) -> Result<Vec<(String, Bytes)>, TransferError> {
    checkpoint_file_ranges(header, payload.len() as u64)?
        .into_iter()
        .map(|range| {
            let data = payload.slice(range.start as usize..range.end as usize);
            range.check_sha256(sha256_hex(&data))?;
            Ok((range.name, data))
        })
        .collect()
}

/// The `meta.files` entries that declare `files`, in order: each one's name, size and sha256.
pub fn describe_files<'a>(files: impl IntoIterator<Item = (&'a str, &'a [u8])>) -> Vec<CheckpointFile> {
    files
        .into_iter()
        .map(|(name, data)| CheckpointFile {
            name: name.to_string(),
            size: data.len() as u64,
            sha256: sha256_hex(data),
        })
        .collect()
}

/// Where one declared file of a checkpoint lies in its payload.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileRange {
    pub name: String,
    pub start: u64,
    pub end: u64,
    /// As declared by the sender.
    pub sha256: String,
}

impl FileRange {
    /// Refuses the file when its bytes hash to `actual` instead of the declared digest.
    pub fn check_sha256(&self, actual: String) -> Result<(), TransferError> {
        if self.sha256.eq_ignore_ascii_case(&actual) {
            Ok(())
        } else {
            Err(TransferError::FileShaMismatch {
                name: self.name.clone(),
                declared: self.sha256.clone(),
                actual,
            })
        }
    }
}

/// The files `header.meta.files` declares, as consecutive ranges that cover a payload of `payload_len`
/// bytes exactly, each with a plain file name named once. Their digests are the caller's to check
/// ([`FileRange::check_sha256`]), so that a receiver can hash a payload it streams to disk.
pub fn checkpoint_file_ranges(header: &CheckpointHeader, payload_len: u64) -> Result<Vec<FileRange>, TransferError> {
    let files = header
        .meta
        .as_ref()
        .map(|meta| meta.files.as_slice())
        .unwrap_or_default();
    let mut offset = 0u64;
    let mut ranges: Vec<FileRange> = Vec::with_capacity(files.len());
    for file in files {
        if !is_plain_name(&file.name) {
            return Err(TransferError::UnsafeFileName {
                name: file.name.clone(),
            });
        }
        if ranges.iter().any(|range| range.name == file.name) {
            return Err(TransferError::DuplicateFileName {
                name: file.name.clone(),
            });
        }
        let end = offset.saturating_add(file.size);
        if end > payload_len {
            return Err(TransferError::FileOutsidePayload {
                name: file.name.clone(),
                end,
                payload: payload_len,
            });
        }
        ranges.push(FileRange {
            name: file.name.clone(),
            start: offset,
            end,
            sha256: file.sha256.clone(),
        });
        offset = end;
    }
    if offset != payload_len {
        return Err(TransferError::UndeclaredBytes {
            files_total: offset,
            payload: payload_len,
        });
    }
    Ok(ranges)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(total_size: u64) -> PolicyHeader {
        PolicyHeader {
            version: 3,
            network: "student".to_string(),
            iteration: 9,
            total_size,
        }
    }

    fn frames(payload: &[u8], chunk_bytes: usize) -> Vec<Frame<PolicyHeader>> {
        let messages: Vec<PolicyChunk> = split(
            header(payload.len() as u64),
            Bytes::copy_from_slice(payload),
            chunk_bytes,
        )
        .collect();
        messages
            .into_iter()
            .map(|message| message.into_frame().unwrap())
            .collect()
    }

    fn feed(frames: Vec<Frame<PolicyHeader>>, max: u64) -> Result<Reassembled<PolicyHeader>, TransferError> {
        let mut reassembler = Reassembler::new(max);
        for frame in frames {
            if let Some(done) = reassembler.push(frame)? {
                return Ok(done);
            }
        }
        Err(reassembler.ended_early())
    }

    /// Streams `frames` through a streaming reassembler: the data it handed back and how it ended.
    fn feed_streaming(
        frames: Vec<Frame<PolicyHeader>>,
        max: u64,
    ) -> (Vec<u8>, Result<Reassembled<PolicyHeader>, TransferError>) {
        let mut reassembler = Reassembler::streaming(max);
        let mut data = Vec::new();
        for frame in frames {
            match reassembler.push_streaming(frame) {
                Ok(Streamed::Header) => assert!(reassembler.header().is_some()),
                Ok(Streamed::Data(chunk)) => data.extend_from_slice(&chunk),
                Ok(Streamed::Done(done)) => return (data, Ok(done)),
                Err(error) => return (data, Err(error)),
            }
        }
        let error = reassembler.ended_early();
        (data, Err(error))
    }

    #[test]
    fn a_streaming_reassembler_hands_back_the_payload_in_order_and_keeps_none_of_it() {
        let payload: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let (data, done) = feed_streaming(frames(&payload, 64), 10_000);
        let done = done.unwrap();
        assert_eq!(data, payload);
        assert!(done.payload.is_empty());
        assert_eq!(done.sha256, sha256_hex(&payload));
        assert_eq!(done.header, header(1000));
    }

    #[test]
    fn a_streaming_reassembler_refuses_what_the_buffered_one_refuses() {
        let payload = vec![5u8; 300];
        let mut corrupted = frames(&payload, 100);
        if let Some(Frame::Data(chunk)) = corrupted.get_mut(2) {
            chunk.data = Bytes::from(vec![6u8; 100]);
        }
        let buffered = feed(corrupted.clone(), 10_000).unwrap_err();
        let (_, streamed) = feed_streaming(corrupted, 10_000);
        assert!(matches!(buffered, TransferError::ShaMismatch { .. }), "{buffered}");
        assert_eq!(streamed.unwrap_err(), buffered);
        let mut truncated = frames(&payload, 100);
        truncated.pop();
        let (data, streamed) = feed_streaming(truncated.clone(), 10_000);
        assert_eq!(data.len(), 300);
        assert_eq!(streamed.unwrap_err(), feed(truncated, 10_000).unwrap_err());
    }

    #[test]
    fn split_then_reassemble_round_trips() {
        let payload: Vec<u8> = (0..10_001u32).map(|i| (i * 31 % 251) as u8).collect();
        let frames = frames(&payload, 1000);
        assert_eq!(frames.len(), 1 + 11 + 1);
        let done = feed(frames, 1 << 20).unwrap();
        assert_eq!(done.payload.as_ref(), payload.as_slice());
        assert_eq!(done.header, header(payload.len() as u64));
        assert_eq!(done.sha256, sha256_hex(&payload));
    }

    #[test]
    fn empty_payload_round_trips_without_data_chunks() {
        let frames = frames(&[], 1000);
        assert_eq!(frames.len(), 2);
        assert!(feed(frames, 0).unwrap().payload.is_empty());
    }

    #[test]
    fn frames_out_of_place_are_refused() {
        let all = frames(&[5u8; 3000], 1000);
        let data_first = all[1..].to_vec();
        assert_eq!(
            feed(data_first, 1 << 20).unwrap_err(),
            TransferError::MissingHeader { index: 0, got: "data" }
        );
        let mut twice = all.clone();
        twice.insert(1, all[0].clone());
        assert_eq!(
            feed(twice, 1 << 20).unwrap_err(),
            TransferError::DuplicateHeader { index: 1 }
        );
        let mut repeated = all.clone();
        repeated.insert(2, all[1].clone());
        assert_eq!(
            feed(repeated, 1 << 20).unwrap_err(),
            TransferError::OutOfOrder { expected: 1, got: 0 }
        );
        let mut missing = all.clone();
        missing.remove(2);
        assert_eq!(
            feed(missing, 1 << 20).unwrap_err(),
            TransferError::OutOfOrder { expected: 1, got: 2 }
        );
    }

    #[test]
    fn frame_after_trailer_is_refused() {
        let all = frames(&[5u8; 10], 4);
        let mut reassembler = Reassembler::new(100);
        for frame in all.clone() {
            reassembler.push(frame).unwrap();
        }
        assert_eq!(
            reassembler.push(all[1].clone()).unwrap_err(),
            TransferError::FrameAfterTrailer { index: 5 }
        );
    }

    #[test]
    fn short_payload_is_refused_at_the_trailer() {
        let mut all = frames(&[5u8; 3000], 1000);
        all.remove(3);
        assert_eq!(
            feed(all, 1 << 20).unwrap_err(),
            TransferError::SizeMismatch {
                received: 2000,
                declared: 3000
            }
        );
    }

    #[test]
    fn message_without_part_is_refused() {
        let mut reassembler = Reassembler::<PolicyHeader>::new(100);
        let error = reassembler.push_message(PolicyChunk { part: None }).unwrap_err();
        assert_eq!(error, TransferError::EmptyFrame { index: 0 });
    }

    #[test]
    fn checkpoint_payload_unpacks_into_verified_files() {
        let (a, b) = (vec![1u8; 10], vec![2u8; 5]);
        let file = |name: &str, data: &[u8]| crate::v1::CheckpointFile {
            name: name.to_string(),
            size: data.len() as u64,
            sha256: sha256_hex(data),
        };
        let meta = crate::v1::CheckpointMeta {
            files: vec![file("a", &a), file("b", &b)],
            ..Default::default()
        };
        let header = CheckpointHeader {
            meta: Some(meta),
            total_size: 15,
        };
        let payload = Bytes::from([a.clone(), b.clone()].concat());
        let files = unpack_checkpoint_files(&header, &payload).unwrap();
        assert_eq!(
            files,
            vec![("a".to_string(), Bytes::from(a)), ("b".to_string(), Bytes::from(b))]
        );

        let mut altered = payload.to_vec();
        altered[12] = 9;
        let error = unpack_checkpoint_files(&header, &Bytes::from(altered)).unwrap_err();
        assert!(
            matches!(error, TransferError::FileShaMismatch { ref name, .. } if name == "b"),
            "{error}"
        );
        let longer = Bytes::from([payload.to_vec(), vec![0]].concat());
        let error = unpack_checkpoint_files(&header, &longer).unwrap_err();
        assert_eq!(
            error,
            TransferError::UndeclaredBytes {
                files_total: 15,
                payload: 16
            }
        );
    }

    fn one_file_checkpoint(id: &str, name: &str) -> (CheckpointHeader, Bytes) {
        let data = b"weights".to_vec();
        let meta = crate::v1::CheckpointMeta {
            id: id.to_string(),
            files: vec![crate::v1::CheckpointFile {
                name: name.to_string(),
                size: data.len() as u64,
                sha256: sha256_hex(&data),
            }],
            ..Default::default()
        };
        let header = CheckpointHeader {
            meta: Some(meta),
            total_size: data.len() as u64,
        };
        (header, Bytes::from(data))
    }

    #[test]
    fn regression_a_file_name_that_climbs_out_of_the_pull_directory_is_refused() {
        for name in ["../../x", "..", ".", "", "a/b", "a\\b", "nul\0"] {
            let (header, payload) = one_file_checkpoint("000001-oracle-00000010", name);
            let error = unpack_checkpoint_files(&header, &payload).unwrap_err();
            assert_eq!(error, TransferError::UnsafeFileName { name: name.to_string() });
        }
        let (header, payload) = one_file_checkpoint("000001-oracle-00000010", "policy.safetensors");
        assert_eq!(unpack_checkpoint_files(&header, &payload).unwrap().len(), 1);
    }

    #[test]
    fn regression_a_checkpoint_id_that_climbs_out_of_the_pull_directory_is_refused() {
        for id in ["../../etc", "..", "", "runs/x"] {
            let (header, _) = one_file_checkpoint(id, "policy.safetensors");
            let error = checkpoint_dir_name(&header).unwrap_err();
            assert_eq!(error, TransferError::UnsafeCheckpointId { id: id.to_string() });
        }
        let (header, _) = one_file_checkpoint("000001-oracle-00000010", "policy.safetensors");
        assert_eq!(checkpoint_dir_name(&header).unwrap(), "000001-oracle-00000010");
    }

    #[test]
    fn a_file_named_twice_is_refused() {
        let (mut header, _) = one_file_checkpoint("c", "policy.safetensors");
        let meta = header.meta.as_mut().unwrap();
        meta.files.push(meta.files[0].clone());
        header.total_size *= 2;
        let payload = Bytes::from(b"weightsweights".to_vec());
        let error = unpack_checkpoint_files(&header, &payload).unwrap_err();
        assert_eq!(
            error,
            TransferError::DuplicateFileName {
                name: "policy.safetensors".into()
            }
        );
    }
}
