//! The sweep's output folder `DIR` (the contract with the report: see `studies/README.md`):
//!
//! - `DIR/study.json`: the study and all its points, written atomically before any point
//!   runs; every shard writes the same bytes. A `DIR` that holds a different study (another
//!   `study_sha256`) is refused, naming both.
//! - `DIR/runs/<id>/`: a complete point. It is built in `DIR/runs/.partial/<id>-<pid>/` and
//!   renamed into place once `summary.json` and `point.json` are written, so a point's folder
//!   exists complete or not at all.
//! - `DIR/scenes/ring-N.xml`: the generated scenes of a `scene: {ring: [..]}` axis.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde_json::{Value as Json, json};

use super::expand::Point;
use super::prepare::Prepared;
use super::StudyError;
use crate::sim::run::output::{LOCK_FILE, OutputDir, OutputError, write_atomic};

/// Version of `study.json`'s layout.
pub const FORMAT: u32 = 1;

/// A point's entry in `study.json` (and, with more keys, its `point.json`).
pub fn point_entry(p: &Point, method: &str) -> Json {
    json!({
        "index": p.index,
        "id": p.id,
        "name": p.name,
        "params": super::id::params_json(&p.params),
        "method": method,
        "baseline": p.baseline,
    })
}

/// `study.json`'s text (pretty JSON, a final newline): the same bytes on every shard.
pub fn study_json(s: &Prepared) -> String {
    let points: Vec<Json> = s.points.iter().map(|p| point_entry(p, s.method(p.index))).collect();
    let v = json!({
        "format": FORMAT,
        "study": s.spec.file.to_string_lossy(),
        "study_sha256": s.sha256,
        "code_version": s.code_version,
        "axes": s.axes,
        "points": points,
    });
    format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
}

/// An output folder holding (or about to hold) one study.
#[derive(Debug, Clone)]
pub struct StudyFolder {
    /// `DIR`.
    pub dir: PathBuf,
}

fn io(dir: &Path, what: &str, e: impl std::fmt::Display) -> StudyError {
    StudyError::Folder { dir: dir.to_owned(), message: format!("{what}: {e}") }
}

impl StudyFolder {
    /// Open `dir` for study `s`: write `study.json` when the folder has none (`resume`
    /// demands one), check it when it has one.
    ///
    /// # Errors
    /// [`StudyError::Folder`]: a different study is there (both named), `--resume` found
    /// nothing to resume, the folder holds other files, or it cannot be written.
    pub fn open(dir: &Path, s: &Prepared, resume: bool) -> Result<StudyFolder, StudyError> {
        let folder = StudyFolder { dir: dir.to_owned() };
        let path = dir.join("study.json");
        let text = study_json(s);
        match std::fs::read_to_string(&path) {
            Ok(old) => {
                let old: Json = serde_json::from_str(&old).map_err(|e| io(dir, "study.json is not JSON (remove the folder, or give another --out)", e))?;
                let theirs = old["study_sha256"].as_str().unwrap_or("none");
                if theirs != s.sha256 {
                    return Err(StudyError::Folder {
                        dir: dir.to_owned(),
                        message: format!(
                            "holds the sweep of study {} (study_sha256 {theirs}, {}), not of {} (study_sha256 {}, {}): the study file, its base experiment or the coload build differ. Give this sweep another --out, or remove the folder",
                            old["study"].as_str().unwrap_or("?"),
                            old["code_version"].as_str().unwrap_or("?"),
                            s.spec.file.display(),
                            s.sha256,
                            s.code_version
                        ),
                    });
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                if resume {
                    return Err(StudyError::Folder { dir: dir.to_owned(), message: "--resume: the folder holds no study.json, so there is no sweep to resume (leave out --resume to start one)".into() });
                }
                if let Ok(entries) = std::fs::read_dir(dir) {
                    // Another shard's study.json on its way (written through a temporary file).
                    let other = entries.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).find(|n| !n.starts_with(".study.json.tmp-"));
                    if let Some(other) = other {
                        return Err(StudyError::Folder { dir: dir.to_owned(), message: format!("is not empty (it holds `{other}`) and holds no study.json: a sweep writes into a new or empty folder, or resumes its own") });
                    }
                }
                std::fs::create_dir_all(dir).map_err(|e| io(dir, "cannot create the folder", e))?;
                write_atomic(&path, text.as_bytes()).map_err(|e| io(dir, "cannot write study.json", e))?;
            }
            Err(e) => return Err(io(dir, "cannot read study.json", e)),
        }
        for sub in ["runs/.partial", "scenes"] {
            std::fs::create_dir_all(dir.join(sub)).map_err(|e| io(dir, &format!("cannot create {sub}"), e))?;
        }
        Ok(folder)
    }

    /// `DIR/runs/<id>`.
    pub fn point_dir(&self, id: &str) -> PathBuf {
        self.dir.join("runs").join(id)
    }

    /// `DIR/runs/.partial/<id>-<pid>` of this process.
    pub fn partial(&self, id: &str) -> PathBuf {
        self.dir.join("runs/.partial").join(format!("{id}-{}", std::process::id()))
    }

    /// Whether point `id` is complete (its folder is in place: it appears atomically).
    pub fn is_complete(&self, id: &str) -> bool {
        self.point_dir(id).join("point.json").is_file()
    }

    /// The status in a complete point's `summary.json` (`completed`, `diverged`, ...).
    pub fn status(&self, id: &str) -> String {
        std::fs::read(self.point_dir(id).join("summary.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<Json>(&b).ok())
            .and_then(|v| v["status"].as_str().map(str::to_owned))
            .unwrap_or_else(|| "unreadable".into())
    }

    /// Remove the partial folders of the points `ids` (left by a killed sweep). A partial
    /// folder that a live run still holds locked is kept; its point ids are returned.
    ///
    /// # Errors
    /// [`StudyError::Folder`] when a partial folder cannot be removed.
    pub fn clean_partials(&self, ids: &HashSet<&str>) -> Result<Vec<String>, StudyError> {
        let root = self.dir.join("runs/.partial");
        let mut busy = Vec::new();
        let Ok(entries) = std::fs::read_dir(&root) else { return Ok(busy) };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let Some((id, _pid)) = name.rsplit_once('-') else { continue };
            if !ids.contains(id) {
                continue;
            }
            let path = e.path();
            match OutputDir::lock(&path) {
                Ok(lock) => drop(lock),
                Err(OutputError::Busy { .. }) => {
                    busy.push(id.to_owned());
                    continue;
                }
                Err(_) => {}
            }
            std::fs::remove_dir_all(&path).map_err(|err| io(&self.dir, &format!("cannot remove the partial point {}", path.display()), err))?;
        }
        Ok(busy)
    }

    /// Write `point.json` into the finished `partial` folder and rename it to
    /// `DIR/runs/<id>`. When another process completed the point first, `partial` is removed
    /// and theirs is kept.
    ///
    /// # Errors
    /// The I/O error (the partial folder is left for the next sweep to remove).
    pub fn finish(&self, partial: &Path, id: &str, point_json: &Json) -> std::io::Result<()> {
        let text = format!("{}\n", serde_json::to_string_pretty(point_json).unwrap_or_default());
        write_atomic(&partial.join("point.json"), text.as_bytes())?;
        let _ = std::fs::remove_file(partial.join(LOCK_FILE));
        let target = self.point_dir(id);
        match std::fs::rename(partial, &target) {
            Ok(()) => Ok(()),
            Err(_) if self.is_complete(id) => std::fs::remove_dir_all(partial),
            Err(e) => Err(e),
        }
    }
}
