//! The writer thread ([`coload::record::background`]) writes exactly the file the recorder
//! writes directly, and reports the thread's errors to the producer.

use std::collections::BTreeMap;

use coload::record::{Background, DEFAULT_QUEUE};
use coload::record::encode_json;
use coload::record::{RecordError, RecordOptions, Recorder};

#[derive(serde::Serialize)]
struct Msg {
    step: u64,
    power: f64,
    cap: Option<f64>,
}

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("record_background").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn schema() -> serde_json::Value {
    serde_json::json!({"type": "object"})
}

#[test]
fn the_thread_writes_the_same_bytes_as_the_recorder() {
    let d = dir("same");
    let msgs: Vec<Msg> = (0..5000).map(|i| Msg { step: i, power: 1.5 * i as f64, cap: (i % 3 == 0).then_some(10.0) }).collect();
    let opts = RecordOptions { chunk_size: 16 * 1024, ..RecordOptions::default() };
    // Direct.
    let mut rec = Recorder::create(d.join("direct.mcap"), opts.clone()).unwrap();
    let ch = rec.json_channel("/m", "M", &schema()).unwrap();
    rec.metadata("run", BTreeMap::from([("a".to_string(), "b".to_string())])).unwrap();
    for (i, m) in msgs.iter().enumerate() {
        rec.write_json(ch, i as u64 * 1000, m).unwrap();
    }
    rec.metadata("end", BTreeMap::new()).unwrap();
    let direct = rec.finish().unwrap();
    // Through the thread.
    let mut rec = Recorder::create(d.join("thread.mcap"), opts).unwrap();
    let ch2 = rec.json_channel("/m", "M", &schema()).unwrap();
    rec.metadata("run", BTreeMap::from([("a".to_string(), "b".to_string())])).unwrap();
    let mut bg = Background::spawn(rec, DEFAULT_QUEUE).unwrap();
    for (i, m) in msgs.iter().enumerate() {
        let mut buf = bg.buffer();
        encode_json(m, &mut buf).unwrap();
        bg.send(ch2, i as u64 * 1000, buf).unwrap();
    }
    bg.metadata("end", BTreeMap::new()).unwrap();
    let threaded = bg.finish().unwrap();
    assert_eq!(direct.message_count, threaded.message_count);
    assert!(direct.chunk_count > 10);
    let a = std::fs::read(d.join("direct.mcap")).unwrap();
    let b = std::fs::read(d.join("thread.mcap")).unwrap();
    assert!(a == b, "the files differ ({} vs {} bytes)", a.len(), b.len());
}

#[test]
fn encode_json_refuses_non_finite_numbers_and_keeps_real_nulls() {
    let mut buf = Vec::new();
    encode_json(&Msg { step: 1, power: 2.0, cap: None }, &mut buf).unwrap();
    assert_eq!(buf, br#"{"step":1,"power":2.0,"cap":null}"#);
    let err = encode_json(&Msg { step: 1, power: f64::NAN, cap: None }, &mut buf).unwrap_err();
    assert!(format!("{err:?}").contains("power"), "{err:?}");
}

#[test]
fn the_threads_errors_reach_the_producer() {
    let d = dir("errors");
    let mut rec = Recorder::create(d.join("t.mcap"), RecordOptions::default()).unwrap();
    let ch = rec.json_channel("/m", "M", &schema()).unwrap();
    let mut bg = Background::spawn(rec, DEFAULT_QUEUE).unwrap();
    let mut buf = bg.buffer();
    encode_json(&Msg { step: 0, power: 0.0, cap: None }, &mut buf).unwrap();
    bg.send(ch, 2_000, buf.clone()).unwrap();
    // Out of time order: the thread refuses it; the error comes back by a later call.
    let mut failed = None;
    for _ in 0..1000 {
        if let Err(e) = bg.send(ch, 1_000, buf.clone()) {
            failed = Some(e);
            break;
        }
    }
    let err = match failed {
        Some(e) => e,
        None => bg.finish().unwrap_err(),
    };
    assert!(matches!(err, RecordError::OutOfOrder { .. }), "{err}");
    assert!(err.to_string().contains("/m"), "{err}");
}

#[test]
fn values_encoded_by_the_thread_give_the_same_file_and_refuse_nan() {
    use coload::record::Json;
    let d = dir("deferred");
    let opts = RecordOptions { chunk_size: 8 * 1024, ..RecordOptions::default() };
    let mut direct = Recorder::create(d.join("direct.mcap"), opts.clone()).unwrap();
    let ch = direct.json_channel("/m", "M", &schema()).unwrap();
    for i in 0..2000u64 {
        direct.write_json(ch, i, &Msg { step: i, power: 0.25 * i as f64, cap: None }).unwrap();
    }
    direct.finish().unwrap();
    let mut rec = Recorder::create(d.join("deferred.mcap"), opts.clone()).unwrap();
    let ch = rec.json_channel("/m", "M", &schema()).unwrap();
    let mut bg = Background::spawn(rec, DEFAULT_QUEUE).unwrap();
    for i in 0..2000u64 {
        bg.send_deferred(ch, i, Box::new(Json(Msg { step: i, power: 0.25 * i as f64, cap: None }))).unwrap();
    }
    bg.finish().unwrap();
    assert!(std::fs::read(d.join("direct.mcap")).unwrap() == std::fs::read(d.join("deferred.mcap")).unwrap());
    // A NaN found by the thread comes back naming the topic and the field.
    let mut rec = Recorder::create(d.join("nan.mcap"), opts).unwrap();
    let ch = rec.json_channel("/m", "M", &schema()).unwrap();
    let mut bg = Background::spawn(rec, DEFAULT_QUEUE).unwrap();
    let mut err = None;
    for i in 0..1000u64 {
        let power = if i == 3 { f64::NAN } else { 1.0 };
        if let Err(e) = bg.send_deferred(ch, i, Box::new(Json(Msg { step: i, power, cap: None }))) {
            err = Some(e);
            break;
        }
    }
    let err = err.unwrap_or_else(|| bg.finish().unwrap_err());
    assert!(matches!(err, RecordError::NonFinite { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("/m") && text.contains("power"), "{text}");
}
