//! [`Recorder`] and its file: [`RecordOptions`] (chunk size in uncompressed bytes,
//! compression), creating the file, metadata, flushing whole chunks to the OS, and
//! [`Recorder::finish`] with its [`RecordStats`]. Channels and messages are in
//! [`super::channels`]; times are ns of simulation time (see the parent module's docs).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::channels::{ChannelInfo, Pending};
use crate::record::error::RecordError;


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

/// Writes one MCAP file. Create with [`Recorder::create`], add channels, write messages in
/// time order, then [`Recorder::finish`] to write the summary and indexes.
///
/// Dropping a recorder without `finish` finishes it best-effort (errors are lost); call
/// `finish` to see them.
pub struct Recorder {
    pub(super) path: PathBuf,
    pub(super) writer: Option<mcap::Writer<BufWriter<File>>>,
    pub(super) channels: BTreeMap<u16, ChannelInfo>,
    chunk_size: u64,
    /// Uncompressed bytes in the open chunk (estimate of what `mcap` buffers).
    pub(super) chunk_bytes: u64,
    /// Schema ids by content (name, encoding, data).
    pub(super) schema_ids: BTreeMap<(String, String, Vec<u8>), u16>,
    /// Schema and channel records to write before the next message.
    pub(super) pending: Vec<Pending>,
    /// Log time of the last message written, ns.
    pub(super) last_log_time: Option<u64>,
    pub(super) time_range: Option<(u64, u64)>,
    /// Reused serialisation buffer of `write_json` / `write_foxglove`.
    pub(super) scratch: Vec<u8>,
}

impl Recorder {
    /// Creates (or truncates) the MCAP file at `path` and writes its header.
    ///
    /// # Errors
    /// [`RecordError::Io`] naming `path` and the OS error if the file cannot be created or
    /// written (missing folder, no permission, full disk, `/dev/full`).
    pub fn create(path: impl AsRef<Path>, options: RecordOptions) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        // An earlier file at the path is unlinked, not truncated: ext4 (`auto_da_alloc`) flushes
        // a truncated-and-rewritten file when it is closed, which would slow down re-running an
        // experiment into the same folder (benches/run.rs). Devices and other non-regular files
        // are opened as they are.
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
            schema_ids: BTreeMap::new(),
            pending: Vec::new(),
            last_log_time: None,
            time_range: None,
            scratch: Vec::with_capacity(4096),
        })
    }

    /// The file this recorder writes.
    pub fn path(&self) -> &Path {
        &self.path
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
        if self.writer.is_some() {
            self.write_pending()?;
        }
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

    pub(super) fn writer_mut(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>, RecordError> {
        match self.writer.as_mut() {
            Some(w) => Ok(w),
            None => Err(RecordError::Channel {
                path: self.path.clone(),
                topic: String::new(),
                reason: "the recorder is finished already".to_string(),
            }),
        }
    }

    pub(super) fn channel_error(&self, topic: &str, reason: &str) -> RecordError {
        RecordError::Channel {
            path: self.path.clone(),
            topic: topic.to_string(),
            reason: reason.to_string(),
        }
    }

    /// Counts `bytes` into the open chunk and closes and flushes it once it is full.
    pub(super) fn after_write(&mut self, bytes: u64) -> Result<(), RecordError> {
        self.chunk_bytes += bytes;
        if self.chunk_bytes >= self.chunk_size {
            self.flush()?;
        }
        Ok(())
    }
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
