//! [`layout`]: the Foxglove layout of a run (`DIR/layout.json`), made for the run's own arms.
//!
//! Panels (the same as the shipped demo layout `foxglove/layout.json`, which is this
//! function's output for the arms `a0`, `a1`, `a2`; a test keeps them equal), each plot on
//! its own auto-ranged y axis (no fixed bounds), against log time:
//!
//! - `3D!coload`: `/scene/static` moved by `/tf`, `/viz/ellipsoids`, `/viz/wrenches`
//!   (transform preloading on, so scrubbing shows the exact pose and the viewer does not ask);
//! - `Plot!utilisation`: per capped arm `/arm/<name>/state.utilisation` (`power / cap`, no
//!   unit) and a dashed reference line at 1 (the cap);
//! - `Plot!power`: per arm `.power` (units of `tau^T W tau`) alone, on its own axis (the caps,
//!   often several times the powers, would squeeze them flat: the cap is the utilisation
//!   plot's line at 1, and the value is in the message beside the power, `.power_cap`);
//! - `Plot!torque_utilisation` (when any arm has joint torque limits): per limited arm
//!   `/arm/<name>/state.torque_utilisation` (the largest `|tau_j| / tau_j,max`, no unit) and
//!   the line at 1 (the limit);
//! - with more than [`ARMS_PER_PLOT`] arms, one plot of each kind per group of that many arms,
//!   in the order given: `Plot!utilisation_1`, `Plot!power_1`, ...;
//! - `Plot!cap_scale`: `/distribution.cap_scale_needed` (`s*`) and the line at 1 (`s* > 1`:
//!   no distribution meets the caps);
//! - `Plot!solve_time`: `/distribution.solve_time_us` (us) and `.solve_time_median_us`, the
//!   median so far (it settles at the run's median);
//! - `Plot!tracking`: `/object.position_error_m` (m) and `.orientation_error_rad` (rad);
//! - `Plot!validation`: `/validation.wrench_rel_error` and `.object_wrench_rel_error`;
//! - `Plot!joint_limits`: `/distribution.joints_at_limit_count`, the arm joints whose
//!   MuJoCo joint-limit constraint pushes at the tick (the names are in `.joints_at_limit`):
//!   nonzero explains planned-vs-transmitted wrench errors (the `joint_limit` warning).
//!
//! Panel titles are written three ways: `title` (older files), `foxglovePanelTitle`
//! (Foxglove) and `lichtblickPanelTitle` (Lichtblick); each viewer reads its own key. A
//! series whose `value` is a number is a horizontal reference line in both viewers.

use serde_json::{Value, json};

/// Arms per utilisation plot and per power plot: more arms get one plot per group.
pub const ARMS_PER_PLOT: usize = 4;

/// Panel id and title of every plot that does not depend on the arms, in layout order.
pub const PLOT_TITLES: [(&str, &str); 5] = [
    ("Plot!cap_scale", "Cap scale needed s* (over 1: caps infeasible)"),
    ("Plot!solve_time", "log10 solve time (us) and its median"),
    ("Plot!tracking", "log10 tracking error (m, rad)"),
    ("Plot!validation", "log10 relative residuals (wrench, model vs MuJoCo)"),
    ("Plot!joint_limits", "Joints at a range limit (MuJoCo's limit constraint active)"),
];

/// Colour of the reference lines (the cap at 1).
const LIMIT_COLOR: &str = "#e03131";

/// Colours of the arms in the arm plots: an arm keeps its colour in every plot of its group
/// (Foxglove's own palette colours by position in each plot, and the torque-utilisation plot
/// lists only the limited arms).
const ARM_COLORS: [&str; ARMS_PER_PLOT] = ["#4e98e2", "#f5774d", "#2f9e44", "#ae3ec9"];

/// One plotted series: message path and legend label.
fn series(path: &str, label: &str) -> Value {
    json!({"value": path, "enabled": true, "timestampMethod": "receiveTime", "label": label})
}

/// [`series`] in a colour, `line` px wide.
fn coloured(path: &str, label: &str, color: &str, line: f64) -> Value {
    json!({"value": path, "enabled": true, "timestampMethod": "receiveTime", "label": label, "color": color, "lineSize": line})
}

/// What the layout needs to know of an arm.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LayoutArm {
    /// The arm's name in the scene (`a0`).
    pub name: String,
    /// Whether the arm has a power cap (its `.power_cap` and `.utilisation` are recorded).
    pub capped: bool,
    /// Whether the arm has joint torque limits (its `.torque_utilisation` is recorded).
    pub limited: bool,
}

impl LayoutArm {
    /// A capped arm without torque limits.
    pub fn capped(name: &str) -> Self {
        Self { name: name.to_owned(), capped: true, limited: false }
    }
}

/// A dashed horizontal line at `value`.
fn reference(value: f64, label: &str) -> Value {
    json!({"value": value.to_string(), "enabled": true, "timestampMethod": "receiveTime", "label": label, "color": LIMIT_COLOR})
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
        "legendDisplay": "left",
        "showPlotValuesInLegend": false,
        "isSynced": true,
        "xAxisVal": "timestamp",
        "sidebarDimension": 128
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
        "scene": {"enableStats": false, "transforms": {"showLabel": false, "axisScale": 0.4, "lineWidth": 0, "enablePreloading": true}},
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

/// The utilisation, power and torque-utilisation plots: `(id, title, series)`, one set per
/// group of [`ARMS_PER_PLOT`] arms.
fn arm_plots(arms: &[LayoutArm]) -> Vec<(String, String, Vec<Value>)> {
    let groups: Vec<&[LayoutArm]> = arms.chunks(ARMS_PER_PLOT).collect();
    let mut out = Vec::new();
    for (g, group) in groups.iter().enumerate() {
        let (suffix, which) = if groups.len() == 1 {
            (String::new(), String::new())
        } else {
            (format!("_{}", g + 1), format!(", {}", if group.len() == 1 { group[0].name.clone() } else { format!("{} to {}", group[0].name, group[group.len() - 1].name) }))
        };
        let colour = |i: usize| ARM_COLORS[i % ARM_COLORS.len()];
        let mut util: Vec<Value> = group.iter().enumerate().filter(|(_, a)| a.capped).map(|(i, a)| coloured(&format!("/arm/{}/state.utilisation", a.name), &a.name, colour(i), 1.5)).collect();
        util.push(reference(1.0, "cap"));
        let power: Vec<Value> = group.iter().enumerate().map(|(i, a)| coloured(&format!("/arm/{}/state.power", a.name), &a.name, colour(i), 1.5)).collect();
        out.push((format!("Plot!utilisation{suffix}"), format!("Utilisation power / cap{which}"), util));
        out.push((format!("Plot!power{suffix}"), format!("Power per arm (tau^T W tau){which}"), power));
        if group.iter().any(|a| a.limited) {
            let mut t: Vec<Value> = group.iter().enumerate().filter(|(_, a)| a.limited).map(|(i, a)| coloured(&format!("/arm/{}/state.torque_utilisation", a.name), &a.name, colour(i), 1.5)).collect();
            t.push(reference(1.0, "limit"));
            out.push((format!("Plot!torque_utilisation{suffix}"), format!("Torque utilisation max |tau_j| / limit{which}"), t));
        }
    }
    out
}

/// A column of panels, equal heights.
fn column(ids: &[String]) -> Value {
    match ids {
        [] => Value::Null,
        [one] => Value::String(one.clone()),
        [first, rest @ ..] => json!({
            "direction": "column",
            "first": first,
            "second": column(rest),
            "splitPercentage": 100.0 / ids.len() as f64
        }),
    }
}

/// The layout for a run whose arms are `arms` (names as in the scene, e.g. `a0`..`a7`), every
/// one capped and none torque-limited: [`layout_for`].
pub fn layout(arms: &[String]) -> Value {
    layout_for(&arms.iter().map(|a| LayoutArm::capped(a)).collect::<Vec<_>>())
}

/// The layout for a run whose arms are `arms`, as a JSON value to write to `DIR/layout.json`
/// (Foxglove: *Layout* > *Import from file*). The 3D panel takes the left half; the plots fill
/// two columns on the right (the arm plots first).
pub fn layout_for(arms: &[LayoutArm]) -> Value {
    let fixed = [
        vec![series("/distribution.cap_scale_needed", "s*"), reference(1.0, "1")],
        vec![series("/distribution.solve_time_us.@log10", "solve"), series("/distribution.solve_time_median_us.@log10", "median")],
        vec![series("/object.position_error_m.@log10", "pos (m)"), series("/object.orientation_error_rad.@log10", "rot (rad)")],
        vec![series("/validation.wrench_rel_error.@log10", "wrench"), series("/validation.object_wrench_rel_error.@log10", "w_obj")],
        vec![series("/distribution.joints_at_limit_count", "joints")],
    ];
    let mut plots = arm_plots(arms);
    for ((id, title), p) in PLOT_TITLES.iter().zip(fixed) {
        plots.push(((*id).to_owned(), (*title).to_owned(), p));
    }
    let mut config = serde_json::Map::new();
    config.insert("3D!coload".into(), three_d());
    let mut ids = Vec::new();
    for (id, title, p) in plots {
        config.insert(id.clone(), plot(&title, p));
        ids.push(id);
    }
    let (left, right) = ids.split_at(ids.len().div_ceil(2));
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "linkedGlobalVariables": [],
        "playbackConfig": {"speed": 1},
        "layout": {
            "direction": "row",
            "first": "3D!coload",
            "second": {"direction": "row", "first": column(left), "second": column(right), "splitPercentage": 50},
            "splitPercentage": 50
        }
    })
}

/// Every message path the layout's plots read (`/topic.field...`, reference lines left out),
/// in layout order, and the 3D panel's topics (as bare `/topic`).
pub fn series_paths(layout: &Value) -> Vec<String> {
    let mut out = Vec::new();
    let Some(config) = layout["configById"].as_object() else { return out };
    for (id, panel) in config {
        if let Some(topics) = panel["topics"].as_object().filter(|_| id.starts_with("3D!")) {
            out.extend(topics.keys().cloned());
        }
        for p in panel["paths"].as_array().into_iter().flatten() {
            if let Some(v) = p["value"].as_str().filter(|v| v.trim().parse::<f64>().is_err()) {
                out.push(v.to_owned());
            }
        }
    }
    out
}

/// [`layout_for`] as the text written to a file: pretty JSON with a final newline.
pub fn layout_text(arms: &[LayoutArm]) -> String {
    let mut s = serde_json::to_string_pretty(&layout_for(arms)).expect("a JSON value always serialises");
    s.push('\n');
    s
}
