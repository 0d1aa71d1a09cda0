//! Plain-text tables of a [`Distribution`]: one row per arm with its power, cap and utilisation.

use std::fmt::Write;

use crate::distributor::Distribution;

/// A fixed-width text table of `d`, for a terminal.
///
/// Columns: arm, power `P_k = tau^T W tau`, cap `P_k,max`, utilisation `P_k / P_k,max`,
/// `|f|` (N) and `|n|` (N m) of the grasp wrench at `O` (m = 6; for other m the norm of the
/// whole wrench), the internal-wrench norm, and the largest torque-limit utilisation.
pub fn distribution_table(d: &Distribution) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "method {}   status {}   iterations {}   solve time {:.1} us",
        d.method,
        d.status,
        d.iterations,
        d.solve_time_ns as f64 / 1e3
    );
    let m = d.wrenches.nrows();
    let _ = writeln!(
        s,
        "{:<12} {:>12} {:>12} {:>8} {:>11} {:>11} {:>11} {:>9}",
        "arm",
        "power",
        "cap",
        "util",
        if m == 6 { "|force| N" } else { "|wrench|" },
        if m == 6 { "|moment|" } else { "" },
        "|internal|",
        "torque%"
    );
    let rule = "-".repeat(93);
    let _ = writeln!(s, "{rule}");
    if d.powers.is_empty() {
        let _ = writeln!(s, "(no distribution)");
    }
    for (k, p) in d.powers.iter().enumerate() {
        let cap = d.power_caps[k];
        let util = cap.map(|c| if c > 0.0 { format!("{:.1}%", 100.0 * p / c) } else { "-".into() });
        let col = d.wrenches.column(k);
        let (a, b) = if m == 6 {
            (col.rows(0, 3).norm(), Some(col.rows(3, 3).norm()))
        } else {
            (col.norm(), None)
        };
        let _ = writeln!(
            s,
            "{:<12} {:>12.6} {:>12} {:>8} {:>11.4} {:>11} {:>11.4} {:>9}",
            d.arms[k],
            p,
            cap.map_or("-".into(), |c| format!("{c:.6}")),
            util.unwrap_or_else(|| "-".into()),
            a,
            b.map_or(String::new(), |b| format!("{b:.4}")),
            d.internal_wrench_norm.get(k).copied().unwrap_or(0.0),
            d.torque_utilisation[k].map_or("-".into(), |u| format!("{:.1}%", 100.0 * u)),
        );
    }
    let _ = writeln!(s, "{rule}");
    let _ = writeln!(s, "{:<12} {:>12.6}", "total", d.total_power);
    if let Some(sc) = d.cap_scale_needed {
        let verdict = if sc <= 1.0 + 1e-9 { "caps feasible" } else { "caps INFEASIBLE" };
        let _ = writeln!(s, "cap scale needed s* = {sc:.6} ({verdict})");
    }
    if !d.active_set_names.is_empty() {
        let _ = writeln!(s, "active: {}", d.active_set_names.join(", "));
    }
    for n in &d.notes {
        let _ = writeln!(s, "note: {n}");
    }
    s
}
