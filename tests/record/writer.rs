//! `Recorder`: what it writes is read back with the `mcap` crate (MessageStream, Summary) and
//! decoded with foxglove's protobuf types; its errors (time order, NaN, I/O) are `Err`s.

use crate::common;

use std::collections::BTreeMap;

use coload::record::foxglove as fx;
use coload::record::{Compression, RecordError, RecordOptions, Recorder};
use common::*;
use foxglove::Decode;
use foxglove::schemas::{FrameTransforms, SceneUpdate};

#[test]
fn round_trip_schemas_counts_order_and_content() {
    let dir = test_dir("writer_round_trip");
    let path = dir.join("run.mcap");
    let (stats, expected) = write_sample(&path, 200, RecordOptions::default());

    // Stats from the recorder.
    assert_eq!(stats.message_count, 200 + 200 + 20);
    assert_eq!(stats.channel_message_counts["/tf"], 200);
    assert_eq!(stats.channel_message_counts["/arms"], 200);
    assert_eq!(stats.channel_message_counts["/scene"], 20);
    assert_eq!(stats.time_range_ns, Some((0, 199 * 2_000_000)));
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(stats.bytes, bytes.len() as u64);

    // Summary: schemas, encodings, statistics, metadata index.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a finished file has a summary");
    let by_topic: BTreeMap<_, _> =
        summary.channels.values().map(|c| (c.topic.clone(), c.clone())).collect();
    assert_eq!(by_topic.len(), 3);
    let tf = &by_topic["/tf"];
    let tf_schema = tf.schema.as_ref().unwrap();
    assert_eq!(tf_schema.name, "foxglove.FrameTransforms");
    assert_eq!(tf_schema.encoding, "protobuf");
    assert_eq!(tf.message_encoding, "protobuf");
    assert!(!tf_schema.data.is_empty(), "the protobuf descriptor is embedded");
    let arms = &by_topic["/arms"];
    let arms_schema = arms.schema.as_ref().unwrap();
    assert_eq!(arms_schema.name, "coload.ArmState");
    assert_eq!(arms_schema.encoding, "jsonschema");
    assert_eq!(arms.message_encoding, "json");
    let schema_doc: serde_json::Value = serde_json::from_slice(&arms_schema.data).unwrap();
    assert_eq!(schema_doc, arm_schema());
    assert_eq!(by_topic["/scene"].schema.as_ref().unwrap().name, "foxglove.SceneUpdate");

    let st = summary.stats.as_ref().unwrap();
    assert_eq!(st.message_count, 420);
    assert_eq!(st.channel_message_counts[&tf.id], 200);
    assert_eq!(st.channel_message_counts[&arms.id], 200);
    assert_eq!((st.message_start_time, st.message_end_time), (0, 398_000_000));
    assert_eq!(st.chunk_count, stats.chunk_count);
    let mut names: Vec<_> = summary.metadata_indexes.iter().map(|m| m.name.clone()).collect();
    names.sort();
    assert_eq!(names, ["checkpoint", "run"]);
    let run = summary.metadata_indexes.iter().find(|m| m.name == "run").unwrap();
    let run = mcap::read::metadata(&bytes, run).unwrap();
    assert_eq!(run.metadata["scene"], "tri");
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd"));

    // Messages: exact sequence (topic, time, bytes) in file order, and publish = log time.
    let got = read_messages(&bytes);
    assert_eq!(got.len(), expected.len());
    assert_eq!(got, expected);
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.publish_time, m.log_time);
    }

    // JSON decodes to the input; protobuf decodes with foxglove's types.
    let arm_msgs: Vec<_> = got.iter().filter(|m| m.topic == "/arms").collect();
    for (i, m) in arm_msgs.iter().enumerate() {
        let state: ArmState = serde_json::from_slice(&m.data).unwrap();
        assert_eq!(state.step, i as u64);
        assert_eq!(state.name, format!("a{}", i % 3));
        let angle = 0.01 * i as f64;
        assert_eq!(state.power, [angle, 2.0 * angle + 1.0, (i as f64).sqrt()]);
    }
    let first_tf = got.iter().find(|m| m.topic == "/tf" && m.log_time == 2_000_000).unwrap();
    let decoded = FrameTransforms::decode(first_tf.data.as_slice()).unwrap();
    assert_eq!(decoded.transforms.len(), 2);
    assert_eq!(decoded.transforms[0].parent_frame_id, "world");
    assert_eq!(decoded.transforms[0].child_frame_id, "object");
    let stamp = decoded.transforms[0].timestamp.unwrap();
    assert_eq!((stamp.sec(), stamp.nsec()), (0, 2_000_000));
    let scene = got.iter().find(|m| m.topic == "/scene").unwrap();
    let decoded = SceneUpdate::decode(scene.data.as_slice()).unwrap();
    assert_eq!(decoded.entities[0].id, "force/a0");
}

#[test]
fn quaternion_order_on_a_known_rotation() {
    let dir = test_dir("writer_quaternion");
    let path = dir.join("q.mcap");
    // 90 degrees about +x: MuJoCo [w, x, y, z] = [cos 45, sin 45, 0, 0].
    let q = quat_wxyz([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2);
    let mut rec = Recorder::create(&path, RecordOptions::default()).unwrap();
    let tf = rec.foxglove_channel::<FrameTransforms>("/tf").unwrap();
    rec.write_foxglove(tf, 5, &fx::frame_transforms(5, &[("world", "b", [1.0, 2.0, 3.0], q)]))
        .unwrap();
    rec.finish().unwrap();

    let bytes = std::fs::read(&path).unwrap();
    let msg = read_messages(&bytes).pop().unwrap();
    let t = &FrameTransforms::decode(msg.data.as_slice()).unwrap().transforms[0];
    let r = t.rotation.unwrap();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!((r.x - h).abs() < 1e-12 && r.y.abs() < 1e-12 && r.z.abs() < 1e-12, "{r:?}");
    assert!((r.w - h).abs() < 1e-12, "{r:?}");
    // Foxglove semantics: the child's +y axis maps to the parent's +z.
    let unit =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
    let y = unit * nalgebra::Vector3::y();
    assert!((y - nalgebra::Vector3::z()).norm() < 1e-12, "{y:?}");
    let p = t.translation.unwrap();
    assert_eq!((p.x, p.y, p.z), (1.0, 2.0, 3.0));
}

#[test]
fn earlier_log_time_is_an_error_and_writes_nothing() {
    let dir = test_dir("writer_order");
    let path = dir.join("order.mcap");
    let mut rec = Recorder::create(&path, RecordOptions::default()).unwrap();
    let a = rec.json_channel("/a", "A", &serde_json::json!({"type": "object"})).unwrap();
    let b = rec.foxglove_channel::<FrameTransforms>("/b").unwrap();
    rec.write_json(a, 100, &serde_json::json!({"x": 1})).unwrap();
    rec.write_json(a, 100, &serde_json::json!({"x": 2})).unwrap(); // equal time is fine
    let err = rec.write_foxglove(b, 99, &fx::frame_transforms(99, &[])).unwrap_err();
    match &err {
        RecordError::OutOfOrder { topic, log_time_ns, previous_ns, .. } => {
            assert_eq!((topic.as_str(), *log_time_ns, *previous_ns), ("/b", 99, 100));
        }
        other => panic!("expected OutOfOrder, got {other:?}"),
    }
    assert!(err.to_string().contains("time order"), "{err}");
    rec.write_json(a, 150, &serde_json::json!({"x": 3})).unwrap();
    let stats = rec.finish().unwrap();
    assert_eq!(stats.channel_message_counts["/a"], 3);
    assert_eq!(stats.channel_message_counts["/b"], 0);
    let got = read_messages(&std::fs::read(&path).unwrap());
    assert_eq!(got.iter().map(|m| m.log_time).collect::<Vec<_>>(), [100, 100, 150]);
}

#[test]
fn non_finite_json_is_an_error_naming_channel_and_field() {
    #[derive(serde::Serialize)]
    struct Arm {
        name: &'static str,
        power: f64,
    }
    #[derive(serde::Serialize)]
    struct Step {
        arms: Vec<Arm>,
    }
    let dir = test_dir("writer_nan");
    let path = dir.join("nan.mcap");
    let mut rec = Recorder::create(&path, RecordOptions::default()).unwrap();
    let ch = rec.json_channel("/step", "Step", &serde_json::json!({"type": "object"})).unwrap();
    let bad =
        Step { arms: vec![Arm { name: "a0", power: 1.0 }, Arm { name: "a1", power: f64::NAN }] };
    let err = rec.write_json(ch, 0, &bad).unwrap_err();
    match &err {
        RecordError::NonFinite { topic, field, value, .. } => {
            assert_eq!(topic, "/step");
            assert_eq!(field, "arms[1].power");
            assert!(value.is_nan());
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    let text = err.to_string();
    assert!(text.contains("/step") && text.contains("arms[1].power"), "{text}");
    let err = rec.write_json(ch, 0, &[1.0, f64::NEG_INFINITY]).unwrap_err();
    assert!(matches!(err, RecordError::NonFinite { ref field, .. } if field == "[1]"), "{err}");

    let good = Step { arms: vec![Arm { name: "a0", power: 1.0 }] };
    rec.write_json(ch, 1, &good).unwrap();
    let stats = rec.finish().unwrap();
    assert_eq!(stats.message_count, 1, "the rejected messages were not written");
    let got = read_messages(&std::fs::read(&path).unwrap());
    assert!(!String::from_utf8_lossy(&got[0].data).contains("null"));
}

#[test]
fn io_errors_name_the_path_and_the_os_error() {
    // A full device.
    let err = Recorder::create("/dev/full", RecordOptions::default()).unwrap_err();
    match &err {
        RecordError::Io { path, source } => {
            assert_eq!(path, std::path::Path::new("/dev/full"));
            assert_eq!(source.raw_os_error(), Some(28), "ENOSPC: {source}");
        }
        other => panic!("expected Io, got {other:?}"),
    }
    let text = err.to_string();
    assert!(text.starts_with("/dev/full: ") && text.contains("No space left on device"), "{text}");

    // A missing folder.
    let dir = test_dir("writer_io");
    let missing = dir.join("no/such/folder/run.mcap");
    let err = Recorder::create(&missing, RecordOptions::default()).unwrap_err();
    let not_found = std::io::ErrorKind::NotFound;
    assert!(matches!(&err, RecordError::Io { source, .. } if source.kind() == not_found));
    let text = err.to_string();
    assert!(
        text.contains("no/such/folder/run.mcap") && text.contains("No such file or directory"),
        "{text}"
    );
}

#[test]
fn write_errors_after_create_are_returned() {
    // /dev/full fails at create (the header is flushed there). For an error after create,
    // write to a FIFO: the open and the header succeed, but it cannot seek, so opening the
    // first chunk fails.
    let dir = test_dir("writer_fifo");
    let fifo = dir.join("pipe.mcap");
    let status = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !matches!(status, Ok(s) if s.success()) {
        eprintln!("mkfifo unavailable; skipping");
        return;
    }
    // A reader that drains the pipe, so that writes do not block.
    let drain = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(&fifo).map(|b| b.len()).unwrap_or(0))
    };
    let result = (|| -> Result<(), RecordError> {
        let mut rec =
            Recorder::create(&fifo, RecordOptions { chunk_size: 1024, ..Default::default() })?;
        let ch = rec.json_channel("/x", "X", &serde_json::json!({"type": "object"}))?;
        for i in 0..1000u64 {
            rec.write_json(ch, i, &serde_json::json!({"i": i, "pad": "x".repeat(100)}))?;
        }
        rec.finish().map(|_| ())
    })();
    let err = result.expect_err("a FIFO cannot hold an MCAP file (no seeking)");
    match &err {
        RecordError::Io { path, source } => {
            assert_eq!(path, &fifo, "the error names the file");
            assert_eq!(source.raw_os_error(), Some(29), "ESPIPE: {source}");
        }
        other => panic!("expected Io, got {other:?}"),
    }
    assert!(err.to_string().contains("Illegal seek"), "{err}");
    drain.join().unwrap();
}

#[test]
fn chunk_size_splits_chunks_and_compression_is_applied() {
    let dir = test_dir("writer_chunks");
    let small = dir.join("small.mcap");
    let (stats, _) =
        write_sample(&small, 300, RecordOptions { chunk_size: 8 * 1024, ..Default::default() });
    assert!(stats.chunk_count >= 10, "8 KiB chunks of ~60 KB: {}", stats.chunk_count);
    let bytes = std::fs::read(&small).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for c in &summary.chunk_indexes {
        // Each chunk closes at the first message past the target.
        assert!(c.uncompressed_size < 8 * 1024 + 1024, "chunk of {} bytes", c.uncompressed_size);
        assert_eq!(c.compression, "zstd");
    }
    let plain = dir.join("plain.mcap");
    let (pstats, _) = write_sample(
        &plain,
        300,
        RecordOptions { compression: Compression::None, ..Default::default() },
    );
    let pbytes = std::fs::read(&plain).unwrap();
    let psummary = mcap::Summary::read(&pbytes).unwrap().unwrap();
    assert!(psummary.chunk_indexes.iter().all(|c| c.compression.is_empty()));
    assert!(pstats.bytes > stats.bytes, "zstd makes the file smaller");
    assert_eq!(read_messages(&pbytes), read_messages(&bytes));
}

#[test]
fn an_earlier_file_is_replaced_not_truncated() {
    // Re-running into the same folder unlinks the old file (ext4 flushes a truncated and
    // rewritten file on close): a hard link to the old run keeps the old run whole.
    let dir = test_dir("writer_replace");
    let path = dir.join("run.mcap");
    let keep = dir.join("previous.mcap");
    let _ = std::fs::remove_file(&keep);
    let write = |n: u64| {
        let mut rec = Recorder::create(&path, RecordOptions::default()).unwrap();
        let ch = rec.json_channel("/x", "X", &serde_json::json!({"type": "object"})).unwrap();
        for i in 0..n {
            rec.write_json(ch, i, &serde_json::json!({"i": i})).unwrap();
        }
        rec.finish().unwrap();
    };
    write(7);
    std::fs::hard_link(&path, &keep).unwrap();
    write(3);
    let count = |p: &std::path::Path| {
        let bytes = std::fs::read(p).unwrap();
        mcap::Summary::read(&bytes).unwrap().expect("summary").stats.unwrap().message_count
    };
    assert_eq!(count(&path), 3);
    assert_eq!(count(&keep), 7, "the earlier run was overwritten in place");
}

#[test]
fn dropping_without_finish_still_finishes() {
    let dir = test_dir("writer_drop");
    let path = dir.join("dropped.mcap");
    {
        let mut rec = Recorder::create(&path, RecordOptions::default()).unwrap();
        let ch = rec.json_channel("/x", "X", &serde_json::json!({"type": "object"})).unwrap();
        for i in 0..10u64 {
            rec.write_json(ch, i, &serde_json::json!({"i": i})).unwrap();
        }
    }
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary written on drop");
    assert_eq!(summary.stats.unwrap().message_count, 10);
}

#[test]
fn channel_misuse_is_an_error() {
    let dir = test_dir("writer_misuse");
    let mut rec = Recorder::create(dir.join("m.mcap"), RecordOptions::default()).unwrap();
    let json = rec.json_channel("/j", "J", &serde_json::json!({"type": "object"})).unwrap();
    let tf = rec.foxglove_channel::<FrameTransforms>("/tf").unwrap();
    assert!(matches!(
        rec.json_channel("/j", "J2", &serde_json::json!({})),
        Err(RecordError::Channel { .. })
    ));
    assert!(matches!(
        rec.json_channel("/k", "K", &serde_json::json!(3)),
        Err(RecordError::Channel { .. })
    ));
    let err = rec.write_json(tf, 0, &serde_json::json!({})).unwrap_err();
    assert!(err.to_string().contains("write_foxglove"), "{err}");
    let err = rec.write_foxglove(json, 0, &fx::frame_transforms(0, &[])).unwrap_err();
    assert!(err.to_string().contains("write_json"), "{err}");
    let err = rec.write_foxglove(tf, 0, &fx::entities_update(vec![])).unwrap_err();
    assert!(err.to_string().contains("foxglove.FrameTransforms"), "{err}");
    rec.finish().unwrap();
}
