//! [`foxglove_schema_problems`]: does Foxglove's JSON Schema parser accept a channel's schema?
//!
//! Foxglove-family viewers (Foxglove, Lichtblick) turn a `jsonschema` channel's schema into
//! message datatypes with `parseJsonSchema` and DROP THE WHOLE TOPIC at load when it throws.
//! That parser accepts a small subset of JSON Schema, much narrower than what a general
//! validator accepts. This module walks a schema exactly as that parser does and reports
//! everything it would refuse; a schema is accepted iff the list is empty.
//!
//! Followed: `packages/mcap-support/src/parseJsonSchema.ts` of lichtblick-suite/lichtblick
//! (commit 66adecb99ca4363b1028c750919c9046609f5c85, 2026-08-07; a fork of
//! foxglove/studio's file of the same path, whose public repository does not hold the
//! source), and its `parseJsonSchema.test.ts` for the cases. What it accepts:
//!
//! - the root (and every nested object) has `"type": "object"` (exactly that string: a list
//!   of types such as `["object", "null"]` is refused); `properties` may be absent;
//! - every property either has `oneOf` whose alternatives all have a numeric `const` (an
//!   enum of numbers), or a `type` that is one of `boolean`, `string`, `number`, `integer`,
//!   `object` (walked recursively) or `array`;
//! - a `string` has no `contentEncoding`, or `"base64"`;
//! - an `array` has `items`, an object whose `type` is `boolean`, `string` (no
//!   `contentEncoding`), `number`, `integer` or `object` (walked recursively): no arrays of
//!   arrays, no tuple `items`;
//! - everything else (`enum` without `type`, `"type": "null"`, a list of types, a missing
//!   `type`, `oneOf` of strings, `anyOf`, `$ref`) is refused.
//!
//! Keywords the parser does not read (`required`, `enum` beside a `type`, `minimum`,
//! `additionalProperties`, `title`, `$schema`) are allowed and ignored.

use std::fmt;

use serde_json::{Map, Value};

/// One thing Foxglove's parser would refuse.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaProblem {
    /// Dotted path of the field (`multipliers.power_caps`), `(root)` for the schema itself.
    pub field: String,
    /// What is wrong and what the parser wants instead.
    pub reason: String,
}

impl fmt::Display for SchemaProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "field `{}`: {}", self.field, self.reason)
    }
}

/// Everything Foxglove's `parseJsonSchema` would refuse in `schema`, in the order it walks
/// the schema (it throws at the first; we go on to list all). Empty: the topic loads.
pub fn foxglove_schema_problems(schema: &Value) -> Vec<SchemaProblem> {
    let mut out = Vec::new();
    walk_object(schema, &[], &mut out);
    out
}

fn path(keys: &[&str]) -> String {
    if keys.is_empty() { "(root)".to_string() } else { keys.join(".") }
}

fn push(out: &mut Vec<SchemaProblem>, keys: &[&str], reason: String) {
    out.push(SchemaProblem { field: path(keys), reason });
}

/// `addFieldsRecursive`: an object schema and its properties.
fn walk_object(schema: &Value, keys: &[&str], out: &mut Vec<SchemaProblem>) {
    let ty = schema.get("type");
    if ty.and_then(Value::as_str) != Some("object") {
        push(out, keys, format!("needs \"type\": \"object\", got {}", shown(ty)));
        return;
    }
    let empty = Map::new();
    let properties = match schema.get("properties") {
        None | Some(Value::Null) => &empty,
        Some(Value::Object(p)) => p,
        Some(other) => {
            push(out, keys, format!("`properties` must be an object, got {other}"));
            return;
        }
    };
    for (name, field) in properties {
        let mut at: Vec<&str> = keys.to_vec();
        at.push(name);
        walk_field(field, &at, out);
    }
}

fn walk_field(field: &Value, at: &[&str], out: &mut Vec<SchemaProblem>) {
    if let Some(Value::Array(alternatives)) = field.get("oneOf") {
        if !alternatives.iter().all(|a| a.get("const").is_some_and(Value::is_number)) {
            push(out, at, "`oneOf` is accepted only when every alternative has a numeric `const`".into());
        }
        return;
    }
    let ty = field.get("type");
    match ty.and_then(Value::as_str) {
        Some("boolean" | "number" | "integer") => {}
        Some("string") => match field.get("contentEncoding") {
            None => {}
            Some(Value::String(e)) if e == "base64" => {}
            Some(other) => push(out, at, format!("unsupported contentEncoding {other} (only \"base64\")")),
        },
        Some("object") => walk_object(field, at, out),
        Some("array") => walk_items(field.get("items"), at, out),
        _ => push(out, at, format!(
            "needs a `type` of boolean, string, number, integer, object or array, got {}{}",
            shown(ty),
            if field.get("enum").is_some() { " (an `enum` needs a `type` beside it, e.g. \"string\")" } else { "" }
        )),
    }
}

/// The `items` of an array field.
fn walk_items(items: Option<&Value>, at: &[&str], out: &mut Vec<SchemaProblem>) {
    let Some(items @ Value::Object(_)) = items else {
        push(out, at, format!("an array needs `items` with a `type` (one schema, not a list), got {}", shown(items)));
        return;
    };
    let ty = items.get("type");
    match ty.and_then(Value::as_str) {
        Some("boolean" | "number" | "integer") => {}
        Some("string") => {
            if items.get("contentEncoding").is_some_and(|e| !e.is_null()) {
                push(out, at, "array items of type string cannot have a contentEncoding".into());
            }
        }
        Some("object") => walk_object(items, at, out),
        _ => push(out, at, format!(
            "array items need a `type` of boolean, string, number, integer or object, got {}",
            shown(ty)
        )),
    }
}

fn shown(v: Option<&Value>) -> String {
    match v {
        None => "none".to_string(),
        Some(v) => v.to_string(),
    }
}
