//! `coload sweep`: every point of a study (or of one shard of it) runs once, over `jobs`
//! worker threads that take points from one shared queue, longest first (see `cost`; the
//! order changes no result). Std threads and an atomic index:
//! a point is seconds of MuJoCo, so the queue costs nothing, and the interrupt flag stops
//! the workers between points without a thread pool's cancellation rules.
//!
//! Before any point runs: the folder is checked (see [`super::folder`]), complete points
//! are skipped, partial ones of this shard removed, generated scenes written, and every
//! point to run is planned against its scene (reach, arm names, ...); all points that cannot
//! run are reported together and nothing runs (each distinct scene is compiled, and each
//! distinct reach check run, once per sweep: [`SetupCache`]). Then `study.json` is written. Each point then runs
//! through [`run_in_folder`] into its partial folder, gets its `point.json`, and is renamed
//! into `DIR/runs/<id>`. A diverged or failed point is a result like a completed one. An
//! interrupt (the [`RunOptions::interrupt`] flag, set by Ctrl-C) stops every running point
//! after its current step; their partial folders are removed and no new point starts.

use std::collections::{BTreeMap, HashSet};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde_json::Value as Json;

use super::expand::Point;
use super::folder::{StudyFolder, point_entry};
use super::prepare::Prepared;
use super::shard::Shard;
use super::value::ValueKind;
use super::{PointError, StudyError};
use crate::report::summary::RunStatus;
use crate::sim::run::output::write_atomic;
use crate::sim::run::{RunOptions, SetupCache, SetupStats, plan_cached, run_in_folder};

/// What the sweep tells its caller as it goes (a progress bar, a log).
#[derive(Debug)]
pub enum SweepEvent<'a> {
    /// Points to run from now on, and points of this shard complete before the sweep.
    Start { to_run: usize, complete: usize },
    /// One point finished (`status`: the run's, or `error` when it could not run).
    Finished { point: &'a Point, status: &'a str, wall_time_s: f64 },
}

/// Callback of [`SweepOptions::on_event`].
pub type OnEvent = Box<dyn Fn(SweepEvent<'_>) + Send + Sync>;

/// How to sweep.
#[derive(Default)]
pub struct SweepOptions {
    /// Worker threads (0: the available cores).
    pub jobs: usize,
    /// The shard to run.
    pub shard: Shard,
    /// Demand that the folder already holds this study (see `StudyFolder::check`).
    pub resume: bool,
    /// Set to a signal number to stop (see [`RunOptions::interrupt`]).
    pub interrupt: Option<Arc<AtomicUsize>>,
    /// Called from the worker threads.
    pub on_event: Option<OnEvent>,
}

/// Points of this shard by status.
pub type Counts = BTreeMap<String, usize>;

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The shard run.
    pub shard: Shard,
    /// Points of the study.
    pub total: usize,
    /// Points of this shard.
    pub points: usize,
    /// Points of this shard that were complete before the sweep (skipped).
    pub complete_before: usize,
    /// Points of this shard by status: a run status (`completed`, `diverged`, `failed`,
    /// `disk_full`), `error` (could not run), `busy` (another process is running it),
    /// `interrupted` or `not_run` (after an interrupt).
    pub counts: Counts,
    /// Why each `error` or `busy` point did not run.
    pub errors: Vec<PointError>,
    /// The signal that interrupted the sweep (0: none).
    pub signal: usize,
    /// Scenes compiled and reach checks run, and how often each was reused (every point is
    /// planned twice: all before any runs, then each as it runs; see [`SetupCache`]).
    pub setup: SetupStats,
}

impl SweepOutcome {
    /// The exit status of `coload sweep`: 0 every point of the shard completed; 5 some
    /// point did not (diverged, failed, disk_full, error, busy); 128 + n when interrupted by
    /// signal n.
    pub fn exit_code(&self) -> u8 {
        if self.signal != 0 {
            return u8::try_from(128 + self.signal).unwrap_or(130);
        }
        let completed = self.counts.get("completed").copied().unwrap_or(0);
        if completed == self.points { 0 } else { 5 }
    }

    /// The final line: counts by status.
    pub fn line(&self) -> String {
        let by: Vec<String> = self.counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
        let of = if self.shard.count > 1 { format!(" (shard {} of {} points)", self.shard, self.total) } else { String::new() };
        let before = if self.complete_before > 0 { format!("; {} were complete before this sweep", self.complete_before) } else { String::new() };
        format!("sweep: {} points{of}: {}{before}", self.points, by.join(", "))
    }
}

/// Run `work(i)` for every item of `items` over `jobs` threads sharing one queue, until
/// `stop()`; the results in the order of `items` (`None`: not started).
fn parallel<R: Send>(items: &[usize], jobs: usize, stop: &(dyn Fn() -> bool + Sync), work: &(dyn Fn(usize) -> R + Sync)) -> Vec<Option<R>> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, items.len().max(1)) {
            s.spawn(|| {
                loop {
                    if stop() {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = items.get(k) else { break };
                    let r = work(i);
                    out.lock().unwrap_or_else(std::sync::PoisonError::into_inner)[k] = Some(r);
                }
            });
        }
    });
    out.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Write the generated scenes the points `pending` use (once each; a file already holding
/// the same text is left alone).
fn write_scenes(s: &Prepared, pending: &[usize]) -> Result<(), StudyError> {
    let mut rings: Vec<usize> = pending.iter().flat_map(|&i| &s.points[i].params).filter_map(|v| match v.kind { ValueKind::Ring(n) => Some(n), _ => None }).collect();
    rings.sort_unstable();
    rings.dedup();
    for n in rings {
        let scene_err = |reason: String| StudyError::Scene { file: s.spec.file.clone(), scene: format!("ring:{n}"), reason };
        let xml = crate::sim::scene_gen::ring_scene(n).map_err(|e| scene_err(e.to_string()))?;
        let path = s.ring_path(n);
        if std::fs::read_to_string(&path).is_ok_and(|old| old == xml) {
            continue;
        }
        write_atomic(&path, xml.as_bytes()).map_err(|e| scene_err(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(())
}

/// Sweep the prepared study into its folder (`s.out`).
///
/// # Errors
/// [`StudyError`] before any point ran: the folder holds another study, a scene cannot be
/// generated, or points cannot be planned (all listed). Everything after that is in the
/// outcome.
pub fn sweep(s: &Prepared, opts: SweepOptions) -> Result<SweepOutcome, StudyError> {
    let folder = StudyFolder::check(&s.out, s, opts.resume)?;
    let jobs = if opts.jobs == 0 { std::thread::available_parallelism().map_or(1, usize::from) } else { opts.jobs };
    let shard = opts.shard;
    let mine: Vec<usize> = (0..s.points.len()).filter(|&i| shard.takes(i)).collect();
    let mut counts = Counts::new();
    let mut errors = Vec::new();
    let (done, mut pending): (Vec<usize>, Vec<usize>) = mine.iter().partition(|&&i| folder.is_complete(&s.points[i].id));
    for &i in &done {
        *counts.entry(folder.status(&s.points[i].id)).or_default() += 1;
    }
    let ids: HashSet<&str> = pending.iter().map(|&i| s.points[i].id.as_str()).collect();
    let busy = folder.clean_partials(&ids)?;
    pending.retain(|&i| {
        let p = &s.points[i];
        let free = !busy.contains(&p.id);
        if !free {
            *counts.entry("busy".into()).or_default() += 1;
            errors.push(PointError { index: i, id: p.id.clone(), message: "another process is running this point (its partial folder is locked)".into() });
        }
        free
    });
    folder.create()?;
    write_scenes(s, &pending)?;
    // Plan every point to run before running any (the scene-dependent checks). Each distinct
    // scene is compiled and each distinct reach check run once (the cache), here and below.
    let cache = SetupCache::new();
    let planned = parallel(&pending, jobs, &|| false, &|i| plan_cached(s.experiments[i].clone(), Some(&folder.partial(&s.points[i].id)), Some(&cache)).err().map(|e| e.to_string()));
    let bad: Vec<PointError> = pending
        .iter()
        .zip(planned)
        .filter_map(|(&i, e)| e.flatten().map(|message| PointError { index: i, id: s.points[i].id.clone(), message }))
        .collect();
    if !bad.is_empty() {
        return Err(StudyError::Points { file: s.spec.file.clone(), total: s.points.len(), errors: bad });
    }
    folder.commit(s)?;
    let emit = |e: SweepEvent<'_>| {
        if let Some(f) = &opts.on_event {
            f(e);
        }
    };
    emit(SweepEvent::Start { to_run: pending.len(), complete: done.len() });
    let signal = || opts.interrupt.as_ref().map_or(0, |f| f.load(Ordering::Relaxed));
    // Longest first, so that no long point starts last while the other workers idle.
    let mut order = pending.clone();
    order.sort_by(|&a, &b| cost(s, b).total_cmp(&cost(s, a)).then(a.cmp(&b)));
    let pending = order;
    let results = parallel(&pending, jobs, &|| signal() != 0, &|i| {
        let t0 = Instant::now();
        let (status, error) = run_point(s, &folder, &cache, shard, i, opts.interrupt.clone(), t0);
        emit(SweepEvent::Finished { point: &s.points[i], status: &status, wall_time_s: t0.elapsed().as_secs_f64() });
        (status, error)
    });
    for (&i, r) in pending.iter().zip(results) {
        let (status, error) = r.unwrap_or_else(|| ("not_run".into(), None));
        *counts.entry(status).or_default() += 1;
        if let Some(message) = error {
            errors.push(PointError { index: i, id: s.points[i].id.clone(), message });
        }
    }
    errors.sort_by_key(|e| e.index);
    // The report is not written here: `coload sweep` (src/bin/coload/study.rs) writes it
    // after the sweep unless `--no-report` (a library caller calls `report::study::report`).
    Ok(SweepOutcome { shard, total: s.points.len(), points: mine.len(), complete_before: done.len(), counts, errors, signal: signal(), setup: cache.stats() })
}

/// The expected cost of point `i`, to order the queue longest first (any order gives the same
/// results): its simulated duration (s) times its method's usual cost per step relative to
/// `dual` (measured on `tri_arm`, 1 s runs: `socp` about 8x, `paper` 1.5-4x, `unconstrained`
/// and `equal` about 1x).
fn cost(s: &Prepared, i: usize) -> f64 {
    let per_step = match s.method(i) {
        "socp" => 8.0,
        "paper" => 3.0,
        _ => 1.0,
    };
    s.experiments[i].spec.duration * per_step
}

/// Run point `i` into its partial folder and move it into place; its status, and why it
/// could not run or be kept.
fn run_point(s: &Prepared, folder: &StudyFolder, cache: &SetupCache, shard: Shard, i: usize, interrupt: Option<Arc<AtomicUsize>>, t0: Instant) -> (String, Option<String>) {
    let p = &s.points[i];
    let partial = folder.partial(&p.id);
    let _ = std::fs::remove_dir_all(&partial);
    let fail = |why: String| {
        let _ = std::fs::remove_dir_all(&partial);
        ("error".to_owned(), Some(why))
    };
    let planned = match plan_cached(s.experiments[i].clone(), Some(&partial), Some(cache)) {
        Ok(pl) => pl,
        Err(e) => return fail(e.to_string()),
    };
    let run = match run_in_folder(&planned, RunOptions { interrupt, progress: None, on_step: None }) {
        Ok(r) => r,
        Err(e) => return fail(e.to_string()),
    };
    drop(planned);
    let status = run.summary.status;
    if status == RunStatus::Interrupted {
        let _ = std::fs::remove_dir_all(&partial);
        return ("interrupted".into(), None);
    }
    if let Some(e) = &run.summary_error {
        return fail(format!("{e}; the point is not kept and runs again on resume"));
    }
    let mut entry = point_entry(p, s.method(i));
    if let Json::Object(m) = &mut entry {
        m.insert("study_sha256".into(), Json::String(s.sha256.clone()));
        m.insert("code_version".into(), Json::String(s.code_version.clone()));
        m.insert("shard".into(), Json::String(shard.to_string()));
        m.insert("wall_time_s".into(), serde_json::json!(t0.elapsed().as_secs_f64()));
    }
    match folder.finish(&partial, &p.id, &entry) {
        Ok(()) => (status.as_str().to_owned(), None),
        Err(e) => ("error".into(), Some(format!("{}: cannot finish the point: {e}", partial.display()))),
    }
}
