//! Flight logs: what the stack was given and what it answered every control period, the car
//! prediction and the MPC's horizon, the world's truth and camera frames, in an MCAP file that
//! Foxglove and Lichtblick open as it is, and that `alight replay` feeds back into the stack.
//!
//! - [`writer::LogWriter`] writes one ([`topics::Topic`] lists the channels);
//! - [`reader::FlightLog`] reads one back, up to its last complete chunk if it was cut;
//! - [`messages`] are alight's own messages (schemas `alight.*`), [`foxglove`] the viewer's
//!   (`foxglove.*`), [`schemas`] their JSON Schemas;
//! - [`num::F`] writes every `f64` so that it reads back bit for bit.
//!
//! This crate depends on the message types only: a field binary records with it without linking
//! the simulator.

pub mod foxglove;
pub mod messages;
pub mod num;
pub mod reader;
pub mod schemas;
pub mod topics;
pub mod writer;

pub use reader::FlightLog;
pub use topics::Topic;
pub use writer::LogWriter;

/// Why a log could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be opened, created or read.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing failed.
    #[error("cannot write the log: {0}")]
    Write(String),
    /// The bytes do not start with MCAP's magic.
    #[error("not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap,
    /// A record is damaged.
    #[error("damaged log: {0}")]
    Corrupt(String),
    /// A message does not decode as its schema says.
    #[error("{topic} message {index}: {message}")]
    Decode {
        /// The topic.
        topic: &'static str,
        /// Index of the message on its topic.
        index: usize,
        /// The decoder's message.
        message: String,
    },
    /// The metadata record is missing or incomplete.
    #[error("log metadata: {0}")]
    Metadata(String),
}

impl LogError {
    fn write(e: impl std::fmt::Display) -> Self {
        LogError::Write(e.to_string())
    }

    fn corrupt(record: u64, e: mcap::McapError) -> Self {
        LogError::Corrupt(format!("record {record}: {e}"))
    }
}

/// The git commit this build is from (`unknown` outside a checkout; uncommitted changes are not
/// marked).
pub const COMMIT: &str = env!("ALIGHT_COMMIT");

/// The version of alight that writes logs.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The version of the log's layout (channels, messages, metadata keys); raised when one changes
/// incompatibly.
pub const LOG_FORMAT_VERSION: u32 = 3;
