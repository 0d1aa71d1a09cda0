//! `recover`: a finished multi-chunk file is cut at many offsets (inside chunks, right after
//! the header, at record boundaries, just before the summary); each cut is recovered and the
//! output must be a finished, indexed file holding exactly the messages of the complete
//! chunks, which are read from the ORIGINAL file's chunk index for comparison.

use crate::common;

use std::collections::HashMap;

use coload::record::{RecordOptions, StopReason, inspect, recover};
use common::*;

/// Start offsets of the top-level records of a finished file (after the magic), read by
/// walking the opcode + length framing, up to and including the data-end record.
fn record_starts(bytes: &[u8]) -> Vec<(u64, u8)> {
    let mut out = Vec::new();
    let mut off = 8usize;
    loop {
        let op = bytes[off];
        let len = u64::from_le_bytes(bytes[off + 1..off + 9].try_into().unwrap()) as usize;
        out.push((off as u64, op));
        if op == mcap::records::op::DATA_END {
            return out;
        }
        off += 9 + len;
    }
}

struct Original {
    bytes: Vec<u8>,
    summary: mcap::Summary,
    starts: Vec<(u64, u8)>,
}

impl Original {
    /// Messages of the chunks that lie wholly before `cut`, from the original's index.
    fn messages_before(&self, cut: u64) -> Vec<Expected> {
        let mut chunks: Vec<_> = self.summary.chunk_indexes.iter().collect();
        chunks.sort_by_key(|c| c.chunk_start_offset);
        let mut out = Vec::new();
        for c in chunks.into_iter().filter(|c| c.chunk_start_offset + c.chunk_length <= cut) {
            for m in self.summary.stream_chunk(&self.bytes, c).unwrap() {
                let m = m.unwrap();
                out.push(Expected {
                    topic: m.channel.topic.clone(),
                    log_time: m.log_time,
                    data: m.data.into_owned(),
                });
            }
        }
        out
    }

    fn chunks_before(&self, cut: u64) -> u64 {
        self.summary
            .chunk_indexes
            .iter()
            .filter(|c| c.chunk_start_offset + c.chunk_length <= cut)
            .count() as u64
    }

    fn metadata_before(&self, cut: u64) -> Vec<String> {
        let mut m: Vec<_> =
            self.summary.metadata_indexes.iter().filter(|m| m.offset + m.length <= cut).collect();
        m.sort_by_key(|m| m.offset);
        m.into_iter().map(|m| m.name.clone()).collect()
    }

    /// The start of the last record boundary at or before `cut` (capped at data end).
    fn readable_until(&self, cut: u64) -> u64 {
        self.starts.iter().map(|s| s.0).filter(|&s| s <= cut).max().unwrap_or(8)
    }

    fn data_end(&self) -> u64 {
        self.starts.last().unwrap().0
    }
}

fn original(dir: &std::path::Path) -> Original {
    let path = dir.join("run.mcap");
    let (stats, _) =
        write_sample(&path, 400, RecordOptions { chunk_size: 6 * 1024, ..Default::default() });
    assert!(stats.chunk_count >= 10, "a multi-chunk file: {}", stats.chunk_count);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let starts = record_starts(&bytes);
    Original { bytes, summary, starts }
}

/// Cuts to try: after the header, inside and at the edges of every chunk, inside message
/// indexes, at the metadata records, just before and after the data-end record.
fn cuts(o: &Original) -> Vec<u64> {
    let mut cuts = vec![8, 9, 12];
    let header_end = o.starts[1].0;
    cuts.extend([header_end - 1, header_end, header_end + 1]);
    for c in &o.summary.chunk_indexes {
        let (s, l) = (c.chunk_start_offset, c.chunk_length);
        cuts.extend([s, s + 5, s + 40, s + l / 2, s + l - 1, s + l, s + l + 3]);
    }
    for m in &o.summary.metadata_indexes {
        cuts.extend([m.offset + 1, m.offset + m.length - 1, m.offset + m.length]);
    }
    let de = o.data_end();
    // The data-end record is 13 bytes (frame + CRC); the summary follows it.
    cuts.extend([de - 1, de, de + 1, de + 5, de + 12, de + 13, de + 20]);
    cuts.sort();
    cuts.dedup();
    cuts
}

#[test]
fn recovers_exactly_the_complete_chunks_at_every_cut() {
    let dir = test_dir("recover_cuts");
    let o = original(&dir);
    let cut_path = dir.join("cut.mcap");
    let out_path = dir.join("cut.recovered.mcap");
    let all = cuts(&o);
    assert!(all.len() > 60, "{} cuts", all.len());
    let mut saw = HashMap::new();
    for &cut in &all {
        std::fs::write(&cut_path, &o.bytes[..cut as usize]).unwrap();
        let report = recover(&cut_path, &out_path).unwrap_or_else(|e| panic!("cut {cut}: {e}"));

        // The output is finished and indexed, and holds exactly the complete chunks' messages.
        let out = std::fs::read(&out_path).unwrap();
        let summary =
            mcap::Summary::read(&out).unwrap().unwrap_or_else(|| panic!("cut {cut}: no summary"));
        let want = o.messages_before(cut);
        let got = read_messages(&out);
        assert_eq!(got.len(), want.len(), "cut {cut}");
        assert_eq!(got, want, "cut {cut}");
        let stats = summary.stats.clone().unwrap();
        assert_eq!(stats.message_count, want.len() as u64, "cut {cut}");
        // Indexed reads agree with the linear read.
        let mut indexed = 0;
        for c in &summary.chunk_indexes {
            indexed += summary.stream_chunk(&out, c).unwrap().count();
        }
        assert_eq!(indexed, want.len(), "cut {cut}");

        // The report's figures.
        assert_eq!(report.input_bytes, cut);
        assert_eq!(report.messages_kept, want.len() as u64, "cut {cut}");
        assert_eq!(report.chunks_kept, o.chunks_before(cut), "cut {cut}");
        let want_counts = counts(&want);
        for (topic, n) in &report.channel_message_counts {
            assert_eq!(*n, want_counts.get(topic).copied().unwrap_or(0), "cut {cut} {topic}");
        }
        assert_eq!(report.last_log_time_ns, want.last().map(|m| m.log_time), "cut {cut}");
        assert_eq!(report.first_log_time_ns, want.first().map(|m| m.log_time), "cut {cut}");
        assert_eq!(report.metadata_kept, o.metadata_before(cut), "cut {cut}");
        let mut out_meta: Vec<_> =
            summary.metadata_indexes.iter().map(|m| m.name.clone()).collect();
        out_meta.sort();
        let mut want_meta = o.metadata_before(cut);
        want_meta.sort();
        assert_eq!(out_meta, want_meta, "cut {cut}");
        assert_eq!(report.output_bytes, out.len() as u64);

        let de = o.data_end();
        if cut >= de + 13 {
            assert_eq!(report.stop, StopReason::DataEnd, "cut {cut}");
            assert_eq!(report.readable_until, de);
        } else {
            assert_eq!(
                report.readable_until,
                o.readable_until(cut),
                "cut {cut}: {:?}",
                report.stop
            );
            let at_boundary = o.starts.iter().any(|s| s.0 == cut);
            match &report.stop {
                StopReason::EndOfFile => assert!(at_boundary, "cut {cut}"),
                StopReason::Truncated(_) => assert!(!at_boundary, "cut {cut}"),
                other => panic!("cut {cut}: unexpected stop {other:?}"),
            }
        }
        *saw.entry(std::mem::discriminant(&report.stop)).or_insert(0) += 1;
        // Channels survive whenever their definition was in a complete chunk.
        if !want.is_empty() {
            assert!(summary.channels.values().any(|c| c.topic == "/tf"));
        }
    }
    assert_eq!(saw.len(), 3, "cuts hit truncated records, record boundaries and the data end");

    // The text report names the offset and the kept count.
    std::fs::write(&cut_path, &o.bytes[..o.data_end() as usize / 2]).unwrap();
    let report = recover(&cut_path, &out_path).unwrap();
    let text = report.to_string();
    assert!(text.contains(&format!("readable up to byte {}", report.readable_until)), "{text}");
    assert!(text.contains(&format!("kept {} messages", report.messages_kept)), "{text}");
}

impl Original {
    /// Messages of every chunk but the one at `skip`, from the original's index.
    fn messages_without(&self, skip: u64) -> (Vec<Expected>, Vec<u64>) {
        let mut chunks: Vec<_> = self.summary.chunk_indexes.iter().collect();
        chunks.sort_by_key(|c| c.chunk_start_offset);
        let (mut kept, mut dropped) = (Vec::new(), Vec::new());
        for c in chunks {
            for m in self.summary.stream_chunk(&self.bytes, c).unwrap() {
                let m = m.unwrap();
                if c.chunk_start_offset == skip {
                    dropped.push(m.log_time);
                } else {
                    kept.push(Expected { topic: m.channel.topic.clone(), log_time: m.log_time, data: m.data.into_owned() });
                }
            }
        }
        (kept, dropped)
    }
}

/// Corrupts `bytes` in the original at `at` (8 bytes, as the trial), recovers, and
/// checks that exactly the chunk at `chunk` was dropped, reported with its byte range,
/// message count and time range, and that every other chunk's messages survive.
fn corrupt_and_recover(dir: &std::path::Path, o: &Original, tag: &str, chunk: &mcap::records::ChunkIndex, at: u64) -> coload::record::RecoveryReport {
    let mut bytes = o.bytes.clone();
    for b in &mut bytes[at as usize..at as usize + 8] {
        *b ^= 0xa5;
    }
    let input = dir.join(format!("{tag}.mcap"));
    let output = dir.join(format!("{tag}.recovered.mcap"));
    std::fs::write(&input, &bytes).unwrap();
    let report = recover(&input, &output).unwrap();
    assert_eq!(report.stop, StopReason::DataEnd, "{tag}: the read goes on to the end");
    assert_eq!(report.dropped.len(), 1, "{tag}: {:?}", report.dropped);
    let d = &report.dropped[0];
    assert_eq!((d.offset, d.bytes, d.record.as_str()), (chunk.chunk_start_offset, chunk.chunk_length, "chunk"), "{tag}");
    let (want, lost) = o.messages_without(chunk.chunk_start_offset);
    assert_eq!(d.messages, Some(lost.len() as u64), "{tag}: from the message indexes");
    assert_eq!(d.time_range_ns, Some((chunk.message_start_time, chunk.message_end_time)), "{tag}");
    assert_eq!(d.time_from, "message_index");
    assert_eq!(report.messages_dropped, lost.len() as u64);
    assert_eq!(read_messages(&std::fs::read(&output).unwrap()), want, "{tag}: every other chunk's messages");
    let text = report.to_string();
    assert!(text.contains("DROPPED 1 corrupt") && text.contains(&format!("bytes {}..", chunk.chunk_start_offset)), "{text}");
    report
}

#[test]
fn a_corrupt_chunk_is_skipped_and_the_rest_kept() {
    let dir = test_dir("recover_corrupt");
    let o = original(&dir);
    let mut chunks: Vec<_> = o.summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    // Inside the compressed data of an early chunk: CRC or decompression fails.
    let c = &chunks[2];
    let r = corrupt_and_recover(&dir, &o, "data", c, c.chunk_start_offset + c.chunk_length - c.compressed_size / 2);
    assert!(r.dropped[0].reason.contains("chunk at offset"), "{}", r.dropped[0].reason);
    // Its header: the compression name's length (after the opcode, length, two times, the
    // uncompressed size and CRC: 9 + 8 + 8 + 8 + 4 bytes in).
    corrupt_and_recover(&dir, &o, "header", c, c.chunk_start_offset + 37);
    // The header's times and sizes.
    corrupt_and_recover(&dir, &o, "sizes", c, c.chunk_start_offset + 9 + 16);
    // The first chunk, which holds the schemas and channels: the input's summary still
    // defines them, so every later chunk survives.
    corrupt_and_recover(&dir, &o, "first", &chunks[0], chunks[0].chunk_start_offset + chunks[0].chunk_length - 16);
}

#[test]
fn an_output_that_is_the_input_is_refused_and_the_input_untouched() {
    let dir = test_dir("recover_same");
    let o = original(&dir);
    let input = dir.join("run.mcap");
    let hard = dir.join("hard.mcap");
    let soft = dir.join("soft.mcap");
    std::fs::hard_link(&input, &hard).unwrap();
    std::os::unix::fs::symlink(&input, &soft).unwrap();
    let dotted = dir.join(".").join("run.mcap");
    for out in [&hard, &soft, &input, &dotted] {
        let err = recover(&input, out).unwrap_err();
        assert!(matches!(err, coload::record::RecordError::SameFile { .. }), "{}: {err:?}", out.display());
        let text = err.to_string();
        assert!(text.contains(&*out.to_string_lossy()) && text.contains(&*input.to_string_lossy()), "{text}");
        assert!(text.contains("same file"), "{text}");
        assert_eq!(std::fs::read(&input).unwrap(), o.bytes, "{}: the input is never modified", out.display());
    }
    // A symlinked input and a hard link as output: the same inode.
    let err = recover(&soft, &hard).unwrap_err();
    assert!(matches!(err, coload::record::RecordError::SameFile { .. }), "{err:?}");
    // Another file is replaced whole, by rename: a hard link to it keeps the old content.
    let other = dir.join("other.mcap");
    std::fs::write(&other, b"old").unwrap();
    let other_link = dir.join("other_link.mcap");
    std::fs::hard_link(&other, &other_link).unwrap();
    recover(&input, &other).unwrap();
    assert_eq!(std::fs::read(&other_link).unwrap(), b"old");
    assert_eq!(read_messages(&std::fs::read(&other).unwrap()), read_messages(&o.bytes));
    // No temporary file is left behind.
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.contains("recover-")).collect();
    assert!(left.is_empty(), "{left:?}");
    // A failed recovery leaves the output alone and no temporary file.
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, vec![0u8; 100]).unwrap();
    assert!(recover(&junk, &other).is_err());
    assert_eq!(read_messages(&std::fs::read(&other).unwrap()), read_messages(&o.bytes));
}

#[test]
fn recovering_a_finished_file_copies_it_and_bad_input_is_refused() {
    let dir = test_dir("recover_finished");
    let o = original(&dir);
    let input = dir.join("run.mcap");
    let output = dir.join("copy.mcap");
    let report = recover(&input, &output).unwrap();
    assert_eq!(report.stop, StopReason::DataEnd);
    assert_eq!(read_messages(&std::fs::read(&output).unwrap()), read_messages(&o.bytes));
    let i = inspect(&output).unwrap();
    assert!(i.has_summary);

    // Not an MCAP file; the output is the input; a missing input.
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"hello, world").unwrap();
    let err = recover(&junk, dir.join("x.mcap")).unwrap_err();
    assert!(err.to_string().contains("MCAP magic"), "{err}");
    assert!(recover(&input, &input).is_err());
    assert_eq!(std::fs::read(&input).unwrap(), o.bytes, "the input is never modified");
    let err = recover(dir.join("missing.mcap"), dir.join("y.mcap")).unwrap_err();
    assert!(err.to_string().contains("missing.mcap"), "{err}");
    // An output that is a folder is named as one, with a file path to give instead (the
    // rename onto it used to fail with "Not a directory"), and nothing is left behind.
    let folder = dir.join("out_folder");
    std::fs::create_dir_all(&folder).unwrap();
    let err = recover(&input, &folder).unwrap_err();
    assert!(err.to_string().contains("is a folder: give the path of the file to write, e.g. "), "{err}");
    assert!(err.to_string().contains("run.recovered.mcap"), "{err}");
    assert_eq!(std::fs::read_dir(&folder).unwrap().count(), 0);
}

#[test]
fn a_killed_recorder_loses_only_the_open_chunk() {
    let dir = test_dir("recover_killed");
    let options = RecordOptions { chunk_size: 4096, ..Default::default() };
    let write = |path: &std::path::Path, finish: bool| {
        let mut rec = coload::record::Recorder::create(path, options.clone()).unwrap();
        let ch = rec.json_channel("/x", "X", &serde_json::json!({"type": "object"})).unwrap();
        for i in 0..500u64 {
            rec.write_json(ch, i * 1000, &serde_json::json!({"i": i, "v": (i as f64).sin()}))
                .unwrap();
        }
        if finish {
            rec.finish().unwrap();
        } else {
            // As SIGKILL would: no finish, no drop, the user-space buffer is lost.
            std::mem::forget(rec);
        }
    };
    let twin = dir.join("twin.mcap");
    let killed = dir.join("killed.mcap");
    write(&twin, true);
    write(&killed, false);
    let twin_bytes = std::fs::read(&twin).unwrap();
    let summary = mcap::Summary::read(&twin_bytes).unwrap().unwrap();
    let killed_len = std::fs::metadata(&killed).unwrap().len();
    let o = Original { starts: record_starts(&twin_bytes), bytes: twin_bytes, summary };
    let want = o.messages_before(killed_len);
    assert!(!want.is_empty() && want.len() < 500, "kept {} of 500", want.len());
    // Everything before the open chunk survives: at most one chunk (about 4 KiB of
    // records, ~60 messages here) is lost.
    assert!(want.len() > 500 - 100, "kept {} of 500", want.len());

    let out = dir.join("killed.recovered.mcap");
    let report = recover(&killed, &out).unwrap();
    assert_eq!(read_messages(&std::fs::read(&out).unwrap()), want);
    assert_eq!(report.messages_kept, want.len() as u64);
    assert_eq!(report.last_log_time_ns, want.last().map(|m| m.log_time));
    assert!(
        matches!(report.stop, StopReason::Truncated(_) | StopReason::EndOfFile),
        "{:?}",
        report.stop
    );

    // A chunk cut off while its writer streamed it carries the placeholder length u64::MAX:
    // said as such, not as a claim of 18446744073709551615 bytes.
    let (at, _) = *record_starts(&o.bytes).iter().rev().find(|(_, op)| *op == mcap::records::op::CHUNK).expect("a chunk");
    let at = at as usize;
    let mut cut = o.bytes[..at + 9 + 100].to_vec();
    cut[at + 1..at + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let streaming = dir.join("streaming.mcap");
    std::fs::write(&streaming, &cut).unwrap();
    let report = recover(&streaming, dir.join("streaming.recovered.mcap")).unwrap();
    let StopReason::Truncated(why) = &report.stop else { panic!("{:?}", report.stop) };
    assert!(why.contains("Chunk record at offset") || why.contains("chunk record at offset") || why.contains("record at offset"), "{why}");
    assert!(why.contains("has no length yet (its writer had not finished it) but only 100 bytes remain"), "{why}");
    assert!(!why.contains("18446744073709551615"), "{why}");
}
