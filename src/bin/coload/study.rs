//! `coload sweep` (every point of a study, then its report) and `coload report` (the results
//! and report of swept folders).

use std::path::PathBuf;
use std::process::ExitCode;

#[cfg(feature = "sim")]
use crate::cli::SweepArgs;
use crate::output::emit;
#[cfg(feature = "sim")]
use crate::output::{progress_bar, stop_flag};

#[cfg(feature = "sim")]
pub(crate) fn sweep(args: &SweepArgs) -> anyhow::Result<ExitCode> {
    use coload::study::{SweepEvent, SweepOptions, parse_shard, prepare, sweep};

    let SweepArgs { study, out, jobs, shard, shard_count, resume, max_points, quiet, no_report } = args;
    let shard = parse_shard(shard.as_deref(), *shard_count, &|v| std::env::var(v).ok())?;
    let prepared = prepare(study, out, *max_points)?;
    for note in &prepared.notes {
        eprintln!("coload: note: {note}");
    }
    let stop = stop_flag();
    let bar = progress_bar(*quiet, "{msg} [{bar:40}] {pos}/{len} points  {elapsed} (eta {eta})");
    let b = bar.clone();
    let on_event = Box::new(move |e: SweepEvent<'_>| match e {
        SweepEvent::Start { to_run, .. } => {
            b.set_length(to_run as u64);
            b.set_message("sweep");
        }
        SweepEvent::Finished { point, status, .. } => {
            if status != "completed" {
                b.println(format!("point {} {}: {status}", point.index, point.id));
            }
            b.inc(1);
        }
    });
    let jobs = jobs.unwrap_or(0);
    let outcome = sweep(&prepared, SweepOptions { jobs, shard, resume: *resume, interrupt: Some(stop), on_event: Some(on_event) })?;
    bar.finish_and_clear();
    for e in &outcome.errors {
        eprintln!("coload: point {} ({}): {}", e.index, e.id, e.message);
    }
    emit(&format!("{}\n", outcome.line()))?;
    let mut code = outcome.exit_code();
    if !*no_report && outcome.signal == 0 {
        use coload::report::study::{ReportOptions, StudyError, report};
        match report(&[out.to_owned()], &ReportOptions { out: None, partial: false }) {
            Ok(done) => emit(&format!("reported {} runs ({} pairs): {}/report.html\n", done.runs, done.pairs, done.out.display()))?,
            // Other shards' points are still to come: their last shard, or `coload report`,
            // writes the report.
            Err(StudyError::Incomplete(_)) if outcome.shard.count > 1 => {
                eprintln!("coload: note: not reporting yet: other shards' points are missing; when every shard has finished: coload report {}", out.display());
            }
            Err(e) => {
                eprintln!("coload: error: the report: {e}");
                if code == 0 {
                    code = 6;
                }
            }
        }
    }
    Ok(ExitCode::from(code))
}

/// Merge the study folders `dirs` (shards of one study), check every point ran exactly once
/// (`partial`: report anyway, saying so), and write the results and the report to `out`
/// (default: the first folder).
pub(crate) fn report(dirs: &[PathBuf], out: Option<PathBuf>, partial: bool) -> anyhow::Result<ExitCode> {
    let done = coload::report::study::report(dirs, &coload::report::study::ReportOptions { out, partial })?;
    if !done.problems.is_empty() {
        eprintln!("coload: warning: partial report: {}", done.problems);
    }
    emit(&format!("reported {} runs ({} pairs) in {}: {} files\n", done.runs, done.pairs, done.out.display(), done.files.len()))?;
    Ok(ExitCode::SUCCESS)
}
