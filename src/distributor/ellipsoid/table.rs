//! [`render_table`]: an [`EllipsoidReport`] as a plain-text table for people.

use std::fmt::Write as _;

use super::{Ellipsoid, EllipsoidReport};

/// A plain-text table for people: one row per arm (joints, `W_s`, manipulability and force
/// volumes, largest/smallest semi-axes of each, condition number), then the team row (`W_m`,
/// `V_mm`, `V_mf`, semi-axes, axis ratio `cond(M)^{1/2}`), then `alpha`'s power and the caps.
pub fn render_table(report: &EllipsoidReport) -> String {
    let mut s = String::new();
    let e = |x: f64| format!("{x:.4e}");
    let name_w = report
        .arms
        .iter()
        .map(|a| a.name.len())
        .chain([4])
        .max()
        .unwrap_or(4);
    let _ = writeln!(
        s,
        "ellipsoids (1)-(20), m = {}, D(m) = {:.6}; W_m = det(M)^-1/2 (erratum)",
        report.m, report.unit_ball_volume
    );
    let _ = writeln!(
        s,
        "{:<name_w$}  {:>3}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}",
        "arm",
        "n",
        "W_s|W_m",
        "V_manip",
        "V_force",
        "manip max",
        "manip min",
        "force max",
        "force min",
        "cond"
    );
    let row = |s: &mut String,
               name: &str,
               n: usize,
               w: f64,
               me: &Ellipsoid,
               fe: &Ellipsoid,
               cond: f64| {
        let _ = writeln!(
            s,
            "{:<name_w$}  {:>3}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}",
            name,
            n,
            e(w),
            e(me.volume),
            e(fe.volume),
            e(me.semi_axes.max()),
            e(me.semi_axes.min()),
            e(fe.semi_axes.max()),
            e(fe.semi_axes.min()),
            e(cond)
        );
    };
    for a in &report.arms {
        row(
            &mut s,
            &a.name,
            a.joints,
            a.measure_ws,
            &a.manipulability,
            &a.force,
            a.condition,
        );
    }
    let t = &report.team;
    let joints = report.arms.iter().map(|a| a.joints).sum();
    row(
        &mut s,
        "team",
        joints,
        t.measure_wm,
        &t.manipulability,
        &t.force,
        t.manipulability.axis_ratio(),
    );
    let _ = writeln!(
        s,
        "manip semi-axes: twist per unit joint-speed norm; force semi-axes: force-like units per \
         unit power^1/2; team cond = cond(M)^1/2"
    );
    let _ = writeln!(
        s,
        "alpha^T M^-1 alpha = {} (28), residual power = {}, least total power = {}",
        e(t.alpha_power),
        e(t.residual_power),
        e(t.min_total_power)
    );
    let caps: Vec<String> = report
        .arms
        .iter()
        .filter_map(|a| {
            a.effective_cap.map(|c| {
                let vol = a
                    .force_at_cap
                    .as_ref()
                    .map_or("-".to_string(), |f| e(f.volume));
                format!(
                    "{}: cap {} effective {} volume {}",
                    a.name,
                    e(a.power_cap.unwrap_or(c)),
                    e(c),
                    vol
                )
            })
        })
        .collect();
    if !caps.is_empty() {
        let _ = writeln!(s, "force ellipsoids at the caps: {}", caps.join("; "));
    }
    if let Some(tc) = t.total_cap {
        let vol = t
            .force_at_total_cap
            .as_ref()
            .map_or("-".to_string(), |f| e(f.volume));
        let _ = writeln!(
            s,
            "team force ellipsoid at total cap {}: volume {} (outer bound of the feasible alpha)",
            e(tc),
            vol
        );
    }
    s
}
