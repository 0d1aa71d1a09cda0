//! A run that owns everything it writes: [`run_in_folder`] locks the plan's output folder,
//! records `run.mcap` (and `layout.json`) and `series.csv` when the experiment asks for them
//! (`record.mcap`, `record.series`), runs, and writes `summary.json` atomically. The CLI, a study worker and the tests get the same files from
//! this one call; [`super::run`] is the lower-level call with an observer of one's own.

use std::path::PathBuf;

use super::output::{OutputDir, OutputError};
use super::series::{SERIES_FILE, SeriesObserver};
use super::{Due, McapObserver, Observer, ObserverError, RunOptions, Tick, run};
use crate::report::summary::{RunStatus, RunSummary};
use crate::sim::run::plan::{RunPlan, SetupError};
use mujoco_rs::prelude::*;

/// Why a run could not start in its folder.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FolderRunError {
    /// The plan's resources could not be allocated.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The output folder is in use by another run, or cannot be created.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// What [`run_in_folder`] leaves behind.
#[derive(Debug)]
pub struct FolderRun {
    /// The summary, as written (its `files` list what the folder holds).
    pub summary: RunSummary,
    /// The output folder.
    pub dir: PathBuf,
    /// Why `summary.json` could not be written, if it could not (the figures are in
    /// `summary`; a full disk also sets its status to `disk_full`).
    pub summary_error: Option<OutputError>,
}

impl FolderRun {
    /// The exit status `coload run` gives this run: 0 `completed` (7 with warnings when
    /// `strict`), 5 `diverged`, 6 `failed` (or the summary could not be written), 8
    /// `disk_full`, 128 + n `interrupted` by signal n (`signal`, 0 when unknown: 130).
    pub fn exit_code(&self, strict: bool, signal: usize) -> u8 {
        match self.summary.status {
            RunStatus::Completed if strict && !self.summary.warnings.is_empty() => 7,
            RunStatus::Completed if self.summary_error.is_some() => 6,
            RunStatus::Completed => 0,
            RunStatus::Diverged => 5,
            RunStatus::Failed => 6,
            RunStatus::DiskFull => 8,
            RunStatus::Interrupted => u8::try_from(128 + if signal == 0 { 2 } else { signal }).unwrap_or(130),
        }
    }
}

/// Run `plan` in its output folder (`plan.out_dir`), writing everything there.
///
/// # Errors
/// [`FolderRunError::Output`] when another run holds the folder or it cannot be created
/// (nothing is written then); `Setup` when MuJoCo cannot allocate. Everything after the
/// first step is a status in the summary instead.
pub fn run_in_folder(plan: &RunPlan, opts: RunOptions) -> Result<FolderRun, FolderRunError> {
    let out = OutputDir::lock(&plan.out_dir)?;
    let record = &plan.experiment.spec.record;
    let mut observers: Vec<Box<dyn Observer>> = Vec::new();
    if record.mcap {
        observers.push(Box::new(McapObserver::new(out.path().join("run.mcap"))));
    }
    if record.series {
        observers.push(Box::new(SeriesObserver::new(out.path().join(SERIES_FILE))));
    }
    let mut fan = Fanout(observers);
    let observer = (!fan.0.is_empty()).then_some(&mut fan as &mut dyn Observer);
    let mut summary = run(plan, observer, opts)?;
    let summary_error = out.write_summary(&summary).err();
    if let Some(e) = &summary_error {
        summary.files.retain(|f| f != "summary.json");
        if e.is_disk_full() {
            summary.status = RunStatus::DiskFull;
        }
    }
    Ok(FolderRun { summary, dir: out.path().to_owned(), summary_error })
}

/// Several observers as one, called in order; the first error stops the call (every observer
/// is still finished, so that each closes its file).
struct Fanout(Vec<Box<dyn Observer>>);

impl Observer for Fanout {
    fn start(&mut self, plan: &RunPlan, data: &MjData<Box<MjModel>>) -> Result<(), ObserverError> {
        self.0.iter_mut().try_for_each(|o| o.start(plan, data))
    }

    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError> {
        self.0.iter_mut().try_for_each(|o| o.tick(tick))
    }

    fn visual(&mut self, time: f64, data: &MjData<Box<MjModel>>, due: Due) -> Result<(), ObserverError> {
        self.0.iter_mut().try_for_each(|o| o.visual(time, data, due))
    }

    fn finish(&mut self, summary: &RunSummary) -> Result<Vec<String>, ObserverError> {
        let mut files = Vec::new();
        let mut first_error = None;
        for o in &mut self.0 {
            match o.finish(summary) {
                Ok(f) => files.extend(f),
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        first_error.map_or(Ok(files), Err)
    }
}
