//! Full verification of an MCAP recording: every CRC (chunks, data section, summary section), every
//! record parsed, and the summary's statistics held against the messages actually in the file.

use std::collections::{BTreeMap, HashMap};

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

#[derive(Debug, thiserror::Error)]
pub enum RecordingCheckError {
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("the recording has no statistics record")]
    NoStatistics,
    #[error("channel {channel} names schema {schema}, which the file does not define")]
    UnknownSchema { channel: u16, schema: u16 },
    #[error("a message names channel {0}, which the file does not define")]
    UnknownChannel(u16),
    #[error("the statistics say {field} = {summary}, the file holds {counted}")]
    StatisticsMismatch { field: String, summary: u64, counted: u64 },
    /// The MCAP reader itself failed on the file (mcap 0.26 overflows on a record longer than the
    /// chunk it is in): the file is malformed.
    #[error("MCAP: the reader failed on a malformed file: {0}")]
    ReaderFailed(String),
}

/// One topic of a verified recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicSummary {
    /// Empty for a channel without a schema.
    pub schema_name: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub messages: u64,
}

/// What a verified recording holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordingSummary {
    pub topics: BTreeMap<String, TopicSummary>,
    pub schema_count: usize,
    pub channel_count: usize,
    pub message_count: u64,
    /// As the statistics say (held against the chunk indexes where the file has them).
    pub chunk_count: u64,
    /// Log times (ns) of the first and last message.
    pub start_time: u64,
    pub end_time: u64,
}

struct SchemaInfo {
    name: String,
    encoding: String,
}

struct ChannelInfo {
    topic: String,
    schema: u16,
    encoding: String,
}

/// The longest record (a decompressed chunk, typically) the check accepts, so that a corrupted length
/// field cannot make it allocate without bound; recordings write chunks of about 1 MiB.
const RECORD_LENGTH_LIMIT: usize = 64 << 20;

/// Reads the whole recording, checking every CRC and the statistics; fails on the first problem.
pub fn verify_recording(bytes: &[u8]) -> Result<RecordingSummary, RecordingCheckError> {
    // The reader is a dependency's; a panic of it on a malformed file becomes that file's error.
    std::panic::catch_unwind(|| read_and_check(bytes)).unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|text| text.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".to_string());
        Err(RecordingCheckError::ReaderFailed(message))
    })
}

fn read_and_check(bytes: &[u8]) -> Result<RecordingSummary, RecordingCheckError> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(bytes.len().max(RECORD_LENGTH_LIMIT)),
    );
    let mut remaining = bytes;
    let mut schemas: HashMap<u16, SchemaInfo> = HashMap::new();
    let mut channels: HashMap<u16, ChannelInfo> = HashMap::new();
    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let mut statistics = None;
    let mut chunk_indexes = 0u64;
    let mut times: Option<(u64, u64)> = None;
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(wanted) => {
                let n = wanted.min(remaining.len());
                reader.insert(n).copy_from_slice(&remaining[..n]);
                reader.notify_read(n);
                remaining = &remaining[n..];
            }
            LinearReadEvent::Record { data, opcode } => match mcap::parse_record(opcode, data)? {
                Record::Schema { header, .. } => {
                    schemas.insert(
                        header.id,
                        SchemaInfo {
                            name: header.name,
                            encoding: header.encoding,
                        },
                    );
                }
                Record::Channel(c) => {
                    channels.insert(
                        c.id,
                        ChannelInfo {
                            topic: c.topic,
                            schema: c.schema_id,
                            encoding: c.message_encoding,
                        },
                    );
                }
                Record::Message { header, .. } => {
                    if !channels.contains_key(&header.channel_id) {
                        return Err(RecordingCheckError::UnknownChannel(header.channel_id));
                    }
                    *counts.entry(header.channel_id).or_insert(0) += 1;
                    let t = header.log_time;
                    times = Some(times.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
                }
                Record::ChunkIndex(_) => chunk_indexes += 1,
                Record::Statistics(s) => statistics = Some(s),
                _ => {}
            },
        }
    }
    let statistics = statistics.ok_or(RecordingCheckError::NoStatistics)?;
    let message_count: u64 = counts.values().sum();
    let (start_time, end_time) = times.unwrap_or((0, 0));
    let mut checks = vec![
        ("message_count".to_string(), statistics.message_count, message_count),
        (
            "schema_count".to_string(),
            statistics.schema_count.into(),
            schemas.len() as u64,
        ),
        (
            "channel_count".to_string(),
            statistics.channel_count.into(),
            channels.len() as u64,
        ),
    ];
    // A writer may leave the chunk indexes out; where it wrote them, there is one per chunk.
    if chunk_indexes > 0 {
        checks.push(("chunk_count".into(), statistics.chunk_count.into(), chunk_indexes));
    }
    if message_count > 0 {
        checks.push(("message_start_time".into(), statistics.message_start_time, start_time));
        checks.push(("message_end_time".into(), statistics.message_end_time, end_time));
    }
    for &id in channels.keys() {
        let summary = statistics.channel_message_counts.get(&id).copied().unwrap_or(0);
        let counted = counts.get(&id).copied().unwrap_or(0);
        checks.push((format!("channel_message_counts[{id}]"), summary, counted));
    }
    for (field, summary, counted) in checks {
        if summary != counted {
            return Err(RecordingCheckError::StatisticsMismatch {
                field,
                summary,
                counted,
            });
        }
    }
    let mut topics = BTreeMap::new();
    for (id, channel) in &channels {
        // Schema id 0 is MCAP's "no schema".
        let (schema_name, schema_encoding) = match channel.schema {
            0 => (String::new(), String::new()),
            id_of_schema => {
                let schema = schemas.get(&id_of_schema).ok_or(RecordingCheckError::UnknownSchema {
                    channel: *id,
                    schema: id_of_schema,
                })?;
                (schema.name.clone(), schema.encoding.clone())
            }
        };
        topics.insert(
            channel.topic.clone(),
            TopicSummary {
                schema_name,
                schema_encoding,
                message_encoding: channel.encoding.clone(),
                messages: counts.get(id).copied().unwrap_or(0),
            },
        );
    }
    Ok(RecordingSummary {
        topics,
        schema_count: schemas.len(),
        channel_count: channels.len(),
        message_count,
        chunk_count: statistics.chunk_count.into(),
        start_time,
        end_time,
    })
}
