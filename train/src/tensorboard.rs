//! TensorBoard event files, written without TensorFlow: a sequence of records, each
//! `u64 length (LE) | u32 masked crc32c(length) | data | u32 masked crc32c(data)`, where `data` is an
//! `Event` protobuf. The first event carries the file version; every later one a summary of scalars.
//! Each record is flushed when written, so `tensorboard --logdir` follows a run live and a killed
//! process loses at most the record it was writing.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use prost::Message;

/// The version string TensorBoard expects in the first event of a file.
pub const FILE_VERSION: &str = "brain.Event:2";

/// `tensorflow.Event`, reduced to the fields written here.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Event {
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    #[prost(int64, tag = "2")]
    pub step: i64,
    #[prost(oneof = "EventContent", tags = "3, 5")]
    pub content: Option<EventContent>,
}

#[derive(Clone, PartialEq, prost::Oneof)]
pub enum EventContent {
    #[prost(string, tag = "3")]
    FileVersion(String),
    #[prost(message, tag = "5")]
    Summary(Summary),
}

/// `tensorflow.Summary`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Summary {
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<SummaryValue>,
}

/// `tensorflow.Summary.Value` with a scalar. `simple_value` is a member of the `value` oneof there, so it
/// is written even when it is zero: a reader ignores a value whose oneof is unset.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SummaryValue {
    #[prost(string, tag = "1")]
    pub tag: String,
    #[prost(float, optional, tag = "2")]
    pub simple_value: Option<f32>,
}

#[derive(Debug, thiserror::Error)]
pub enum EventFileError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: record at byte {offset} is truncated", path.display())]
    Truncated { path: PathBuf, offset: usize },
    #[error("{}: record at byte {offset}: the {part} checksum does not match", path.display())]
    Checksum {
        path: PathBuf,
        offset: usize,
        part: &'static str,
    },
    #[error("{}: record at byte {offset}: not an Event: {message}", path.display())]
    Decode {
        path: PathBuf,
        offset: usize,
        message: String,
    },
}

/// Appends events to one `events.out.tfevents.<seconds>.<host>` file.
pub struct EventWriter {
    out: BufWriter<File>,
    path: PathBuf,
}

impl EventWriter {
    /// Creates `dir` if needed and a new event file in it, starting with the file-version event. A
    /// resumed run gets a new file in the same directory; TensorBoard reads them as one run.
    pub fn create(dir: &Path) -> Result<EventWriter, EventFileError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| EventFileError::Io { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let seconds = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
        let host = host_name();
        // Two writers started in the same second (a learner restarted at once) must not share a file.
        let mut path = dir.join(format!("events.out.tfevents.{seconds}.{host}"));
        let mut n = 1;
        while path.exists() {
            path = dir.join(format!("events.out.tfevents.{seconds}.{host}.{n}"));
            n += 1;
        }
        let file = File::create_new(&path).map_err(io(&path))?;
        let mut writer = EventWriter {
            out: BufWriter::new(file),
            path,
        };
        writer
            .write(&Event {
                wall_time: wall_time(),
                step: 0,
                content: Some(EventContent::FileVersion(FILE_VERSION.into())),
            })
            .map_err(io(&writer.path.clone()))?;
        Ok(writer)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one event with the scalars `(tag, value)` at `step`, and flushes it to the file.
    pub fn scalars(&mut self, step: i64, values: &[(&str, f64)]) -> std::io::Result<()> {
        let summary = Summary {
            value: values
                .iter()
                .map(|(tag, value)| SummaryValue {
                    tag: tag.to_string(),
                    simple_value: Some(*value as f32),
                })
                .collect(),
        };
        self.write(&Event {
            wall_time: wall_time(),
            step,
            content: Some(EventContent::Summary(summary)),
        })
    }

    fn write(&mut self, event: &Event) -> std::io::Result<()> {
        self.out.write_all(&encode_record(&event.encode_to_vec()))?;
        self.out.flush()
    }
}

/// One record around `data`.
pub fn encode_record(data: &[u8]) -> Vec<u8> {
    let length = (data.len() as u64).to_le_bytes();
    let mut record = Vec::with_capacity(data.len() + 16);
    record.extend_from_slice(&length);
    record.extend_from_slice(&masked_crc32c(&length).to_le_bytes());
    record.extend_from_slice(data);
    record.extend_from_slice(&masked_crc32c(data).to_le_bytes());
    record
}

/// Every event of the file at `path`, checking both checksums of every record.
pub fn read_events(path: &Path) -> Result<Vec<Event>, EventFileError> {
    let bytes = std::fs::read(path).map_err(|source| EventFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut events = Vec::new();
    let mut offset = 0;
    while offset < bytes.len() {
        let truncated = || EventFileError::Truncated {
            path: path.to_path_buf(),
            offset,
        };
        let checksum = |part| EventFileError::Checksum {
            path: path.to_path_buf(),
            offset,
            part,
        };
        let header = bytes.get(offset..offset + 12).ok_or_else(truncated)?;
        let (length_bytes, length_crc) = header.split_at(8);
        if masked_crc32c(length_bytes) != u32::from_le_bytes(length_crc.try_into().expect("4 bytes")) {
            return Err(checksum("length"));
        }
        let length =
            usize::try_from(u64::from_le_bytes(length_bytes.try_into().expect("8 bytes"))).map_err(|_| truncated())?;
        let end = offset
            .checked_add(12)
            .and_then(|start| start.checked_add(length))
            .and_then(|data_end| data_end.checked_add(4))
            .filter(|&end| end <= bytes.len())
            .ok_or_else(truncated)?;
        let data = &bytes[offset + 12..end - 4];
        if masked_crc32c(data) != u32::from_le_bytes(bytes[end - 4..end].try_into().expect("4 bytes")) {
            return Err(checksum("data"));
        }
        let event = Event::decode(data).map_err(|e| EventFileError::Decode {
            path: path.to_path_buf(),
            offset,
            message: e.to_string(),
        })?;
        events.push(event);
        offset = end;
    }
    Ok(events)
}

/// TensorFlow's record checksum: crc32c rotated right by 15 bits plus a constant, so that a CRC of data
/// that itself holds CRCs stays well distributed.
pub fn masked_crc32c(data: &[u8]) -> u32 {
    let crc = crc32c(data);
    (crc.rotate_right(15)).wrapping_add(0xa282_ead8)
}

/// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), table-driven.
pub fn crc32c(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = crc32c_table();
    let mut crc = !0u32;
    for &byte in data {
        crc = TABLE[((crc ^ u32::from(byte)) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

const fn crc32c_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = i as u32;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0x82f6_3b78
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
}

fn wall_time() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The machine's name for the file name, as TensorFlow writes it; only characters safe in a file name.
fn host_name() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_default();
    let safe: String = name
        .trim()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        .collect();
    if safe.is_empty() {
        "localhost".into()
    } else {
        safe
    }
}
