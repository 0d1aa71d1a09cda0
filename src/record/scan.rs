//! Lenient linear read of an MCAP data section, for files that may have been cut off (a
//! killed run) or damaged: yields the records of every complete, valid chunk and top-level
//! record in file order, SKIPS a complete record that is corrupt (a chunk whose CRC, header or
//! compressed data is bad: its frame length is readable, so the next record is found) and
//! lists it as [`Dropped`], and stops cleanly, with the byte offset and the reason, at the
//! first record that is incomplete (the open chunk of a killed run).
//!
//! What a dropped chunk held is told by the message index records the writer put right
//! after it (message count and log-time range), else by the chunk's header if it parses.
//!
//! Framing is read here (opcode `u8`, length `u64` LE, body, after the 8-byte magic); the
//! bodies are parsed by `mcap::parse_record`, and chunks are decompressed and CRC-checked by
//! `mcap`'s sans-io `LinearReader`. A chunk's records are handed out only after the whole chunk
//! has been read and checked, so a partial chunk contributes nothing.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use mcap::records::{self, Record};
use serde::Serialize;

use super::error::RecordError;

/// One record of the data section, as handed to a scan's visitor.
#[derive(Debug)]
pub(crate) enum Item {
    Schema {
        id: u16,
        name: String,
        encoding: String,
        data: Vec<u8>,
    },
    Channel(records::Channel),
    Message {
        header: records::MessageHeader,
        data: Vec<u8>,
    },
    Metadata(records::Metadata),
    /// A chunk whose records (given just before) were all read: its offset in the file,
    /// compression (`""` for none) and the time range its header claims.
    ChunkEnd {
        offset: u64,
        compression: String,
        header_times: (u64, u64),
    },
}

/// Why a scan stopped.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", content = "detail", rename_all = "snake_case")]
pub enum StopReason {
    /// The data-end record: the data section is complete.
    DataEnd,
    /// The file ends exactly after a complete record (no data-end record, no summary).
    EndOfFile,
    /// The file ends inside a record (a chunk still open when the writer was killed).
    Truncated(String),
    /// A complete record that cannot be parsed, decompressed or CRC-checked.
    Corrupt(String),
}

/// Where and why a scan stopped, and what it skipped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ScanEnd {
    /// Offset of the first byte not used: the start of the record that stopped the scan (the
    /// data-end record, or the incomplete one), or the file length.
    pub readable_until: u64,
    pub stop: StopReason,
    pub file_len: u64,
    /// Complete but corrupt records skipped, in file order.
    pub dropped: Vec<Dropped>,
}

/// A complete record that was skipped because it is corrupt.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Dropped {
    /// Offset of the record's opcode byte in the file.
    pub offset: u64,
    /// Bytes of the record, framing included (`offset .. offset + bytes` was skipped).
    pub bytes: u64,
    /// `chunk`, `metadata`, ...
    pub record: String,
    /// What is wrong with it (CRC mismatch, decompression failure, unparsable header).
    pub reason: String,
    /// Messages it held, from the message index records after it; `None` if unknown.
    pub messages: Option<u64>,
    /// Log-time range of its messages, ns of simulation time; `None` if unknown.
    pub time_range_ns: Option<(u64, u64)>,
    /// Where `time_range_ns` comes from: `message_index` (exact) or `chunk_header` (as the
    /// header claims; the header itself may be damaged); empty if unknown.
    pub time_from: String,
}

const MAGIC_LEN: u64 = 8;
const FRAME_LEN: u64 = 9;

/// Scans the data section of `path`, calling `visit` for every usable record in file order.
///
/// # Errors
/// [`RecordError::Io`] if the file cannot be opened or read; [`RecordError::NotMcap`] if it
/// does not start with the MCAP magic.
pub(crate) fn scan(
    path: &Path,
    visit: impl FnMut(Item) -> Result<(), RecordError>,
) -> Result<ScanEnd, RecordError> {
    scan_with(path, None, visit)
}

/// [`scan`], first handing `visit` the schemas and channels of `known` (the file's own
/// summary section, when it has a readable one), so that chunks whose channels were
/// defined in a dropped chunk stay readable.
///
/// # Errors
/// As [`scan`].
pub(crate) fn scan_with(
    path: &Path,
    known: Option<&mcap::Summary>,
    mut visit: impl FnMut(Item) -> Result<(), RecordError>,
) -> Result<ScanEnd, RecordError> {
    let file = File::open(path).map_err(|e| RecordError::io(path, e))?;
    let file_len = file.metadata().map_err(|e| RecordError::io(path, e))?.len();
    let mut reader = BufReader::with_capacity(1 << 16, file);

    let mut magic = [0u8; MAGIC_LEN as usize];
    let got = read_full(&mut reader, &mut magic).map_err(|e| RecordError::io(path, e))?;
    if got < magic.len() || magic != mcap::MAGIC {
        return Err(RecordError::NotMcap {
            path: path.to_path_buf(),
            reason: "it does not start with the MCAP magic bytes".to_string(),
        });
    }

    let mut offset = MAGIC_LEN;
    let mut schemas: BTreeSet<u16> = BTreeSet::new();
    let mut channels: BTreeSet<u16> = BTreeSet::new();
    if let Some(summary) = known {
        let mut ids: Vec<u16> = summary.schemas.keys().copied().collect();
        ids.sort_unstable();
        for id in ids {
            let sc = &summary.schemas[&id];
            schemas.insert(id);
            visit(Item::Schema { id, name: sc.name.clone(), encoding: sc.encoding.clone(), data: sc.data.to_vec() })?;
        }
        let mut ids: Vec<u16> = summary.channels.keys().copied().collect();
        ids.sort_unstable();
        for id in ids {
            let c = &summary.channels[&id];
            channels.insert(id);
            visit(Item::Channel(records::Channel {
                id,
                schema_id: c.schema.as_ref().map_or(0, |sc| sc.id),
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                metadata: c.metadata.clone(),
            }))?;
        }
    }
    let mut dropped: Vec<Dropped> = Vec::new();
    // The dropped chunk that message index records now follow.
    let mut indexing: Option<usize> = None;
    let end = |offset: u64, stop: StopReason, dropped: Vec<Dropped>| {
        Ok(ScanEnd { readable_until: offset, stop, file_len, dropped })
    };

    loop {
        let mut frame = [0u8; FRAME_LEN as usize];
        let got = read_full(&mut reader, &mut frame).map_err(|e| RecordError::io(path, e))?;
        if got == 0 {
            return end(offset, StopReason::EndOfFile, dropped);
        }
        if got < frame.len() {
            return end(
                offset,
                StopReason::Truncated(format!(
                    "the file ends {got} bytes into the record frame at offset {offset}"
                )),
                dropped,
            );
        }
        let opcode = frame[0];
        let len = u64::from_le_bytes(frame[1..].try_into().expect("8 bytes"));
        let remaining = file_len.saturating_sub(offset + FRAME_LEN);
        if len > remaining {
            // A writer streaming a record (the `mcap` crate's open chunk) puts u64::MAX in its
            // length until it finishes it: a placeholder, not a size.
            let claim = if len == u64::MAX { "has no length yet (its writer had not finished it)".to_owned() } else { format!("claims {len} bytes") };
            return end(
                offset,
                StopReason::Truncated(format!(
                    "the {} record at offset {offset} {claim} but only {remaining} bytes \
                     remain (cut off while it was being written)",
                    op_name(opcode)
                )),
                dropped,
            );
        }
        if opcode == mcap::records::op::DATA_END {
            return end(offset, StopReason::DataEnd, dropped);
        }
        let mut body = vec![0u8; len as usize];
        let got = read_full(&mut reader, &mut body).map_err(|e| RecordError::io(path, e))?;
        if got < body.len() {
            // The file shrank while we read it.
            return end(
                offset,
                StopReason::Truncated(format!(
                    "the file ends inside the record at offset {offset}"
                )),
                dropped,
            );
        }
        let bytes = FRAME_LEN + len;
        let mut drop = |record: &str, reason: String, header_times: Option<(u64, u64)>| {
            dropped.push(Dropped {
                offset,
                bytes,
                record: record.to_string(),
                reason,
                messages: None,
                time_from: if header_times.is_some() { "chunk_header".into() } else { String::new() },
                time_range_ns: header_times,
            });
            dropped.len() - 1
        };
        let record = match mcap::parse_record(opcode, &body) {
            Ok(r) => r,
            Err(e) => {
                let name = op_name(opcode);
                let i = drop(&name, format!("the {name} record at offset {offset}: {e}"), None);
                indexing = (opcode == mcap::records::op::CHUNK).then_some(i);
                offset += bytes;
                continue;
            }
        };
        match record {
            Record::Chunk { header, .. } => {
                indexing = None;
                let compression = header.compression.clone();
                match chunk_items(&frame, &body, &mut schemas, &mut channels) {
                    Ok(items) => {
                        for item in items {
                            visit(item)?;
                        }
                        let header_times = (header.message_start_time, header.message_end_time);
                        visit(Item::ChunkEnd { offset, compression, header_times })?;
                    }
                    Err(e) => {
                        let times = (header.message_start_time, header.message_end_time);
                        let i = drop("chunk", format!("the chunk at offset {offset}: {e}"), Some(times));
                        indexing = Some(i);
                    }
                }
            }
            Record::MessageIndex(index) => {
                // After a dropped chunk: what it held.
                if let Some(d) = indexing.and_then(|i| dropped.get_mut(i)) {
                    if d.time_from != "message_index" {
                        d.messages = Some(0);
                        d.time_range_ns = None;
                        d.time_from = "message_index".into();
                    }
                    d.messages = Some(d.messages.unwrap_or(0) + index.records.len() as u64);
                    for e in &index.records {
                        d.time_range_ns = Some(match d.time_range_ns {
                            None => (e.log_time, e.log_time),
                            Some((a, b)) => (a.min(e.log_time), b.max(e.log_time)),
                        });
                    }
                }
            }
            other => {
                indexing = None;
                let mut items = Vec::new();
                if let Err(e) = push_item(other, &mut items, &mut schemas, &mut channels) {
                    let name = op_name(opcode);
                    drop(&name, format!("the {name} record at offset {offset}: {e}"), None);
                } else {
                    for item in items {
                        visit(item)?;
                    }
                }
            }
        }
        offset += FRAME_LEN + len;
    }
}

/// Largest uncompressed chunk or record accepted, bytes (1 GiB). A corrupt size field beyond
/// it is reported as corruption instead of being allocated.
const RECORD_LENGTH_LIMIT: usize = 1 << 30;

/// All records of one chunk record (`frame` = opcode and length, `body`), decompressed and
/// CRC-checked before any is returned, or the first error.
///
/// The chunk goes through `mcap`'s sans-io `LinearReader` with `prevalidate_chunk_crcs` and a
/// record length limit, so garbage from a damaged chunk can neither yield records nor make
/// the reader allocate a corrupt length.
fn chunk_items(
    frame: &[u8],
    body: &[u8],
    schemas: &mut BTreeSet<u16>,
    channels: &mut BTreeSet<u16>,
) -> Result<Vec<Item>, String> {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    // Ids are committed only if the whole chunk is good.
    let mut chunk_schemas = schemas.clone();
    let mut chunk_channels = channels.clone();
    let mut items = Vec::new();
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_emit_chunks(false)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LENGTH_LIMIT),
    );
    let mut sources = [frame, body];
    let mut which = 0;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            LinearReadEvent::ReadRequest(need) => {
                while which < sources.len() && sources[which].is_empty() {
                    which += 1;
                }
                if which == sources.len() {
                    reader.notify_read(0);
                    continue;
                }
                let src = sources[which];
                let n = need.min(src.len());
                reader.insert(n).copy_from_slice(&src[..n]);
                reader.notify_read(n);
                sources[which] = &src[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                let record = mcap::parse_record(opcode, data).map_err(|e| e.to_string())?;
                push_item(record, &mut items, &mut chunk_schemas, &mut chunk_channels)?;
            }
        }
    }
    *schemas = chunk_schemas;
    *channels = chunk_channels;
    Ok(items)
}

/// Converts a record to an [`Item`] (skipping indexes, statistics and attachments), checking
/// that channels name known schemas and messages known channels.
fn push_item(
    record: Record<'_>,
    items: &mut Vec<Item>,
    schemas: &mut BTreeSet<u16>,
    channels: &mut BTreeSet<u16>,
) -> Result<(), String> {
    match record {
        Record::Schema { header, data } => {
            schemas.insert(header.id);
            items.push(Item::Schema {
                id: header.id,
                name: header.name,
                encoding: header.encoding,
                data: data.into_owned(),
            });
        }
        Record::Channel(c) => {
            if c.schema_id != 0 && !schemas.contains(&c.schema_id) {
                return Err(format!("channel `{}` names unknown schema {}", c.topic, c.schema_id));
            }
            channels.insert(c.id);
            items.push(Item::Channel(c));
        }
        Record::Message { header, data } => {
            if !channels.contains(&header.channel_id) {
                return Err(format!("a message names unknown channel {}", header.channel_id));
            }
            items.push(Item::Message { header, data: data.into_owned() });
        }
        Record::Metadata(m) => items.push(Item::Metadata(m)),
        Record::Chunk { .. } => return Err("a chunk inside a chunk".to_string()),
        // Indexes, attachments, statistics and unknown records carry no messages.
        _ => {}
    }
    Ok(())
}

/// The header record (profile, library) of the MCAP file at `path`, if its first record is a
/// complete header.
///
/// # Errors
/// [`RecordError::Io`] if the file cannot be read.
pub(crate) fn read_header(path: &Path) -> Result<Option<records::Header>, RecordError> {
    let mut reader = BufReader::new(File::open(path).map_err(|e| RecordError::io(path, e))?);
    let mut start = [0u8; (MAGIC_LEN + FRAME_LEN) as usize];
    let got = read_full(&mut reader, &mut start).map_err(|e| RecordError::io(path, e))?;
    if got < start.len() || start[..8] != *mcap::MAGIC || start[8] != records::op::HEADER {
        return Ok(None);
    }
    let len = u64::from_le_bytes(start[9..].try_into().expect("8 bytes"));
    if len > 1 << 20 {
        return Ok(None);
    }
    let mut body = vec![0u8; len as usize];
    if read_full(&mut reader, &mut body).map_err(|e| RecordError::io(path, e))? < body.len() {
        return Ok(None);
    }
    match mcap::parse_record(records::op::HEADER, &body) {
        Ok(Record::Header(h)) => Ok(Some(h)),
        _ => Ok(None),
    }
}

/// Reads until `buf` is full or the input ends; returns the bytes read.
fn read_full(reader: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match reader.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

fn op_name(opcode: u8) -> String {
    use mcap::records::op;
    match opcode {
        op::HEADER => "header".into(),
        op::FOOTER => "footer".into(),
        op::SCHEMA => "schema".into(),
        op::CHANNEL => "channel".into(),
        op::MESSAGE => "message".into(),
        op::CHUNK => "chunk".into(),
        op::MESSAGE_INDEX => "message index".into(),
        op::CHUNK_INDEX => "chunk index".into(),
        op::ATTACHMENT => "attachment".into(),
        op::METADATA => "metadata".into(),
        op::DATA_END => "data end".into(),
        other => format!("opcode {other:#04x}"),
    }
}
