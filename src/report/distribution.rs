//! The plain-text table of a [`Distribution`]: one row per arm with its power, cap and
//! utilisation (drawn with [`super::table::Table`]).

use std::fmt::Write;

use super::table::{Column, Table, or_dash};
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
    let table = Table::new([
        Column::left(12),
        Column::right(12),
        Column::right(12),
        Column::right(8),
        Column::right(11),
        Column::right(11),
        Column::right(11),
        Column::right(9),
    ]);
    let (wrench_head, moment_head) = if m == 6 { ("|force| N", "|moment|") } else { ("|wrench|", "") };
    table.row(&mut s, &[&"arm", &"power", &"cap", &"util", &wrench_head, &moment_head, &"|internal|", &"torque%"]);
    s.push_str(&table.rule());
    if d.powers.is_empty() {
        let _ = writeln!(s, "(no distribution)");
    }
    for (k, p) in d.powers.iter().enumerate() {
        let cap = d.power_caps[k];
        let util = or_dash(cap.filter(|c| *c > 0.0), |c| format!("{:.1}%", 100.0 * p / c));
        let col = d.wrenches.column(k);
        let (a, b) = if m == 6 {
            (col.rows(0, 3).norm(), Some(col.rows(3, 3).norm()))
        } else {
            (col.norm(), None)
        };
        table.row(
            &mut s,
            &[
                &d.arms[k],
                &format!("{p:.6}"),
                &or_dash(cap, |c| format!("{c:.6}")),
                &util,
                &format!("{a:.4}"),
                &b.map_or(String::new(), |b| format!("{b:.4}")),
                &format!("{:.4}", d.internal_wrench_norm.get(k).copied().unwrap_or(0.0)),
                &or_dash(d.torque_utilisation[k], |u| format!("{:.1}%", 100.0 * u)),
            ],
        );
    }
    s.push_str(&table.rule());
    table.row(&mut s, &[&"total", &format!("{:.6}", d.total_power)]);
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
