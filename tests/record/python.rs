//! The independent Python check (`scripts/check_mcap.py`, Python's `mcap` + `jsonschema`) on
//! files our recorder writes: a good file passes with the right counts; a JSON message that
//! breaks its schema, and a cut-off file, fail. Runs `scripts/install_pytools.sh` first, which
//! installs `.pytools/` from PyPI if it is missing.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use coload::record::{RecordOptions, Recorder, recover};
use common::*;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `.pytools/bin/python`, after running `scripts/install_pytools.sh` once per test binary
/// (idempotent: it returns at once when the pinned tools are in place, and installs them
/// from PyPI when `.pytools/` is missing or holds other versions).
fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let out = Command::new("bash")
            .arg(root().join("scripts/install_pytools.sh"))
            .output()
            .expect("run scripts/install_pytools.sh");
        assert!(
            out.status.success(),
            "install_pytools.sh failed:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let py = root().join(".pytools/bin/python");
        assert!(py.exists(), "install_pytools.sh left no {}", py.display());
        py
    })
}

fn check(file: &Path, topics: &[&str]) -> Output {
    let mut cmd = Command::new(python());
    cmd.arg(root().join("scripts/check_mcap.py")).arg(file);
    for t in topics {
        cmd.args(["--expect-topic", t]);
    }
    cmd.output().expect("run check_mcap.py")
}

#[test]
fn python_reader_accepts_our_file_with_the_right_counts() {
    let dir = test_dir("python_good");
    let path = dir.join("run.mcap");
    let (stats, expected) =
        write_sample(&path, 300, RecordOptions { chunk_size: 8192, ..Default::default() });
    let out = check(&path, &["/tf", "/arms", "/scene"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "check_mcap failed: {stderr}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["has_summary"], true);
    assert_eq!(report["message_count"], expected.len() as u64);
    assert_eq!(report["time_range_ns"], serde_json::json!([0, 299 * 2_000_000]));
    assert_eq!(report["metadata"], serde_json::json!(["run", "checkpoint"]));
    assert_eq!(report["problems"], serde_json::json!([]));
    let want = counts(&expected);
    let channels = report["channels"].as_array().unwrap();
    assert_eq!(channels.len(), 3);
    for c in channels {
        let topic = c["topic"].as_str().unwrap();
        assert_eq!(c["messages"], want[topic], "{topic}");
        assert_eq!(c["messages"], stats.channel_message_counts[topic], "{topic}");
    }
    let arms = channels.iter().find(|c| c["topic"] == "/arms").unwrap();
    assert_eq!(arms["schema_encoding"], "jsonschema");
    assert_eq!(arms["message_encoding"], "json");

    // A recovered file passes too.
    let cut = dir.join("cut.mcap");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let out = check(&cut, &[]);
    assert!(!out.status.success(), "a cut-off file has no summary: must fail");
    let fixed = dir.join("cut.recovered.mcap");
    let rep = recover(&cut, &fixed).unwrap();
    let out = check(&fixed, &["/tf"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["message_count"], rep.messages_kept);
}

#[test]
fn python_reader_rejects_schema_violations_and_missing_topics() {
    let dir = test_dir("python_bad");
    let path = dir.join("bad.mcap");
    let mut rec = Recorder::create(&path, RecordOptions::default()).unwrap();
    let ch = rec.json_channel("/arms", "coload.ArmState", &arm_schema()).unwrap();
    rec.write_json(ch, 0, &serde_json::json!({"step": 0, "name": "a0", "power": [1.0, 2.0, 3.0]}))
        .unwrap();
    // `power` has two entries, the schema wants three.
    rec.write_json(ch, 1, &serde_json::json!({"step": 1, "name": "a0", "power": [1.0, 2.0]}))
        .unwrap();
    rec.finish().unwrap();
    let out = check(&path, &["/arms", "/nowhere"]);
    assert_eq!(out.status.code(), Some(1));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let problems: Vec<String> = report["problems"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap().to_string())
        .collect();
    assert_eq!(problems.len(), 2, "{problems:?}");
    assert!(problems[0].contains("/arms") && problems[0].contains("power"), "{problems:?}");
    assert!(problems[1].contains("/nowhere"), "{problems:?}");
}

/// A file as the recorder wrote it before: schemas and channels alone in the first chunk
/// (time range 0..0), a schema Foxglove refuses (`status` with an `enum` and no `type`).
fn write_old_style(path: &Path) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::Writer::with_options(file, mcap::WriteOptions::new().chunk_size(None)).unwrap();
    let schema = serde_json::json!({"type": "object", "properties": {"status": {"enum": ["optimal", "infeasible"]}}});
    let sid = w.add_schema("coload.Distribution", "jsonschema", &serde_json::to_vec(&schema).unwrap()).unwrap();
    let cid = w.add_channel(sid, "/distribution", "json", &Default::default()).unwrap();
    w.flush().unwrap();
    for k in 0..10u64 {
        let t = 1_000_000 * (k + 1);
        let header = mcap::records::MessageHeader { channel_id: cid, sequence: k as u32, log_time: t, publish_time: t };
        w.write_to_known_channel(&header, br#"{"status":"optimal"}"#).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn python_reader_flags_empty_chunks_and_schemas_foxglove_drops() {
    let dir = test_dir("python_old_style");
    let path = dir.join("old.mcap");
    write_old_style(&path);
    let out = check(&path, &["/distribution"]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let problems: Vec<&str> = report["problems"].as_array().unwrap().iter().map(|p| p.as_str().unwrap()).collect();
    assert!(problems.iter().any(|p| p.contains("Foxglove") && p.contains("status")), "{problems:?}");
    assert!(problems.iter().any(|p| p.starts_with("chunk 0: a chunk without messages")), "{problems:?}");
    assert!(problems.iter().any(|p| p.starts_with("chunk index at offset") && p.contains("without messages")), "{problems:?}");
    // The same messages through our recorder: one chunk, its time range 1..10 ms.
    let good = dir.join("new.mcap");
    let mut rec = Recorder::create(&good, RecordOptions::default()).unwrap();
    let schema = serde_json::json!({"type": "object", "properties": {"status": {"type": "string", "enum": ["optimal", "infeasible"]}}});
    let ch = rec.json_channel("/distribution", "coload.Distribution", &schema).unwrap();
    for k in 0..10u64 {
        rec.write_json(ch, 1_000_000 * (k + 1), &serde_json::json!({"status": "optimal"})).unwrap();
    }
    rec.finish().unwrap();
    let out = check(&good, &["/distribution"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
