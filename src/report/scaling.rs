//! `coload scaling`: each method's solve time against the number of arms N, on seeded random
//! problems ([`crate::distributor::random::capped_problem`], the benchmarks' generator: m = 6,
//! 6 joints per arm, caps binding on every third arm).
//!
//! For each method and N, `samples` problems (seeds `seed, seed + 1, ...`) are solved on one
//! [`Distributor`] kept across them (the control loop's usage), after `warmup` untimed solves
//! of the first problem; the time of a solve is the distribution's own `solve_time_ns` (the
//! library measures it once, around the method). Medians and 99th percentiles are of those
//! samples (nearest rank). `paper` visits up to 2^N subsets of the capped arms (THEORY.md,
//! the active-set algorithm): it runs up to `paper_max_arms` (the distributor's setting,
//! default 12) and its larger N are rows marked skipped, with the reason.
//!
//! Wall-clock figures depend on the machine (machines differ 2-3x): compare the ratios
//! between methods of one run, not figures across machines.

use std::fmt::Write as _;

use crate::distributor::random::capped_problem;
use crate::distributor::{Distributor, InputError, Method, Settings, Status};

/// What to measure.
#[derive(Debug, Clone)]
pub struct ScalingOptions {
    /// Methods, in the order of the output.
    pub methods: Vec<Method>,
    /// Numbers of arms (each >= 1).
    pub arms: Vec<usize>,
    /// Problems per method and N (>= 1).
    pub samples: usize,
    /// Untimed solves before the samples.
    pub warmup: usize,
    /// Seed of the first problem.
    pub seed: u64,
    /// The distributor's settings (`paper_max_arms` bounds `paper`).
    pub settings: Settings,
}

impl Default for ScalingOptions {
    fn default() -> Self {
        ScalingOptions {
            methods: Method::ALL.to_vec(),
            arms: vec![3, 4, 8, 16, 32, 64],
            samples: 200,
            warmup: 20,
            seed: 1,
            settings: Settings::default(),
        }
    }
}

/// One method at one N.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScalingRow {
    pub method: String,
    pub arms: usize,
    /// Samples timed (0 when skipped).
    pub samples: usize,
    /// Median, 99th percentile and smallest solve time (ns); `None` when skipped.
    pub median_ns: Option<u64>,
    pub p99_ns: Option<u64>,
    pub min_ns: Option<u64>,
    /// Samples whose status was not `optimal` (infeasible caps, singular, iteration limit).
    pub not_optimal: usize,
    /// Why the row was not measured.
    pub skipped: Option<String>,
}

/// Nearest-rank percentile `q` in [0, 1] of sorted `v` (non-empty).
fn percentile(v: &[u64], q: f64) -> u64 {
    let rank = (q * v.len() as f64).ceil().max(1.0) as usize;
    v[rank.min(v.len()) - 1]
}

/// Measure every method at every N (module docs). `progress` is called after each row with
/// (rows done, rows in all).
///
/// # Errors
/// [`InputError`] when the generator's problem is refused (N past the distributor's limits).
pub fn measure(opts: &ScalingOptions, mut progress: impl FnMut(usize, usize)) -> Result<Vec<ScalingRow>, InputError> {
    let total = opts.methods.len() * opts.arms.len();
    let mut rows = Vec::with_capacity(total);
    for &n in &opts.arms {
        let problems = (0..opts.samples.max(1))
            .map(|i| capped_problem(n, opts.seed.wrapping_add(i as u64)))
            .collect::<Result<Vec<_>, _>>()?;
        for &method in &opts.methods {
            let mut row = ScalingRow {
                method: method.as_str().to_owned(),
                arms: n,
                samples: 0,
                median_ns: None,
                p99_ns: None,
                min_ns: None,
                not_optimal: 0,
                skipped: None,
            };
            if method == Method::Paper && n > opts.settings.paper_max_arms {
                row.skipped = Some(format!(
                    "paper visits up to 2^N subsets; N = {n} is past paper_max_arms = {}",
                    opts.settings.paper_max_arms
                ));
            } else {
                let mut solver = Distributor::new(opts.settings.clone())?;
                for _ in 0..opts.warmup {
                    solver.solve(&problems[0], method)?;
                }
                let mut times = Vec::with_capacity(problems.len());
                for p in &problems {
                    let d = solver.solve(p, method)?;
                    if d.status != Status::Optimal {
                        row.not_optimal += 1;
                    }
                    times.push(d.solve_time_ns);
                }
                times.sort_unstable();
                row.samples = times.len();
                row.median_ns = Some(percentile(&times, 0.5));
                row.p99_ns = Some(percentile(&times, 0.99));
                row.min_ns = times.first().copied();
            }
            rows.push(row);
            progress(rows.len(), total);
        }
    }
    Ok(rows)
}

/// `rows` as CSV: `method,arms,samples,median_ns,p99_ns,min_ns,not_optimal,skipped` (empty
/// cells for skipped rows; the reason quoted).
pub fn to_csv(rows: &[ScalingRow]) -> String {
    let mut s = String::from("method,arms,samples,median_ns,p99_ns,min_ns,not_optimal,skipped\n");
    let cell = |x: Option<u64>| x.map_or(String::new(), |v| v.to_string());
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{}",
            r.method,
            r.arms,
            r.samples,
            cell(r.median_ns),
            cell(r.p99_ns),
            cell(r.min_ns),
            r.not_optimal,
            r.skipped.as_deref().map_or(String::new(), |x| format!("\"{}\"", x.replace('"', "\"\"")))
        );
    }
    s
}

/// A Markdown table: one row per N, per method its median (p99) in microseconds.
pub fn to_markdown(rows: &[ScalingRow], methods: &[Method], arms: &[usize]) -> String {
    let mut s = String::from("| N |");
    for m in methods {
        let _ = write!(s, " {} median (p99) us |", m.as_str());
    }
    s.push_str("\n|---:|");
    for _ in methods {
        s.push_str("---:|");
    }
    s.push('\n');
    for &n in arms {
        let _ = write!(s, "| {n} |");
        for m in methods {
            let r = rows.iter().find(|r| r.arms == n && r.method == m.as_str());
            match r.and_then(|r| Some((r.median_ns?, r.p99_ns?))) {
                Some((med, p99)) => {
                    let _ = write!(s, " {:.1} ({:.1}) |", med as f64 / 1e3, p99 as f64 / 1e3);
                }
                None => s.push_str(" - |"),
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_is_nearest_rank() {
        let v: Vec<u64> = (1..=100).collect();
        assert_eq!(percentile(&v, 0.5), 50);
        assert_eq!(percentile(&v, 0.99), 99);
        assert_eq!(percentile(&[7], 0.99), 7);
        assert_eq!(percentile(&[1, 2, 3], 0.5), 2);
    }

    #[test]
    fn every_row_present_and_paper_skipped_past_its_limit() {
        let opts = ScalingOptions {
            methods: vec![Method::Unconstrained, Method::Paper],
            arms: vec![3, 5],
            samples: 5,
            warmup: 1,
            settings: Settings { paper_max_arms: 4, ..Settings::default() },
            ..ScalingOptions::default()
        };
        let mut calls = 0;
        let rows = measure(&opts, |done, total| {
            calls += 1;
            assert_eq!(total, 4);
            assert_eq!(done, calls);
        })
        .unwrap();
        assert_eq!(rows.len(), 4);
        let paper5 = rows.iter().find(|r| r.method == "paper" && r.arms == 5).unwrap();
        assert!(paper5.skipped.as_deref().unwrap().contains("paper_max_arms = 4"));
        assert_eq!(paper5.median_ns, None);
        let paper3 = rows.iter().find(|r| r.method == "paper" && r.arms == 3).unwrap();
        assert_eq!((paper3.samples, paper3.not_optimal), (5, 0));
        assert!(paper3.min_ns <= paper3.median_ns && paper3.median_ns <= paper3.p99_ns);
        let csv = to_csv(&rows);
        assert_eq!(csv.lines().count(), 5);
        assert!(csv.lines().nth(4).unwrap().starts_with("paper,5,0,,,,0,\"paper visits"));
        let md = to_markdown(&rows, &opts.methods, &opts.arms);
        assert!(md.lines().nth(3).unwrap().ends_with(" - |"), "{md}");
    }
}
