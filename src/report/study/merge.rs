//! Reading one study from one or more folders (the shards of a sweep, or one folder they
//! shared): every folder's `study.json` must hold the same study (`study_sha256`), and every
//! point must have run exactly once across the folders. A point that is missing, ran twice,
//! or a run folder of a point the study does not have is listed; the caller decides whether
//! a partial study may be reported (`--partial`).
//!
//! Layout read (the contract with `coload sweep`): `DIR/study.json`;
//! `DIR/runs/<id>/summary.json` and `point.json` for each point that ran (a folder without
//! `point.json` has not finished and is ignored, as is `DIR/runs/.partial/`); `series.csv`
//! beside them when the study records series.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use super::error::StudyError;

/// One point of `study.json`.
#[derive(Debug, Clone)]
pub struct PointMeta {
    pub index: usize,
    pub id: String,
    pub name: String,
    /// Axis key to value (JSON of the YAML value).
    pub params: Map<String, Value>,
    pub method: String,
    /// Id of the unconstrained twin, when the point has one.
    pub baseline: Option<String>,
}

/// `study.json`.
#[derive(Debug, Clone)]
pub struct StudyMeta {
    pub study: String,
    pub study_sha256: String,
    pub code_version: String,
    pub axes: Vec<String>,
    pub points: Vec<PointMeta>,
}

/// One run of a point.
#[derive(Debug, Clone)]
pub struct Run {
    /// Index into [`StudyMeta::points`].
    pub point: usize,
    /// `DIR/runs/<id>/`.
    pub dir: PathBuf,
    pub summary: Value,
    pub point_json: Value,
}

/// A study read from its folders.
#[derive(Debug, Clone)]
pub struct Study {
    pub meta: StudyMeta,
    pub dirs: Vec<PathBuf>,
    /// One run per point that ran (the first folder's, for a point that ran twice), in point order.
    pub runs: Vec<Run>,
    /// Ids of points that did not run.
    pub missing: Vec<String>,
    /// Ids of points that ran more than once, with the folders of every run.
    pub duplicated: Vec<(String, Vec<PathBuf>)>,
}

impl Study {
    /// Whether every point ran exactly once.
    pub fn is_whole(&self) -> bool {
        self.missing.is_empty() && self.duplicated.is_empty()
    }

    /// What is missing and duplicated, for people (empty when whole).
    pub fn problems(&self) -> String {
        let mut o = String::new();
        if !self.missing.is_empty() {
            o.push_str(&format!("{} of {} points did not run: {}", self.missing.len(), self.meta.points.len(), self.missing.join(", ")));
        }
        if !self.duplicated.is_empty() {
            if !o.is_empty() {
                o.push_str("; ");
            }
            let list: Vec<String> =
                self.duplicated.iter().map(|(id, dirs)| format!("{id} (in {})", dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", "))).collect();
            o.push_str(&format!("{} points ran more than once: {}", self.duplicated.len(), list.join("; ")));
        }
        o
    }

    /// The run of point `id`, if it ran.
    pub fn run_of(&self, id: &str) -> Option<&Run> {
        self.runs.iter().find(|r| self.meta.points[r.point].id == id)
    }
}

pub(crate) fn read_json(path: &Path, hint: &str) -> Result<Value, StudyError> {
    let text = fs::read_to_string(path).map_err(|source| StudyError::Read { path: path.to_owned(), hint: hint.to_owned(), source })?;
    serde_json::from_str(&text).map_err(|e| StudyError::Format { path: path.to_owned(), message: format!("not valid JSON: {e}") })
}

fn field<'a>(v: &'a Value, key: &str, path: &Path, what: &str) -> Result<&'a Value, StudyError> {
    v.get(key).ok_or_else(|| StudyError::Format { path: path.to_owned(), message: format!("`{key}` is missing; expected {what}") })
}

fn text(v: &Value, key: &str, path: &Path) -> Result<String, StudyError> {
    field(v, key, path, "text")?.as_str().map(str::to_owned).ok_or_else(|| StudyError::Format { path: path.to_owned(), message: format!("`{key}` is not text") })
}

fn parse_point(v: &Value, path: &Path, at: usize) -> Result<PointMeta, StudyError> {
    let bad = |m: String| StudyError::Format { path: path.to_owned(), message: format!("`points.{at}`: {m}") };
    let id = v.get("id").and_then(Value::as_str).ok_or_else(|| bad("`id` is missing or not text".into()))?.to_owned();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"._-".contains(&b)) || id.starts_with('.') {
        return Err(bad(format!("`id` {id:?} is not a folder name of [a-z0-9._-]")));
    }
    let index = v.get("index").and_then(Value::as_u64).map_or(at, |i| i as usize);
    let name = v.get("name").and_then(Value::as_str).unwrap_or(&id).to_owned();
    let params = v.get("params").and_then(Value::as_object).cloned().ok_or_else(|| bad("`params` is missing or not a map".into()))?;
    let method = v
        .get("method")
        .and_then(Value::as_str)
        .or_else(|| params.get("distributor.method").and_then(Value::as_str))
        .ok_or_else(|| bad("`method` is missing".into()))?
        .to_owned();
    let baseline = match v.get("baseline") {
        None | Some(Value::Null) => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(other) => return Err(bad(format!("`baseline` is {other}; expected a point id or null"))),
    };
    Ok(PointMeta { index, id, name, params, method, baseline })
}

/// Read `DIR/study.json`.
///
/// # Errors
/// [`StudyError::Read`] or `Format`, naming the file and the field.
pub fn read_meta(dir: &Path) -> Result<StudyMeta, StudyError> {
    let path = dir.join("study.json");
    let v = read_json(&path, " (is this a folder that `coload sweep --out` wrote?)")?;
    let format = field(&v, "format", &path, "1")?;
    if format.as_u64() != Some(1) {
        return Err(StudyError::Format { path, message: format!("`format` is {format}; this coload reads format 1 (a newer coload wrote it?)") });
    }
    let axes = field(&v, "axes", &path, "a list of dotted keys")?
        .as_array()
        .and_then(|a| a.iter().map(|x| x.as_str().map(str::to_owned)).collect::<Option<Vec<_>>>())
        .ok_or_else(|| StudyError::Format { path: path.clone(), message: "`axes` is not a list of text".into() })?;
    let points = field(&v, "points", &path, "a list of points")?
        .as_array()
        .ok_or_else(|| StudyError::Format { path: path.clone(), message: "`points` is not a list".into() })?
        .iter()
        .enumerate()
        .map(|(i, p)| parse_point(p, &path, i))
        .collect::<Result<Vec<_>, _>>()?;
    let mut seen = BTreeMap::new();
    for p in &points {
        if let Some(other) = seen.insert(p.id.clone(), p.index) {
            return Err(StudyError::Format { path, message: format!("points {other} and {} have the same id {}", p.index, p.id) });
        }
    }
    for p in &points {
        if let Some(b) = &p.baseline
            && !seen.contains_key(b)
        {
            return Err(StudyError::Format { path, message: format!("point {}: its baseline {b} is not a point of the study", p.id) });
        }
    }
    Ok(StudyMeta {
        study: text(&v, "study", &path)?,
        study_sha256: text(&v, "study_sha256", &path)?,
        code_version: text(&v, "code_version", &path)?,
        axes,
        points,
    })
}

/// Read the study in `dirs` (the same folder named twice counts once).
///
/// # Errors
/// [`StudyError::DifferentStudies`] when two folders hold different studies; `ForeignRun`
/// when a run folder belongs to another study; `Read`, `Format` for unreadable files. Missing
/// and duplicated points are not errors here (see [`Study::is_whole`]).
pub fn read_study(dirs: &[PathBuf]) -> Result<Study, StudyError> {
    let mut unique: Vec<PathBuf> = Vec::new();
    for d in dirs {
        let canon = fs::canonicalize(d).map_err(|source| StudyError::Read { path: d.clone(), hint: " (no such study folder?)".into(), source })?;
        if !unique.iter().any(|u| fs::canonicalize(u).is_ok_and(|c| c == canon)) {
            unique.push(d.clone());
        }
    }
    let first = unique.first().ok_or(StudyError::NoFolders)?;
    let meta = read_meta(first)?;
    for d in &unique[1..] {
        let other = read_meta(d)?;
        if other.study_sha256 != meta.study_sha256 {
            return Err(StudyError::DifferentStudies {
                first: first.join("study.json"),
                first_sha: meta.study_sha256.clone(),
                second: d.join("study.json"),
                second_sha: other.study_sha256,
            });
        }
    }
    let by_id: BTreeMap<&str, usize> = meta.points.iter().enumerate().map(|(i, p)| (p.id.as_str(), i)).collect();
    let mut found: Vec<Vec<Run>> = vec![Vec::new(); meta.points.len()];
    for d in &unique {
        let runs = d.join("runs");
        let entries = match fs::read_dir(&runs) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(source) => return Err(StudyError::Read { path: runs, hint: String::new(), source }),
        };
        let mut names: Vec<String> = entries.filter_map(|e| e.ok()).filter(|e| e.path().is_dir()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        for name in names {
            if name.starts_with('.') {
                continue;
            }
            let dir = runs.join(&name);
            let point_path = dir.join("point.json");
            if !point_path.is_file() {
                continue;
            }
            let point_json = read_json(&point_path, "")?;
            if let Some(sha) = point_json.get("study_sha256").and_then(Value::as_str)
                && sha != meta.study_sha256
            {
                return Err(StudyError::ForeignRun { path: dir, found: sha.to_owned(), expected: meta.study_sha256.clone() });
            }
            let Some(&point) = by_id.get(name.as_str()) else {
                return Err(StudyError::ForeignRun { path: dir, found: format!("a point `{name}` that study.json does not list"), expected: meta.study_sha256.clone() });
            };
            let summary = read_json(&dir.join("summary.json"), " (the run's point.json is there but not its summary)")?;
            found[point].push(Run { point, dir, summary, point_json });
        }
    }
    let mut runs = Vec::new();
    let mut missing = Vec::new();
    let mut duplicated = Vec::new();
    for (i, mut f) in found.into_iter().enumerate() {
        let id = meta.points[i].id.clone();
        match f.len() {
            0 => missing.push(id),
            1 => runs.push(f.remove(0)),
            _ => {
                duplicated.push((id, f.iter().map(|r| r.dir.clone()).collect()));
                runs.push(f.remove(0));
            }
        }
    }
    Ok(Study { meta, dirs: unique, runs, missing, duplicated })
}
