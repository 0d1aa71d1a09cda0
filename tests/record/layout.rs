//! `layout`: the per-run Foxglove layout: one power and one cap series per arm, the same
//! panels and titles whatever the arm count, and the shipped demo layout
//! (`foxglove/layout.json`) is exactly the generator's output for `a0`..`a2`.

use coload::record::{PLOT_TITLES, layout, layout_text};
use serde_json::Value;

fn names(n: usize) -> Vec<String> {
    (0..n).map(|k| format!("a{k}")).collect()
}

fn power_paths(l: &Value) -> Vec<String> {
    l["configById"]["Plot!power"]["paths"].as_array().unwrap().iter().map(|p| p["value"].as_str().unwrap().to_owned()).collect()
}

#[test]
fn every_arm_of_an_eight_arm_ring_has_its_power_and_cap() {
    let l = layout(&names(8));
    let want: Vec<String> = (0..8).flat_map(|k| [format!("/arm/a{k}/state.power"), format!("/arm/a{k}/state.power_cap")]).collect();
    assert_eq!(power_paths(&l), want);
    let labels: Vec<&str> = l["configById"]["Plot!power"]["paths"].as_array().unwrap().iter().map(|p| p["label"].as_str().unwrap()).collect();
    assert_eq!(labels[14..], ["a7 power", "a7 cap"]);
    let three = layout(&names(3));
    assert_eq!(power_paths(&three).len(), 6);
    assert!(!power_paths(&three).iter().any(|p| p.contains("/a3/")));
    // The other panels do not depend on the arms.
    for id in ["3D!coload", "Plot!tracking", "Plot!solver", "Plot!validation"] {
        assert_eq!(l["configById"][id], three["configById"][id], "{id}");
    }
    // Named arms (not only aK) are taken as given.
    let odd = layout(&["left".to_string(), "right".to_string(), "top".to_string()]);
    assert_eq!(power_paths(&odd)[4], "/arm/top/state.power");
}

#[test]
fn every_panel_has_its_title_under_every_key() {
    let l = layout(&names(3));
    for (id, title) in PLOT_TITLES {
        for key in ["title", "foxglovePanelTitle", "lichtblickPanelTitle"] {
            assert_eq!(l["configById"][id][key], title, "{id} {key}");
        }
    }
    let td = &l["configById"]["3D!coload"];
    assert_eq!(td["foxglovePanelTitle"], td["lichtblickPanelTitle"]);
    assert!(td["foxglovePanelTitle"].is_string());
    // Every panel of configById is placed in the layout tree and vice versa.
    fn leaves(v: &Value, out: &mut Vec<String>) {
        match v {
            Value::String(s) => out.push(s.clone()),
            Value::Object(m) => {
                leaves(&m["first"], out);
                leaves(&m["second"], out);
            }
            _ => panic!("unexpected layout node {v}"),
        }
    }
    let mut placed = Vec::new();
    leaves(&l["layout"], &mut placed);
    placed.sort();
    let mut ids: Vec<String> = l["configById"].as_object().unwrap().keys().cloned().collect();
    ids.sort();
    assert_eq!(placed, ids);
}

#[test]
fn the_shipped_layout_is_the_generators_for_tri_arm() {
    let text = layout_text(&names(3));
    let fresh = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("layout_tri_arm.json");
    std::fs::write(&fresh, &text).unwrap();
    let shipped_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("foxglove/layout.json");
    let shipped = std::fs::read_to_string(&shipped_path).unwrap();
    assert_eq!(
        serde_json::from_str::<Value>(&shipped).unwrap(),
        serde_json::from_str::<Value>(&text).unwrap(),
        "foxglove/layout.json drifted from record::layout; regenerate it: cp {} {}",
        fresh.display(),
        shipped_path.display()
    );
    assert_eq!(shipped, text, "same JSON, other formatting: cp {} {}", fresh.display(), shipped_path.display());
}
