//! [`inspect`]: what an MCAP recording holds (channels and counts, time range, metadata,
//! chunks) and whether it was finished, as a table for people ([`fmt::Display`]) or JSON
//! (`serde::Serialize`).
//!
//! A finished file is described from its summary section alone (no data is read). A file
//! without a summary (a killed run) is scanned linearly up to its first incomplete record;
//! the figures then cover the complete chunks only, and the inspection says so and how to
//! repair the file (`coload recover IN OUT`).

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{Read, Seek};
use std::path::{Path, PathBuf};

use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use serde::Serialize;

use super::error::RecordError;
use super::scan::{Item, StopReason, read_header, scan};
use crate::report::table::{Column, Table};

/// One channel of a recording.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ChannelSummary {
    /// MCAP channel id.
    pub id: u16,
    pub topic: String,
    /// Schema name (`foxglove.FrameTransforms`, or ours); empty without a schema.
    pub schema_name: String,
    /// Schema encoding (`protobuf`, `jsonschema`).
    pub schema_encoding: String,
    /// Message encoding (`protobuf`, `json`).
    pub message_encoding: String,
    pub message_count: u64,
}

/// Log-time range of the messages, ns of simulation time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct TimeRange {
    pub first_ns: u64,
    pub last_ns: u64,
}

/// How far an unfinished file is readable.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Unfinished {
    /// Offset of the first byte that could not be used.
    pub readable_until: u64,
    /// Why the scan stopped there.
    pub stop: StopReason,
    /// What to do: `not finished; run `coload recover IN OUT``.
    pub advice: String,
}

/// What [`inspect`] found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Inspection {
    pub path: PathBuf,
    /// File size, bytes.
    pub bytes: u64,
    /// The writing library named in the header (`coload 0.1.0 (mcap-rust/0.26.0)`); empty if
    /// the header is missing.
    pub library: String,
    /// The header's profile (empty for ours).
    pub profile: String,
    /// Whether the file has a summary section (it was finished).
    pub has_summary: bool,
    /// Channels by id.
    pub channels: Vec<ChannelSummary>,
    pub message_count: u64,
    /// `None` without messages.
    pub time_range: Option<TimeRange>,
    /// Names of the metadata records, in file order.
    pub metadata: Vec<String>,
    pub chunk_count: u64,
    /// Distinct chunk compressions (`zstd`, `none`), sorted.
    pub compression: Vec<String>,
    /// Set for a file without a summary.
    pub unfinished: Option<Unfinished>,
    /// Set by `coload inspect --verify` ([`super::verify()`]); the rest of the inspection
    /// trusts the summary.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verification: Option<super::verify::Verification>,
}

/// Describes the recording at `path` (see the module doc).
///
/// # Errors
/// [`RecordError::Io`] if the file cannot be read; [`RecordError::NotMcap`] if it is not an
/// MCAP file.
pub fn inspect(path: impl AsRef<Path>) -> Result<Inspection, RecordError> {
    let path = path.as_ref();
    let summary = read_summary(path)?;
    let mut inspection = match summary {
        Some(summary) if summary.stats.is_some() => from_summary(path, &summary)?,
        _ => from_scan(path)?,
    };
    if let Some(header) = read_header(path)? {
        inspection.library = header.library;
        inspection.profile = header.profile;
    }
    Ok(inspection)
}

/// The summary section, or `None` if the file has none or its end is missing or damaged.
pub(crate) fn read_summary(path: &Path) -> Result<Option<mcap::Summary>, RecordError> {
    let mut file = File::open(path).map_err(|e| RecordError::io(path, e))?;
    let len = file.metadata().map_err(|e| RecordError::io(path, e))?.len();
    let mut reader =
        SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(len));
    while let Some(event) = reader.next_event() {
        match event {
            Ok(SummaryReadEvent::ReadRequest(n)) => {
                let got = file.read(reader.insert(n)).map_err(|e| RecordError::io(path, e))?;
                reader.notify_read(got);
            }
            Ok(SummaryReadEvent::SeekRequest(to)) => {
                let pos = file.seek(to).map_err(|e| RecordError::io(path, e))?;
                reader.notify_seeked(pos);
            }
            // No footer, bad end magic, cut-off summary: not a finished file.
            Err(mcap::McapError::Io(e)) => return Err(RecordError::io(path, e)),
            Err(_) => return Ok(None),
        }
    }
    Ok(reader.finish())
}

fn from_summary(path: &Path, summary: &mcap::Summary) -> Result<Inspection, RecordError> {
    let bytes = std::fs::metadata(path).map_err(|e| RecordError::io(path, e))?.len();
    let stats = summary.stats.clone().unwrap_or_default();
    let mut channels: Vec<ChannelSummary> = summary
        .channels
        .values()
        .map(|c| ChannelSummary {
            id: c.id,
            topic: c.topic.clone(),
            schema_name: c.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
            schema_encoding: c.schema.as_ref().map(|s| s.encoding.clone()).unwrap_or_default(),
            message_encoding: c.message_encoding.clone(),
            message_count: stats.channel_message_counts.get(&c.id).copied().unwrap_or(0),
        })
        .collect();
    channels.sort_by_key(|c| c.id);
    let mut metadata_indexes = summary.metadata_indexes.clone();
    metadata_indexes.sort_by_key(|m| m.offset);
    let mut compression: Vec<String> =
        summary.chunk_indexes.iter().map(|c| compression_name(&c.compression)).collect();
    compression.sort();
    compression.dedup();
    Ok(Inspection {
        path: path.to_path_buf(),
        bytes,
        library: String::new(),
        profile: String::new(),
        has_summary: true,
        channels,
        message_count: stats.message_count,
        time_range: (stats.message_count > 0).then_some(TimeRange {
            first_ns: stats.message_start_time,
            last_ns: stats.message_end_time,
        }),
        metadata: metadata_indexes.into_iter().map(|m| m.name).collect(),
        chunk_count: u64::from(stats.chunk_count),
        compression,
        unfinished: None,
        verification: None,
    })
}

fn from_scan(path: &Path) -> Result<Inspection, RecordError> {
    let mut channels: BTreeMap<u16, ChannelSummary> = BTreeMap::new();
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut metadata = Vec::new();
    let mut chunk_count = 0u64;
    let mut compression = Vec::new();
    let mut times: Option<TimeRange> = None;
    let end = scan(path, |item| {
        match item {
            Item::Schema { id, name, encoding, .. } => {
                schemas.insert(id, (name, encoding));
            }
            Item::Channel(c) => {
                let (schema_name, schema_encoding) =
                    schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.entry(c.id).or_insert(ChannelSummary {
                    id: c.id,
                    topic: c.topic,
                    schema_name,
                    schema_encoding,
                    message_encoding: c.message_encoding,
                    message_count: 0,
                });
            }
            Item::Message { header, .. } => {
                if let Some(c) = channels.get_mut(&header.channel_id) {
                    c.message_count += 1;
                }
                let t = header.log_time;
                times = Some(match times {
                    None => TimeRange { first_ns: t, last_ns: t },
                    Some(r) => TimeRange { first_ns: r.first_ns.min(t), last_ns: r.last_ns.max(t) },
                });
            }
            Item::Metadata(m) => metadata.push(m.name),
            Item::ChunkEnd { compression: c, .. } => {
                chunk_count += 1;
                compression.push(compression_name(&c));
            }
        }
        Ok(())
    })?;
    compression.sort();
    compression.dedup();
    let channels: Vec<ChannelSummary> = channels.into_values().collect();
    let advice = format!(
        "not finished; run `coload recover {} {}`",
        path.display(),
        recovered_name(path).display()
    );
    Ok(Inspection {
        path: path.to_path_buf(),
        bytes: end.file_len,
        library: String::new(),
        profile: String::new(),
        has_summary: false,
        message_count: channels.iter().map(|c| c.message_count).sum(),
        channels,
        time_range: times,
        metadata,
        chunk_count,
        compression,
        unfinished: Some(Unfinished { readable_until: end.readable_until, stop: end.stop, advice }),
        verification: None,
    })
}

/// `DIR/run.mcap` -> `DIR/run.recovered.mcap`.
pub fn recovered_name(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!("{stem}.recovered.mcap"))
}

fn compression_name(c: &str) -> String {
    if c.is_empty() { "none".to_string() } else { c.to_string() }
}

fn seconds(ns: u64) -> String {
    format!("{:.6} s", ns as f64 * 1e-9)
}

impl fmt::Display for Inspection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "file      {}  ({} bytes)", self.path.display(), self.bytes)?;
        if !self.library.is_empty() {
            writeln!(f, "written   by {}", self.library)?;
        }
        match &self.unfinished {
            None => writeln!(f, "status    finished (summary and indexes present)")?,
            Some(u) => {
                let why = match &u.stop {
                    StopReason::DataEnd => "complete data section but no summary".to_string(),
                    StopReason::EndOfFile => "the file ends after a complete record".to_string(),
                    StopReason::Truncated(s) | StopReason::Corrupt(s) => s.clone(),
                };
                writeln!(f, "status    {}", u.advice.replacen("not finished", "NOT FINISHED", 1))?;
                writeln!(
                    f,
                    "          readable up to byte {} of {}: {why}\n          \
                     (the figures below cover the complete chunks)",
                    u.readable_until, self.bytes
                )?;
            }
        }
        match self.time_range {
            Some(r) => writeln!(
                f,
                "time      {} .. {}  (log time = simulation time)",
                seconds(r.first_ns),
                seconds(r.last_ns)
            )?,
            None => writeln!(f, "time      - (no messages)")?,
        }
        let comp =
            if self.compression.is_empty() { "-".to_string() } else { self.compression.join(", ") };
        writeln!(f, "chunks    {} ({comp})", self.chunk_count)?;
        let meta =
            if self.metadata.is_empty() { "-".to_string() } else { self.metadata.join(", ") };
        writeln!(f, "metadata  {meta}")?;
        let table = Table::new([Column::left(28), Column::left(32), Column::left(11), Column::left(9), Column::right(10)]);
        writeln!(f, "{}", table.line(&[&"topic", &"schema", &"schema enc", &"msg enc", &"messages"]))?;
        write!(f, "{}", table.rule())?;
        for c in &self.channels {
            let row = table.line(&[&c.topic, &c.schema_name, &c.schema_encoding, &c.message_encoding, &c.message_count]);
            writeln!(f, "{row}")?;
        }
        write!(f, "{}", table.rule())?;
        writeln!(f, "{}", table.line(&[&"total", &"", &"", &"", &self.message_count]))?;
        if let Some(v) = &self.verification {
            write!(f, "{v}")?;
        }
        Ok(())
    }
}
