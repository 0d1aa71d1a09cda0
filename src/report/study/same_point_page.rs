//! The report's section "Methods at the same point" ([`super::same_point`]) and the caps
//! claims ([`super::claims`]), as Markdown and HTML. The claims are also written, one per
//! line, to `claims.json` for scripts and tests.

use std::fmt::Write as _;

use serde_json::json;

use super::claims::{Claim, ENERGY_TOL, Verdict};
use super::same_point::{Comparison, FLOOR, MIN_POWER_CAPPED, table};
use super::table::{Table, html_escape};

/// The section's content.
#[derive(Debug, Clone)]
pub struct Section {
    pub comparisons: Vec<Comparison>,
    pub claims: Vec<Claim>,
}

impl Section {
    fn intro() -> String {
        format!(
            "Runs whose points differ only in the method, among the methods that minimise power under the caps ({}), each compared with the first run of its point: the largest per-tick relative difference of every arm's power tau'W tau over the ticks of both series (|P - P_ref| / max(P, P_ref, {FLOOR:e} of the arm's peak)), and the relative difference of total energy. The claims below are checked on every run; tolerance {ENERGY_TOL:e} relative.",
            MIN_POWER_CAPPED.join(", ")
        )
    }

    fn table(&self) -> Table {
        table(&self.comparisons)
    }

    /// The section in Markdown (from its `##` heading).
    pub fn markdown(&self) -> String {
        let mut o = String::from("## Methods at the same point\n\n");
        let _ = writeln!(o, "{}\n", Self::intro());
        for c in &self.claims {
            let _ = writeln!(o, "- **{}**: {} ({} checked; {})", c.verdict.text(), c.claim, c.checked, c.worst);
        }
        o.push('\n');
        if self.comparisons.is_empty() {
            o.push_str("No two min-power capped runs share a point.\n\n");
        } else {
            let _ = writeln!(o, "{}", self.table().markdown());
        }
        o
    }

    /// The section in HTML (from its `<h2>`).
    pub fn html(&self) -> String {
        let mut o = String::from("<h2 id=\"methods-at-the-same-point\">Methods at the same point</h2>\n");
        let _ = writeln!(o, "<p>{}</p>\n<ul>", html_escape(&Self::intro()));
        for c in &self.claims {
            let class = match c.verdict {
                Verdict::Held => "held",
                Verdict::NotHeld => "not-held",
                Verdict::NotApplicable => "na",
            };
            let _ = writeln!(
                o,
                "<li class=\"claim {class}\"><strong>{}</strong>: {} ({} checked; {})</li>",
                html_escape(c.verdict.text()),
                html_escape(&c.claim),
                c.checked,
                html_escape(&c.worst)
            );
        }
        o.push_str("</ul>\n");
        if self.comparisons.is_empty() {
            o.push_str("<p>No two min-power capped runs share a point.</p>\n");
        } else {
            o.push_str(&self.table().html());
        }
        o
    }

    /// `claims.json`: `{"claims": [{claim, verdict, worst, checked}], "comparisons": [...]}`;
    /// `verdict` is `held`, `not_held` or `not_applicable`.
    pub fn json(&self) -> String {
        let claims: Vec<_> = self
            .claims
            .iter()
            .map(|c| {
                let v = match c.verdict {
                    Verdict::Held => "held",
                    Verdict::NotHeld => "not_held",
                    Verdict::NotApplicable => "not_applicable",
                };
                json!({"claim": c.claim, "verdict": v, "worst": c.worst, "checked": c.checked})
            })
            .collect();
        let comparisons: Vec<_> = self
            .comparisons
            .iter()
            .map(|c| {
                let power: serde_json::Map<String, serde_json::Value> = c.power.iter().map(|(a, d)| (a.clone(), d.map_or(serde_json::Value::Null, serde_json::Value::from))).collect();
                json!({"reference": c.reference, "reference_method": c.reference_method, "compared": c.other, "compared_method": c.other_method,
                       "ticks": c.ticks, "power_max_rel_diff": power, "energy_rel_diff": c.energy})
            })
            .collect();
        let mut s = serde_json::to_string_pretty(&json!({"claims": claims, "comparisons": comparisons})).unwrap_or_default();
        s.push('\n');
        s
    }
}
