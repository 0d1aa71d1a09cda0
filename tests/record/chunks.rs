//! Chunks as the recorder writes them, read back with the `mcap` crate: every chunk holds
//! messages, and every chunk's (and chunk index's) time range is the smallest and largest
//! log time of its messages. (Python's reader checks the same in `scripts/check_mcap.py`,
//! see `python::`.)

use crate::common;

use coload::record::{RecordOptions, Recorder};
use common::*;

/// One chunk index: its start and end time, the min and max log time of the chunk's
/// messages, and their count.
type ChunkRange = (u64, u64, Option<(u64, u64)>, usize);

/// Per chunk index, in file order.
fn chunk_ranges(bytes: &[u8]) -> Vec<ChunkRange> {
    let summary = mcap::Summary::read(bytes).unwrap().expect("summary");
    let mut idx = summary.chunk_indexes.clone();
    idx.sort_by_key(|c| c.chunk_start_offset);
    idx.iter()
        .map(|c| {
            let times: Vec<u64> = summary.stream_chunk(bytes, c).unwrap().map(|m| m.unwrap().log_time).collect();
            let range = times.iter().min().zip(times.iter().max()).map(|(a, b)| (*a, *b));
            (c.message_start_time, c.message_end_time, range, times.len())
        })
        .collect()
}

#[test]
fn every_chunk_holds_messages_and_its_index_time_range_is_theirs() {
    let dir = test_dir("chunks_times");
    let path = dir.join("run.mcap");
    // The sample starts at t = 0; a file whose messages start later shows a 0..0 range.
    let mut rec = Recorder::create(&path, RecordOptions { chunk_size: 4096, ..Default::default() }).unwrap();
    let a = rec.json_channel("/a", "A", &arm_schema()).unwrap();
    let mut meta = std::collections::BTreeMap::new();
    meta.insert("k".to_string(), "v".to_string());
    rec.metadata("run", meta).unwrap();
    for step in 0..400u64 {
        let t = 1_000_000_000 + step * 2_000_000;
        if step == 200 {
            // A channel added mid-run goes into the chunk of the next message.
            let b = rec.json_channel("/b", "A", &arm_schema()).unwrap();
            rec.write_json(b, t, &ArmState { step, name: "b".into(), power: [0.0; 3] }).unwrap();
        }
        rec.write_json(a, t, &ArmState { step, name: "a0".into(), power: [1.0, 2.0, 3.0] }).unwrap();
    }
    let stats = rec.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let ranges = chunk_ranges(&bytes);
    assert!(ranges.len() > 5, "{ranges:?}");
    assert_eq!(ranges.len() as u32, stats.chunk_count);
    for (k, (start, end, got, n)) in ranges.iter().enumerate() {
        assert!(*n > 0, "chunk {k} holds no messages: {ranges:?}");
        assert_eq!(Some((*start, *end)), *got, "chunk {k}");
    }
    assert_eq!(ranges[0].0, 1_000_000_000, "the first chunk starts at the first message");
    // Both channels read back with their schemas (ids as before: 1, 2; one shared schema).
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.channels.len(), 2);
    assert_eq!(summary.schemas.len(), 1);
    assert_eq!(read_messages(&bytes).len(), 401);
}

#[test]
fn a_recorder_without_messages_still_lists_its_channels() {
    let dir = test_dir("chunks_empty");
    let path = dir.join("empty.mcap");
    let mut rec = Recorder::create(&path, RecordOptions::default()).unwrap();
    rec.json_channel("/a", "A", &arm_schema()).unwrap();
    rec.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.channels.values().map(|c| c.topic.as_str()).collect::<Vec<_>>(), ["/a"]);
    assert_eq!(summary.stats.unwrap().message_count, 0);
}
