//! The study file (`studies/*.yaml`, documented key by key in `studies/README.md`), read
//! through the YAML pre-check of [`crate::yaml_guard`] and walked by hand: axis keys are the
//! experiment's dotted keys, so the file has no fixed shape below `grid`, `zip` and `set`.
//! Every error names the file, line and column, the field, and the valid choices.

use std::path::{Path, PathBuf};

use super::StudyError;
use super::value::AxisValue;
use crate::yaml_guard::{self, Mark, Node, Scalar, Value};

/// Points a study may expand to unless `max_points` (or `--max-points`) allows more.
pub const DEFAULT_MAX_POINTS: usize = 1000;

/// Most seeds `seed: {count: N}` may ask for.
pub const MAX_SEEDS: usize = 1_000_000;

/// The keys of a study file.
pub const KEYS: &[&str] = &["description", "base", "set", "grid", "zip", "baseline", "seed", "scene", "series", "record", "max_points"];

/// Experiment keys a study may not set: the sweep owns them.
const OWNED: &[(&str, &str)] = &[
    ("record.out", "the sweep gives every point its own folder DIR/runs/<id>"),
    ("record.mcap", "use the study's `record: true` to write run.mcap for every point"),
    ("record.series", "use the study's `series: false` to leave series.csv out"),
];

/// One axis: a dotted experiment key and its values, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The experiment key (`arms.a1.power_cap`, `seed`, `scene`).
    pub key: String,
    /// Its values (at least one).
    pub values: Vec<AxisValue>,
    /// Where the axis is written (`grid.arms.a1.power_cap`), for messages.
    pub field: String,
    /// Its line in the study.
    pub line: usize,
}

/// A parsed study.
#[derive(Debug, Clone)]
pub struct StudySpec {
    /// The study file, as given.
    pub file: PathBuf,
    /// Its text, verbatim (hashed into `study_sha256`).
    pub text: String,
    /// Free text.
    pub description: String,
    /// The base experiment, resolved against the study's folder.
    pub base: PathBuf,
    /// Values applied to every point, before the axes.
    pub set: Vec<AxisValue>,
    /// Cartesian-product axes, in file order.
    pub grid: Vec<Axis>,
    /// Axes varied together (all of one length), in file order.
    pub zip: Vec<Axis>,
    /// The `seed:` axis.
    pub seed: Option<Axis>,
    /// The generated-scene axis (`scene: {ring: [..]}`).
    pub scene: Option<Axis>,
    /// The baseline's values (`None`: `baseline: none`).
    pub baseline: Option<Vec<AxisValue>>,
    /// Write `series.csv` for every point (default true).
    pub series: bool,
    /// Write `run.mcap` for every point (default false).
    pub record: bool,
    /// The study's own point limit, if it sets one.
    pub max_points: Option<usize>,
}

/// Builds errors at nodes of one file.
struct At<'a> {
    file: &'a Path,
}

impl At<'_> {
    fn invalid(&self, node: &Node, field: &str, message: impl Into<String>) -> StudyError {
        let (line, column) = node.mark.position().unwrap_or((1, 1));
        StudyError::Invalid { file: self.file.to_owned(), line, column, field: field.to_owned(), message: message.into() }
    }

    fn map<'n>(&self, node: &'n Node, field: &str, what: &str) -> Result<&'n [(Node, Node)], StudyError> {
        match &node.value {
            Value::Map(e) => Ok(e),
            _ => Err(self.invalid(node, field, format!("must be a mapping: {what}"))),
        }
    }

    fn list<'n>(&self, node: &'n Node, field: &str, what: &str) -> Result<&'n [Node], StudyError> {
        match &node.value {
            Value::Seq(items) if !items.is_empty() => Ok(items),
            Value::Seq(_) => Err(self.invalid(node, field, format!("is an empty list; give at least one value ({what})"))),
            _ => Err(self.invalid(node, field, format!("must be a list of values ({what}), e.g. `[300, 330]`"))),
        }
    }

    fn boolean(&self, node: &Node, field: &str) -> Result<bool, StudyError> {
        match node.scalar() {
            Some(Scalar::Bool(b)) => Ok(b),
            _ => Err(self.invalid(node, field, "must be `true` or `false`")),
        }
    }

    fn uint(&self, node: &Node, field: &str, what: &str) -> Result<u64, StudyError> {
        match node.scalar() {
            Some(Scalar::UInt(u)) => Ok(u),
            _ => Err(self.invalid(node, field, format!("must be a whole number, 0 or more ({what})"))),
        }
    }

    fn origin(&self, field: &str, node: &Node) -> String {
        let line = node.mark.position().map_or(1, |p| p.0);
        format!("{}: {field} (line {line})", self.file.display())
    }
}

fn key_text(k: &Node) -> &str {
    match &k.value {
        Value::Scalar { text, .. } => text,
        _ => "",
    }
}

fn line_of(n: &Node) -> usize {
    n.mark.position().map_or(1, |p| p.0)
}

/// Read and parse the study file `file`.
///
/// # Errors
/// [`StudyError::Io`], `Parse` or `Invalid`.
pub fn load(file: &Path) -> Result<StudySpec, StudyError> {
    let text = std::fs::read_to_string(file).map_err(|source| StudyError::Io { file: file.to_owned(), source })?;
    parse(file, text)
}

/// Parse `text` as the study `file` (relative paths resolve against its folder).
///
/// # Errors
/// [`StudyError::Parse`] or `Invalid`.
pub fn parse(file: &Path, text: String) -> Result<StudySpec, StudyError> {
    let root = yaml_guard::parse(&text).map_err(|e| StudyError::Parse { file: file.to_owned(), line: e.line, column: e.column, message: e.to_string() })?;
    let at = At { file };
    let Value::Map(entries) = &root.value else {
        let (line, column) = root.mark.position().unwrap_or((1, 1));
        return Err(StudyError::Parse { file: file.to_owned(), line, column, message: "the file is not a study: give at least `base` and `grid` (see studies/README.md)".into() });
    };
    let mut s = StudySpec {
        file: file.to_owned(),
        text: String::new(),
        description: String::new(),
        base: PathBuf::new(),
        set: Vec::new(),
        grid: Vec::new(),
        zip: Vec::new(),
        seed: None,
        scene: None,
        baseline: Some(vec![AxisValue::from_text("distributor.method", "unconstrained", format!("{}: baseline (default: distributor.method: unconstrained)", file.display()))]),
        series: true,
        record: false,
        max_points: None,
    };
    let mut base = None;
    for (k, v) in entries {
        let key = key_text(k);
        match key {
            "description" => {
                s.description = match v.scalar() {
                    Some(Scalar::Str(t)) => t.to_owned(),
                    Some(_) => crate::study::value::to_yaml(v),
                    None => return Err(at.invalid(v, "description", "must be text")),
                }
            }
            "base" => match v.scalar() {
                Some(Scalar::Str(p)) if !p.trim().is_empty() => base = Some(p.to_owned()),
                _ => return Err(at.invalid(v, "base", "must be the path of the base experiment, relative to the study's folder (e.g. `../experiments/tri_arm_capped.yaml`)")),
            },
            "set" => {
                for (sk, sv) in at.map(v, "set", "experiment keys and the value every point gets, e.g. `duration: 2.0`")? {
                    let field = format!("set.{}", key_text(sk));
                    let name = experiment_key(&at, sk, &field)?;
                    s.set.push(AxisValue::from_node(name, sv, at.origin(&field, sv)));
                }
            }
            "grid" | "zip" => {
                let what = if key == "grid" { "one axis per experiment key, every combination runs" } else { "experiment keys varied together, lists of one length" };
                let mut axes = Vec::new();
                for (ak, av) in at.map(v, key, what)? {
                    let field = format!("{key}.{}", key_text(ak));
                    let name = experiment_key(&at, ak, &field)?;
                    axes.push(axis(&at, name, av, &field, key == "grid")?);
                }
                if key == "zip"
                    && let Some(first) = axes.first()
                    && let Some(other) = axes.iter().find(|a| a.values.len() != first.values.len())
                {
                    let node = v.entry(other.key.as_str()).map_or(v, |(_, n)| n);
                    return Err(at.invalid(node, &other.field, format!(
                        "has {} values but `{}` (line {}) has {}; every list under `zip` is varied together and needs the same length",
                        other.values.len(), first.field, first.line, first.values.len()
                    )));
                }
                if key == "zip" {
                    check_zip_rows(&at, v, &axes)?;
                    s.zip = axes;
                } else {
                    s.grid = axes;
                }
            }
            "baseline" => {
                s.baseline = match (&v.value, v.scalar()) {
                    (_, Some(Scalar::Str("none")) | Some(Scalar::Null)) => None,
                    (Value::Map(_), _) => {
                        let mut vals = Vec::new();
                        for (bk, bv) in at.map(v, "baseline", "")? {
                            let field = format!("baseline.{}", key_text(bk));
                            let name = experiment_key(&at, bk, &field)?;
                            vals.push(AxisValue::from_node(name, bv, at.origin(&field, bv)));
                        }
                        if vals.is_empty() { None } else { Some(vals) }
                    }
                    _ => return Err(at.invalid(v, "baseline", "must be a mapping of experiment keys to the baseline's values (default `{distributor.method: unconstrained}`), or `none`")),
                }
            }
            "seed" => s.seed = Some(seed_axis(&at, v)?),
            "scene" => s.scene = Some(scene_axis(&at, v)?),
            "series" => s.series = at.boolean(v, "series")?,
            "record" => s.record = at.boolean(v, "record")?,
            "max_points" => {
                let n = at.uint(v, "max_points", "the most points this study may expand to")?;
                if n == 0 {
                    return Err(at.invalid(v, "max_points", "is 0; give at least 1"));
                }
                s.max_points = Some(usize::try_from(n).unwrap_or(usize::MAX));
            }
            _ => {
                let valid = KEYS.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
                return Err(at.invalid(k, key, format!("unknown key `{key}`, expected one of {valid}{}", crate::suggest::did_you_mean(key, KEYS))));
            }
        }
    }
    let Some(base) = base else {
        let (line, column) = root.mark.position().unwrap_or((1, 1));
        return Err(StudyError::Invalid { file: file.to_owned(), line, column, field: "base".into(), message: "is missing; name the base experiment, relative to the study's folder".into() });
    };
    s.base = file.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf).join(base);
    check_axes(&at, &s)?;
    s.text = text;
    Ok(s)
}

/// The dotted experiment key `k`, checked: no empty segments, not a key the sweep owns.
fn experiment_key<'n>(at: &At<'_>, k: &'n Node, field: &str) -> Result<&'n str, StudyError> {
    let key = key_text(k);
    if key.split('.').any(|s| s.trim().is_empty()) {
        return Err(at.invalid(k, field, format!("`{key}` is not an experiment key; write dotted keys such as `arms.a1.power_cap`")));
    }
    if let Some((_, why)) = OWNED.iter().find(|(o, _)| key == *o || key.starts_with(&format!("{o}."))) {
        return Err(at.invalid(k, field, format!("`{key}` cannot be set by a study: {why}")));
    }
    Ok(key)
}

fn axis(at: &At<'_>, key: &str, node: &Node, field: &str, unique: bool) -> Result<Axis, StudyError> {
    let items = at.list(node, field, "one run per value")?;
    let values: Vec<AxisValue> = items.iter().enumerate().map(|(i, n)| AxisValue::from_node(key, n, at.origin(&format!("{field}[{i}]"), n))).collect();
    for (i, v) in values.iter().enumerate().filter(|_| unique) {
        if let Some(j) = values[..i].iter().position(|w| super::value::same(&w.json, &v.json)) {
            return Err(at.invalid(&items[i], &format!("{field}[{i}]"), format!("repeats item {j} (line {}); every value of an axis runs once, list it once", line_of(&items[j]))));
        }
    }
    Ok(Axis { key: key.to_owned(), values, field: field.to_owned(), line: line_of(node) })
}

/// `seed: [1, 2, 3]` or `seed: {from: 0, count: 20}`.
fn seed_axis(at: &At<'_>, node: &Node) -> Result<Axis, StudyError> {
    let what = "seeds: a list of whole numbers, or `{from: S, count: N}`";
    if let Value::Map(entries) = &node.value {
        let (mut from, mut count) = (0u64, None);
        for (k, v) in entries {
            match key_text(k) {
                "from" => from = at.uint(v, "seed.from", "the first seed")?,
                "count" => count = Some((at.uint(v, "seed.count", "how many seeds")?, v)),
                other => {
                    return Err(at.invalid(k, "seed", format!("unknown key `{other}`, expected one of `from`, `count`{}", crate::suggest::did_you_mean(other, &["from", "count"]))));
                }
            }
        }
        let Some((n, cnode)) = count else { return Err(at.invalid(node, "seed", format!("needs `count` ({what})"))) };
        if n == 0 || n > MAX_SEEDS as u64 || from.checked_add(n).is_none() {
            return Err(at.invalid(cnode, "seed.count", format!("is {n}; give 1 to {MAX_SEEDS} seeds that fit in 64 bits")));
        }
        let values = (0..n)
            .map(|i| AxisValue::from_text("seed", &(from + i).to_string(), format!("{}: seed {} of seed: {{from: {from}, count: {n}}} (line {})", at.file.display(), from + i, line_of(cnode))))
            .collect();
        return Ok(Axis { key: "seed".into(), values, field: "seed".into(), line: line_of(node) });
    }
    let items = at.list(node, "seed", what)?;
    for (i, n) in items.iter().enumerate() {
        at.uint(n, &format!("seed[{i}]"), "a seed")?;
    }
    axis(at, "seed", node, "seed", true)
}

/// `scene: {ring: [3, 4, 8, 16]}`.
fn scene_axis(at: &At<'_>, node: &Node) -> Result<Axis, StudyError> {
    let entries = at.map(node, "scene", "generated scenes, e.g. `{ring: [3, 4, 8, 16]}`")?;
    let mut values = Vec::new();
    for (k, v) in entries {
        if key_text(k) != "ring" {
            return Err(at.invalid(k, "scene", format!("unknown scene generator `{}`, expected `ring` (N arms on a ring, `coload scene ring --arms N`)", key_text(k))));
        }
        let range = crate::sim::scene_gen::RING_ARMS;
        for (i, n) in at.list(v, "scene.ring", "arm counts")?.iter().enumerate() {
            let field = format!("scene.ring[{i}]");
            let arms = at.uint(n, &field, "an arm count")?;
            if !range.contains(&(arms as usize)) {
                return Err(at.invalid(n, &field, format!("is {arms}; ring scenes have {} to {} arms", range.start(), range.end())));
            }
            values.push(AxisValue::ring(arms as usize, at.origin(&field, n)));
        }
    }
    if values.is_empty() {
        return Err(at.invalid(node, "scene", "names no scene; give e.g. `{ring: [3, 4, 8]}`"));
    }
    Ok(Axis { key: "scene".into(), values, field: "scene".into(), line: line_of(node) })
}

/// Each key on one axis only; `set` values not also varied.
fn check_axes(at: &At<'_>, s: &StudySpec) -> Result<(), StudyError> {
    let mut seen: Vec<(&str, &str, usize)> = Vec::new();
    let all = s.scene.iter().chain(&s.grid).chain(&s.zip).chain(&s.seed);
    for a in all {
        if let Some((_, field, line)) = seen.iter().find(|(k, _, _)| *k == a.key) {
            let node = Node::plain("", Mark::File { line: a.line, column: 1 });
            return Err(at.invalid(&node, &a.field, format!("`{}` is already an axis (`{field}`, line {line}); vary each key on one axis only", a.key)));
        }
        seen.push((&a.key, &a.field, a.line));
    }
    for v in &s.set {
        if let Some((_, field, line)) = seen.iter().find(|(k, _, _)| *k == v.key) {
            let node = Node::plain("", Mark::File { line: origin_line(&v.origin), column: 1 });
            return Err(at.invalid(&node, &format!("set.{}", v.key), format!("`{}` is also an axis (`{field}`, line {line}); give it in one place", v.key)));
        }
    }
    Ok(())
}

/// No two positions of the zipped lists alike in every list (the same point twice). Each
/// list alone may repeat a value (`axis` refuses that only outside `zip`).
fn check_zip_rows(at: &At<'_>, node: &Node, axes: &[Axis]) -> Result<(), StudyError> {
    let n = axes.first().map_or(0, |a| a.values.len());
    for i in 0..n {
        if let Some(j) = (0..i).find(|&j| axes.iter().all(|a| super::value::same(&a.values[i].json, &a.values[j].json))) {
            return Err(at.invalid(node, "zip", format!("position {i} repeats position {j} in every list; each point runs once, list it once")));
        }
    }
    Ok(())
}

fn origin_line(origin: &str) -> usize {
    origin.rsplit("(line ").next().and_then(|t| t.trim_end_matches(')').parse().ok()).unwrap_or(1)
}
