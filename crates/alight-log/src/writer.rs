//! Writing a flight log: an MCAP file of JSON messages, chunked so that a file cut anywhere (a
//! crash in flight) still reads back up to its last complete chunk.
//!
//! The metadata record comes first, before any chunk. A chunk is closed when the next message is
//! [`CHUNK_SPAN_NS`] (1 s) or more after the chunk's first message, or when it holds
//! [`CHUNK_BYTES`]; closing a chunk also flushes the file. Chunks are not compressed (the
//! default build links no compression library).

use crate::topics::Topic;
use crate::LogError;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

/// Longest span of log time in one chunk, ns.
pub const CHUNK_SPAN_NS: u64 = 1_000_000_000;

/// Largest uncompressed chunk, bytes (camera frames fill chunks faster than time does).
pub const CHUNK_BYTES: u64 = 4 << 20;

/// The name of the metadata record alight writes.
pub const METADATA_NAME: &str = "alight";

/// A flight log being written.
pub struct LogWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    channels: [Option<u16>; Topic::ALL.len()],
    sequence: [u32; Topic::ALL.len()],
    chunk_start_ns: Option<u64>,
    buf: Vec<u8>,
    messages: u64,
}

impl LogWriter<BufWriter<std::fs::File>> {
    /// Create the file `path` (parents included) and write the header and `metadata`.
    pub fn create(path: &Path, metadata: &BTreeMap<String, String>) -> Result<Self, LogError> {
        let io = |source| LogError::Io {
            path: path.display().to_string(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = std::fs::File::create(path).map_err(io)?;
        LogWriter::new(BufWriter::new(file), metadata)
    }
}

impl<W: Write + Seek> LogWriter<W> {
    /// Start a log on `sink` with `metadata` (the record [`METADATA_NAME`]).
    pub fn new(sink: W, metadata: &BTreeMap<String, String>) -> Result<Self, LogError> {
        let mut mcap = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("alight ", env!("CARGO_PKG_VERSION")))
            .chunk_size(Some(CHUNK_BYTES))
            .create(sink)
            .map_err(LogError::write)?;
        mcap.write_metadata(&mcap::records::Metadata {
            name: METADATA_NAME.to_string(),
            metadata: metadata.clone(),
        })
        .map_err(LogError::write)?;
        mcap.flush().map_err(LogError::write)?;
        Ok(LogWriter {
            mcap,
            channels: [None; Topic::ALL.len()],
            sequence: [0; Topic::ALL.len()],
            chunk_start_ns: None,
            buf: Vec::with_capacity(64 << 10),
            messages: 0,
        })
    }

    fn channel(&mut self, topic: Topic) -> Result<u16, LogError> {
        if let Some(id) = self.channels[topic.index()] {
            return Ok(id);
        }
        let schema = serde_json::to_vec(&topic.schema()).map_err(LogError::write)?;
        let schema_id = self
            .mcap
            .add_schema(topic.schema_name(), "jsonschema", &schema)
            .map_err(LogError::write)?;
        let id = self
            .mcap
            .add_channel(schema_id, topic.name(), "json", &BTreeMap::new())
            .map_err(LogError::write)?;
        self.channels[topic.index()] = Some(id);
        Ok(id)
    }

    /// Write `message` on `topic` at `log_time_ns` (negative times are written as 0).
    pub fn write<M: Serialize>(
        &mut self,
        topic: Topic,
        log_time_ns: i64,
        message: &M,
    ) -> Result<(), LogError> {
        let t = log_time_ns.max(0) as u64;
        match self.chunk_start_ns {
            Some(start) if t.saturating_sub(start) >= CHUNK_SPAN_NS => {
                self.mcap.flush().map_err(LogError::write)?;
                self.chunk_start_ns = Some(t);
            }
            None => self.chunk_start_ns = Some(t),
            Some(_) => {}
        }
        let channel_id = self.channel(topic)?;
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, message).map_err(LogError::write)?;
        let i = topic.index();
        self.mcap
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: self.sequence[i],
                    log_time: t,
                    publish_time: t,
                },
                &self.buf,
            )
            .map_err(LogError::write)?;
        self.sequence[i] = self.sequence[i].wrapping_add(1);
        self.messages += 1;
        Ok(())
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Close the last chunk, write the summary and the footer; the sink.
    pub fn finish(mut self) -> Result<W, LogError> {
        self.mcap.finish().map_err(LogError::write)?;
        Ok(self.mcap.into_inner())
    }
}
