//! Shared fixture of the `record` tests: a sample run written with [`Recorder`], and the
//! messages it must hold.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use coload::record::foxglove as fx;
use coload::record::{RecordOptions, RecordStats, Recorder};
use foxglove::Encode;
use foxglove::schemas::{FrameTransforms, SceneUpdate};
use serde::Serialize;

/// One message as the recorder must have written it.
#[derive(Debug, Clone, PartialEq)]
pub struct Expected {
    pub topic: String,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// The JSON record of the sample's `/arms` channel.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct ArmState {
    pub step: u64,
    pub name: String,
    pub power: [f64; 3],
}

pub fn arm_schema() -> serde_json::Value {
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "type": "object",
        "properties": {
            "step": {"type": "integer", "minimum": 0},
            "name": {"type": "string"},
            "power": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
        },
        "required": ["step", "name", "power"],
        "additionalProperties": false
    })
}

/// A fresh, empty folder for one test under the target directory.
pub fn test_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("record").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn encode<T: Encode>(msg: &T) -> Vec<u8> {
    let mut buf = Vec::new();
    msg.encode(&mut buf).unwrap();
    buf
}

/// MuJoCo quaternion `[w, x, y, z]` of a rotation by `angle` about unit `axis`.
pub fn quat_wxyz(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let (s, c) = (0.5 * angle).sin_cos();
    [c, s * axis[0], s * axis[1], s * axis[2]]
}

/// Writes a run of `steps` steps at 2 ms: per step a `/tf` FrameTransforms, an `/arms` JSON
/// record and, every 10th step, a `/scene` SceneUpdate; metadata `run` at the start and
/// `checkpoint` half way. Returns the stats and every message in file order.
pub fn write_sample(
    path: &Path,
    steps: u64,
    options: RecordOptions,
) -> (RecordStats, Vec<Expected>) {
    let mut rec = Recorder::create(path, options).unwrap();
    let tf = rec.foxglove_channel::<FrameTransforms>("/tf").unwrap();
    let arms = rec.json_channel("/arms", "coload.ArmState", &arm_schema()).unwrap();
    let scene = rec.foxglove_channel::<SceneUpdate>("/scene").unwrap();
    let mut meta = BTreeMap::new();
    meta.insert("scene".to_string(), "tri".to_string());
    meta.insert("dt_s".to_string(), "0.002".to_string());
    rec.metadata("run", meta).unwrap();

    let mut expected = Vec::new();
    for step in 0..steps {
        let t = step * 2_000_000;
        let angle = 0.01 * step as f64;
        let msg = fx::frame_transforms(
            t,
            &[
                (
                    "world",
                    "object",
                    [0.1 * angle.cos(), 0.1 * angle.sin(), 0.5],
                    quat_wxyz([0.0, 0.0, 1.0], angle),
                ),
                ("object", "a0_ee", [0.2, 0.0, 0.0], quat_wxyz([1.0, 0.0, 0.0], -angle)),
            ],
        );
        rec.write_foxglove(tf, t, &msg).unwrap();
        expected.push(Expected { topic: "/tf".into(), log_time: t, data: encode(&msg) });

        let state = ArmState {
            step,
            name: format!("a{}", step % 3),
            power: [angle, 2.0 * angle + 1.0, (step as f64).sqrt()],
        };
        rec.write_json(arms, t, &state).unwrap();
        expected.push(Expected {
            topic: "/arms".into(),
            log_time: t,
            data: serde_json::to_vec(&state).unwrap(),
        });

        if step % 10 == 0 {
            let msg = fx::entities_update(vec![fx::arrow_entity(
                t,
                "force/a0",
                "world",
                [0.2, 0.0, 0.5],
                [0.0, angle.sin(), 9.81],
                0.01,
                [1.0, 0.0, 0.0, 1.0],
            )]);
            rec.write_foxglove(scene, t, &msg).unwrap();
            expected.push(Expected { topic: "/scene".into(), log_time: t, data: encode(&msg) });
        }
        if step == steps / 2 {
            let mut meta = BTreeMap::new();
            meta.insert("step".to_string(), step.to_string());
            rec.metadata("checkpoint", meta).unwrap();
        }
    }
    (rec.finish().unwrap(), expected)
}

/// Every message of an MCAP file in file order, read with `mcap::MessageStream`.
pub fn read_messages(bytes: &[u8]) -> Vec<Expected> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            Expected {
                topic: m.channel.topic.clone(),
                log_time: m.log_time,
                data: m.data.into_owned(),
            }
        })
        .collect()
}

/// Messages per topic.
pub fn counts(messages: &[Expected]) -> BTreeMap<String, u64> {
    let mut out = BTreeMap::new();
    for m in messages {
        *out.entry(m.topic.clone()).or_insert(0) += 1;
    }
    out
}
