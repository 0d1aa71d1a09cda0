//! The report's model-error figure (`figures/model_error.*`, `src/report/study/plot/belief.rs`):
//! drawn for a study that varies the controller's belief of the payload (here
//! `object.perturb` over two seeds, with and without feedback), with the errors the summaries'
//! `belief` holds, and absent from a study whose beliefs are the scene's.

use serde_json::Value;

use crate::common::{fresh, study, sweep};

const BELIEF: &str = "base: BASE\nset:\n  duration: 0.3\n  object.perturb: {mass: 0.3, com: 0.045}\ngrid:\n  control.feedback:\n    - {position: {kp: 400.0, kd: 40.0}, orientation: {kp: 400.0, kd: 40.0}}\n    - none\nseed: [1, 2]\nbaseline: none\n";

#[test]
fn a_belief_study_gets_the_model_error_figure() {
    let file = study("belief", BELIEF);
    let out = fresh("belief_out");
    sweep(&file, &out, &["--jobs", "1", "--quiet"], 0);
    let png = std::fs::read(out.join("figures/model_error.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(out.join("figures/model_error.svg")).unwrap();
    for label in ["mass error |m_belief - m| / m (%)", "centre-of-mass error |c_belief - c| (mm)", "position error, RMS (mm)", "wrench error, RMS (% of planned)", "feedback=none"] {
        assert!(svg.contains(label), "{label} missing from the SVG");
    }
    // Inertia is not perturbed: no inertia column.
    assert!(!svg.contains("inertia error"));
    // The drawn beliefs are within the stated bounds, and not the scene's.
    for e in std::fs::read_dir(out.join("runs")).unwrap().flatten().filter(|e| e.file_name() != ".partial") {
        let s: Value = serde_json::from_slice(&std::fs::read(e.path().join("summary.json")).unwrap()).unwrap();
        let (b, m) = (s["belief"]["mass"].as_f64().unwrap(), s["belief"]["scene"]["mass"].as_f64().unwrap());
        assert!((b - m).abs() <= 0.3 * m && b != m, "belief mass {b} against {m}");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("](figures/model_error.png)"));
}
