//! One value of an axis (or of `set`, or of the baseline) in the three forms a sweep needs:
//! YAML text for the experiment override, JSON for `params` in `study.json`, and a short
//! label for the point's readable name. Each value knows where in the study it came from.

use serde_json::Value as Json;

use crate::yaml_guard::{Node, Scalar, Value};

/// What an axis value stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum ValueKind {
    /// A value of the experiment, given as YAML text.
    Yaml(String),
    /// A generated ring scene of this many arms (`scene: {ring: [..]}`); the override is the
    /// path of `DIR/scenes/ring-N.xml`, known only when the output folder is.
    Ring(usize),
}

/// One value with its origin.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisValue {
    /// The dotted experiment key it sets (`arms.a1.power_cap`).
    pub key: String,
    /// The value.
    pub kind: ValueKind,
    /// The value in `params` (`"ring:8"` for a generated scene).
    pub json: Json,
    /// The value in a readable name (`[a-z0-9._-]`).
    pub label: String,
    /// Where it came from, for errors: `studies/x.yaml: grid.arms.a1.power_cap[1] (line 4)`.
    pub origin: String,
}

impl AxisValue {
    /// A value read from the study file at `node`.
    pub fn from_node(key: &str, node: &Node, origin: String) -> AxisValue {
        AxisValue { key: key.to_owned(), kind: ValueKind::Yaml(to_yaml(node)), json: to_json(node), label: label(node), origin }
    }

    /// A value given as YAML text (defaults the study file does not spell out).
    ///
    /// # Panics
    /// Never for the texts this module passes (plain scalars).
    pub fn from_text(key: &str, text: &str, origin: String) -> AxisValue {
        let node = crate::yaml_guard::parse(text).unwrap_or_else(|_| Node::plain(text, crate::yaml_guard::Mark::Given(0)));
        AxisValue::from_node(key, &node, origin)
    }

    /// A generated ring scene of `n` arms.
    pub fn ring(n: usize, origin: String) -> AxisValue {
        AxisValue { key: "scene".into(), kind: ValueKind::Ring(n), json: Json::String(format!("ring:{n}")), label: format!("ring-{n}"), origin }
    }
}

/// `node` as YAML text that parses back to the same value: plain scalars as written, quoted
/// ones double-quoted (JSON escapes are YAML's), lists and mappings in flow style.
pub fn to_yaml(node: &Node) -> String {
    match &node.value {
        Value::Scalar { text, plain: true } => text.clone(),
        Value::Scalar { text, plain: false } => serde_json::to_string(text).unwrap_or_else(|_| format!("{text:?}")),
        Value::Seq(items) => format!("[{}]", items.iter().map(to_yaml).collect::<Vec<_>>().join(", ")),
        Value::Map(entries) => {
            let body: Vec<String> = entries.iter().map(|(k, v)| format!("{}: {}", to_yaml(k), to_yaml(v))).collect();
            format!("{{{}}}", body.join(", "))
        }
    }
}

/// `node` as JSON: numbers, booleans, null and strings as YAML resolves them; a non-finite
/// number as its YAML text (`".nan"`), which JSON cannot hold.
pub fn to_json(node: &Node) -> Json {
    match &node.value {
        Value::Scalar { .. } => match node.scalar() {
            Some(Scalar::Null) | None => Json::Null,
            Some(Scalar::Bool(b)) => Json::Bool(b),
            Some(Scalar::Int(i)) => Json::from(i),
            Some(Scalar::UInt(u)) => Json::from(u),
            Some(Scalar::Float(x)) => serde_json::Number::from_f64(x).map_or_else(|| Json::String(to_yaml(node)), Json::Number),
            Some(Scalar::Str(s)) => Json::String(s.to_owned()),
        },
        Value::Seq(items) => Json::Array(items.iter().map(to_json).collect()),
        Value::Map(entries) => Json::Object(entries.iter().map(|(k, v)| (to_yaml(k), to_json(v))).collect()),
    }
}

/// The value for a readable name: as written, lowercased, anything outside `[a-z0-9.-]`
/// becoming `-`; list items joined by `-`.
pub fn label(node: &Node) -> String {
    match &node.value {
        Value::Scalar { text, .. } => sanitize(text),
        Value::Seq(items) => items.iter().map(label).collect::<Vec<_>>().join("-"),
        Value::Map(entries) => entries.iter().map(|(k, v)| format!("{}-{}", label(k), label(v))).collect::<Vec<_>>().join("-"),
    }
}

/// `text` in `[a-z0-9.-]`: lowercased, every other character `-`, runs of `-` collapsed, no
/// `-` at the end (a leading one stays: `-5`).
pub fn sanitize(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars().flat_map(char::to_lowercase) {
        let c = if c.is_ascii_lowercase() || c.is_ascii_digit() || c == '.' { c } else { '-' };
        if !(c == '-' && out.ends_with('-')) {
            out.push(c);
        }
    }
    out.trim_end_matches('-').to_owned()
}

/// Whether two JSON values are the same setting: numbers by value (`300` and `300.0`), the
/// rest structurally.
pub fn same(a: &Json, b: &Json) -> bool {
    match (a, b) {
        (Json::Number(x), Json::Number(y)) => x.as_f64() == y.as_f64(),
        (Json::Array(x), Json::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b)),
        _ => a == b,
    }
}

/// `v` as JSON text with every object's keys sorted (the form point ids hash).
pub fn canonical(v: &Json) -> String {
    match v {
        Json::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            let body: Vec<String> = keys.iter().map(|k| format!("{}:{}", Json::String((*k).clone()), canonical(&m[*k]))).collect();
            format!("{{{}}}", body.join(","))
        }
        Json::Array(items) => format!("[{}]", items.iter().map(canonical).collect::<Vec<_>>().join(",")),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(text: &str) -> Node {
        crate::yaml_guard::parse(text).unwrap()
    }

    #[test]
    fn yaml_text_parses_back_to_the_same_json() {
        for t in ["300", "2.5e2", "paper", "'300'", "\"a \\\"b\\\"\"", "[1, 2.0, x]", "{axis: [0, 0, 1], amplitude_deg: 5}", "true", "~"] {
            let n = node(t);
            assert_eq!(to_json(&node(&to_yaml(&n))), to_json(&n), "{t}");
        }
        // A quoted number stays a string.
        assert_eq!(to_json(&node("'300'")), Json::String("300".into()));
    }

    #[test]
    fn labels_and_canonical_form() {
        // The sign stays: `-2` and `2` read differently.
        assert_eq!(label(&node("[0.1, -2]")), "0.1--2");
        assert_eq!(sanitize("Ring 8/A"), "ring-8-a");
        let v: Json = serde_json::json!({"b": 1, "a": [2, {"d": 3, "c": 4}]});
        assert_eq!(canonical(&v), r#"{"a":[2,{"c":4,"d":3}],"b":1}"#);
        assert!(same(&serde_json::json!(300), &serde_json::json!(300.0)));
        assert!(!same(&serde_json::json!("300"), &serde_json::json!(300)));
    }
}
