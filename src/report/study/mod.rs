//! The results and the report of a study (`coload report DIR [DIR...]`, also run at the end
//! of `coload sweep`): read the folders a sweep wrote (`merge`), check the study is whole,
//! and write into the output folder
//! - `results.csv`, `results.jsonl`: one row per run (`results`; columns in
//!   `studies/README.md`, "Results and reports");
//! - `paired.tex`: the paired table (`paired`) for LaTeX (booktabs);
//! - `claims.json`: "Methods at the same point" (`same_point`) and the caps claims
//!   (`claims`), also a section of both pages;
//! - `figures/*.png`, `figures/*.svg` (`charts`, drawn with plotters);
//! - `report.md`, `report.html` (`page`; the HTML self-contained, figures inline).
//!
//! Pure with respect to the simulation: it reads files only (no MuJoCo).

pub(crate) mod charts;
pub(crate) mod claims;
pub(crate) mod error;
pub(crate) mod figure;
pub(crate) mod glyph;
pub(crate) mod merge;
pub(crate) mod page;
pub(crate) mod paired;
pub(crate) mod plot;
pub(crate) mod results;
pub(crate) mod same_point;
pub(crate) mod same_point_page;
pub(crate) mod series_file;
pub(crate) mod table;

use std::path::{Path, PathBuf};

pub use error::StudyError;
pub use merge::{PointMeta, Run, Study, StudyMeta, read_study};
pub use results::Row;

/// Options of [`report`].
#[derive(Debug, Clone, Default)]
pub struct ReportOptions {
    /// Output folder; default the first study folder.
    pub out: Option<PathBuf>,
    /// Report a study that is not whole (missing or duplicated points), saying so at the top.
    pub partial: bool,
}

/// What [`report`] wrote.
#[derive(Debug, Clone)]
pub struct ReportOutcome {
    pub out: PathBuf,
    /// Every file written (paths inside `out`).
    pub files: Vec<PathBuf>,
    /// Runs reported.
    pub runs: usize,
    /// Rows of the paired table.
    pub pairs: usize,
    /// Empty when the study is whole; else what is missing or duplicated.
    pub problems: String,
}

/// A temporary name beside `path` (same folder, so the rename is atomic), unique to this
/// process and call.
pub(crate) fn temp_beside(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()))
}

/// Write `bytes` to `path` atomically: a reader (or a second report writing the same folder
/// at the same time, e.g. two shards ending together) sees the old file or the new one,
/// never a mixture.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    let tmp = temp_beside(path);
    let fail = |source| StudyError::Write { path: path.to_owned(), source };
    if let Err(e) = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(e));
    }
    Ok(())
}

fn write(path: &Path, text: &str, files: &mut Vec<PathBuf>) -> Result<(), StudyError> {
    write_atomic(path, text.as_bytes())?;
    files.push(path.to_owned());
    Ok(())
}

/// Report the study in `dirs`.
///
/// # Errors
/// [`StudyError::Incomplete`] when points are missing or ran more than once (unless
/// `opts.partial`), listing them; the other [`StudyError`]s for unreadable or inconsistent
/// folders and files that cannot be written.
pub fn report(dirs: &[PathBuf], opts: &ReportOptions) -> Result<ReportOutcome, StudyError> {
    let study = read_study(dirs)?;
    if !study.is_whole() && !opts.partial {
        return Err(StudyError::Incomplete(format!(
            "{}: the study is not whole: {}; run the missing points (the same `coload sweep` command again resumes), remove the extra copies, or report what is there with --partial",
            study.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", "),
            study.problems()
        )));
    }
    let out = opts.out.clone().unwrap_or_else(|| study.dirs[0].clone());
    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|source| StudyError::Write { path: fig_dir.clone(), source })?;
    let mut files = Vec::new();
    let res = results::results(&study);
    write(&out.join("results.csv"), &results::to_csv(&res), &mut files)?;
    write(&out.join("results.jsonl"), &results::to_jsonl(&res), &mut files)?;
    let pairs = paired::pairs(&res);
    let table = paired::table(&res, &pairs);
    let caption = format!("Capped against unconstrained runs of {}", study.meta.study);
    write(&out.join("paired.tex"), &table.latex(&caption), &mut files)?;
    let figures = charts::figures(&fig_dir, &study, &res, &pairs)?;
    for f in &figures {
        files.push(f.png.clone());
        files.push(f.svg.clone());
    }
    let comparisons = same_point::comparisons(&study, &res)?;
    let claims = claims::claims(&study, &comparisons, &pairs);
    let methods = same_point_page::Section { comparisons, claims };
    write(&out.join("claims.json"), &methods.json(), &mut files)?;
    let page = page::Page { study: &study, results: &res, paired: &table, figures: &figures, methods: &methods };
    write(&out.join("report.md"), &page.markdown(), &mut files)?;
    write(&out.join("report.html"), &page.html(), &mut files)?;
    Ok(ReportOutcome { out, files, runs: res.rows.len(), pairs: pairs.len(), problems: study.problems() })
}
