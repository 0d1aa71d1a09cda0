//! A study folder built the way `coload sweep` writes one (the contract of session 5:
//! `DIR/study.json`, `DIR/runs/<id>/{summary.json, point.json, series.csv}`), from real short
//! runs of `experiments/tri_arm_capped.yaml`, so that the report is tested without the sweep.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::{Value, json};
use sha2::{Digest, Sha256};

use coload::experiment::Experiment;
use coload::experiment::{Override, Overrides};
use coload::sim::run::{RunOptions, plan, run_in_folder};

/// The checkout.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A command running the `coload` binary built for these tests.
pub fn coload() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coload"))
}

/// A fresh, empty folder for one test, named after this process and `tag`.
pub fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("coload_report_{}_{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Sim time of every fixture run (s).
pub const DURATION: f64 = 0.3;
/// The caps on a1 of the fixture's points; its unconstrained runs peak near 306 there.
pub const CAPS: [f64; 2] = [250.0, 290.0];
/// The methods of the fixture's points (the first is the baseline).
pub const METHODS: [&str; 2] = ["unconstrained", "dual"];

/// One point of a fixture study.
#[derive(Debug, Clone)]
pub struct Point {
    pub index: usize,
    pub id: String,
    pub name: String,
    pub method: String,
    pub cap: f64,
    pub baseline: Option<String>,
}

impl Point {
    fn params(&self) -> Value {
        json!({"distributor.method": self.method, "arms.a1.power_cap": self.cap})
    }

    /// The point's entry of `study.json`.
    pub fn entry(&self) -> Value {
        json!({"index": self.index, "id": self.id, "name": self.name, "params": self.params(), "method": self.method, "baseline": self.baseline})
    }
}

/// The grid METHODS x CAPS, ids as the contract makes them (readable name, `-`, 8 hex chars
/// of the SHA-256 of the sorted params JSON).
pub fn points() -> Vec<Point> {
    let mut out = Vec::new();
    for m in METHODS {
        for c in CAPS {
            let name = format!("{m}_cap-a1-{c}");
            let params = json!({"arms.a1.power_cap": c, "distributor.method": m});
            let hash = hex(&Sha256::digest(params.to_string().as_bytes()));
            let id = format!("{name}-{}", &hash[..8]);
            out.push(Point { index: out.len(), id, name, method: m.to_owned(), cap: c, baseline: None });
        }
    }
    let ids: Vec<(String, f64, String)> = out.iter().map(|p| (p.method.clone(), p.cap, p.id.clone())).collect();
    for p in &mut out {
        if p.method != METHODS[0] {
            p.baseline = ids.iter().find(|(m, c, _)| m == METHODS[0] && *c == p.cap).map(|(_, _, id)| id.clone());
        }
    }
    out
}

pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `study.json` of the fixture with `sha`.
pub fn study_json(sha: &str) -> Value {
    json!({"format": 1, "study": "studies/fixture.yaml", "study_sha256": sha, "code_version": "coload 0.1.0 test",
           "axes": ["distributor.method", "arms.a1.power_cap"], "points": points().iter().map(Point::entry).collect::<Vec<_>>()})
}

pub const SHA: &str = "5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e5e";

fn set(key: &str, value: &str) -> Override {
    Override { key: key.into(), value: value.into(), origin: format!("--set {key}={value}") }
}

/// Run `p` for real into `dir/runs/<id>/` and write its `point.json` (shard `shard`).
pub fn run_point(dir: &Path, p: &Point, shard: &str) {
    let exp = Experiment::load(&root().join("experiments/tri_arm_capped.yaml")).unwrap();
    let ov = Overrides {
        duration: Some(DURATION),
        method: Some(p.method.parse().unwrap()),
        set: vec![set("arms.a1.power_cap", &p.cap.to_string()), set("record.mcap", "false"), set("record.series", "true"), set("record.rate_hz", "1000")],
    };
    let exp = exp.with_overrides(&ov).unwrap();
    let run_dir = dir.join("runs").join(&p.id);
    let plan = plan(exp, Some(&run_dir)).unwrap();
    let done = run_in_folder(&plan, RunOptions::default()).unwrap();
    assert!(done.summary_error.is_none());
    let mut point = p.entry();
    let o = point.as_object_mut().unwrap();
    o.insert("study_sha256".into(), SHA.into());
    o.insert("code_version".into(), "coload 0.1.0 test".into());
    o.insert("shard".into(), shard.into());
    o.insert("wall_time_s".into(), done.summary.wall_time_s.into());
    std::fs::write(run_dir.join("point.json"), serde_json::to_string_pretty(&point).unwrap()).unwrap();
    // The run's lock file is the run's own business; a sweep leaves it as the run does.
}

/// The whole fixture study, run once per test process into a shared folder (read-only for
/// the tests: copy it to change it).
pub fn study() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = out_dir("study");
        std::fs::write(dir.join("study.json"), serde_json::to_string_pretty(&study_json(SHA)).unwrap()).unwrap();
        for p in points() {
            run_point(&dir, &p, "0/1");
        }
        dir
    })
}

/// Copy folder `from` to `to` (recursively).
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// The summary of point `id` in `dir`.
pub fn summary(dir: &Path, id: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("runs").join(id).join("summary.json")).unwrap()).unwrap()
}

/// The Python of `.pytools/` (installed by `scripts/install_pytools.sh`).
pub fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let out = Command::new("bash").arg(root().join("scripts/install_pytools.sh")).output().expect("install_pytools.sh");
        assert!(out.status.success(), "install_pytools.sh: {}", String::from_utf8_lossy(&out.stderr));
        root().join(".pytools/bin/python")
    })
}

/// A CSV file as rows of cells (the report's files quote no cell of these studies).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(str::to_owned).collect();
    let rows = lines.map(|l| l.split(',').map(str::to_owned).collect()).collect();
    (head, rows)
}
