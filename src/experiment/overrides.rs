//! Values given outside the experiment file (`coload run --duration`, `--method`,
//! `--set KEY=VALUE`): each is an [`Override`] of one dotted key with a YAML value, applied to
//! the file's YAML tree before the typed parse and the checks. Every node an override brings
//! keeps its origin, so an error in it, found while parsing or later against the scene, names
//! the override (`--method paper`) and not a line of the file.

use serde::{Deserialize, Serialize};

use super::load::{Experiment, ExperimentError};
use crate::distributor::Method;
use crate::yaml_guard::{self, Mark, Node};

/// One value given outside the file. Serialised as `{key, value, origin}` (the summary's and
/// the MCAP metadata's `overrides`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Override {
    /// Dotted key path in the file's terms (`duration`, `distributor.method`,
    /// `arms.a1.power_cap`, `trajectory.waypoints.0.time`: list items by number from 0).
    pub key: String,
    /// The value as YAML text: a scalar (`0.5`, `paper`) or a flow list or mapping (`[1, 2]`).
    pub value: String,
    /// How the user gave it, for errors (`--method paper`, `--set duration=2`).
    pub origin: String,
}

/// The overrides `coload run` takes; [`Overrides::list`] turns them into [`Override`]s.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `--duration S`: `duration` (s).
    pub duration: Option<f64>,
    /// `--method M`: `distributor.method`.
    pub method: Option<Method>,
    /// Any further key, applied after the two above (in order; a later one wins).
    pub set: Vec<Override>,
}

/// `x` as a user would have typed it: plain for everyday magnitudes, in exponent form for the
/// extremes (`1e300`, not its 301 digits).
pub(crate) fn as_typed(x: f64) -> String {
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) || !x.is_finite() { format!("{x}") } else { format!("{x:e}") }
}

/// `x` as YAML (non-finite values as `.nan`, `.inf`, `-.inf`, which the checks then refuse).
fn yaml_number(x: f64) -> String {
    if x.is_nan() {
        ".nan".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 { ".inf".to_owned() } else { "-.inf".to_owned() }
    } else {
        format!("{x:?}")
    }
}

/// `key` with every list index written `[i]` (as the checks' messages name list items:
/// `trajectory.waypoints[1].time`) turned into the dotted `.i`, so that a path copied from a
/// message works in `--set` (an [`Override`]'s key is dotted from [`Override::from_assignment`]
/// on) and is found in the file by the same steps (`load.rs`, `split_path`); anything else is
/// left as it is.
pub(crate) fn dotted(key: &str) -> String {
    let mut out = String::with_capacity(key.len() + 2);
    let mut rest = key;
    while let Some(open) = rest.find('[') {
        let Some(close) = rest[open..].find(']').map(|c| open + c) else { break };
        let index = &rest[open + 1..close];
        if index.is_empty() || !index.bytes().all(|b| b.is_ascii_digit()) {
            out.push_str(&rest[..=close]);
        } else {
            out.push_str(&rest[..open]);
            out.push('.');
            out.push_str(index);
        }
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    out
}

impl Overrides {
    /// Every override, in the order applied.
    pub fn list(&self) -> Vec<Override> {
        let mut out = Vec::new();
        if let Some(d) = self.duration {
            out.push(Override { key: "duration".into(), value: yaml_number(d), origin: format!("--duration {}", as_typed(d)) });
        }
        if let Some(m) = self.method {
            let m = m.as_str();
            out.push(Override { key: "distributor.method".into(), value: m.into(), origin: format!("--method {m}") });
        }
        out.extend(self.set.iter().cloned());
        out
    }
}

impl Override {
    /// The override of `coload run --set KEY=VALUE`: `text` split at its first `=` (a value may
    /// hold further `=`), the origin `--set KEY=VALUE`.
    ///
    /// # Errors
    /// When `text` has no `=` or nothing before it (the message says how to write it).
    pub fn from_assignment(text: &str) -> Result<Override, String> {
        let Some((key, value)) = text.split_once('=') else {
            return Err(format!(
                "`{text}` has no `=`; write KEY=VALUE with a dotted key, e.g. `--set arms.a1.power_cap=300` or `--set trajectory.period=2`"
            ));
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(format!("`{text}` has no key before `=`; write KEY=VALUE, e.g. `--set distributor.method=socp`"));
        }
        Ok(Override { key: dotted(key), value: value.to_owned(), origin: format!("--set {text}") })
    }

    /// Put this override (number `index` in the experiment's list) into `root`.
    ///
    /// # Errors
    /// Why the key or the value is unusable (the message, without the origin).
    pub(crate) fn apply(&self, root: &mut Node, index: usize) -> Result<(), String> {
        let path: Vec<&str> = self.key.split('.').collect();
        if path.iter().any(|s| s.trim().is_empty()) {
            return Err(format!("`{}` is not a key path; write dotted keys such as `distributor.method`", self.key));
        }
        let mut value = yaml_guard::parse(&self.value)
            .map_err(|e| format!("the value `{}` is not a YAML value: {e}", self.value))?;
        value.remark(Mark::Given(index));
        root.set(&path, value)
    }
}

impl Experiment {
    /// This experiment with `overrides` applied (after any it already has), parsed and
    /// checked again: the result is what the run uses.
    ///
    /// # Errors
    /// [`ExperimentError::Override`] when an override's key or value is wrong (or makes the
    /// experiment invalid, e.g. `--duration 0`); the errors of [`Experiment::parse`] otherwise.
    pub fn with_overrides(self, overrides: &Overrides) -> Result<Experiment, ExperimentError> {
        let mut list = self.overrides;
        let new = overrides.list();
        // A generated scene stays unless these overrides name another scene.
        let generated = self.generated_scene.filter(|_| !new.iter().any(|o| o.key == "scene"));
        list.extend(new);
        let mut exp = Experiment::parse_with(&self.file, self.text, list)?;
        exp.generated_scene = generated;
        Ok(exp)
    }
}

#[cfg(test)]
mod tests {
    use super::dotted;

    #[test]
    fn bracketed_list_indices_become_dotted() {
        assert_eq!(dotted("trajectory.waypoints[1].time"), "trajectory.waypoints.1.time");
        assert_eq!(dotted("a[0][12].b"), "a.0.12.b");
        assert_eq!(dotted("arms.a1.power_cap"), "arms.a1.power_cap");
        // Not an index: left for the key check to refuse, as typed.
        assert_eq!(dotted("a[x].b"), "a[x].b");
        assert_eq!(dotted("a[].b"), "a[].b");
        assert_eq!(dotted("a[1"), "a[1");
    }
}
