//! The YAML pre-check (`coload::yaml_guard`) shared by experiment and problem files: depth,
//! one document, tags, anchors and aliases, duplicate keys and tabs, each refused with its
//! line and column before serde sees the text. Without the pre-check serde_yaml accepts every
//! case here, reports it at `0:0`, or takes seconds over it.

use std::path::Path;

use coload::distributor::spec::ProblemSpec;
use coload::experiment::{Experiment, ExperimentError};
use coload::yaml_guard::{self, GuardErrorKind, MAX_DEPTH};

const HEAD: &str = "name: t\nscene: s.xml\nduration: 1.0\n";

/// `HEAD + body` as an experiment: a `Parse` error at `(line, column)`; returns its message.
#[track_caller]
fn refused(body: &str, line: usize, column: usize) -> String {
    let text = format!("{HEAD}{body}");
    match Experiment::parse(Path::new("x.yaml"), text.clone()) {
        Err(ExperimentError::Parse { line: l, column: c, message, .. }) => {
            assert_eq!((l, c), (line, column), "{text}\n-> {message}");
            message
        }
        other => panic!("{text}\n-> expected a Parse error, got {other:?}"),
    }
}

#[track_caller]
fn has(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "message lacks {w:?}: {msg}");
    }
}

#[test]
fn nesting_past_the_limit_is_refused_with_its_place() {
    let flow = |n: usize| format!("x: {}1{}\n", "[".repeat(n), "]".repeat(n));
    // The root mapping is one level: MAX_DEPTH - 1 lists fit, one more does not.
    yaml_guard::check(&flow(MAX_DEPTH - 1)).unwrap();
    let e = yaml_guard::check(&flow(MAX_DEPTH)).unwrap_err();
    assert_eq!((e.kind.clone(), e.line, e.column), (GuardErrorKind::TooDeep, 1, 4 + MAX_DEPTH - 1), "{e}");
    // 80k levels (28.6 s in serde_yaml): refused, in flow and block style, mappings and lists
    // (block mappings need one more space per level: 200 levels there).
    let n = 80_000;
    let deep = [
        format!("{HEAD}trajectory: {}1{}\n", "[".repeat(n), "]".repeat(n)),
        format!("{HEAD}trajectory: {}1{}\n", "{a: ".repeat(n), "}".repeat(n)),
        format!("{HEAD}trajectory:\n  {}x\n", "- ".repeat(n)),
        format!("{HEAD}object:\n{}", (1..200).map(|i| format!("{}k{i}:\n", " ".repeat(i))).collect::<String>()),
    ];
    for text in &deep {
        let e = yaml_guard::check(text).unwrap_err();
        assert_eq!(e.kind, GuardErrorKind::TooDeep, "{e}");
        assert!(e.line >= 4, "the place is inside the nesting: {}:{}", e.line, e.column);
        match Experiment::parse(Path::new("x.yaml"), text.clone()) {
            Err(ExperimentError::Parse { message, .. }) => has(&message, &["nested more than 64 levels deep"]),
            other => panic!("expected a Parse error, got {other:?}"),
        }
    }
    // Problem files too.
    let (_, _, m) = ProblemSpec::parse(&format!("object_wrench: {}0{}\narms: []\n", "[".repeat(n), "]".repeat(n))).unwrap_err();
    has(&m, &["nested more than 64 levels deep"]);
}

#[test]
fn a_second_document_is_named() {
    let m = refused("---\nname: u\n", 4, 1);
    assert_eq!(m, "one YAML document expected; found a second at line 4 (remove the `---` and what follows, or split the file)");
    // Problem files too (serde_yaml said 0:0).
    let (l, c, m) = ProblemSpec::parse("object_wrench: [0, 0, 1]\narms: []\n---\narms: []\n").unwrap_err();
    assert_eq!((l, c), (3, 1), "{m}");
    has(&m, &["found a second at line 3"]);
}

#[test]
fn tags_are_refused_not_ignored() {
    // serde_yaml read `method: !socp` as the variant `socp` (a tag on an empty value), and
    // ignored other tags: refuse them, at the tag.
    let m = refused("distributor:\n  method: !socp\n", 5, 11);
    has(&m, &["tag `!socp`", "plain value"]);
    let m = refused("seed: !!int 1\n", 4, 7);
    has(&m, &["tag `!!int`"]);
    assert!(ProblemSpec::parse("object_wrench: !w [0, 0, 1]\narms: []\n").is_err());
}

#[test]
fn duplicate_keys_name_both_lines() {
    let m = refused("arms:\n  a1: {power_cap: 1}\n  a1: {power_cap: 2}\n", 6, 3);
    assert_eq!(m, "duplicate key `a1`: first at line 5, again at line 6; give each key once");
    let m = refused("arms:\n  all:\n    power_cap: 1\n  a0: {}\n  all:\n    power_cap: 2\n", 8, 3);
    has(&m, &["duplicate key `all`", "first at line 5, again at line 8"]);
    let m = refused("arms:\n  a0: {power_cap: 1, power_cap: 2}\n", 5, 22);
    has(&m, &["duplicate key `power_cap`"]);
    let m = refused("duration: 2.0\n", 4, 1);
    has(&m, &["duplicate key `duration`: first at line 3, again at line 4"]);
    let (l, c, m) = ProblemSpec::parse("object_wrench: [0, 0, 1]\narms: []\narms: []\n").unwrap_err();
    assert_eq!((l, c), (3, 1), "{m}");
    has(&m, &["duplicate key `arms`"]);
}

#[test]
fn anchors_and_aliases_are_refused() {
    let m = refused("arms:\n  all: &cap {power_cap: 1}\n  a1: *cap\n", 5, 8);
    has(&m, &["anchors (`&name`) are not supported", "`all` block"]);
    // An alias of an anchor the file never defined is refused too (as the YAML error it is).
    let e = yaml_guard::check("a: *x\n").unwrap_err();
    assert_eq!(e.line, 1, "{e}");
    // 40k aliases of one arm (12.8 GB in a run): refused at the anchor, nothing expanded.
    let many: String = (0..40_000).map(|i| format!("  - *arm # {i}\n")).collect();
    let text = format!("object_wrench: [0, 0, 1]\narms:\n  - &arm {{jacobian: [[1]], bias: [0]}}\n{many}");
    let (l, c, m) = ProblemSpec::parse(&text).unwrap_err();
    assert_eq!((l, c), (3, 5), "{m}");
    has(&m, &["anchors"]);
}

#[test]
fn a_tab_in_indentation_gets_a_hint() {
    let m = refused("arms:\n  a1:\n\tpower_cap: 1\n", 6, 1);
    has(&m, &["a tab at line 6, column 1", "YAML forbids tabs in indentation", "with spaces"]);
    let m = refused("\tseed: 1\n", 4, 1);
    has(&m, &["a tab at line 4, column 1"]);
    // This reader takes no tab after a key's colon either: the same hint, at the tab.
    let m = refused("seed:\t3\n", 4, 6);
    has(&m, &["a tab at line 4, column 6"]);
    // Tabs in comments and quoted text are fine.
    let exp = Experiment::parse(Path::new("x.yaml"), format!("{HEAD}description: \"a\tb\" # c\td\n")).unwrap();
    assert_eq!(exp.spec.description, "a\tb");
    // A syntax error without a tab has no hint.
    let m = refused("arms: [a, b\n", 5, 1);
    assert!(!m.contains("tab"), "{m}");
}

#[test]
fn scalars_resolve_as_serde_yaml_does() {
    use coload::yaml_guard::Scalar;
    let node = yaml_guard::parse("[~, null, '', true, False, 12, -3, 0x1f, 0o17, 0b101, 1.5, -2e-3, .inf, -.inf, .nan, inf, nan, 1_000, '7', 99999999999999999999]").unwrap();
    let coload::yaml_guard::Value::Seq(items) = &node.value else { panic!("{node:?}") };
    let got: Vec<String> = items.iter().map(|n| format!("{:?}", n.scalar().unwrap())).collect();
    let want = [
        "Null", "Null", "Str(\"\")", "Bool(true)", "Bool(false)", "UInt(12)", "Int(-3)", "UInt(31)", "UInt(15)", "UInt(5)",
        "Float(1.5)", "Float(-0.002)", "Float(inf)", "Float(-inf)", "Float(NaN)", "Str(\"inf\")", "Str(\"nan\")",
        "Str(\"1_000\")", "Str(\"7\")", "Float(1e20)",
    ];
    assert_eq!(got, want);
    // The same as serde_yaml (the second reader) on each.
    for text in ["~", "true", "12", "-3", "0x1f", "0o17", "0b101", "1.5", "-2e-3", ".inf", "inf", "1_000"] {
        let ours = yaml_guard::parse(text).unwrap();
        let theirs: serde_yaml::Value = serde_yaml::from_str(text).unwrap();
        let ours = match ours.scalar().unwrap() {
            Scalar::Null => serde_yaml::Value::Null,
            Scalar::Bool(b) => serde_yaml::Value::Bool(b),
            Scalar::Int(i) => serde_yaml::Value::Number(i.into()),
            Scalar::UInt(u) => serde_yaml::Value::Number(u.into()),
            Scalar::Float(f) => serde_yaml::Value::Number(f.into()),
            Scalar::Str(s) => serde_yaml::Value::String(s.to_owned()),
        };
        assert_eq!(ours, theirs, "{text}");
    }
}
