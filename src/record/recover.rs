//! Recovery of a cut-off recording: [`recover`] turns the MCAP file of a killed run (header,
//! complete chunks, a partial chunk, no summary) into a finished, indexed file with every
//! message of the complete chunks, and reports what it kept.
//!
//! How: a lenient linear read (module `scan`) walks the input record by record. A chunk is
//! kept only once all of its bytes are present and it decompresses and passes its CRC. A
//! complete chunk (or other record) that is corrupt is SKIPPED and listed in
//! [`RecoveryReport::dropped`] with its byte range and, where the message indexes after it
//! tell, its message count and time range; the read goes on with the next record, as
//! `mcap recover` does. The read stops cleanly at the first record that is incomplete (the
//! chunk that was open when the process died). If the input still has a readable summary
//! section, its schemas and channels are taken first, so chunks whose channels were
//! defined in a dropped chunk stay readable. Schemas, channels (with their original ids),
//! messages (bytes, times and sequence numbers unchanged) and complete metadata records are
//! written in input order by the `mcap` writer, which adds the summary: schemas, channels,
//! statistics, chunk, message and metadata indexes.
//!
//! The input is never modified: the output is written to a temporary file in the output's
//! folder and renamed over the output path only when complete, and an output that is the
//! input itself (same path, symlink or hard link: same device and inode) is refused before
//! anything is opened for writing.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::error::RecordError;
use super::inspect::read_summary;
use super::scan::{Dropped, Item, StopReason, read_header, scan_with};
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
    /// Complete but corrupt records (chunks) that were skipped, in file order: byte ranges,
    /// reasons, and the messages and time range they held where known. Empty: nothing
    /// complete was lost.
    pub dropped: Vec<Dropped>,
    /// Messages in the dropped records, where known (sum over `dropped`).
    pub messages_dropped: u64,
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
    refuse_same_file(input, output)?;
    if output.is_dir() {
        // Renaming the finished temporary file onto a folder fails with "Not a directory".
        let name = input.file_stem().map_or_else(|| "recovered".into(), |s| s.to_string_lossy().into_owned());
        let hint = format!("is a folder: give the path of the file to write, e.g. {}", output.join(format!("{name}.recovered.mcap")).display());
        return Err(RecordError::io(output, std::io::Error::new(std::io::ErrorKind::IsADirectory, hint)));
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
    let known = read_summary(input)?;

    let tmp = temporary_path(output);
    let result = write_recovered(input, output, &tmp, &profile, known.as_ref());
    match result {
        Ok(report) => {
            std::fs::rename(&tmp, output).map_err(|e| {
                let _ = std::fs::remove_file(&tmp);
                RecordError::io(output, e)
            })?;
            Ok(report)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Refuses an `output` that is `input` itself: the same path, or a symlink or hard link to
/// it (compared by device and inode; nothing is opened for writing).
///
/// # Errors
/// [`RecordError::SameFile`] naming both paths.
pub fn refuse_same_file(input: &Path, output: &Path) -> Result<(), RecordError> {
    use std::os::unix::fs::MetadataExt;
    let same = input == output
        || match (std::fs::metadata(input), std::fs::metadata(output)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        };
    if same {
        return Err(RecordError::SameFile { input: input.to_path_buf(), output: output.to_path_buf() });
    }
    Ok(())
}

/// `DIR/.NAME.recover-PID.tmp` next to `output`.
fn temporary_path(output: &Path) -> PathBuf {
    let name = output.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    output.with_file_name(format!(".{name}.recover-{}.tmp", std::process::id()))
}

fn write_recovered(
    input: &Path,
    output: &Path,
    tmp: &Path,
    profile: &str,
    known: Option<&mcap::Summary>,
) -> Result<RecoveryReport, RecordError> {
    // Errors name the output (the temporary file is an implementation detail).
    let file = File::create(tmp).map_err(|e| RecordError::io(output, e))?;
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

    // Schemas and channels go into the chunk of the next message (as the recorder writes
    // them), so that no chunk of the output is without messages.
    let mut pending: Vec<Item> = Vec::new();
    let flush = |writer: &mut mcap::Writer<BufWriter<File>>, pending: &mut Vec<Item>| -> Result<(), RecordError> {
        for item in pending.drain(..) {
            match item {
                Item::Schema { id, name, encoding, data } => {
                    writer.add_schema_with_id(id, &name, &encoding, &data).map_err(out_err)?;
                }
                Item::Channel(c) => {
                    writer
                        .add_channel_with_id(c.id, c.schema_id, &c.topic, &c.message_encoding, &c.metadata)
                        .map_err(out_err)?;
                }
                _ => {}
            }
        }
        Ok(())
    };
    let end = scan_with(input, known, |item| {
        match item {
            Item::Schema { .. } => pending.push(item),
            Item::Channel(c) => {
                counts.entry(c.topic.clone()).or_insert(0);
                topics.insert(c.id, c.topic.clone());
                pending.push(Item::Channel(c));
            }
            Item::Message { header, data } => {
                flush(&mut writer, &mut pending)?;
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

    flush(&mut writer, &mut pending)?;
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
        messages_dropped: end.dropped.iter().filter_map(|d| d.messages).sum(),
        dropped: end.dropped,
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
        if self.dropped.is_empty() {
            writeln!(f, "dropped nothing complete")?;
        } else {
            writeln!(
                f,
                "DROPPED {} corrupt record(s) ({} messages where known); the rest was kept:",
                self.dropped.len(),
                self.messages_dropped
            )?;
            for d in &self.dropped {
                writeln!(f, "  {}", dropped_line(d))?;
            }
        }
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

/// One line about a dropped record: byte range, messages and time range where known, why.
pub(crate) fn dropped_line(d: &Dropped) -> String {
    let msgs = d.messages.map_or_else(|| "? messages".to_string(), |n| format!("{n} messages"));
    let time = match d.time_range_ns {
        Some((a, b)) => format!(", log time {:.6} .. {:.6} s ({})", a as f64 * 1e-9, b as f64 * 1e-9, d.time_from.replace('_', " ")),
        None => String::new(),
    };
    format!("{} at bytes {}..{}: {msgs}{time}; {}", d.record, d.offset, d.offset + d.bytes, d.reason)
}
