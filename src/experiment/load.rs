//! Reading an experiment file: the YAML pre-check and tree (`yaml_guard`), the overrides
//! ([`super::overrides`]), the typed parse ([`super::spec`], errors worded by
//! `experiment::shape`), then the checks that need no scene; each error names the file, the line
//! and column (or the override), the field and the fix.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::overrides::{Override, as_typed, dotted};
use super::spec::{ArmSettings, ExperimentSpec, Feedback, Gains};
use super::trajectory::TrajectorySpec;
use crate::distributor::Distributor;
use crate::yaml_guard::de::{DeError, DeErrorKind};
use crate::yaml_guard::{self, Mark, Node, Value};


/// A 1-based position in the experiment file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
}

/// Why an experiment cannot run. Every variant names the file; all but `Io` and `Override`
/// the position.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The file could not be read.
    #[error("{}: cannot read the experiment: {source}", file.display())]
    Io { file: PathBuf, source: std::io::Error },
    /// Not YAML the pre-check accepts (syntax, depth, tags, anchors, duplicate keys, a second
    /// document; see `yaml_guard`), or a shape error at the top level.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Parse { file: PathBuf, line: usize, column: usize, message: String },
    /// A value of the wrong type or shape, an unknown or missing key, a value out of range or
    /// inconsistent with the scene.
    #[error("{}:{line}:{column}: `{field}`: {message}", file.display())]
    Invalid { file: PathBuf, line: usize, column: usize, field: String, message: String },
    /// A value given outside the file (`--duration`, `--method`) is wrong, or makes the
    /// experiment invalid; `origin` is how it was given (`--method paper`).
    #[error("{origin}: `{field}`: {message} (in {})", file.display())]
    Override { file: PathBuf, origin: String, field: String, message: String },
}

impl ExperimentError {
    /// The field path (`arms.a2.power_cap`) of an `Invalid` or `Override` error.
    pub fn field(&self) -> Option<&str> {
        match self {
            ExperimentError::Invalid { field, .. } | ExperimentError::Override { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// A parsed experiment with its text (for error positions) and folder (for relative paths).
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The file it came from.
    pub file: PathBuf,
    /// Its text, verbatim (recorded in the MCAP metadata).
    pub text: String,
    /// The parsed content, overrides applied.
    pub spec: ExperimentSpec,
    /// The values given outside the file, in the order applied (see [`Experiment::with_overrides`]).
    pub overrides: Vec<Override>,
    /// Set by a study for a scene it generated (`scene: {ring: [..]}`); `None` for a scene
    /// file the experiment names. Kept by [`Experiment::with_overrides`].
    pub generated_scene: Option<GeneratedScene>,
    /// The YAML tree the spec was parsed from, with every node's origin.
    tree: Node,
}

/// A scene a study generated into its output folder: the experiment's `scene` is then
/// relative to `folder` (not to the experiment's folder), and the run's summary names the
/// scene by `label` and that relative path (`ring:8 (scenes/ring-8.xml in the study
/// folder)`), the same wherever the study folder lies.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratedScene {
    /// The folder `scene` is relative to (the study's output folder).
    pub folder: PathBuf,
    /// How the study names the scene (`ring:8`).
    pub label: String,
}

/// Split `a.b[2].c` into `["a", "b", "2", "c"]`.
fn split_path(field: &str) -> Vec<String> {
    dotted(field).split('.').filter(|s| !s.is_empty()).map(str::to_owned).collect()
}

/// The first node in `node`'s subtree given outside the file.
fn given(node: &Node) -> Option<usize> {
    if let Mark::Given(i) = node.mark {
        return Some(i);
    }
    match &node.value {
        Value::Scalar { .. } => None,
        Value::Seq(items) => items.iter().find_map(given),
        Value::Map(entries) => entries.iter().find_map(|(k, v)| given(k).or_else(|| given(v))),
    }
}

impl Experiment {
    /// Parse `text` as the experiment `file` and run the checks that need no scene.
    ///
    /// # Errors
    /// [`ExperimentError::Parse`] or [`ExperimentError::Invalid`].
    pub fn parse(file: &Path, text: String) -> Result<Experiment, ExperimentError> {
        Experiment::parse_with(file, text, Vec::new())
    }

    /// [`Experiment::parse`] with `overrides` applied to the YAML tree before the typed parse.
    pub(crate) fn parse_with(file: &Path, text: String, overrides: Vec<Override>) -> Result<Experiment, ExperimentError> {
        let mut tree = yaml_guard::parse(&text).map_err(|e| ExperimentError::Parse {
            file: file.to_owned(),
            line: e.line,
            column: e.column,
            message: e.to_string(),
        })?;
        for (i, o) in overrides.iter().enumerate() {
            o.apply(&mut tree, i).map_err(|message| ExperimentError::Override {
                file: file.to_owned(),
                origin: o.origin.clone(),
                field: o.key.clone(),
                message,
            })?;
        }
        let mut spec = match yaml_guard::de::from_node::<ExperimentSpec>(&tree) {
            Ok(spec) => spec,
            Err(e) => return Err(shape_error(file, &overrides, &e)),
        };
        // Random waypoints are drawn from the experiment's seed.
        let seed = spec.seed;
        if let Some(TrajectorySpec::RandomWaypoints { seed: s, .. }) = &mut spec.trajectory {
            *s = seed;
        }
        let exp = Experiment { file: file.to_owned(), text, spec, overrides, generated_scene: None, tree };
        exp.check()?;
        Ok(exp)
    }

    /// Read and parse an experiment file.
    ///
    /// # Errors
    /// As [`Experiment::parse`], or [`ExperimentError::Io`].
    pub fn load(file: &Path) -> Result<Experiment, ExperimentError> {
        let text = std::fs::read_to_string(file).map_err(|source| ExperimentError::Io { file: file.to_owned(), source })?;
        Experiment::parse(file, text)
    }

    /// The folder relative paths in the file are resolved against.
    pub fn folder(&self) -> PathBuf {
        self.file.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }

    /// The scene file's path: `scene` against the experiment's folder (or against the
    /// study folder of a [`GeneratedScene`]).
    pub fn scene_path(&self) -> PathBuf {
        match &self.generated_scene {
            Some(g) => g.folder.join(&self.spec.scene),
            None => self.folder().join(&self.spec.scene),
        }
    }

    /// How a run's summary names the scene: `None` for a scene file the experiment names
    /// (the summary gives its path); for a [`GeneratedScene`] its label and its path
    /// relative to the study folder, e.g. `ring:8 (scenes/ring-8.xml in the study folder)`.
    pub fn scene_name(&self) -> Option<String> {
        self.generated_scene.as_ref().map(|g| format!("{} ({} in the study folder)", g.label, self.spec.scene))
    }

    /// The position of a dotted field path (`arms.a2.power_cap`, `trajectory.waypoints[1].time`):
    /// its key (a list item: the item), or the deepest step of it the file has; 1:1 for a
    /// value given outside the file.
    pub fn position(&self, field: &str) -> Position {
        let (_, mark) = self.origin(field);
        let (line, column) = mark.position().unwrap_or((1, 1));
        Position { line, column }
    }

    /// Where the value at `field` came from: `(Some(i), _)` when override `i` gave it (or
    /// part of it), else the mark of its key in the file. Of several overrides on the path
    /// (`--set trajectory={..}` then `--set trajectory.waypoints.1.time=..`), the deepest
    /// node's.
    fn origin(&self, field: &str) -> (Option<usize>, Mark) {
        let mut node = &self.tree;
        let mut mark = Mark::File { line: 1, column: 1 };
        let mut deepest = None;
        for step in split_path(field) {
            let next = match &node.value {
                Value::Map(_) => node.entry(&step).map(|(k, v)| (k.mark, v)),
                Value::Seq(items) => step.parse::<usize>().ok().and_then(|i| items.get(i)).map(|v| (v.mark, v)),
                Value::Scalar { .. } => None,
            };
            let Some((m, v)) = next else { return (deepest, mark) };
            for n in [m, v.mark] {
                if let Mark::Given(i) = n {
                    deepest = Some(i);
                }
            }
            if deepest.is_none() {
                mark = m;
            }
            node = v;
        }
        (given(node).or(deepest), mark)
    }

    /// An [`ExperimentError::Invalid`] at `field` ([`ExperimentError::Override`] when an
    /// override gave its value).
    pub fn invalid(&self, field: impl Into<String>, message: impl Into<String>) -> ExperimentError {
        let field = field.into();
        let message = message.into();
        match self.origin(&field) {
            (Some(i), _) => {
                let origin = self.overrides.get(i).map_or_else(|| "an override".to_owned(), |o| o.origin.clone());
                ExperimentError::Override { file: self.file.clone(), origin, field, message }
            }
            (None, mark) => {
                let (line, column) = mark.position().unwrap_or((1, 1));
                ExperimentError::Invalid { file: self.file.clone(), line, column, field, message }
            }
        }
    }

    /// Whether an override gave the value at `field`.
    fn overridden(&self, field: &str) -> bool {
        self.origin(field).0.is_some()
    }

    fn check(&self) -> Result<(), ExperimentError> {
        let s = &self.spec;
        let positive = |field: &str, v: f64, unit: &str| -> Result<(), ExperimentError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.invalid(field, format!("is {} {unit}; it must be a finite number greater than zero", as_typed(v))))
            }
        };
        let non_negative = |field: &str, v: f64, unit: &str| -> Result<(), ExperimentError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(self.invalid(field, format!("is {} {unit}; it must be a finite number, zero or more", as_typed(v))))
            }
        };
        if let Err(why) = check_name(&s.name) {
            return Err(self.invalid("name", format!("{why}; the name is one folder name (the output folder `runs/<name>`)")));
        }
        positive("duration", s.duration, "s")?;
        if let Some(dt) = s.timestep {
            positive("timestep", dt, "s")?;
            if dt > s.duration {
                // Blame the value given last: an override of the duration, else the timestep.
                return Err(if self.overridden("duration") && !self.overridden("timestep") {
                    self.invalid("duration", format!("{} s is shorter than the timestep {} s", as_typed(s.duration), as_typed(dt)))
                } else {
                    self.invalid("timestep", format!("{} s is longer than the duration {} s", as_typed(dt), as_typed(s.duration)))
                });
            }
        }
        positive("record.rate_hz", s.record.rate_hz, "Hz")?;
        positive("record.visual_rate_hz", s.record.visual_rate_hz, "Hz")?;
        positive("record.ellipsoid_scale", s.record.ellipsoid_scale, "(a factor)")?;
        positive("record.wrench_scale", s.record.wrench_scale, "(a factor)")?;
        if s.record.out.as_deref().is_some_and(|o| o.trim().is_empty()) {
            return Err(self.invalid("record.out", "is empty; give a folder, or omit it for `runs/<name>`"));
        }
        non_negative("control.settle", s.control.settle, "s")?;
        non_negative("control.null_space_damping", s.control.null_space_damping, "1/s")?;
        non_negative("control.joint_limit_gain", s.control.joint_limit_gain, "rad/s^2")?;
        positive("control.divergence.position_error_m", s.control.divergence.position_error_m, "m")?;
        positive("control.divergence.orientation_error_rad", s.control.divergence.orientation_error_rad, "rad")?;
        if let Feedback::Pd { position, orientation } = s.control.feedback {
            for (part, Gains { kp, kd }) in [("position", position), ("orientation", orientation)] {
                non_negative(&format!("control.feedback.{part}.kp"), kp, "1/s^2")?;
                non_negative(&format!("control.feedback.{part}.kd"), kd, "1/s")?;
            }
        }
        if let Err(e) = Distributor::new(s.distributor.settings.clone()) {
            // Name the setting's own key (and its line), not the block.
            if let crate::distributor::InputError::Setting { field, value, reason } = &e {
                return Err(self.invalid(format!("distributor.settings.{field}"), format!("is {value}: {reason}")));
            }
            return Err(self.invalid("distributor.settings", e.to_string()));
        }
        for (name, a) in &s.arms {
            self.check_arm(name, a)?;
        }
        self.check_mujoco()?;
        let o = &s.object;
        if let Some(m) = o.mass {
            positive("object.mass", m, "kg")?;
        }
        if let Some(r) = o.reference_point
            && r.iter().any(|v| !v.is_finite())
        {
            return Err(self.invalid("object.reference_point", "every entry must be finite (m, body frame)"));
        }
        if let Some(c) = o.com
            && c.iter().any(|v| !v.is_finite())
        {
            return Err(self.invalid("object.com", "every entry must be finite (m, body frame)"));
        }
        if let Some(p) = &o.perturb {
            for (key, v, unit) in [("mass", p.mass, "(relative)"), ("inertia", p.inertia, "(relative)")] {
                if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                    return Err(self.invalid(
                        format!("object.perturb.{key}"),
                        format!("is {v} {unit}; it must be within [0, 1): the belief is drawn within +-{key} times the base value, which must stay positive"),
                    ));
                }
            }
            non_negative("object.perturb.com", p.com, "m")?;
        }
        if let Some(why) = o.inertia.as_ref().and_then(super::inertia::inconsistency) {
            return Err(self.invalid("object.inertia", why));
        }
        Ok(())
    }

    fn check_arm(&self, name: &str, a: &ArmSettings) -> Result<(), ExperimentError> {
        let field = |k: &str| format!("arms.{name}.{k}");
        let max = crate::distributor::MAX_MAGNITUDE;
        if let Some(c) = a.power_cap
            && !(c.is_finite() && (c == 0.0 || (1.0 / max..=max).contains(&c)))
        {
            return Err(self.invalid(
                field("power_cap"),
                format!(
                    "is {}; a power cap must be 0 or within [{:e}, {max:e}] (leave it out for an arm without a cap)",
                    short(c),
                    1.0 / max
                ),
            ));
        }
        for (key, v, lo) in [("torque_limit", &a.torque_limit, 0.0), ("weight", &a.weight, 1.0 / max)] {
            if let Some(v) = v
                && let Some(bad) = v.values().iter().find(|x| !(x.is_finite() && **x > 0.0 && **x >= lo && **x <= max))
            {
                return Err(self.invalid(field(key), format!("contains {}; every entry must be finite, > 0 and within [{lo:e}, {max:e}]", short(*bad))));
            }
        }
        Ok(())
    }
}

/// `x` for a message: plain in [1e-4, 1e6), else in scientific notation.
fn short(x: f64) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) || !x.is_finite() { format!("{x}") } else { format!("{x:e}") }
}

/// Why `name` is not one path component (`runs/<name>` must stay inside `runs/`).
fn check_name(name: &str) -> Result<(), String> {
    if name.trim().is_empty() {
        return Err("is empty".into());
    }
    if name == "." || name == ".." {
        return Err(format!("is `{name}`, which names a folder above or at `runs/`, not one of its own"));
    }
    if let Some(c) = name.chars().find(|c| matches!(c, '/' | '\\' | '\0')) {
        let c = if c == '\0' { "NUL".to_owned() } else { format!("`{c}`") };
        return Err(format!("contains {c}, a path separator or a character no file name may hold"));
    }
    Ok(())
}

/// A typed-parse error as an [`ExperimentError`]: at its node in the file, or naming the
/// override that gave the node.
fn shape_error(file: &Path, overrides: &[Override], e: &DeError) -> ExperimentError {
    let (path, message) = super::shape::message(&e.path, &e.kind);
    let field = path.join(".");
    match e.mark {
        Some(Mark::Given(i)) => ExperimentError::Override {
            file: file.to_owned(),
            origin: overrides.get(i).map_or_else(|| "an override".to_owned(), |o| o.origin.clone()),
            field,
            message,
        },
        mark => {
            let (line, column) = mark.and_then(|m| m.position()).unwrap_or((1, 1));
            if field.is_empty() {
                let message = match &e.kind {
                    DeErrorKind::InvalidType { found, .. } => format!(
                        "the file holds {found}, not an experiment; give at least `name`, `scene` and `duration` (see experiments/README.md)"
                    ),
                    _ => message,
                };
                ExperimentError::Parse { file: file.to_owned(), line, column, message }
            } else {
                ExperimentError::Invalid { file: file.to_owned(), line, column, field, message }
            }
        }
    }
}

/// The symmetric 3x3 inertia of `[ixx, iyy, izz, ixy, ixz, iyz]`.
pub fn inertia_matrix(i: &[f64; 6]) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2])
}
