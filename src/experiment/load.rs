//! Reading an experiment file: parse ([`super::spec`]), then the checks that need no scene,
//! each error naming the file, the line and column, the field and the fix.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::locate::{Position, locate};
use super::spec::{ArmSettings, ExperimentSpec, Feedback, Gains};
use crate::distributor::Distributor;

/// Why an experiment cannot run. Every variant names the file; all but `Io` the position.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The file could not be read.
    #[error("{}: cannot read the experiment: {source}", file.display())]
    Io { file: PathBuf, source: std::io::Error },
    /// Not valid YAML of the experiment's shape (unknown keys list the valid ones).
    #[error("{}:{line}:{column}: {message}", file.display())]
    Parse { file: PathBuf, line: usize, column: usize, message: String },
    /// A value is out of range or inconsistent with the scene.
    #[error("{}:{line}:{column}: `{field}`: {message}", file.display())]
    Invalid { file: PathBuf, line: usize, column: usize, field: String, message: String },
}

impl ExperimentError {
    /// The field path (`arms.a2.power_cap`) of an `Invalid` error.
    pub fn field(&self) -> Option<&str> {
        match self {
            ExperimentError::Invalid { field, .. } => Some(field),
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
    /// The parsed content.
    pub spec: ExperimentSpec,
}

/// Split `a.b[2].c` into `["a", "b", "2", "c"]`.
fn split_path(field: &str) -> Vec<String> {
    field.replace('[', ".").replace(']', "").split('.').filter(|s| !s.is_empty()).map(str::to_owned).collect()
}

impl Experiment {
    /// Parse `text` as the experiment `file` and run the checks that need no scene.
    ///
    /// # Errors
    /// [`ExperimentError::Parse`] or [`ExperimentError::Invalid`].
    pub fn parse(file: &Path, text: String) -> Result<Experiment, ExperimentError> {
        let spec: ExperimentSpec = serde_yaml::from_str(&text).map_err(|e| {
            let (line, column) = e.location().map_or((1, 1), |l| (l.line(), l.column()));
            let (line, column, message) = refine_position(&text, line, column, &e.to_string());
            ExperimentError::Parse { file: file.to_owned(), line, column, message }
        })?;
        let exp = Experiment { file: file.to_owned(), text, spec };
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

    /// The scene file's path.
    pub fn scene_path(&self) -> PathBuf {
        self.folder().join(&self.spec.scene)
    }

    /// The position of a dotted field path (`arms.a2.power_cap`, `trajectory.waypoints[1].time`).
    pub fn position(&self, field: &str) -> Position {
        let parts = split_path(field);
        let refs: Vec<&str> = parts.iter().map(String::as_str).collect();
        locate(&self.text, &refs)
    }

    /// An [`ExperimentError::Invalid`] at `field`.
    pub fn invalid(&self, field: impl Into<String>, message: impl Into<String>) -> ExperimentError {
        let field = field.into();
        let Position { line, column } = self.position(&field);
        ExperimentError::Invalid { file: self.file.clone(), line, column, field, message: message.into() }
    }

    fn check(&self) -> Result<(), ExperimentError> {
        let s = &self.spec;
        let positive = |field: &str, v: f64, unit: &str| -> Result<(), ExperimentError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.invalid(field, format!("is {v} {unit}; it must be a finite number greater than zero")))
            }
        };
        let non_negative = |field: &str, v: f64, unit: &str| -> Result<(), ExperimentError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(self.invalid(field, format!("is {v} {unit}; it must be a finite number, zero or more")))
            }
        };
        if s.name.trim().is_empty() || s.name.contains(['/', '\\']) {
            return Err(self.invalid("name", "must be a non-empty name without `/` (it names the output folder)"));
        }
        positive("duration", s.duration, "s")?;
        if let Some(dt) = s.timestep {
            positive("timestep", dt, "s")?;
            if dt > s.duration {
                return Err(self.invalid("timestep", format!("{dt} s is longer than the duration {} s", s.duration)));
            }
        }
        positive("record.rate_hz", s.record.rate_hz, "Hz")?;
        positive("record.visual_rate_hz", s.record.visual_rate_hz, "Hz")?;
        if s.record.out.as_deref().is_some_and(|o| o.trim().is_empty()) {
            return Err(self.invalid("record.out", "is empty; give a folder, or omit it for `runs/<name>`"));
        }
        non_negative("control.settle", s.control.settle, "s")?;
        non_negative("control.null_space_damping", s.control.null_space_damping, "1/s")?;
        positive("control.divergence.position_error_m", s.control.divergence.position_error_m, "m")?;
        positive("control.divergence.orientation_error_rad", s.control.divergence.orientation_error_rad, "rad")?;
        if let Feedback::Pd { position, orientation } = s.control.feedback {
            for (part, Gains { kp, kd }) in [("position", position), ("orientation", orientation)] {
                non_negative(&format!("control.feedback.{part}.kp"), kp, "1/s^2")?;
                non_negative(&format!("control.feedback.{part}.kd"), kd, "1/s")?;
            }
        }
        if let Err(e) = Distributor::new(s.distributor.settings.clone()) {
            return Err(self.invalid("distributor.settings", e.to_string()));
        }
        for (name, a) in &s.arms {
            self.check_arm(name, a)?;
        }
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
        if let Some(i) = o.inertia {
            let m = inertia_matrix(&i);
            let ok = i.iter().all(|v| v.is_finite()) && m.cholesky().is_some();
            if !ok {
                return Err(self.invalid(
                    "object.inertia",
                    format!("{i:?} is not a positive definite inertia [ixx, iyy, izz, ixy, ixz, iyz] (kg m^2)"),
                ));
            }
        }
        Ok(())
    }

    fn check_arm(&self, name: &str, a: &ArmSettings) -> Result<(), ExperimentError> {
        let field = |k: &str| format!("arms.{name}.{k}");
        if let Some(c) = a.power_cap
            && !(c.is_finite() && c >= 0.0)
        {
            return Err(self.invalid(field("power_cap"), format!("is {c}; a power cap must be finite and >= 0")));
        }
        for (key, v) in [("torque_limit", &a.torque_limit), ("weight", &a.weight)] {
            if let Some(v) = v
                && let Some(bad) = v.values().iter().find(|x| !(x.is_finite() && **x > 0.0))
            {
                return Err(self.invalid(field(key), format!("contains {bad}; every entry must be finite and > 0")));
            }
        }
        Ok(())
    }
}

/// serde_yaml's position of an unknown or duplicate key is sometimes the start of the
/// enclosing document (inside internally tagged enums such as `trajectory`, and for duplicate
/// top-level keys). Point at the key itself instead, and drop the message's own
/// "at line L column C" suffix (the error prints the position in front).
fn refine_position(text: &str, line: usize, column: usize, message: &str) -> (usize, usize, String) {
    let message = match message.rfind(" at line ") {
        Some(i) if message[i..].contains(" column ") => message[..i].to_owned(),
        _ => message.to_owned(),
    };
    let key = ["unknown field `", "duplicate field `"].iter().find_map(|p| {
        let rest = &message[message.find(p)? + p.len()..];
        Some((rest[..rest.find('`')?].to_owned(), p.starts_with("duplicate")))
    });
    let Some((key, duplicate)) = key else { return (line, column, message) };
    let hits = super::locate::key_positions(text, &key);
    if hits.iter().any(|p| p.line == line) && !duplicate {
        return (line, column, message);
    }
    let pick = if duplicate { hits.get(1) } else { hits.iter().find(|p| p.line >= line).or(hits.first()) };
    let Some(p) = pick else { return (line, column, message) };
    // Name the top-level block the key sits in when serde lost the path.
    let lines: Vec<&str> = text.lines().take(p.line).collect();
    let top = lines.iter().rev().find_map(|l| {
        let t = l.trim_end();
        (!t.is_empty() && !t.starts_with([' ', '#', '-'])).then(|| t.split(':').next().unwrap_or("").to_owned())
    });
    let message = match top {
        Some(top) if p.column > 1 && !message.starts_with(&top) => format!("{top}: {message}"),
        _ => message,
    };
    (p.line, p.column, message)
}

/// The symmetric 3x3 inertia of `[ixx, iyy, izz, ixy, ixz, iyz]`.
pub fn inertia_matrix(i: &[f64; 6]) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2])
}
