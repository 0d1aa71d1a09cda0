//! `inspect` on a finished file (from its summary) and on a cut-off one (linear scan), with
//! the figures compared against what was written.

use crate::common;

use coload::record::{RecordOptions, StopReason, inspect, recover, recovered_name};
use common::*;

#[test]
fn finished_file_is_described_from_its_summary() {
    let dir = test_dir("inspect_finished");
    let path = dir.join("run.mcap");
    let (stats, expected) =
        write_sample(&path, 150, RecordOptions { chunk_size: 4096, ..Default::default() });
    let i = inspect(&path).unwrap();
    assert!(i.has_summary);
    assert!(i.unfinished.is_none());
    assert_eq!(i.bytes, stats.bytes);
    assert!(i.library.starts_with("coload "), "{}", i.library);
    assert_eq!(i.message_count, expected.len() as u64);
    assert_eq!(i.chunk_count, u64::from(stats.chunk_count));
    assert_eq!(i.compression, ["zstd"]);
    assert_eq!(i.metadata, ["run", "checkpoint"], "file order");
    let tr = i.time_range.unwrap();
    assert_eq!((tr.first_ns, tr.last_ns), (0, 149 * 2_000_000));
    let want = counts(&expected);
    assert_eq!(i.channels.len(), 3);
    for c in &i.channels {
        assert_eq!(c.message_count, want[&c.topic], "{}", c.topic);
        match c.topic.as_str() {
            "/tf" => assert_eq!(
                (c.schema_name.as_str(), c.schema_encoding.as_str(), c.message_encoding.as_str()),
                ("foxglove.FrameTransforms", "protobuf", "protobuf")
            ),
            "/arms" => assert_eq!(
                (c.schema_name.as_str(), c.schema_encoding.as_str(), c.message_encoding.as_str()),
                ("coload.ArmState", "jsonschema", "json")
            ),
            "/scene" => assert_eq!(c.schema_name, "foxglove.SceneUpdate"),
            other => panic!("unexpected topic {other}"),
        }
    }
    let text = i.to_string();
    assert!(text.contains("finished"), "{text}");
    assert!(text.contains("foxglove.FrameTransforms") && text.contains("/arms"), "{text}");
    let json = serde_json::to_value(&i).unwrap();
    assert_eq!(json["has_summary"], true);
    assert_eq!(json["message_count"], expected.len() as u64);
    assert_eq!(json["channels"][0]["topic"], "/tf");
}

#[test]
fn unfinished_file_is_scanned_and_says_how_to_recover() {
    let dir = test_dir("inspect_unfinished");
    let path = dir.join("run.mcap");
    write_sample(&path, 300, RecordOptions { chunk_size: 4096, ..Default::default() });
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut chunks = summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    // Cut in the middle of the 6th chunk, as a kill would leave it.
    let c = &chunks[5];
    let cut = c.chunk_start_offset + c.chunk_length / 2;
    let killed = dir.join("killed.mcap");
    std::fs::write(&killed, &bytes[..cut as usize]).unwrap();

    let i = inspect(&killed).unwrap();
    assert!(!i.has_summary);
    let u = i.unfinished.as_ref().unwrap();
    assert_eq!(u.readable_until, c.chunk_start_offset);
    assert!(matches!(u.stop, StopReason::Truncated(_)), "{:?}", u.stop);
    assert_eq!(
        u.advice,
        format!(
            "not finished; run `coload recover {} {}`",
            killed.display(),
            recovered_name(&killed).display()
        )
    );
    assert_eq!(i.chunk_count, 5);
    assert_eq!(i.compression, ["zstd"]);
    assert_eq!(i.metadata, ["run"]);
    assert_eq!(i.bytes, cut);

    // Figures equal those of the recovered file (and of the original's first 5 chunks).
    let recovered = dir.join("killed.recovered.mcap");
    let report = recover(&killed, &recovered).unwrap();
    assert_eq!(i.message_count, report.messages_kept);
    let kept = read_messages(&std::fs::read(&recovered).unwrap());
    let want = counts(&kept);
    for ch in &i.channels {
        assert_eq!(ch.message_count, want.get(&ch.topic).copied().unwrap_or(0), "{}", ch.topic);
    }
    let tr = i.time_range.unwrap();
    assert_eq!((tr.first_ns, tr.last_ns), (kept[0].log_time, kept.last().unwrap().log_time));
    assert!(kept.len() < 300 && !kept.is_empty());
    let r = inspect(&recovered).unwrap();
    assert!(r.has_summary && r.unfinished.is_none());
    assert_eq!(r.message_count, i.message_count);

    let text = i.to_string();
    assert!(text.contains("NOT FINISHED") && text.contains("coload recover"), "{text}");
    let json = serde_json::to_value(&i).unwrap();
    assert_eq!(json["has_summary"], false);
    assert_eq!(json["unfinished"]["stop"]["kind"], "truncated");

    // Cut right after the header: no channels, nothing to count, still an Inspection.
    let header_only = dir.join("header_only.mcap");
    std::fs::write(&header_only, &bytes[..40]).unwrap();
    let h = inspect(&header_only).unwrap();
    assert_eq!((h.message_count, h.chunk_count), (0, 0));
    assert!(h.time_range.is_none() && h.unfinished.is_some());

    // Not MCAP.
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not an mcap").unwrap();
    assert!(inspect(&junk).unwrap_err().to_string().contains("MCAP"));
}

#[test]
fn verify_reads_every_chunk_and_lists_what_is_wrong() {
    use coload::record::verify;
    let dir = test_dir("inspect_verify");
    let path = dir.join("run.mcap");
    write_sample(&path, 400, RecordOptions { chunk_size: 6 * 1024, ..Default::default() });
    let good = verify(&path).unwrap();
    assert!(good.ok(), "{:?}", good.problems);
    assert_eq!(good.messages_read.values().sum::<u64>(), 400 + 400 + 40);
    assert!(good.chunks_ok >= 10);
    // A flipped byte inside the third chunk's compressed data.
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut chunks = summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    let c = &chunks[2];
    let mut bad = bytes.clone();
    bad[(c.chunk_start_offset + c.chunk_length - c.compressed_size / 2) as usize] ^= 0xff;
    let broken = dir.join("broken.mcap");
    std::fs::write(&broken, &bad).unwrap();
    let v = verify(&broken).unwrap();
    assert!(!v.ok());
    assert_eq!(v.bad_chunks.len(), 1);
    assert_eq!(v.bad_chunks[0].offset, c.chunk_start_offset);
    assert_eq!(v.chunks_ok, good.chunks_ok - 1);
    // The summary (trusted by plain inspect) still counts them: verify says they differ.
    assert!(v.problems.iter().any(|p| p.starts_with("corrupt chunk at bytes")), "{:?}", v.problems);
    assert!(v.problems.iter().any(|p| p.contains("the statistics count")), "{:?}", v.problems);
    let text = v.to_string();
    assert!(text.contains("1 corrupt") && text.contains("PROBLEM"), "{text}");
    // A cut-off file: not finished.
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let v = verify(&cut).unwrap();
    assert!(v.problems.iter().any(|p| p.contains("not finished")), "{:?}", v.problems);
}
