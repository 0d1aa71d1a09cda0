//! What can go wrong reading a study's folders and writing its report: each error names the
//! file (or the folders) and the fix.

use std::path::PathBuf;

/// Why a study cannot be reported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// No folder was given.
    #[error("no study folder given: name the folder(s) `coload sweep --out` wrote")]
    NoFolders,
    /// A file could not be read.
    #[error("{}: cannot read: {source}{hint}", path.display())]
    Read { path: PathBuf, hint: String, source: std::io::Error },
    /// A JSON file is not what the contract says.
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
    /// Two folders hold different studies (or the same study from different builds).
    #[error(
        "{} and {} hold different studies (study_sha256 {} against {}: another study file, base experiment or coload build); report each on its own",
        first.display(), second.display(), first_sha, second_sha
    )]
    DifferentStudies { first: PathBuf, first_sha: String, second: PathBuf, second_sha: String },
    /// A run folder belongs to another study.
    #[error("{}: this run belongs to study {found}, not to {expected} of study.json; remove it (a leftover of an earlier sweep) or sweep again", path.display())]
    ForeignRun { path: PathBuf, found: String, expected: String },
    /// Points are missing or ran more than once: the study is not whole.
    #[error("{0}")]
    Incomplete(String),
    /// An output file could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
    /// A figure could not be drawn.
    #[error("{}: cannot draw the figure: {message}", path.display())]
    Figure { path: PathBuf, message: String },
}
