//! Studies: one base experiment, axes over its dotted keys, and the sweep that runs every
//! point (`coload sweep`, issue 11 sections 2, 3 and 6). The file format is documented in
//! `studies/README.md`; the output folder in `/work/notes/s5/contract_study.md` (the report reads it).
//!
//! Stages, one file each:
//! - `spec`: the study file, parsed through [`crate::yaml_guard`] (every error with line
//!   and column; unknown keys refused with the valid ones);
//! - `value`: one axis value, as YAML (the override), JSON (`params`) and a label (the id);
//! - `expand`: the points (grid x zip x seed x scene, then the baseline twins);
//! - `id`: a point's stable id (readable name + 8 hex of the SHA-256 of its parameters);
//! - `prepare`: the base experiment, every point's overrides checked up front, scenes;
//! - `folder`: `DIR/study.json`, complete and partial points, the atomic rename;
//! - `shard`: `--shard I/N` and `--shard auto` (Slurm, Kubernetes);
//! - `sweep`: the worker threads over a shared queue.

pub(crate) mod expand;
pub(crate) mod folder;
pub(crate) mod id;
pub(crate) mod prepare;
pub(crate) mod shard;
pub(crate) mod spec;
pub(crate) mod sweep;
pub(crate) mod value;

use std::path::PathBuf;

pub use expand::{Expansion, Point};
pub use prepare::{Prepared, prepare};
pub use id::{params_hash, params_json, point_id};
pub use shard::{Shard, ShardError, parse as parse_shard};
pub use spec::{StudySpec, DEFAULT_MAX_POINTS};
pub use sweep::{Counts, OnEvent, SweepEvent, SweepOptions, SweepOutcome, sweep};
pub use value::{AxisValue, ValueKind};

/// One point that cannot run, found before anything ran.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointError {
    /// The point's index in the study.
    pub index: usize,
    /// Its id.
    pub id: String,
    /// Why (the experiment's error: it names the override and its place in the study).
    pub message: String,
}

/// Why a study cannot be swept. Every variant names the file or folder.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The study file could not be read.
    #[error("{}: cannot read the study: {source}", file.display())]
    Io { file: PathBuf, source: std::io::Error },
    /// Not YAML the pre-check accepts, or not a study at the top level.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Parse { file: PathBuf, line: usize, column: usize, message: String },
    /// A key or value of the study is wrong.
    #[error("{}:{line}:{column}: `{field}`: {message}", file.display())]
    Invalid { file: PathBuf, line: usize, column: usize, field: String, message: String },
    /// The base experiment (with the study's `set` values) is wrong.
    #[error("{}: base experiment: {source}", file.display())]
    Base { file: PathBuf, source: crate::experiment::ExperimentError },
    /// The study expands past its point limit.
    #[error("{}: the study expands to {points} points ({breakdown}), more than the limit of {max}; raise it with `--max-points {points}` (or `max_points:` in the study), or shorten the axes", file.display())]
    TooManyPoints { file: PathBuf, points: u128, breakdown: String, max: usize },
    /// Points that cannot run (all of them are listed).
    #[error("{}: {} of {total} points cannot run; nothing was run:\n{}", file.display(), errors.len(), list_points(errors))]
    Points { file: PathBuf, total: usize, errors: Vec<PointError> },
    /// A generated scene could not be made or written.
    #[error("{}: scene `{scene}`: {reason}", file.display())]
    Scene { file: PathBuf, scene: String, reason: String },
    /// The output folder cannot be used for this study.
    #[error("{}: {message}", dir.display())]
    Folder { dir: PathBuf, message: String },
    /// `--shard` is wrong or its environment variables are missing.
    #[error(transparent)]
    Shard(#[from] ShardError),
}

fn list_points(errors: &[PointError]) -> String {
    errors.iter().map(|e| format!("  point {} ({}): {}", e.index, e.id, e.message)).collect::<Vec<_>>().join("\n")
}

/// `coload <version> <git describe>`: recorded in `study.json` and every `point.json`, and
/// hashed into the study's SHA-256 (two builds never mix in one folder). The describe part is
/// `COLOAD_GIT_DESCRIBE`, which build.rs sets (`git describe --always --dirty`, else `unknown`).
pub fn code_version() -> String {
    format!("coload {} {}", env!("CARGO_PKG_VERSION"), option_env!("COLOAD_GIT_DESCRIBE").unwrap_or("unknown"))
}
