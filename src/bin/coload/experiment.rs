//! `coload run`: one experiment, its summary printed and its exit status.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::output::{Format, emit, progress_bar, stop_flag};

/// Run `file` with `overrides` into `out` (default: the experiment's `record.out`, else
/// runs/<name>), print the summary in `format`, and map its status to the exit code
/// (`--strict`: 7 for a completed run with warnings).
pub(crate) fn run_experiment(
    file: &std::path::Path,
    out: Option<PathBuf>,
    overrides: &coload::experiment::Overrides,
    format: Format,
    quiet: bool,
    strict: bool,
) -> anyhow::Result<ExitCode> {
    use std::sync::atomic::Ordering;

    use coload::experiment::Experiment;
    use coload::report::summary::render_table;
    use coload::sim::run::{RunOptions, run_in_folder};
    use coload::sim::run::plan;

    let exp = Experiment::load(file)?.with_overrides(overrides)?;
    let plan = plan(exp, out.as_deref())?;
    if let Some(w) = plan.scene.body_order_warning() {
        eprintln!("coload: warning: {w}");
    }
    let caught_signal = stop_flag();
    let bar = progress_bar(quiet, "{msg} [{bar:40}] {pos}/{len} steps  {elapsed} (eta {eta})");
    bar.set_length(plan.steps as u64);
    bar.set_message(plan.experiment.spec.name.clone());
    let progress: Option<Box<dyn FnMut(usize, usize) + Send>> = (!bar.is_hidden()).then(|| {
        let b = bar.clone();
        Box::new(move |i: usize, _n: usize| b.set_position(i as u64)) as Box<dyn FnMut(usize, usize) + Send>
    });
    let done = run_in_folder(&plan, RunOptions { interrupt: Some(caught_signal.clone()), progress, on_step: None })?;
    bar.finish_and_clear();
    // The figures are printed whatever happened to the summary file.
    let summary = &done.summary;
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(summary)? + "\n"))?,
        Format::Table => {
            emit(&render_table(summary))?;
            let dir = done.dir.display();
            if !summary.files.is_empty() {
                emit(&format!("wrote {}\n", summary.files.iter().map(|f| format!("{dir}/{f}")).collect::<Vec<_>>().join(", ")))?;
            }
        }
    }
    if let Some(e) = &done.summary_error {
        eprintln!("coload: error: {e}");
    }
    Ok(ExitCode::from(done.exit_code(strict, caught_signal.load(Ordering::Relaxed))))
}
