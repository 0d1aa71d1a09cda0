//! The per-run layout against its recording (a capped run, an eight-arm one, a torque-limited
//! one): every message path of every plot of `DIR/layout.json` resolves, through the channel's JSON Schema as stored in `run.mcap`, to a
//! number (and has at least one value in the demo), every 3D topic is a recorded channel, and
//! the run's topics stay at or under Lichtblick's high-frequency threshold where the rate
//! allows; `/viz/*` are drawn at the stated readable scale with the true values in metadata.
#![cfg(feature = "sim")]

use std::collections::BTreeMap;
use std::path::Path;

use foxglove::Decode;
use foxglove::schemas::SceneUpdate;
use serde_json::Value;

use crate::common::{coload, experiment, out_dir, root};

/// Channels of a recording: topic -> (schema encoding, schema JSON if JSON Schema), and the
/// JSON messages' values, and per topic the log times.
struct Recording {
    schemas: BTreeMap<String, (String, Value)>,
    json: BTreeMap<String, Vec<Value>>,
    times: BTreeMap<String, Vec<u64>>,
    scenes: BTreeMap<String, Vec<(u64, SceneUpdate)>>,
}

fn read(file: &Path) -> Recording {
    let bytes = std::fs::read(file).unwrap();
    let mut r = Recording { schemas: BTreeMap::new(), json: BTreeMap::new(), times: BTreeMap::new(), scenes: BTreeMap::new() };
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
    for ch in summary.channels.values() {
        let s = ch.schema.as_ref().unwrap();
        let doc = if s.encoding == "jsonschema" { serde_json::from_slice(&s.data).unwrap() } else { Value::Null };
        r.schemas.insert(ch.topic.clone(), (s.encoding.clone(), doc));
    }
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        r.times.entry(topic.clone()).or_default().push(m.log_time);
        if m.channel.message_encoding == "json" {
            r.json.entry(topic).or_default().push(serde_json::from_slice(&m.data).unwrap());
        } else if topic.starts_with("/viz/") {
            r.scenes.entry(topic).or_default().push((m.log_time, SceneUpdate::decode(&m.data[..]).unwrap()));
        }
    }
    r
}

/// `/topic.a.b[2].c.@log10` -> (`/topic`, [`a`, `b`, `[2]`, `c`]); a trailing `@modifier`
/// (a math function of the viewers' plot) is dropped. Topics have no `.` in coload.
fn split(path: &str) -> (String, Vec<String>) {
    let (topic, rest) = path.split_once('.').unwrap_or((path, ""));
    let mut fields = Vec::new();
    for part in rest.split('.').filter(|p| !p.is_empty() && !p.starts_with('@')) {
        match part.split_once('[') {
            Some((name, idx)) => {
                fields.push(name.to_owned());
                fields.push(format!("[{idx}"));
            }
            None => fields.push(part.to_owned()),
        }
    }
    (topic.to_owned(), fields)
}

/// The schema node `fields` lead to from `schema` (`None`: the path leaves the schema).
fn resolve<'a>(schema: &'a Value, fields: &[String]) -> Option<&'a Value> {
    fields.iter().try_fold(schema, |node, f| if f.starts_with('[') { node.get("items") } else { node.get("properties")?.get(f) })
}

/// The value `fields` lead to in a message.
fn value<'a>(msg: &'a Value, fields: &[String]) -> Option<&'a Value> {
    fields.iter().try_fold(msg, |v, f| match f.strip_prefix('[') {
        Some(i) => v.get(i.trim_end_matches(']').parse::<usize>().ok()?),
        None => v.get(f),
    })
}

/// Checks every path of `layout` against `r`; returns how many message paths were checked.
/// With `every_plot_has_data`, each plotted path must also have a number in some message.
fn check_layout(layout: &Value, r: &Recording, every_plot_has_data: bool) -> usize {
    let paths = coload::record::series_paths(layout);
    let mut checked = 0;
    for p in &paths {
        let (topic, fields) = split(p);
        let (encoding, schema) = r.schemas.get(&topic).unwrap_or_else(|| panic!("{p}: topic {topic} is not a channel of the recording"));
        if fields.is_empty() {
            continue; // a 3D topic: any recorded channel will do
        }
        assert_eq!(encoding, "jsonschema", "{p}: plots read our JSON channels");
        let node = resolve(schema, &fields).unwrap_or_else(|| panic!("{p}: no such field in {topic}'s schema {}", schema["title"]));
        let ty = node["type"].as_str().unwrap_or_else(|| panic!("{p}: the field has no `type` (Lichtblick drops such a topic)"));
        assert!(ty == "number" || ty == "integer", "{p}: plots a {ty}, not a number");
        if every_plot_has_data {
            let msgs = &r.json[&topic];
            assert!(msgs.iter().any(|m| value(m, &fields).is_some_and(Value::is_number)), "{p}: no message of {topic} has a number there");
        }
        checked += 1;
    }
    checked
}

fn run(name: &str, tag: &str, duration: f64, extra: &[&str]) -> std::path::PathBuf {
    let dir = out_dir(tag);
    let out = coload()
        .args(["run", experiment(name).to_str().unwrap(), "--quiet", "--out", dir.to_str().unwrap(), "--duration", &duration.to_string()])
        .args(extra)
        .output()
        .unwrap();
    assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    dir
}

fn json_file(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

/// The demo's own layout (the shipped one) resolves in its recording with data in every plot;
/// the eight-arm ring's layout (a plot per group of four arms) resolves in its recording.
#[test]
fn every_layout_path_resolves_in_the_runs_recording() {
    let dir = run("tri_arm_circle", "layout", 0.2, &[]);
    let r = read(&dir.join("run.mcap"));
    let own = json_file(&dir.join("layout.json"));
    assert_eq!(own, json_file(&root().join("foxglove/layout.json")), "tri_arm's layout is the shipped one");
    // tri_arm's arms are capped and carry their motors' torque limits (the scene's force ranges).
    assert_eq!(check_layout(&own, &r, true), 3 + 3 + 3 + 1 + 2 + 2 + 2 + 1);
    let summary = json_file(&dir.join("summary.json"));
    let files: Vec<&str> = summary["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap()).collect();
    assert!(files.contains(&"layout.json") && files.contains(&"run.mcap"), "{files:?}");
    // A path the schema lacks is caught (the check can fail).
    let mut bad = own.clone();
    bad["configById"]["Plot!power"]["paths"][0]["value"] = Value::from("/arm/a0/state.pwer");
    let caught = std::panic::catch_unwind(|| check_layout(&bad, &r, false));
    assert!(caught.is_err(), "a misspelt field must not resolve");

    let dir = run("ring8_lift", "layout_ring8", 0.1, &[]);
    let r = read(&dir.join("run.mcap"));
    let own = json_file(&dir.join("layout.json"));
    assert!(own["configById"]["Plot!utilisation_2"].is_object(), "eight arms: two groups");
    assert_eq!(check_layout(&own, &r, false), 8 + 8 + 8 + 1 + 2 + 2 + 2 + 1);

    // Torque limits on every arm: the torque-utilisation plot, with data.
    let dir = run("tri_arm_torque_limited", "layout_torque", 0.2, &[]);
    let r = read(&dir.join("run.mcap"));
    let own = json_file(&dir.join("layout.json"));
    assert!(own["configById"]["Plot!torque_utilisation"].is_object(), "limited arms: a torque plot");
    assert_eq!(check_layout(&own, &r, true), 3 + 3 + 3 + 1 + 2 + 2 + 2 + 1);
}

/// Lichtblick's "High frequency topics detected" warning fires for a topic whose
/// `(messages - 1) / (last - first log time)` exceeds 60 Hz (`isTopicHighFrequency.ts`,
/// `FREQUENCY_LIMIT = 60`): the 60 Hz visual topics stay at or under it on the 1 ms grid, the
/// 100 Hz data topics exceed it, and `record.rate_hz: 60` brings them under.
#[test]
fn visual_topics_stay_under_the_viewers_high_frequency_limit() {
    let freq = |t: &[u64]| (t.len() - 1) as f64 / ((t[t.len() - 1] - t[0]) as f64 * 1e-9);
    let r = read(&run("tri_arm_circle", "rates", 1.0, &[]).join("run.mcap"));
    let f = freq(&r.times["/tf"]);
    assert!(f <= 60.0 && f > 59.0, "/tf: {f} Hz");
    // The viz topics: recorded ticks (10 ms) thinned to at most 60 Hz, i.e. every second one.
    for topic in ["/viz/ellipsoids", "/viz/wrenches"] {
        let f = freq(&r.times[topic]);
        assert!((f - 50.0).abs() < 1e-6, "{topic}: {f} Hz");
    }
    assert!(freq(&r.times["/distribution"]) > 60.0, "the default 100 Hz data trips the warning (documented)");
    let r = read(&run("tri_arm_circle", "rates60", 1.0, &["--set", "record.rate_hz=60"]).join("run.mcap"));
    for (topic, t) in &r.times {
        if topic != "/scene/static" {
            assert!(freq(t) <= 60.0, "{topic}: {} Hz at record.rate_hz 60", freq(t));
        }
    }
}

fn meta(e: &foxglove::schemas::SceneEntity, key: &str) -> Vec<f64> {
    let v = &e.metadata.iter().find(|kv| kv.key == key).unwrap_or_else(|| panic!("{}: no metadata {key}", e.id)).value;
    v.split(", ").map(|x| x.parse().unwrap()).collect()
}

/// The first drawn tick's largest arm ellipsoid has its longest semi-axis at 1.5 x the grasp
/// radius, the team's at 2.5 x, the longest planned arrow at 1.5 x (times the scale
/// factors); each drawn size is the metadata's true semi-axis (N) times its `m_per_N`; each
/// arrow ends at its grasp point.
#[test]
fn ellipsoids_and_arrows_are_drawn_at_the_stated_scale() {
    for (factor, args) in [(1.0, vec![]), (0.5, vec!["--set", "record.ellipsoid_scale=0.5", "--set", "record.wrench_scale=0.5"])] {
        let tag = format!("scale_{factor}");
        let r = read(&run("tri_arm_circle", &tag, 0.1, &args).join("run.mcap"));
        let (t0, first) = &r.scenes["/viz/ellipsoids"][0];
        let (_, arrows) = r.scenes["/viz/wrenches"].iter().find(|(t, _)| t == t0).unwrap();
        // The grasp radius: the arm ellipsoids sit at the grasp points, the team's at O.
        let centre = |e: &foxglove::schemas::SceneEntity| {
            let p = e.spheres[0].pose.as_ref().unwrap().position.as_ref().unwrap();
            [p.x, p.y, p.z]
        };
        let team = first.entities.iter().find(|e| e.id == "ellipsoid/team").unwrap();
        let o = centre(team);
        let dist = |p: [f64; 3]| ((p[0] - o[0]).powi(2) + (p[1] - o[1]).powi(2) + (p[2] - o[2]).powi(2)).sqrt();
        let radius = first.entities.iter().filter(|e| e.id.starts_with("ellipsoid/a")).map(|e| dist(centre(e))).fold(0.0, f64::max);
        assert!(radius > 0.05 && radius < 1.0, "grasp radius {radius} m");
        let longest_drawn = |ids: &dyn Fn(&str) -> bool| {
            first.entities.iter().filter(|e| ids(&e.id)).map(|e| {
                let s = e.spheres[0].size.as_ref().unwrap();
                // Drawn diameters are the true semi-axes times m_per_N, doubled.
                let (semi, m_per_n) = (meta(e, "semi_axes_N"), meta(e, "m_per_N")[0]);
                for (d, t) in [s.x, s.y, s.z].iter().zip(&semi) {
                    assert!((d / 2.0 - t * m_per_n).abs() <= 1e-9 * d, "{}: drawn {d} m vs {t} N x {m_per_n} m/N", e.id);
                }
                s.x.max(s.y).max(s.z) / 2.0
            }).fold(0.0, f64::max)
        };
        let arm = longest_drawn(&|id| id.starts_with("ellipsoid/a"));
        let team_len = longest_drawn(&|id| id == "ellipsoid/team");
        assert!((arm - 1.5 * factor * radius).abs() < 1e-9, "arm {arm} m, radius {radius} m, factor {factor}");
        assert!((team_len - 2.5 * factor * radius).abs() < 1e-9, "team {team_len} m");
        let longest_arrow = arrows
            .entities
            .iter()
            .filter(|e| e.id.starts_with("planned/"))
            .map(|e| {
                let a = &e.arrows[0];
                let (f, m_per_n) = (meta(e, "force_N"), meta(e, "m_per_N")[0]);
                let n = f.iter().map(|x| x * x).sum::<f64>().sqrt();
                let len = a.shaft_length + a.head_length;
                assert!((len - n * m_per_n).abs() < 1e-9, "{}", e.id);
                // The tip (tail + length along the force) is the grasp point, an arm
                // ellipsoid's centre.
                let tail = a.pose.as_ref().unwrap().position.as_ref().unwrap();
                let tip = [tail.x + f[0] / n * len, tail.y + f[1] / n * len, tail.z + f[2] / n * len];
                let grasp = meta(e, "grasp_point_m");
                assert!((0..3).all(|i| (tip[i] - grasp[i]).abs() < 1e-9), "{}: tip {tip:?} vs grasp {grasp:?}", e.id);
                let arm = e.id.trim_start_matches("planned/");
                let ell = first.entities.iter().find(|x| x.id == format!("ellipsoid/{arm}")).unwrap();
                assert!((0..3).all(|i| (grasp[i] - centre(ell)[i]).abs() < 1e-12), "{arm}");
                a.shaft_length + a.head_length
            })
            .fold(0.0, f64::max);
        assert!((longest_arrow - 1.5 * factor * radius).abs() < 1e-9, "arrow {longest_arrow} m");
    }
}

/// `record.time_origin: wall` adds the run's start (Unix ns) to every log time and timestamp;
/// the default keeps sim time.
#[test]
fn wall_time_origin_offsets_every_log_time() {
    let before = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as u64;
    let dir = run("tri_arm_circle", "wall", 0.1, &["--set", "record.time_origin=wall"]);
    let after = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as u64;
    let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut origin = None;
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, idx).unwrap();
        if m.name == "coload" {
            assert_eq!(m.metadata["time_origin"], "wall");
            origin = Some(m.metadata["time_origin_unix_ns"].parse::<u64>().unwrap());
        }
    }
    let origin = origin.expect("coload metadata");
    assert!(before <= origin && origin <= after, "origin {origin} not within the run ({before}..{after})");
    let r = read(&dir.join("run.mcap"));
    for (topic, t) in &r.times {
        assert_eq!(t[0], origin, "{topic}: the first tick is at sim time 0");
    }
    for (topic, msgs) in &r.json {
        for (m, t) in msgs.iter().zip(&r.times[topic]) {
            let ts = &m["timestamp"];
            assert_eq!(ts["sec"].as_u64().unwrap() * 1_000_000_000 + ts["nsec"].as_u64().unwrap(), *t, "{topic}");
            assert_eq!((t - origin) % 10_000_000, 0, "{topic}: on the 10 ms grid of sim time");
        }
    }
    // Default: sim time from 0.
    let r = read(&run("tri_arm_circle", "zero", 0.05, &[]).join("run.mcap"));
    assert_eq!(r.times["/distribution"][0], 0);
}
