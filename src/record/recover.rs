//! Recovery of a cut-off recording: [`recover`] turns the MCAP file of a killed run (header,
//! complete chunks, a partial chunk, no summary) into a finished, indexed file with every
//! message of the complete chunks, and reports what it kept.
//!
//! How: a lenient linear read (module `scan`) walks the input record by record. A chunk is
//! kept only once all of its bytes are present and it decompresses and passes its CRC; the
//! read stops cleanly at the first record that is incomplete (the chunk that was open when
//! the process died) or corrupt. Schemas, channels (with their original ids), messages
//! (bytes, times and sequence numbers unchanged) and complete metadata records are written
//! in input order to a new file by the `mcap` writer, which adds the summary: schemas,
//! channels, statistics, chunk, message and metadata indexes. The input is never modified.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::error::RecordError;
use super::scan::{Item, StopReason, read_header, scan};
use super::writer::DEFAULT_CHUNK_SIZE;

/// What [`recover`] kept.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecoveryReport {
    pub input: PathBuf,
    pub output: PathBuf,
    /// Size of the input, bytes.
    pub input_bytes: u64,
    /// Byte offset in the input where it stopped being readable: the start of the first
    /// incomplete or corrupt record (or of the data-end record, or the file length).
    pub readable_until: u64,
    /// Why the read stopped there.
    pub stop: StopReason,
    /// Complete chunks copied.
    pub chunks_kept: u64,
    /// Messages copied, all channels.
    pub messages_kept: u64,
    /// Messages copied per channel, by topic (channels without messages included, with 0).
    pub channel_message_counts: BTreeMap<String, u64>,
    /// Names of the metadata records copied, in file order.
    pub metadata_kept: Vec<String>,
    /// Log time of the first and last message kept, ns of simulation time.
    pub first_log_time_ns: Option<u64>,
    pub last_log_time_ns: Option<u64>,
    /// Size of the output, bytes.
    pub output_bytes: u64,
}

/// Writes to `output` a finished, indexed MCAP file holding everything readable in `input`
/// (see the module doc), and reports what it kept. Works on finished files too (a copy).
///
/// # Errors
/// [`RecordError::NotMcap`] if `input` is not an MCAP file or is `output` itself;
/// [`RecordError::Io`] naming the file if reading the input or writing the output fails;
/// [`RecordError::Mcap`] if the input's schemas or channels conflict.
pub fn recover(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
) -> Result<RecoveryReport, RecordError> {
    let input = input.as_ref();
    let output = output.as_ref();
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize())
        && a == b
    {
        return Err(RecordError::NotMcap {
            path: input.to_path_buf(),
            reason: "the output must be another file than the input".to_string(),
        });
    }
    // Check the input's magic before creating the output; keep its profile.
    let profile = match read_header(input)? {
        Some(h) => h.profile,
        None => {
            use std::io::Read;
            let mut magic = [0u8; 8];
            let mut f = File::open(input).map_err(|e| RecordError::io(input, e))?;
            let n = f.read(&mut magic).map_err(|e| RecordError::io(input, e))?;
            if n < magic.len() || magic != mcap::MAGIC {
                return Err(RecordError::NotMcap {
                    path: input.to_path_buf(),
                    reason: "it does not start with the MCAP magic bytes".to_string(),
                });
            }
            String::new()
        }
    };

    let file = File::create(output).map_err(|e| RecordError::io(output, e))?;
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .profile(profile)
        .chunk_size(Some(DEFAULT_CHUNK_SIZE))
        .library(format!(
            "coload {} recover ({})",
            env!("CARGO_PKG_VERSION"),
            mcap::LIBRARY_IDENTIFIER
        ));
    let mut writer = mcap::Writer::with_options(BufWriter::new(file), options)
        .map_err(|e| RecordError::from_mcap(output, e))?;

    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut metadata_kept = Vec::new();
    let mut chunks_kept = 0u64;
    let mut times: Option<(u64, u64)> = None;
    let out_err = |e| RecordError::from_mcap(output, e);

    let end = scan(input, |item| {
        match item {
            Item::Schema { id, name, encoding, data } => {
                writer.add_schema_with_id(id, &name, &encoding, &data).map_err(out_err)?;
            }
            Item::Channel(c) => {
                writer
                    .add_channel_with_id(
                        c.id,
                        c.schema_id,
                        &c.topic,
                        &c.message_encoding,
                        &c.metadata,
                    )
                    .map_err(out_err)?;
                counts.entry(c.topic.clone()).or_insert(0);
                topics.insert(c.id, c.topic);
            }
            Item::Message { header, data } => {
                writer.write_to_known_channel(&header, &data).map_err(out_err)?;
                if let Some(topic) = topics.get(&header.channel_id) {
                    *counts.entry(topic.clone()).or_insert(0) += 1;
                }
                times = Some(match times {
                    None => (header.log_time, header.log_time),
                    Some((first, _)) => (first, header.log_time),
                });
            }
            Item::Metadata(m) => {
                writer.write_metadata(&m).map_err(out_err)?;
                metadata_kept.push(m.name);
            }
            Item::ChunkEnd { .. } => chunks_kept += 1,
        }
        Ok(())
    })?;

    writer.finish().map_err(out_err)?;
    let file =
        writer.into_inner().into_inner().map_err(|e| RecordError::io(output, e.into_error()))?;
    let output_bytes = file.metadata().map(|m| m.len()).unwrap_or(0);

    Ok(RecoveryReport {
        input: input.to_path_buf(),
        output: output.to_path_buf(),
        input_bytes: end.file_len,
        readable_until: end.readable_until,
        stop: end.stop,
        chunks_kept,
        messages_kept: counts.values().sum(),
        channel_message_counts: counts,
        metadata_kept,
        first_log_time_ns: times.map(|t| t.0),
        last_log_time_ns: times.map(|t| t.1),
        output_bytes,
    })
}

impl fmt::Display for RecoveryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "recovered {} -> {}", self.input.display(), self.output.display())?;
        let why = match &self.stop {
            StopReason::DataEnd => "the data section is complete".to_string(),
            StopReason::EndOfFile => "the file ends after a complete record".to_string(),
            StopReason::Truncated(s) | StopReason::Corrupt(s) => s.clone(),
        };
        writeln!(
            f,
            "input readable up to byte {} of {}: {why}",
            self.readable_until, self.input_bytes
        )?;
        let last = match self.last_log_time_ns {
            Some(t) => format!("{:.6} s", t as f64 * 1e-9),
            None => "-".to_string(),
        };
        writeln!(
            f,
            "kept {} messages in {} complete chunks, last log time {last}; output {} bytes",
            self.messages_kept, self.chunks_kept, self.output_bytes
        )?;
        if !self.metadata_kept.is_empty() {
            writeln!(f, "metadata kept: {}", self.metadata_kept.join(", "))?;
        }
        writeln!(f, "{:<40} {:>12}", "topic", "messages")?;
        for (topic, n) in &self.channel_message_counts {
            writeln!(f, "{topic:<40} {n:>12}")?;
        }
        Ok(())
    }
}
