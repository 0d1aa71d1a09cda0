//! [`verify`]: `coload inspect --verify`. Reads every chunk of an MCAP file (not only its
//! summary), checks its CRC and decompresses it, and checks what the file says about itself
//! against what it holds, like `mcap doctor`:
//!
//! - every chunk decompresses and passes its CRC (a bad one is listed with its byte range and,
//!   from the message indexes after it, its message count and time range);
//! - every chunk header's and chunk index's time range is the smallest and largest log time
//!   of the chunk's messages, and every chunk index points at a chunk;
//! - the summary's statistics (message count, per-channel counts, chunk count) equal the
//!   counts of the messages read;
//! - the file was finished (a summary section) and its data section is complete.
//!
//! Problems are values ([`Verification::problems`]); an `Err` only when the file cannot be
//! read at all.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::error::RecordError;
use super::inspect::read_summary;
use super::recover::dropped_line;
use super::scan::{Dropped, Item, StopReason, scan_with};

/// What [`verify`] found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Verification {
    pub path: PathBuf,
    /// Chunks read and intact.
    pub chunks_ok: u64,
    /// Complete records that are corrupt (chunks with a bad CRC, header or compressed data).
    pub bad_chunks: Vec<Dropped>,
    /// Messages read from the intact chunks, per topic (by channel id where the topic is
    /// unknown).
    pub messages_read: BTreeMap<String, u64>,
    /// Everything wrong, one sentence each (bad chunks included). Empty: the file is sound.
    pub problems: Vec<String>,
}

impl Verification {
    /// No problem found.
    pub fn ok(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Messages of one chunk as read.
#[derive(Default)]
struct Open {
    count: u64,
    times: Option<(u64, u64)>,
}

/// Verifies the MCAP file at `path` (see the module doc).
///
/// # Errors
/// [`RecordError::Io`] if the file cannot be read; [`RecordError::NotMcap`] if it is not an
/// MCAP file.
pub fn verify(path: impl AsRef<Path>) -> Result<Verification, RecordError> {
    let path = path.as_ref();
    let summary = read_summary(path)?;
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut per_channel: BTreeMap<u16, u64> = BTreeMap::new();
    let mut chunks: BTreeMap<u64, (u64, Option<(u64, u64)>)> = BTreeMap::new();
    let mut problems = Vec::new();
    let mut open = Open::default();
    let end = scan_with(path, summary.as_ref(), |item| {
        match item {
            Item::Channel(c) => {
                topics.insert(c.id, c.topic);
            }
            Item::Message { header, .. } => {
                *per_channel.entry(header.channel_id).or_insert(0) += 1;
                let t = header.log_time;
                open.count += 1;
                open.times = Some(open.times.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
            Item::ChunkEnd { offset, header_times, .. } => {
                let got = std::mem::take(&mut open);
                let want = got.times.unwrap_or((0, 0));
                if header_times != want {
                    problems.push(format!(
                        "chunk at byte {offset}: its header's time range {}..{} ns differs from its messages' {}..{} ns",
                        header_times.0, header_times.1, want.0, want.1
                    ));
                }
                chunks.insert(offset, (got.count, got.times));
            }
            Item::Schema { .. } | Item::Metadata(_) => {}
        }
        Ok(())
    })?;

    for d in &end.dropped {
        problems.push(format!("corrupt {}", dropped_line(d)));
    }
    match &end.stop {
        StopReason::DataEnd => {}
        StopReason::EndOfFile => problems.push("the data section has no data-end record (the writer did not finish)".into()),
        StopReason::Truncated(s) | StopReason::Corrupt(s) => problems.push(format!("the data section stops at byte {}: {s}", end.readable_until)),
    }
    let topic = |id: u16| topics.get(&id).cloned().unwrap_or_else(|| format!("channel {id}"));
    let messages_read: BTreeMap<String, u64> = per_channel.iter().map(|(id, n)| (topic(*id), *n)).collect();

    match &summary {
        None => problems.push(format!(
            "no readable summary section (not finished); run `coload recover {} {}`",
            path.display(),
            super::inspect::recovered_name(path).display()
        )),
        Some(s) => {
            match &s.stats {
                None => problems.push("the summary has no statistics record".into()),
                Some(st) => {
                    let read: u64 = per_channel.values().sum();
                    if st.message_count != read {
                        problems.push(format!("the statistics count {} messages, the chunks hold {read}", st.message_count));
                    }
                    let ids: std::collections::BTreeSet<u16> = st.channel_message_counts.keys().chain(per_channel.keys()).copied().collect();
                    for id in ids {
                        let (a, b) = (st.channel_message_counts.get(&id).copied().unwrap_or(0), per_channel.get(&id).copied().unwrap_or(0));
                        if a != b {
                            problems.push(format!("`{}`: the statistics count {a} messages, the chunks hold {b}", topic(id)));
                        }
                    }
                    let found = chunks.len() as u64 + end.dropped.iter().filter(|d| d.record == "chunk").count() as u64;
                    if u64::from(st.chunk_count) != found {
                        problems.push(format!("the statistics count {} chunks, the file holds {found}", st.chunk_count));
                    }
                }
            }
            for idx in &s.chunk_indexes {
                match chunks.get(&idx.chunk_start_offset) {
                    Some((_, times)) => {
                        let want = times.unwrap_or((0, 0));
                        if (idx.message_start_time, idx.message_end_time) != want {
                            problems.push(format!(
                                "the chunk index of the chunk at byte {}: time range {}..{} ns, its messages {}..{} ns",
                                idx.chunk_start_offset, idx.message_start_time, idx.message_end_time, want.0, want.1
                            ));
                        }
                    }
                    None if end.dropped.iter().any(|d| d.offset == idx.chunk_start_offset) => {}
                    None => problems.push(format!("a chunk index points at byte {}, where no chunk starts", idx.chunk_start_offset)),
                }
            }
        }
    }
    Ok(Verification { path: path.to_path_buf(), chunks_ok: chunks.len() as u64, bad_chunks: end.dropped, messages_read, problems })
}

impl fmt::Display for Verification {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let read: u64 = self.messages_read.values().sum();
        writeln!(
            f,
            "verify    {} intact chunks ({read} messages, CRCs checked), {} corrupt",
            self.chunks_ok,
            self.bad_chunks.len()
        )?;
        if self.problems.is_empty() {
            writeln!(f, "          OK: every chunk intact; counts and time ranges agree with the summary")
        } else {
            writeln!(f, "          {} PROBLEM(S):", self.problems.len())?;
            for p in &self.problems {
                writeln!(f, "          - {p}")?;
            }
            Ok(())
        }
    }
}
