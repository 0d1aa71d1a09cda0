//! `schema_check`: the JSON Schema subset Foxglove's parser accepts
//! (lichtblick-suite/lichtblick `packages/mcap-support/src/parseJsonSchema.ts`). The cases
//! are those of that parser's own test file (`parseJsonSchema.test.ts`: rejects `{}`,
//! `{type: 3}`, `{type: "string"}`, a `null` field, an unknown `contentEncoding`, base64
//! array items; accepts missing sub-properties, `oneOf` of numeric consts, an "any object"),
//! plus the field that made viewers drop `/distribution`: an `enum` without a `type`.

use crate::common;

use coload::record::{RecordError, RecordOptions, Recorder, foxglove_schema_problems};
use serde_json::{Value, json};

fn fields(schema: &Value) -> Vec<String> {
    foxglove_schema_problems(schema).into_iter().map(|p| p.field).collect()
}

#[test]
fn the_parsers_own_rejections_are_refused() {
    for root in [json!({}), json!({"type": 3}), json!({"type": "string"}), json!({"type": ["object", "null"]})] {
        let p = foxglove_schema_problems(&root);
        assert_eq!(p.len(), 1, "{root}: {p:?}");
        assert_eq!(p[0].field, "(root)");
        assert!(p[0].reason.contains("\"type\": \"object\""), "{}", p[0].reason);
    }
    let obj = |props: Value| json!({"type": "object", "properties": props});
    assert_eq!(fields(&obj(json!({"x": {"type": "null"}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"type": "string", "contentEncoding": "X"}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"type": "array", "items": {"type": "string", "contentEncoding": "base64"}}}))), ["x"]);
    // Beyond the parser's tests, what its code throws on.
    assert_eq!(fields(&obj(json!({"x": {"type": ["number", "null"]}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"type": "array"}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"type": "array", "items": [{"type": "number"}]}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"oneOf": [{"const": "a"}, {"const": "b"}]}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"anyOf": [{"type": "number"}]}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": {"$ref": "#/defs/y"}}))), ["x"]);
    assert_eq!(fields(&obj(json!({"x": true}))), ["x"]);
    // Nested objects and array items are walked, and the path names the field.
    let nested = obj(json!({
        "m": {"type": "object", "properties": {"k": {"enum": [1, 2]}, "ok": {"type": "number"}}},
        "a": {"type": "array", "items": {"type": "object", "properties": {"z": {}}}},
        "n": {"properties": {"q": {"type": "number"}}}
    }));
    assert_eq!(fields(&nested), ["a.z", "m.k", "n"]);
}

#[test]
fn an_enum_without_a_type_is_refused_naming_the_field() {
    // `/distribution`'s `status` as it was: Foxglove drops the whole topic.
    let before = json!({"type": "object", "properties": {
        "method": {"type": "string"},
        "status": {"enum": ["optimal", "infeasible", "singular", "iteration_limit"]}
    }});
    let p = foxglove_schema_problems(&before);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].field, "status");
    assert!(p[0].reason.contains("enum") && p[0].reason.contains("type"), "{}", p[0].reason);
    let after = json!({"type": "object", "properties": {
        "method": {"type": "string"},
        "status": {"type": "string", "enum": ["optimal", "infeasible", "singular", "iteration_limit"]}
    }});
    assert!(foxglove_schema_problems(&after).is_empty());
}

#[test]
fn the_parsers_acceptances_are_accepted() {
    for ok in [
        json!({"type": "object"}),
        json!({"type": "object", "properties": {"o": {"type": "object"}}}),
        json!({"type": "object", "properties": {"a": {"type": "array", "items": {"type": "object"}}}}),
        json!({"type": "object", "properties": {"e": {"oneOf": [{"title": "A", "const": 1}, {"title": "B", "const": 2}]}}}),
        json!({"type": "object", "required": ["b"], "additionalProperties": false, "properties": {
            "b": {"type": "boolean"}, "s": {"type": "string", "contentEncoding": "base64"},
            "i": {"type": "integer", "minimum": 0}, "n": {"type": "number", "maximum": 3},
            "l": {"type": "array", "items": {"type": "string"}, "minItems": 2}
        }}),
    ] {
        assert!(foxglove_schema_problems(&ok).is_empty(), "{ok}: {:?}", foxglove_schema_problems(&ok));
    }
}

#[test]
fn the_recorder_refuses_a_schema_foxglove_would_drop() {
    let dir = common::test_dir("schema_refused");
    let mut rec = Recorder::create(dir.join("r.mcap"), RecordOptions::default()).unwrap();
    let bad = json!({"type": "object", "properties": {"status": {"enum": ["optimal"]}}});
    let err = rec.json_channel("/distribution", "coload.Distribution", &bad).unwrap_err();
    assert!(matches!(err, RecordError::Channel { .. }), "{err:?}");
    let text = err.to_string();
    for want in ["/distribution", "coload.Distribution", "`status`", "Foxglove", "type"] {
        assert!(text.contains(want), "{want}: {text}");
    }
    assert!(rec.json_channel("/b", "B", &json!(true)).is_err(), "a boolean schema is dropped too");
    rec.finish().unwrap();
}
