//! Reading a flight log back: every complete chunk, in file order.
//!
//! A log cut anywhere (a crash in flight, a copy interrupted) reads up to its last complete
//! chunk and says so ([`FlightLog::truncated`]); a damaged one (a chunk whose CRC does not match,
//! a record that does not parse) is an error naming the byte offset.

use crate::topics::Topic;
use crate::writer::METADATA_NAME;
use crate::LogError;
use mcap::records::Record;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::path::Path;

/// A channel as the log declares it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// Channel id.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Schema name (empty without a schema).
    pub schema_name: String,
    /// Schema encoding (`jsonschema`).
    pub schema_encoding: String,
    /// The schema.
    pub schema: Vec<u8>,
    /// Message encoding (`json`).
    pub message_encoding: String,
    /// Messages read.
    pub messages: u64,
    /// Log time of the first and last message, ns.
    pub span_ns: Option<(u64, u64)>,
}

/// One message.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedMessage {
    /// Channel id.
    pub channel: u16,
    /// Log time, ns.
    pub log_time_ns: u64,
    /// The encoded message.
    pub data: Vec<u8>,
}

/// A flight log read into memory.
#[derive(Debug, Clone, Default)]
pub struct FlightLog {
    /// alight's metadata record (empty if the log has none).
    pub metadata: BTreeMap<String, String>,
    /// Channels by id.
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// Every message of every complete chunk, in file order.
    pub messages: Vec<LoggedMessage>,
    /// Complete chunks read.
    pub chunks: u64,
    /// Why the log ends early (`None`: it ends with its data-end record).
    pub truncated: Option<String>,
    /// The file's size, bytes.
    pub bytes: u64,
}

struct SchemaInfo {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

fn is_eof(e: &mcap::McapError) -> bool {
    match e {
        // A record longer than the whole file: its end was cut off.
        mcap::McapError::UnexpectedEof | mcap::McapError::RecordTooLarge { .. } => true,
        mcap::McapError::Io(io) => io.kind() == std::io::ErrorKind::UnexpectedEof,
        mcap::McapError::Parse(binrw) => format!("{binrw}").contains("end of file"),
        _ => false,
    }
}

impl FlightLog {
    /// Read the file at `path`.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let bytes = std::fs::read(path).map_err(|source| LogError::Io {
            path: path.display().to_string(),
            source,
        })?;
        FlightLog::read(&bytes)
    }

    /// Read a log from its bytes.
    pub fn read(bytes: &[u8]) -> Result<Self, LogError> {
        if bytes.len() < mcap::MAGIC.len() || bytes[..mcap::MAGIC.len()] != mcap::MAGIC[..] {
            return Err(LogError::NotMcap);
        }
        let mut log = FlightLog {
            bytes: bytes.len() as u64,
            ..FlightLog::default()
        };
        let mut schemas: BTreeMap<u16, SchemaInfo> = BTreeMap::new();
        let reader = mcap::read::LinearReader::new_with_options(
            bytes,
            mcap::read::Options::IgnoreEndMagic.into(),
        )
        .map_err(|e| LogError::corrupt(0, e))?;
        let mut data_end = false;
        let mut records = 0u64;
        for record in reader {
            records += 1;
            let record = match record {
                Ok(r) => r,
                Err(e) if is_eof(&e) => {
                    log.truncated = Some(format!(
                        "the file ends inside a record after {} complete chunk(s) ({e})",
                        log.chunks
                    ));
                    break;
                }
                Err(e) => return Err(LogError::corrupt(records, e)),
            };
            match record {
                Record::Chunk { header, data } => {
                    let mut staged = Vec::new();
                    let inner = mcap::read::ChunkReader::new(header, &data)
                        .map_err(|e| LogError::corrupt(records, e))?;
                    for r in inner {
                        let r = r.map_err(|e| LogError::corrupt(records, e))?;
                        log.take(r, &mut schemas, &mut staged)?;
                    }
                    log.commit(staged);
                    log.chunks += 1;
                }
                Record::DataEnd(_) => {
                    data_end = true;
                    break;
                }
                other => {
                    let mut staged = Vec::new();
                    log.take(other, &mut schemas, &mut staged)?;
                    log.commit(staged);
                }
            }
        }
        if !data_end && log.truncated.is_none() {
            log.truncated = Some(format!(
                "the file ends after {} complete chunk(s) without its data-end record",
                log.chunks
            ));
        }
        Ok(log)
    }

    fn take(
        &mut self,
        record: Record<'_>,
        schemas: &mut BTreeMap<u16, SchemaInfo>,
        staged: &mut Vec<LoggedMessage>,
    ) -> Result<(), LogError> {
        match record {
            Record::Schema { header, data } => {
                schemas.insert(
                    header.id,
                    SchemaInfo {
                        name: header.name,
                        encoding: header.encoding,
                        data: data.into_owned(),
                    },
                );
            }
            Record::Channel(c) => {
                let schema = schemas.get(&c.schema_id);
                self.channels.entry(c.id).or_insert(ChannelInfo {
                    id: c.id,
                    topic: c.topic,
                    schema_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
                    schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
                    schema: schema.map(|s| s.data.clone()).unwrap_or_default(),
                    message_encoding: c.message_encoding,
                    messages: 0,
                    span_ns: None,
                });
            }
            Record::Message { header, data } => {
                if !self.channels.contains_key(&header.channel_id) {
                    return Err(LogError::Corrupt(format!(
                        "message {} is on channel {}, which the log never declared",
                        header.sequence, header.channel_id
                    )));
                }
                staged.push(LoggedMessage {
                    channel: header.channel_id,
                    log_time_ns: header.log_time,
                    data: data.into_owned(),
                });
            }
            Record::Metadata(m) if m.name == METADATA_NAME => self.metadata = m.metadata,
            _ => {}
        }
        Ok(())
    }

    fn commit(&mut self, staged: Vec<LoggedMessage>) {
        for m in &staged {
            if let Some(c) = self.channels.get_mut(&m.channel) {
                c.messages += 1;
                let t = m.log_time_ns;
                c.span_ns = Some(c.span_ns.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
        }
        self.messages.extend(staged);
    }

    /// The channel of `topic`, if the log has it.
    pub fn channel(&self, topic: &str) -> Option<&ChannelInfo> {
        self.channels.values().find(|c| c.topic == topic)
    }

    /// The messages on `topic`, in file order.
    pub fn on<'a>(&'a self, topic: &str) -> impl Iterator<Item = &'a LoggedMessage> + 'a {
        let id = self.channel(topic).map(|c| c.id);
        self.messages.iter().filter(move |m| Some(m.channel) == id)
    }

    /// Decode every message on `topic` as `T`.
    pub fn decode<T: DeserializeOwned>(&self, topic: Topic) -> Result<Vec<T>, LogError> {
        self.on(topic.name())
            .enumerate()
            .map(|(i, m)| {
                serde_json::from_slice(&m.data).map_err(|e| LogError::Decode {
                    topic: topic.name(),
                    index: i,
                    message: e.to_string(),
                })
            })
            .collect()
    }

    /// A metadata value.
    pub fn meta(&self, key: &str) -> Result<&str, LogError> {
        self.metadata
            .get(key)
            .map(String::as_str)
            .ok_or_else(|| LogError::Metadata(format!("the metadata record has no `{key}`")))
    }

    /// First to last log time over every message, ns.
    pub fn span_ns(&self) -> Option<(u64, u64)> {
        self.channels
            .values()
            .filter_map(|c| c.span_ns)
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }
}
