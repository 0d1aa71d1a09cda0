//! [`layout`]: the Foxglove layout of a run (`DIR/layout.json`), made for the run's own arms.
//!
//! Panels (the same as the shipped demo layout `foxglove/layout.json`, which is this
//! function's output for the arms `a0`, `a1`, `a2`; a test keeps them equal):
//!
//! - `3D!coload`: `/scene/static` moved by `/tf`, `/viz/ellipsoids`, `/viz/wrenches`;
//! - `Plot!power`: per arm `/arm/<name>/state.power` and `.power_cap` (units of `tau^T W tau`),
//!   two series per arm, in the order given;
//! - `Plot!tracking`: `/object.position_error_m` (m) and `.orientation_error_rad` (rad);
//! - `Plot!solver`: `/distribution.solve_time_ns` (ns) and `.cap_scale_needed` (`s*`);
//! - `Plot!validation`: `/validation.wrench_rel_error` and `.object_wrench_rel_error`.
//!
//! Panel titles are written three ways: `title` (older files), `foxglovePanelTitle`
//! (Foxglove) and `lichtblickPanelTitle` (Lichtblick); each viewer reads its own key.

use serde_json::{Value, json};

/// Panel id and title of every plot, in layout order.
pub const PLOT_TITLES: [(&str, &str); 4] = [
    ("Plot!power", "Power against cap (tau^T W tau)"),
    ("Plot!tracking", "Tracking error (m, rad)"),
    ("Plot!solver", "Distributor solve time (ns) and cap scale needed"),
    ("Plot!validation", "Planned vs transmitted wrench, model vs MuJoCo (relative)"),
];

/// One plotted series: message path and legend label.
fn series(path: &str, label: &str) -> Value {
    json!({"value": path, "enabled": true, "timestampMethod": "receiveTime", "label": label})
}

fn plot(title: &str, paths: Vec<Value>) -> Value {
    json!({
        "title": title,
        "foxglovePanelTitle": title,
        "lichtblickPanelTitle": title,
        "paths": paths,
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "showLegend": true,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": false,
        "isSynced": true,
        "xAxisVal": "timestamp",
        "sidebarDimension": 240
    })
}

fn three_d() -> Value {
    json!({
        "foxglovePanelTitle": "Scene, force ellipsoids and wrenches",
        "lichtblickPanelTitle": "Scene, force ellipsoids and wrenches",
        "cameraState": {
            "perspective": true, "distance": 2.6, "phi": 55, "thetaOffset": 35,
            "targetOffset": [0, 0, 0.35], "target": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
            "fovy": 45, "near": 0.01, "far": 100
        },
        "followMode": "follow-none",
        "followTf": "world",
        "scene": {"enableStats": false, "transforms": {"showLabel": false, "axisScale": 0.4}},
        "transforms": {},
        "topics": {
            "/scene/static": {"visible": true},
            "/viz/ellipsoids": {"visible": true},
            "/viz/wrenches": {"visible": true}
        },
        "layers": {
            "grid": {"layerId": "foxglove.Grid", "visible": true, "frameId": "world", "size": 3,
                     "divisions": 30, "position": [0, 0, 0], "rotation": [0, 0, 0], "color": "#248eff40"}
        },
        "publish": {"type": "point", "poseTopic": "/move_base_simple/goal", "pointTopic": "/clicked_point",
                    "poseEstimateTopic": "/initialpose"},
        "imageMode": {}
    })
}

/// The layout for a run whose arms are `arms` (names as in the scene, e.g. `a0`..`a7`), as a
/// JSON value to write to `DIR/layout.json` (Foxglove: *Layout* > *Import from file*).
pub fn layout(arms: &[String]) -> Value {
    let power: Vec<Value> = arms
        .iter()
        .flat_map(|a| {
            let topic = format!("/arm/{a}/state");
            [
                series(&format!("{topic}.power"), &format!("{a} power")),
                series(&format!("{topic}.power_cap"), &format!("{a} cap")),
            ]
        })
        .collect();
    let paths = [
        power,
        vec![
            series("/object.position_error_m", "position (m)"),
            series("/object.orientation_error_rad", "orientation (rad)"),
        ],
        vec![
            series("/distribution.solve_time_ns", "solve time (ns)"),
            series("/distribution.cap_scale_needed", "s*"),
        ],
        vec![
            series("/validation.wrench_rel_error", "wrenches"),
            series("/validation.object_wrench_rel_error", "w_obj vs mj_inverse"),
        ],
    ];
    let mut config = serde_json::Map::new();
    config.insert("3D!coload".into(), three_d());
    for ((id, title), p) in PLOT_TITLES.iter().zip(paths) {
        config.insert((*id).into(), plot(title, p));
    }
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "linkedGlobalVariables": [],
        "playbackConfig": {"speed": 1},
        "layout": {
            "direction": "row",
            "first": "3D!coload",
            "second": {
                "direction": "column",
                "first": {"direction": "column", "first": "Plot!power", "second": "Plot!tracking", "splitPercentage": 55},
                "second": {"direction": "column", "first": "Plot!solver", "second": "Plot!validation", "splitPercentage": 50},
                "splitPercentage": 55
            },
            "splitPercentage": 55
        }
    })
}

/// [`layout`] as the text written to a file: pretty JSON with a final newline.
pub fn layout_text(arms: &[String]) -> String {
    let mut s = serde_json::to_string_pretty(&layout(arms)).expect("a JSON value always serialises");
    s.push('\n');
    s
}
