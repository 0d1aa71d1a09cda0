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
//! `dual` and `balanced` run up to [`DENSE_MAX_ARMS`] (their Newton is dense in N); past it
//! their rows are skipped too.
//!
//! Wall-clock figures depend on the machine (machines differ 2-3x): compare the ratios
//! between methods of one run, not figures across machines.
//!
//! [`write()`] puts the rows in a folder: `scaling.csv` ([`to_csv`]), `scaling.md` ([`page`])
//! and the log-log figure `scaling.png` and `scaling.svg` ([`plot::ScalingPlot`]).

mod plot;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::distributor::limits::DENSE_MAX_ARMS;
use crate::distributor::random::capped_problem;
use crate::distributor::{Distributor, InputError, Method, Settings, Status};
use crate::report::study::StudyError;

pub use plot::ScalingPlot;

/// Why a scaling measurement cannot be made or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScalingError {
    /// An option is out of range (`field` is the [`ScalingOptions`] field, which is also
    /// the `coload scaling` flag).
    #[error("scaling: `--{field}` {problem}; {fix}")]
    Options { field: &'static str, problem: String, fix: &'static str },
    /// The generator's problem was refused.
    #[error("scaling: {0}")]
    Input(#[from] InputError),
    /// A file could not be written or the figure drawn (the error names the file).
    #[error(transparent)]
    Output(#[from] StudyError),
}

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

impl ScalingOptions {
    /// `Err` naming the field when a list is empty or repeats an entry, an N is 0, or
    /// `samples` is 0.
    ///
    /// # Errors
    /// [`ScalingError::Options`].
    pub fn check(&self) -> Result<(), ScalingError> {
        let bad = |field, problem: String, fix| Err(ScalingError::Options { field, problem, fix });
        if self.methods.is_empty() {
            return bad("methods", "is empty".into(), "name at least one method");
        }
        if let Some(m) = self.methods.iter().enumerate().find_map(|(i, m)| self.methods[..i].contains(m).then_some(m)) {
            return bad("methods", format!("names `{}` twice", m.as_str()), "name each method once");
        }
        if self.arms.is_empty() {
            return bad("arms", "is empty".into(), "give at least one number of arms, e.g. 3,4,8");
        }
        if self.arms.contains(&0) {
            return bad("arms", "holds 0".into(), "every number of arms is at least 1");
        }
        if let Some(n) = self.arms.iter().enumerate().find_map(|(i, n)| self.arms[..i].contains(n).then_some(n)) {
            return bad("arms", format!("lists {n} twice"), "give each number of arms once");
        }
        if self.samples == 0 {
            return bad("samples", "is 0".into(), "time at least 1 problem per method and N");
        }
        Ok(())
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
    /// Those samples by status (`infeasible`, `singular`, `iteration_limit`), in name order;
    /// the counts sum to `not_optimal`.
    pub not_optimal_by_status: std::collections::BTreeMap<&'static str, usize>,
    /// Why the row was not measured.
    pub skipped: Option<String>,
}

/// Nearest-rank percentile `q` in [0, 1] of sorted `v` (non-empty).
fn percentile(v: &[u64], q: f64) -> u64 {
    let rank = (q * v.len() as f64).ceil().max(1.0) as usize;
    v[rank.min(v.len()) - 1]
}

/// Why `method` is not run at `n` arms, if it is not.
fn skip_reason(method: Method, n: usize, settings: &Settings) -> Option<String> {
    match method {
        Method::Paper if n > settings.paper_max_arms => {
            Some(format!("paper visits up to 2^N subsets; N = {n} is past paper_max_arms = {}", settings.paper_max_arms))
        }
        Method::Dual | Method::Balanced if n > DENSE_MAX_ARMS => Some(format!(
            "{}'s Newton is dense in N; N = {n} is past DENSE_MAX_ARMS = {DENSE_MAX_ARMS}",
            method.as_str()
        )),
        _ => None,
    }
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
                not_optimal_by_status: Default::default(),
                skipped: None,
            };
            if let Some(reason) = skip_reason(method, n, &opts.settings) {
                row.skipped = Some(reason);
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
                        *row.not_optimal_by_status.entry(d.status.as_str()).or_default() += 1;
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

/// `scaling.md`: what was measured, the table ([`to_markdown`]), the skipped rows with
/// their reasons, and the figure.
pub fn page(rows: &[ScalingRow], opts: &ScalingOptions) -> String {
    let mut s = String::from("# Solver time against the number of arms\n\n");
    let _ = writeln!(
        s,
        "coload {}: seeded random capped problems (m = 6, 6 joints per arm, caps binding on every third arm), \
         {} problems per method and N (seeds {}..{}), {} untimed solves first; the distributor's own solve time, \
         median (99th percentile) in microseconds. Wall-clock figures vary 2-3x between machines: compare methods \
         within one table.\n",
        env!("CARGO_PKG_VERSION"),
        opts.samples,
        opts.seed,
        opts.seed.wrapping_add(opts.samples as u64 - 1),
        opts.warmup
    );
    s.push_str(&to_markdown(rows, &opts.methods, &opts.arms));
    let skipped: Vec<&ScalingRow> = rows.iter().filter(|r| r.skipped.is_some()).collect();
    if !skipped.is_empty() {
        s.push_str("\nNot measured (`-`):\n\n");
        for r in skipped {
            let _ = writeln!(s, "- `{}`, N = {}: {}", r.method, r.arms, r.skipped.as_deref().unwrap_or_default());
        }
    }
    let odd: Vec<&ScalingRow> = rows.iter().filter(|r| r.not_optimal > 0).collect();
    if !odd.is_empty() {
        s.push_str("\nSamples whose status was not `optimal` (timed all the same):\n\n");
        for r in odd {
            let _ = writeln!(s, "- `{}`, N = {}: {} of {} ({})", r.method, r.arms, r.not_optimal, r.samples, by_status(r));
        }
    }
    s.push_str("\n![Solver time against N](scaling.png)\n");
    s
}

/// A row's non-optimal samples by status: `infeasible 2, iteration_limit 1`.
fn by_status(r: &ScalingRow) -> String {
    r.not_optimal_by_status.iter().map(|(s, n)| format!("{s} {n}")).collect::<Vec<_>>().join(", ")
}

/// What [`write()`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    pub csv: PathBuf,
    pub markdown: PathBuf,
    pub png: PathBuf,
    pub svg: PathBuf,
}

/// Write `dir/scaling.csv`, `dir/scaling.md`, `dir/scaling.png` and `dir/scaling.svg`
/// (each atomically; `dir` is created).
///
/// # Errors
/// [`ScalingError::Output`] naming the file.
pub fn write(dir: &Path, rows: &[ScalingRow], opts: &ScalingOptions) -> Result<Written, ScalingError> {
    use crate::report::study::{figure, write_atomic};
    std::fs::create_dir_all(dir).map_err(|source| StudyError::Write { path: dir.to_owned(), source })?;
    let csv = dir.join("scaling.csv");
    write_atomic(&csv, to_csv(rows).as_bytes())?;
    let markdown = dir.join("scaling.md");
    write_atomic(&markdown, page(rows, opts).as_bytes())?;
    let plot = ScalingPlot::new(rows, &opts.methods, opts.samples);
    let fig = figure::render(dir, "scaling", "Solver time against the number of arms", plot::SIZE, &plot)?;
    Ok(Written { csv, markdown, png: fig.png, svg: fig.svg })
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
    fn dense_methods_are_skipped_past_their_limit_and_only_there() {
        let s = Settings::default();
        assert!(skip_reason(Method::Dual, DENSE_MAX_ARMS, &s).is_none());
        let why = skip_reason(Method::Balanced, DENSE_MAX_ARMS + 1, &s).unwrap();
        assert!(why.contains("DENSE_MAX_ARMS = 2048"), "{why}");
        assert!(skip_reason(Method::Socp, DENSE_MAX_ARMS + 1, &s).is_none());
        assert!(skip_reason(Method::Paper, 12, &s).is_none());
        assert!(skip_reason(Method::Paper, 13, &s).is_some());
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

    /// One Newton iteration is not enough for `dual` on the generator's capped problems: the
    /// samples that stop there are counted by status, and the page lists them so.
    #[test]
    fn samples_that_are_not_optimal_are_counted_by_status() {
        let opts = ScalingOptions {
            methods: vec![Method::Dual, Method::Unconstrained],
            arms: vec![6],
            samples: 4,
            warmup: 0,
            settings: Settings { max_iterations: 1, ..Settings::default() },
            ..ScalingOptions::default()
        };
        let rows = measure(&opts, |_, _| {}).unwrap();
        let dual = &rows[0];
        assert!(dual.not_optimal > 0, "{dual:?}");
        assert_eq!(dual.not_optimal_by_status.values().sum::<usize>(), dual.not_optimal, "{dual:?}");
        assert!(dual.not_optimal_by_status.keys().all(|s| *s != "optimal"), "{dual:?}");
        let unconstrained = &rows[1];
        assert_eq!((unconstrained.not_optimal, unconstrained.not_optimal_by_status.len()), (0, 0));
        let md = page(&rows, &opts);
        let line = md.lines().find(|l| l.starts_with("- `dual`, N = 6:")).unwrap_or_else(|| panic!("{md}"));
        assert_eq!(line, format!("- `dual`, N = 6: {} of 4 ({})", dual.not_optimal, by_status(dual)), "{md}");
        assert!(line.contains("iteration_limit"), "{line}");
        assert!(!md.contains("`unconstrained`, N = 6:"), "{md}");
    }
}
