//! [`Recorder`]: writes one run to an MCAP file (`DIR/run.mcap`) with JSON channels (our own
//! records, each with a JSON Schema) and Foxglove channels (official protobuf schemas).
//!
//! Time: every message's `log_time` and `publish_time` is the simulation time in nanoseconds
//! since the start of the run (not wall-clock time). Messages must arrive in time order
//! across all channels (equal times are fine); an earlier time is an `Err`.
//!
//! Durability: the file is written in chunks of about [`RecordOptions::chunk_size`]
//! uncompressed bytes. When a chunk is full the recorder closes it and hands it to the
//! operating system (`flush`), so a process that is killed loses at most the open chunk: a
//! killed run's file holds every earlier chunk and can be repaired with
//! [`crate::record::recover()`]. (Data still in the OS page cache is lost only if the machine
//! itself goes down; the recorder does not `fsync`.)

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::RecordError;
use super::finite::first_non_finite;

/// Default target chunk size: 256 KiB of uncompressed records.
///
/// Why: a kill loses at most one open chunk, so the chunk size bounds the loss. 256 KiB is
/// well under a second of a typical run (a 3-arm scene logged at 500 Hz writes about
/// 0.5-1 MB/s), zstd still compresses chunks this size nearly as well as the `mcap` crate's
/// 1 MiB default, and Foxglove seeks in steps of one chunk.
pub const DEFAULT_CHUNK_SIZE: u64 = 256 * 1024;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Compression {
    /// Chunks stored uncompressed.
    None,
    /// Zstandard (the MCAP and Foxglove default).
    #[default]
    Zstd,
}

/// How a [`Recorder`] writes its file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordOptions {
    /// Target uncompressed chunk size in bytes; a chunk is closed once it reaches this size
    /// (default [`DEFAULT_CHUNK_SIZE`], 256 KiB). It bounds what a killed run loses.
    pub chunk_size: u64,
    /// Chunk compression (default zstd).
    pub compression: Compression,
    /// zstd level, 1 (fast) to 19 (small); 0 means zstd's default (3).
    pub compression_level: u32,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            chunk_size: DEFAULT_CHUNK_SIZE,
            compression: Compression::Zstd,
            compression_level: 0,
        }
    }
}

/// A channel of one [`Recorder`], returned by [`Recorder::json_channel`] or
/// [`Recorder::foxglove_channel`]. It is the MCAP channel id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct ChannelId(pub u16);

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordStats {
    /// The file written.
    pub path: PathBuf,
    /// Messages in the file, all channels.
    pub message_count: u64,
    /// Messages per channel, by topic (channels without messages included, with 0).
    pub channel_message_counts: BTreeMap<String, u64>,
    /// Chunks in the file.
    pub chunk_count: u32,
    /// First and last log time, ns of simulation time; `None` without messages.
    pub time_range_ns: Option<(u64, u64)>,
    /// File size in bytes.
    pub bytes: u64,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Json,
    /// Protobuf with this official schema name (`foxglove.FrameTransforms`) and the Rust type
    /// that encodes it (compared on every write; cheaper than rebuilding the schema).
    Foxglove(String, &'static str),
}

#[derive(Debug)]
struct ChannelInfo {
    topic: String,
    kind: Kind,
    count: u64,
}

/// Writes one MCAP file. Create with [`Recorder::create`], add channels, write messages in
/// time order, then [`Recorder::finish`] to write the summary and indexes.
///
/// Dropping a recorder without `finish` finishes it best-effort (errors are lost); call
/// `finish` to see them.
pub struct Recorder {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channels: BTreeMap<u16, ChannelInfo>,
    chunk_size: u64,
    /// Uncompressed bytes in the open chunk (estimate of what `mcap` buffers).
    chunk_bytes: u64,
    /// Log time of the last message written, ns.
    last_log_time: Option<u64>,
    time_range: Option<(u64, u64)>,
    /// Reused serialisation buffer of `write_json` / `write_foxglove`.
    scratch: Vec<u8>,
}

/// Record framing: opcode (1) + length (8).
const RECORD_OVERHEAD: u64 = 9;
/// Message record header: channel id, sequence, log time, publish time.
const MESSAGE_HEADER: u64 = 2 + 4 + 8 + 8;

impl Recorder {
    /// Creates (or truncates) the MCAP file at `path` and writes its header.
    ///
    /// # Errors
    /// [`RecordError::Io`] naming `path` and the OS error if the file cannot be created or
    /// written (missing folder, no permission, full disk, `/dev/full`).
    pub fn create(path: impl AsRef<Path>, options: RecordOptions) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        // An earlier file at the path is unlinked, not truncated: ext4 (`auto_da_alloc`) flushes
        // a truncated-and-rewritten file when it is closed, which made re-running an experiment
        // into the same folder ~10 % slower (benches/run.rs). Devices and other non-regular
        // files are opened as they are.
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
            std::fs::remove_file(&path).map_err(|e| RecordError::io(&path, e))?;
        }
        let file = File::create(&path).map_err(|e| RecordError::io(&path, e))?;
        let compression = match options.compression {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
        };
        let write_options = mcap::WriteOptions::new()
            .compression(compression)
            .compression_level(options.compression_level)
            // Single-threaded zstd: no worker threads, output independent of the CPU count.
            .compression_threads(0)
            // The recorder closes chunks itself (see `after_write`), so that each closed chunk
            // is also flushed to the OS.
            .chunk_size(None)
            .library(format!(
                "coload {} ({})",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ));
        let mut writer = mcap::Writer::with_options(BufWriter::new(file), write_options)
            .map_err(|e| RecordError::from_mcap(&path, e))?;
        // Push the header to the OS now, so a full disk or a bad device fails here.
        writer.flush().map_err(|e| RecordError::from_mcap(&path, e))?;
        Ok(Recorder {
            path,
            writer: Some(writer),
            channels: BTreeMap::new(),
            chunk_size: options.chunk_size.max(1),
            chunk_bytes: 0,
            last_log_time: None,
            time_range: None,
            scratch: Vec::with_capacity(4096),
        })
    }

    /// The file this recorder writes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Adds a channel of JSON messages (message encoding `json`) described by a JSON Schema
    /// (schema encoding `jsonschema`, named `schema_name`).
    ///
    /// # Errors
    /// [`RecordError::Channel`] if the topic is taken or the schema is not a JSON object or
    /// boolean; I/O errors as in [`Recorder::create`].
    pub fn json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        json_schema: &serde_json::Value,
    ) -> Result<ChannelId, RecordError> {
        if !(json_schema.is_object() || json_schema.is_boolean()) {
            return Err(self.channel_error(topic, "a JSON Schema must be an object (or a boolean)"));
        }
        let data = serde_json::to_vec(json_schema)
            .map_err(|e| self.channel_error(topic, &format!("cannot serialise the schema: {e}")))?;
        self.add_channel(topic, schema_name, "jsonschema", &data, "json", Kind::Json)
    }

    /// Adds a channel of an official Foxglove message type `T` (e.g.
    /// `foxglove::schemas::FrameTransforms`): protobuf messages, schema name, encoding and
    /// descriptor taken from `T`.
    ///
    /// # Errors
    /// [`RecordError::Channel`] if the topic is taken or `T` has no schema.
    pub fn foxglove_channel<T: foxglove::Encode>(
        &mut self,
        topic: &str,
    ) -> Result<ChannelId, RecordError> {
        let Some(schema) = T::get_schema() else {
            return Err(self.channel_error(topic, "the message type has no schema"));
        };
        let encoding = T::get_message_encoding();
        let kind = Kind::Foxglove(schema.name.clone(), std::any::type_name::<T>());
        self.add_channel(topic, &schema.name, &schema.encoding, &schema.data, &encoding, kind)
    }

    fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema_data: &[u8],
        message_encoding: &str,
        kind: Kind,
    ) -> Result<ChannelId, RecordError> {
        if self.channels.values().any(|c| c.topic == topic) {
            return Err(self.channel_error(topic, "a channel with this topic exists already"));
        }
        let path = self.path.clone();
        let writer = self.writer_mut()?;
        let schema_id = writer
            .add_schema(schema_name, schema_encoding, schema_data)
            .map_err(|e| RecordError::from_mcap(&path, e))?;
        let id = writer
            .add_channel(schema_id, topic, message_encoding, &BTreeMap::new())
            .map_err(|e| RecordError::from_mcap(&path, e))?;
        self.channels.insert(id, ChannelInfo { topic: topic.to_string(), kind, count: 0 });
        let records = schema_name.len() + schema_encoding.len() + schema_data.len() + topic.len();
        self.after_write(2 * RECORD_OVERHEAD + 32 + records as u64)?;
        Ok(ChannelId(id))
    }

    /// Writes `value` as one JSON message on `channel` at simulation time `log_time_ns`.
    ///
    /// # Errors
    /// [`RecordError::NonFinite`] naming the field if any number is NaN or infinite (nothing
    /// is written); [`RecordError::OutOfOrder`] if `log_time_ns` is earlier than the previous
    /// message's; [`RecordError::Channel`] if `channel` is not a JSON channel of this
    /// recorder; I/O errors.
    pub fn write_json<T: Serialize + ?Sized>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        value: &T,
    ) -> Result<(), RecordError> {
        self.check_channel(channel, None)?;
        self.check_order(channel, log_time_ns)?;
        let mut data = std::mem::take(&mut self.scratch);
        let result = match encode_json(value, &mut data) {
            Ok(()) => self.write_raw(channel, log_time_ns, &data),
            Err(problem) => Err(problem.into_error(&self.path, self.topic(channel))),
        };
        self.scratch = data;
        result
    }

    /// Writes an already encoded message (JSON from [`encode_json`], or a Foxglove message's
    /// protobuf bytes) on `channel` at `log_time_ns`: the path of a writer thread
    /// ([`crate::record::background`]) whose producer encodes and checks the values.
    ///
    /// # Errors
    /// [`RecordError::OutOfOrder`], [`RecordError::Channel`] for an unknown channel; I/O
    /// errors.
    pub fn write_encoded(&mut self, channel: ChannelId, log_time_ns: u64, data: &[u8]) -> Result<(), RecordError> {
        if !self.channels.contains_key(&channel.0) {
            return Err(self.channel_error(&format!("#{}", channel.0), "no such channel in this recorder"));
        }
        self.check_order(channel, log_time_ns)?;
        self.write_raw(channel, log_time_ns, data)
    }

    /// Writes one Foxglove message on `channel` (made by [`Recorder::foxglove_channel`] with
    /// the same `T`) at simulation time `log_time_ns`.
    ///
    /// # Errors
    /// As [`Recorder::write_json`], less the finiteness check (protobuf has NaN; the builders
    /// in [`crate::record::foxglove`] never produce it).
    pub fn write_foxglove<T: foxglove::Encode>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.check_channel(channel, Some(std::any::type_name::<T>()))?;
        self.check_order(channel, log_time_ns)?;
        let mut data = std::mem::take(&mut self.scratch);
        data.clear();
        let result = match message.encode(&mut data) {
            Ok(_) => self.write_raw(channel, log_time_ns, &data),
            Err(e) => Err(RecordError::Encode { path: self.path.clone(), topic: self.topic(channel), reason: e.to_string() }),
        };
        self.scratch = data;
        result
    }

    /// Writes a metadata record `name` with string entries (run settings, versions, seeds).
    /// Closes the open chunk first and flushes the file to the OS.
    ///
    /// # Errors
    /// I/O errors.
    pub fn metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let path = self.path.clone();
        let record = mcap::records::Metadata { name: name.to_string(), metadata: entries };
        let writer = self.writer_mut()?;
        writer.write_metadata(&record).map_err(|e| RecordError::from_mcap(&path, e))?;
        self.flush()
    }

    /// Closes the open chunk (if any) and hands everything written so far to the OS, so that
    /// a kill from now on loses nothing written before this call.
    ///
    /// # Errors
    /// I/O errors.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let path = self.path.clone();
        self.writer_mut()?.flush().map_err(|e| RecordError::from_mcap(&path, e))?;
        self.chunk_bytes = 0;
        Ok(())
    }

    /// Writes the summary (schemas, channels, statistics, chunk and metadata indexes) and the
    /// footer, and closes the file.
    ///
    /// # Errors
    /// I/O errors, including those of the final flush.
    pub fn finish(mut self) -> Result<RecordStats, RecordError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<RecordStats, RecordError> {
        let path = self.path.clone();
        let Some(mut writer) = self.writer.take() else {
            return Err(self.channel_error("", "the recorder is finished already"));
        };
        let summary = writer.finish().map_err(|e| RecordError::from_mcap(&path, e))?;
        let file =
            writer.into_inner().into_inner().map_err(|e| RecordError::io(&path, e.into_error()))?;
        let bytes = file.metadata().map(|m| m.len()).unwrap_or(0);
        let chunk_count = summary.stats.as_ref().map_or(0, |s| s.chunk_count);
        let channel_message_counts: BTreeMap<String, u64> =
            self.channels.values().map(|c| (c.topic.clone(), c.count)).collect();
        Ok(RecordStats {
            path,
            message_count: channel_message_counts.values().sum(),
            channel_message_counts,
            chunk_count,
            time_range_ns: self.time_range,
            bytes,
        })
    }

    fn writer_mut(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>, RecordError> {
        match self.writer.as_mut() {
            Some(w) => Ok(w),
            None => Err(RecordError::Channel {
                path: self.path.clone(),
                topic: String::new(),
                reason: "the recorder is finished already".to_string(),
            }),
        }
    }

    fn channel_error(&self, topic: &str, reason: &str) -> RecordError {
        RecordError::Channel {
            path: self.path.clone(),
            topic: topic.to_string(),
            reason: reason.to_string(),
        }
    }

    /// The topic of `channel` (for error messages; `#id` when there is none).
    pub fn topic(&self, channel: ChannelId) -> String {
        self.channels.get(&channel.0).map_or_else(|| format!("#{}", channel.0), |c| c.topic.clone())
    }

    /// `channel` exists and is of the wanted kind: JSON (`foxglove_type` None) or the
    /// Foxglove channel of the Rust type `foxglove_type`. Allocates only on error.
    fn check_channel(&self, channel: ChannelId, foxglove_type: Option<&'static str>) -> Result<(), RecordError> {
        let Some(info) = self.channels.get(&channel.0) else {
            return Err(self.channel_error(&format!("#{}", channel.0), "no such channel in this recorder"));
        };
        let reason = match (&info.kind, foxglove_type) {
            (Kind::Json, None) => return Ok(()),
            (Kind::Foxglove(_, ty), Some(want)) if *ty == want => return Ok(()),
            (Kind::Json, Some(_)) => "is a JSON channel: use write_json".to_string(),
            (Kind::Foxglove(name, _), None) => format!("is a Foxglove `{name}` channel: use write_foxglove"),
            (Kind::Foxglove(name, _), Some(got)) => format!("carries `{name}`, not `{got}`"),
        };
        Err(self.channel_error(&info.topic, &reason))
    }

    fn check_order(&self, channel: ChannelId, log_time_ns: u64) -> Result<(), RecordError> {
        match self.last_log_time {
            Some(previous_ns) if log_time_ns < previous_ns => Err(RecordError::OutOfOrder {
                path: self.path.clone(),
                topic: self.topic(channel),
                log_time_ns,
                previous_ns,
            }),
            _ => Ok(()),
        }
    }

    fn write_raw(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let count = self.channels.get(&channel.0).map_or(0, |c| c.count);
        let header = mcap::records::MessageHeader {
            channel_id: channel.0,
            // Per-channel message number, from 0 (wraps after 2^32 messages).
            sequence: count as u32,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        let writer = self.writer.as_mut().expect("checked by check_channel's caller");
        if let Err(e) = writer.write_to_known_channel(&header, data) {
            return Err(RecordError::from_mcap(&self.path, e));
        }
        let info = self.channels.get_mut(&channel.0).expect("checked by check_channel");
        info.count += 1;
        self.last_log_time = Some(log_time_ns);
        self.time_range = Some(match self.time_range {
            None => (log_time_ns, log_time_ns),
            Some((first, _)) => (first, log_time_ns),
        });
        self.after_write(RECORD_OVERHEAD + MESSAGE_HEADER + data.len() as u64)
    }

    /// Counts `bytes` into the open chunk and closes and flushes it once it is full.
    fn after_write(&mut self, bytes: u64) -> Result<(), RecordError> {
        self.chunk_bytes += bytes;
        if self.chunk_bytes >= self.chunk_size {
            self.flush()?;
        }
        Ok(())
    }
}

/// Why a value cannot be written as JSON.
#[derive(Debug, Clone, PartialEq)]
pub enum JsonProblem {
    /// A NaN or infinite number at this field path.
    NonFinite { field: String, value: f64 },
    /// serde could not serialise the value.
    Encode(String),
}

impl JsonProblem {
    /// The [`RecordError`] of this problem on `topic` of the file `path`.
    pub fn into_error(self, path: &Path, topic: String) -> RecordError {
        match self {
            JsonProblem::NonFinite { field, value } => RecordError::NonFinite { path: path.to_owned(), topic, field, value },
            JsonProblem::Encode(reason) => RecordError::Encode { path: path.to_owned(), topic, reason },
        }
    }
}

/// Serialise `value` as JSON into `out` (cleared first), refusing NaN and infinities (which
/// serde_json would write as `null`). Only a message with a `null` in it can hold one, so
/// only then does the slower walk of [`first_non_finite`] run to tell a real `None` from a
/// non-finite number.
///
/// # Errors
/// [`JsonProblem`] naming the field.
pub fn encode_json<T: Serialize + ?Sized>(value: &T, out: &mut Vec<u8>) -> Result<(), JsonProblem> {
    out.clear();
    serde_json::to_writer(&mut *out, value).map_err(|e| JsonProblem::Encode(e.to_string()))?;
    if memchr::memmem::find(out, b"null").is_some() {
        match first_non_finite(value) {
            Ok(None) => {}
            Ok(Some(at)) => return Err(JsonProblem::NonFinite { field: at.field, value: at.value }),
            Err(reason) => return Err(JsonProblem::Encode(reason)),
        }
    }
    Ok(())
}

impl Drop for Recorder {
    /// Finishes the file best-effort if [`Recorder::finish`] was not called (errors are lost).
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = self.finish_inner();
        }
    }
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("channels", &self.channels)
            .field("finished", &self.writer.is_none())
            .finish_non_exhaustive()
    }
}
