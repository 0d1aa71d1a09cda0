//! The points of a study: the cartesian product of its dimensions (the `scene` axis, each
//! `grid` axis in file order, the `zip` axes as one dimension, the `seed` axis; the last one
//! varies fastest), then the baseline twins the product does not already hold, appended in
//! the order the points first need them. A point's index is its place in this list (shards
//! take `index % N == I`).

use std::collections::HashMap;

use super::id::point_id;
use super::spec::{Axis, StudySpec};
use super::value::{AxisValue, same};
use super::StudyError;
use crate::yaml_guard::Node;

/// One point of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Place in the study (0-based).
    pub index: usize,
    /// `<name>-<hash>` (see `super::id`).
    pub id: String,
    /// The readable part of the id.
    pub name: String,
    /// Its values, in axis order.
    pub params: Vec<AxisValue>,
    /// The id of its baseline twin; `None` for a baseline point, or without a baseline.
    pub baseline: Option<String>,
    /// Whether it is a baseline twin the axes did not include.
    pub added: bool,
}

/// The study's points and its axis keys (in order).
#[derive(Debug, Clone)]
pub struct Expansion {
    /// The keys of `params`, in order.
    pub axes: Vec<String>,
    /// Every point.
    pub points: Vec<Point>,
}

/// The product's dimensions: one list of value tuples each.
fn dimensions(s: &StudySpec) -> Vec<(String, Vec<Vec<AxisValue>>)> {
    let one = |a: &Axis| (format!("{} {}", a.field, a.values.len()), a.values.iter().map(|v| vec![v.clone()]).collect());
    let mut dims: Vec<(String, Vec<Vec<AxisValue>>)> = s.scene.iter().chain(&s.grid).map(one).collect();
    if let Some(first) = s.zip.first() {
        let rows = (0..first.values.len()).map(|i| s.zip.iter().map(|a| a.values[i].clone()).collect()).collect();
        let names = s.zip.iter().map(|a| a.key.as_str()).collect::<Vec<_>>().join(", ");
        dims.push((format!("zip ({names}) {}", first.values.len()), rows));
    }
    dims.extend(s.seed.iter().map(one));
    dims
}

/// The most points [`expand`] builds, beyond its limit, to count their baseline twins for its
/// error.
const COUNT_TWINS_UP_TO: u128 = 1_000_000;

/// Expand `s`. `base_value(key)` is the base experiment's value of a baseline key the axes do
/// not vary (its node, `None` when the base leaves it to the default); `max` the point limit.
///
/// # Errors
/// [`StudyError::TooManyPoints`], checked before any point is built and again with the
/// baseline twins.
pub fn expand(s: &StudySpec, base_value: &dyn Fn(&str) -> Option<Node>, max: usize) -> Result<Expansion, StudyError> {
    let dims = dimensions(s);
    let count: u128 = dims.iter().try_fold(1u128, |acc, (_, d)| acc.checked_mul(d.len() as u128)).unwrap_or(u128::MAX);
    let breakdown = if dims.is_empty() { "no axes: 1 point".to_owned() } else { dims.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>().join(" x ") };
    let too_many = |points: u128, breakdown: String| StudyError::TooManyPoints { file: s.file.clone(), points, breakdown, max };
    let baseline = s.baseline.clone().unwrap_or_default();
    // Over the limit: without a baseline that is the answer. With one, the points are built
    // anyway (up to COUNT_TWINS_UP_TO) so that the error counts their twins too and the
    // `--max-points` it suggests is enough; past that, each point's twin is counted as possible.
    if count > max as u128 {
        if baseline.is_empty() {
            return Err(too_many(count, breakdown));
        }
        if count > COUNT_TWINS_UP_TO {
            return Err(too_many(count.saturating_mul(2), format!("{breakdown} = {count}, + up to {count} baseline twins")));
        }
    }
    let mut axes: Vec<String> = dims.iter().flat_map(|(_, d)| d[0].iter().map(|v| v.key.clone())).collect();
    // Baseline keys no axis varies: every point gets the base's value, so that the table of
    // points has one column per key and the twins differ in it.
    let mut fixed = Vec::new();
    for b in &baseline {
        if !axes.contains(&b.key) {
            axes.push(b.key.clone());
            if let Some(node) = base_value(&b.key) {
                let origin = format!("{}: base experiment {} (`{}`)", s.file.display(), s.base.display(), b.key);
                fixed.push(AxisValue::from_node(&b.key, &node, origin));
            }
        }
    }
    let mut points = Vec::with_capacity(count as usize);
    let mut at = vec![0usize; dims.len()];
    for _ in 0..count {
        let mut params: Vec<AxisValue> = dims.iter().zip(&at).flat_map(|((_, d), &i)| d[i].iter().cloned()).collect();
        params.extend(fixed.iter().cloned());
        let (name, id) = point_id(&params);
        points.push(Point { index: points.len(), id, name, params, baseline: None, added: false });
        // The odometer: the last dimension fastest.
        for k in (0..dims.len()).rev() {
            at[k] += 1;
            if at[k] < dims[k].1.len() {
                break;
            }
            at[k] = 0;
        }
    }
    if !baseline.is_empty() {
        pair(&mut points, &baseline, &axes);
        if points.len() > max {
            // (Also when the points alone were over the limit: the total with their twins.)
            let added = points.iter().filter(|p| p.added).count();
            return Err(too_many(points.len() as u128, format!("{breakdown} = {count}, + {added} baseline twins")));
        }
    }
    Ok(Expansion { axes, points })
}

/// Give every non-baseline point its twin: the same parameters with the baseline's values
/// for the baseline keys; add the twins the points do not hold yet.
fn pair(points: &mut Vec<Point>, baseline: &[AxisValue], axes: &[String]) {
    // A baseline value an axis spells differently (`300` and `300.0`) takes the axis' form,
    // so the twin is the point the axis already holds.
    let baseline: Vec<AxisValue> = baseline
        .iter()
        .map(|b| points.iter().flat_map(|p| &p.params).find(|v| v.key == b.key && same(&v.json, &b.json)).map_or_else(|| b.clone(), |v| AxisValue { origin: b.origin.clone(), ..v.clone() }))
        .collect();
    let baseline = baseline.as_slice();
    let mut by_id: HashMap<String, usize> = points.iter().map(|p| (p.id.clone(), p.index)).collect();
    let is_baseline = |params: &[AxisValue]| baseline.iter().all(|b| params.iter().any(|v| v.key == b.key && same(&v.json, &b.json)));
    let n = points.len();
    for i in 0..n {
        if is_baseline(&points[i].params) {
            continue;
        }
        let mut twin: Vec<AxisValue> = points[i].params.iter().filter(|v| !baseline.iter().any(|b| b.key == v.key)).cloned().collect();
        twin.extend(baseline.iter().cloned());
        twin.sort_by_key(|v| axes.iter().position(|a| *a == v.key).unwrap_or(usize::MAX));
        let (name, id) = point_id(&twin);
        if !by_id.contains_key(&id) {
            by_id.insert(id.clone(), points.len());
            points.push(Point { index: points.len(), id: id.clone(), name, params: twin, baseline: None, added: true });
        }
        points[i].baseline = Some(id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(text: &str) -> StudySpec {
        super::super::spec::parse(std::path::Path::new("studies/t.yaml"), text.to_owned()).unwrap()
    }

    #[test]
    fn the_last_dimension_varies_fastest() {
        let s = study("base: b.yaml\ngrid:\n  distributor.method: [unconstrained, dual]\n  arms.a1.power_cap: [300, 330, 360]\n");
        let e = expand(&s, &|_| None, 1000).unwrap();
        let caps: Vec<String> = e.points.iter().map(|p| p.params[1].label.clone()).collect();
        assert_eq!(caps, ["300", "330", "360", "300", "330", "360"]);
        assert_eq!(e.axes, ["distributor.method", "arms.a1.power_cap"]);
    }
}
