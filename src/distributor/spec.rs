//! The problem file of `coload distribute` and `coload ellipsoid` (JSON or YAML):
//!
//! ```text
//! {"object_wrench": [m numbers],
//!  "arms": [{"name": "a0", "jacobian": [[n_k numbers], ... m rows], "bias": [n_k numbers],
//!            "power_cap": 12.5, "torque_limit": [n_k numbers], "weight": [n_k numbers],
//!            "grasp_point": [3 numbers]}],
//!  "settings": {"max_condition": 1e6, ...}}
//! ```
//! `name`, `power_cap`, `torque_limit`, `weight`, `grasp_point` and `settings` are optional.
//! Unknown keys are errors. Units and frames as in `super::problem`.

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector};
use serde::Deserialize;
use thiserror::Error;

use super::error::InputError;
use super::problem::{Arm, Problem};
use super::status::Settings;

/// One arm as written in the file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Arm name; `a{index}` when absent.
    pub name: Option<String>,
    /// `J_k` as m rows of n_k numbers.
    pub jacobian: Vec<Vec<f64>>,
    /// `C_k`, n_k numbers.
    pub bias: Vec<f64>,
    /// `P_k,max`.
    pub power_cap: Option<f64>,
    /// Symmetric torque limits, n_k numbers.
    pub torque_limit: Option<Vec<f64>>,
    /// Per-joint weights, n_k numbers.
    pub weight: Option<Vec<f64>>,
    /// Grasp point relative to `O` (3 numbers for m = 6, 2 for m = 3).
    pub grasp_point: Option<Vec<f64>>,
}

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    /// `w_obj`, m numbers.
    pub object_wrench: Vec<f64>,
    /// The arms.
    pub arms: Vec<ArmSpec>,
    /// Solver settings (all optional).
    #[serde(default)]
    pub settings: Settings,
}

/// Why a problem file could not be used.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    /// The file is not valid JSON/YAML of the expected shape.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse { path: PathBuf, line: usize, column: usize, message: String },
    /// The numbers are inconsistent or out of range.
    #[error("{}: {source}", path.display())]
    Input { path: PathBuf, source: InputError },
}

impl ProblemSpec {
    /// Parse JSON (when the text starts with `{`) or YAML.
    ///
    /// # Errors
    /// `(line, column, message)` of the first syntax or shape error.
    pub fn parse(text: &str) -> Result<Self, (usize, usize, String)> {
        if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| (e.line(), e.column(), e.to_string()))
        } else {
            crate::yaml_guard::check(text).map_err(|e| (e.line, e.column, e.to_string()))?;
            serde_yaml::from_str(text).map_err(|e| {
                let (l, c) = e.location().map_or((0, 0), |l| (l.line(), l.column()));
                (l, c, e.to_string())
            })
        }
    }

    /// Build the validated [`Problem`].
    ///
    /// # Errors
    /// [`InputError`] naming the arm and field.
    pub fn to_problem(&self) -> Result<Problem, InputError> {
        let m = self.object_wrench.len();
        // Sizes first, before anything of the problem's size is allocated.
        super::limits::check_arms(self.arms.len())?;
        for (k, a) in self.arms.iter().enumerate() {
            let name = a.name.clone().unwrap_or_else(|| format!("a{k}"));
            super::limits::check_joints(&name, a.jacobian.first().map_or(0, Vec::len))?;
        }
        let mut arms = Vec::with_capacity(self.arms.len());
        for (k, a) in self.arms.iter().enumerate() {
            let name = a.name.clone().unwrap_or_else(|| format!("a{k}"));
            let rows = a.jacobian.len();
            let n = a.jacobian.first().map_or(0, Vec::len);
            if rows != m {
                return Err(InputError::Shape {
                    arm: name,
                    field: "jacobian",
                    expected: format!("{m} rows (the length of object_wrench)"),
                    got: format!("{rows} rows"),
                });
            }
            if let Some(r) = a.jacobian.iter().position(|row| row.len() != n) {
                return Err(InputError::Shape {
                    arm: name,
                    field: "jacobian",
                    expected: format!("every row with {n} numbers (as row 0)"),
                    got: format!("row {r} with {}", a.jacobian[r].len()),
                });
            }
            let j = DMatrix::from_fn(rows, n, |r, c| a.jacobian[r][c]);
            let mut arm = Arm::new(name, j, DVector::from_vec(a.bias.clone()));
            arm.power_cap = a.power_cap;
            arm.torque_limit = a.torque_limit.clone().map(DVector::from_vec);
            arm.weight = a.weight.clone().map(DVector::from_vec);
            arm.grasp_point = a.grasp_point.clone().map(DVector::from_vec);
            arms.push(arm);
        }
        Problem::new(DVector::from_vec(self.object_wrench.clone()), arms)
    }
}

/// A parse message made to read like the experiment loader's: without serde_yaml's trailing
/// ` at line L column C` (the location is already in front), with "did you mean" for a
/// misspelt key (edit distance, a swap of neighbours one edit, case ignored), and saying so
/// when the file is an experiment rather than a problem.
fn tidy_parse_message(text: &str, line: usize, column: usize, message: String) -> String {
    let tail = format!(" at line {line} column {column}");
    let mut m = match message.strip_suffix(&tail) {
        Some(head) => head.to_owned(),
        None => message,
    };
    const UNKNOWN: &str = "unknown field `";
    if let Some(at) = m.find(UNKNOWN) {
        let word = m[at + UNKNOWN.len()..].split('`').next().unwrap_or_default();
        let names: Vec<&str> = m.split("expected one of ").nth(1).map_or_else(Vec::new, |l| l.split('`').skip(1).step_by(2).collect());
        let hint = crate::suggest::did_you_mean(word, &names);
        m.push_str(&hint);
        // An experiment file has top-level keys a problem never has.
        let experiment = text.lines().any(|l| ["scene:", "trajectory:", "duration:"].iter().any(|k| l.starts_with(k)));
        if experiment {
            m.push_str("; this looks like an experiment file (`scene`, `duration`, `trajectory`): `coload run` reads those, `coload distribute` distribution problems");
        }
    }
    m
}

/// Read, parse and validate a problem file.
///
/// # Errors
/// [`LoadError`] naming the file, and the line and column or the arm and field.
pub fn load(path: &Path) -> Result<(Problem, Settings), LoadError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| LoadError::Io { path: path.to_owned(), source })?;
    let spec = ProblemSpec::parse(&text).map_err(|(line, column, message)| LoadError::Parse {
        path: path.to_owned(),
        line,
        column,
        message: tidy_parse_message(&text, line, column, message),
    })?;
    let problem =
        spec.to_problem().map_err(|source| LoadError::Input { path: path.to_owned(), source })?;
    Ok((problem, spec.settings))
}
