//! `control.settle` on large scenes (issue 12): a generated 64-arm ring with the default
//! 0.05 s settle starts with the welds still taking up the load (planned-vs-transmitted wrench
//! error 42 % at t = 0.01 s, MuJoCo's weld forces the oracle), and the run says so with a
//! `short_settle` warning that names the fix; a 32-arm ring has settled by then (3.4e-4) and
//! gets no warning. A start that is settled at t = 0 but moves fast (1 mm in 20 ms) is
//! `fast_start`, whose advice is not the settle.
#![cfg(feature = "sim")]

use std::path::Path;

use crate::common::{coload, out_dir};

/// `coload scene ring --arms N`, then a 0.1 s hold on it with `settle` (None: the default);
/// the summary as JSON.
fn hold_on_ring(dir: &Path, arms: usize, settle: Option<f64>) -> serde_json::Value {
    let scene = dir.join(format!("ring{arms}.xml"));
    let o = coload().args(["scene", "ring", "--arms", &arms.to_string(), "-o", scene.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let settle = settle.map_or_else(String::new, |s| format!("control: {{settle: {s}}}\n"));
    let file = dir.join("hold.yaml");
    std::fs::write(&file, format!("name: hold\nscene: {}\nduration: 0.1\nrecord: {{mcap: false}}\n{settle}", scene.display())).unwrap();
    let o = coload().args(["run", file.to_str().unwrap(), "--quiet", "--format", "json", "--out", dir.join("out").to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["status"], "completed", "{s}");
    s
}

#[test]
fn a_64_arm_ring_with_the_default_settle_is_warned_naming_the_fix() {
    let s = hold_on_ring(&out_dir("settle64"), 64, None);
    let max = s["wrench_agreement"]["max_rel_error"].as_f64().unwrap();
    assert!(max > 0.1, "the unsettled start this test is about has gone (max wrench error {max:e}): revisit the short_settle check");
    let w = s["warnings"].as_array().unwrap();
    let settle = w.iter().find(|w| w["kind"] == "short_settle").unwrap_or_else(|| panic!("no short_settle warning: {w:?}"));
    let msg = settle["message"].as_str().unwrap();
    for words in ["had not taken up the load", "in the first 0.1 s", "raise control.settle (now 0.05 s", "0.5 s"] {
        assert!(msg.contains(words), "lacks {words:?}: {msg}");
    }
}

#[test]
fn a_32_arm_ring_settles_within_the_default_and_is_not_warned() {
    let s = hold_on_ring(&out_dir("settle32"), 32, None);
    let max = s["wrench_agreement"]["max_rel_error"].as_f64().unwrap();
    assert!(max < 1e-3, "max wrench error {max:e}");
    assert_eq!(s["warnings"], serde_json::json!([]), "{s}");
}

#[test]
fn a_fast_start_after_a_long_settle_is_not_blamed_on_the_settle() {
    // tests/data/experiments/set_waypoints.yaml moves the box 1 mm in its first 20 ms: with a
    // 1 s settle the welds carry the load at t = 0 (error ~1e-10), then lag the motion (~33 %).
    let dir = out_dir("fast_start");
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/experiments/set_waypoints.yaml");
    let o = coload()
        .args(["run", file.to_str().unwrap(), "--quiet", "--format", "json", "--set", "control.settle=1.0", "--out", dir.join("out").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = s["warnings"].as_array().unwrap();
    assert!(w.iter().all(|w| w["kind"] != "short_settle"), "{w:?}");
    let fast = w.iter().find(|w| w["kind"] == "fast_start").unwrap_or_else(|| panic!("no fast_start warning: {w:?}"));
    let msg = fast["message"].as_str().unwrap();
    for words in ["although the welds had taken up the load (at t = 0 it was", "a longer control.settle does not help", "start more gently"] {
        assert!(msg.contains(words), "lacks {words:?}: {msg}");
    }
}
