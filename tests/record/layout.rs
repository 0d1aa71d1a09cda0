//! `layout`: the per-run Foxglove layout: utilisation (with the line at 1) and power plots
//! per group of arms, `s*` (with its line at 1), log10 solve time with its median, log10
//! tracking and residuals, each on its own auto-ranged axis, titles under every key both viewers read, and
//! the shipped demo layout (`foxglove/layout.json`) is exactly the generator's output for
//! `a0`..`a2`. That every path resolves in a real recording: `tests/sim/run_mcap_layout.rs`.

use coload::record::{PLOT_TITLES, layout, layout_text, series_paths};
use serde_json::Value;

fn names(n: usize) -> Vec<String> {
    (0..n).map(|k| format!("a{k}")).collect()
}

fn paths(l: &Value, id: &str) -> Vec<String> {
    l["configById"][id]["paths"].as_array().unwrap_or_else(|| panic!("no panel {id}")).iter().map(|p| p["value"].as_str().unwrap().to_owned()).collect()
}

fn plots(l: &Value) -> Vec<String> {
    l["configById"].as_object().unwrap().keys().filter(|k| k.starts_with("Plot!")).cloned().collect()
}

#[test]
fn three_arms_get_one_utilisation_and_one_power_plot() {
    let l = layout(&names(3));
    assert_eq!(paths(&l, "Plot!utilisation"), ["/arm/a0/state.utilisation", "/arm/a1/state.utilisation", "/arm/a2/state.utilisation", "1"]);
    // Powers alone, so their own range shows them (the caps, 6x larger here, would flatten
    // them; the cap is the utilisation plot's line at 1).
    assert_eq!(paths(&l, "Plot!power"), ["/arm/a0/state.power", "/arm/a1/state.power", "/arm/a2/state.power"]);
    assert_eq!(paths(&l, "Plot!cap_scale"), ["/distribution.cap_scale_needed", "1"]);
    // Quantities spanning decades on log10 axes (Lichtblick's y ticks have 3 decimals, so
    // values under 1e-3 would draw flat on a linear axis).
    assert_eq!(paths(&l, "Plot!solve_time"), ["/distribution.solve_time_us.@log10", "/distribution.solve_time_median_us.@log10"]);
    assert_eq!(paths(&l, "Plot!tracking"), ["/object.position_error_m.@log10", "/object.orientation_error_rad.@log10"]);
    assert_eq!(paths(&l, "Plot!validation"), ["/validation.wrench_rel_error.@log10", "/validation.object_wrench_rel_error.@log10"]);
    assert_eq!(paths(&l, "Plot!joint_limits"), ["/distribution.joints_at_limit_count"]);
    assert_eq!(plots(&l).len(), 2 + PLOT_TITLES.len());
    // Named arms (not only aK) are taken as given.
    let odd = layout(&["left".to_string(), "right".to_string(), "top".to_string()]);
    assert_eq!(paths(&odd, "Plot!power")[2], "/arm/top/state.power");
}

#[test]
fn an_eight_arm_ring_gets_a_plot_per_group_of_four() {
    let l = layout(&names(8));
    assert!(l["configById"]["Plot!utilisation"].is_null() && l["configById"]["Plot!power"].is_null());
    assert_eq!(paths(&l, "Plot!utilisation_1")[..4], ["/arm/a0/state.utilisation", "/arm/a1/state.utilisation", "/arm/a2/state.utilisation", "/arm/a3/state.utilisation"]);
    assert_eq!(paths(&l, "Plot!utilisation_2")[3], "/arm/a7/state.utilisation");
    assert_eq!(paths(&l, "Plot!utilisation_2")[4], "1");
    assert_eq!(paths(&l, "Plot!power_2"), ["/arm/a4/state.power", "/arm/a5/state.power", "/arm/a6/state.power", "/arm/a7/state.power"]);
    assert_eq!(l["configById"]["Plot!power_2"]["lichtblickPanelTitle"], "Power per arm (tau^T W tau), a4 to a7");
    // Five arms: a group of four and a group of one.
    let five = layout(&names(5));
    assert_eq!(paths(&five, "Plot!utilisation_2"), ["/arm/a4/state.utilisation", "1"]);
    assert_eq!(five["configById"]["Plot!utilisation_2"]["title"], "Utilisation power / cap, a4");
    // The other panels do not depend on the arms.
    let three = layout(&names(3));
    for id in ["3D!coload", "Plot!cap_scale", "Plot!solve_time", "Plot!tracking", "Plot!validation"] {
        assert_eq!(l["configById"][id], three["configById"][id], "{id}");
    }
    // Every arm's utilisation and power are plotted once.
    let all = series_paths(&l);
    for k in 0..8 {
        for f in ["utilisation", "power"] {
            assert_eq!(all.iter().filter(|p| **p == format!("/arm/a{k}/state.{f}")).count(), 1, "a{k} {f}");
        }
    }
}

#[test]
fn every_panel_has_a_unique_title_under_every_key_and_an_auto_ranged_axis() {
    for n in [3, 8] {
        let l = layout(&names(n));
        let mut titles = Vec::new();
        for id in plots(&l) {
            let p = &l["configById"][&id];
            let title = p["title"].as_str().unwrap_or_else(|| panic!("{id}: no title"));
            assert!(!title.is_empty());
            for key in ["foxglovePanelTitle", "lichtblickPanelTitle"] {
                assert_eq!(p[key], title, "{id} {key}");
            }
            // No fixed bounds: each plot ranges over its own data.
            for key in ["minYValue", "maxYValue"] {
                assert!(p[key].is_null(), "{id} has {key}");
            }
            titles.push(title.to_owned());
        }
        let mut unique = titles.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), titles.len(), "{titles:?}");
        for (id, title) in PLOT_TITLES {
            assert_eq!(l["configById"][id]["lichtblickPanelTitle"], title, "{id}");
        }
        let td = &l["configById"]["3D!coload"];
        assert_eq!(td["foxglovePanelTitle"], td["lichtblickPanelTitle"]);
        assert!(td["foxglovePanelTitle"].is_string());
        // Transform preloading on: Lichtblick's "Transform topics detected" alert is for
        // 3D panels with transform topics and preloading off.
        assert_eq!(td["scene"]["transforms"]["enablePreloading"], true);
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
}

#[test]
fn reference_lines_are_numbers_and_not_message_paths() {
    let l = layout(&names(3));
    let all = series_paths(&l);
    assert!(!all.iter().any(|p| p == "1"), "{all:?}");
    assert!(all.contains(&"/tf".to_string()) || all.contains(&"/scene/static".to_string()));
    for p in &all {
        assert!(p.starts_with('/'), "{p}");
    }
}

#[test]
fn the_shipped_layout_is_the_generators_for_tri_arm() {
    // The demo's arms are capped and torque-limited (their motors' force ranges).
    let text = layout_text(&names(3).iter().map(|a| coload::record::LayoutArm { name: a.clone(), capped: true, limited: true }).collect::<Vec<_>>());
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

#[test]
fn torque_limited_arms_get_a_torque_utilisation_plot_and_uncapped_arms_no_utilisation() {
    use coload::record::{LayoutArm, layout_for};
    let arm = |name: &str, capped, limited| LayoutArm { name: name.to_owned(), capped, limited };
    // a1 uncapped, a0 and a2 limited.
    let l = layout_for(&[arm("a0", true, true), arm("a1", false, false), arm("a2", true, true)]);
    assert_eq!(paths(&l, "Plot!utilisation"), ["/arm/a0/state.utilisation", "/arm/a2/state.utilisation", "1"]);
    assert_eq!(paths(&l, "Plot!power"), ["/arm/a0/state.power", "/arm/a1/state.power", "/arm/a2/state.power"]);
    assert_eq!(paths(&l, "Plot!torque_utilisation"), ["/arm/a0/state.torque_utilisation", "/arm/a2/state.torque_utilisation", "1"]);
    assert_eq!(l["configById"]["Plot!torque_utilisation"]["lichtblickPanelTitle"], "Torque utilisation max |tau_j| / limit");
    // An arm keeps its colour across plots: a2 is the third colour in the power plot and in the
    // torque plot, where it is the second series.
    let colour = |id: &str, k: usize| l["configById"][id]["paths"][k]["color"].as_str().unwrap().to_owned();
    assert_eq!(colour("Plot!power", 2), colour("Plot!torque_utilisation", 1));
    assert_ne!(colour("Plot!power", 0), colour("Plot!power", 2));
    // No limits anywhere: no torque plot (the default layout).
    assert!(layout(&names(3))["configById"]["Plot!torque_utilisation"].is_null());
    // Eight arms, limits on a5 only: a torque plot for the second group alone.
    let eight: Vec<LayoutArm> = (0..8).map(|k| arm(&format!("a{k}"), true, k == 5)).collect();
    let l = layout_for(&eight);
    assert!(l["configById"]["Plot!torque_utilisation_1"].is_null());
    assert_eq!(paths(&l, "Plot!torque_utilisation_2"), ["/arm/a5/state.torque_utilisation", "1"]);
}
