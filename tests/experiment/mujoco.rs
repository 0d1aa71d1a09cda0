//! The `mujoco:` block of an experiment (`src/experiment/mujoco.rs`): every key parsed, checked
//! like every other key (unknown keys and values with line, column and the valid choices;
//! out-of-range values with the range and the fix), and overridable with `--set`. What reaches
//! MuJoCo is tested against MuJoCo itself in `tests/sim/mujoco_options.rs`.

use std::path::Path;

use coload::experiment::mujoco::{Cone, Integrator, Jacobian, MujocoSpec, Solver};
use coload::experiment::{Experiment, ExperimentError, Override, Overrides};

const HEAD: &str = "name: t\nscene: s.xml\nduration: 1.0\n";

fn parse(body: &str) -> Result<Experiment, ExperimentError> {
    Experiment::parse(Path::new("x.yaml"), format!("{HEAD}{body}"))
}

/// `(line, column, field, message)` of the `Invalid` error of `body`.
#[track_caller]
fn invalid(body: &str) -> (usize, usize, String, String) {
    match parse(body) {
        Err(ExperimentError::Invalid { line, column, field, message, .. }) => (line, column, field, message),
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[track_caller]
fn has(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "message lacks {w:?}: {msg}");
    }
}

#[test]
fn every_key_is_parsed_and_an_absent_block_sets_nothing() {
    let e = parse(
        "mujoco:\n  solver: pgs\n  iterations: 20\n  tolerance: 0\n  ls_iterations: 10\n  ls_tolerance: 0.05\n  \
         noslip_iterations: 3\n  noslip_tolerance: 1.0e-5\n  jacobian: sparse\n  integrator: euler\n  cone: elliptic\n  impratio: 10\n",
    )
    .unwrap();
    let want = MujocoSpec {
        solver: Some(Solver::Pgs),
        iterations: Some(20),
        tolerance: Some(0.0),
        ls_iterations: Some(10),
        ls_tolerance: Some(0.05),
        noslip_iterations: Some(3),
        noslip_tolerance: Some(1e-5),
        jacobian: Some(Jacobian::Sparse),
        integrator: Some(Integrator::Euler),
        cone: Some(Cone::Elliptic),
        impratio: Some(10.0),
    };
    assert_eq!(e.spec.mujoco, want);
    assert_eq!(parse("").unwrap().spec.mujoco, MujocoSpec::default());
    assert_eq!(parse("mujoco: {}\n").unwrap().spec.mujoco, MujocoSpec::default());
}

#[test]
fn an_unknown_key_lists_the_valid_ones_and_the_step_points_to_timestep() {
    let (line, column, field, msg) = invalid("mujoco:\n  solver: cg\n  iteration: 5\n");
    assert_eq!((line, column, field.as_str()), (6, 3, "mujoco.iteration"));
    has(&msg, &["unknown field `iteration`", "`iterations`", "`ls_iterations`", "`jacobian`", "`integrator`", "`impratio`"]);
    // One key for the step: the top-level `timestep`.
    let (_, _, field, msg) = invalid("mujoco:\n  timestep: 0.002\n");
    assert_eq!(field, "mujoco.timestep");
    has(&msg, &["unknown field `timestep`", "the top-level `timestep`"]);
}

#[test]
fn an_unknown_choice_lists_the_valid_ones() {
    let (line, column, field, msg) = invalid("mujoco:\n  solver: fast\n");
    assert_eq!((line, column, field.as_str()), (5, 11, "mujoco.solver"));
    has(&msg, &["unknown value `fast`", "`pgs`", "`cg`", "`newton`"]);
    let (_, _, _, msg) = invalid("mujoco:\n  jacobian: banded\n");
    has(&msg, &["`dense`", "`sparse`", "`auto`"]);
    let (_, _, _, msg) = invalid("mujoco:\n  cone: round\n");
    has(&msg, &["`pyramidal`", "`elliptic`"]);
    // `discrete` is only ever read back from a scene; the experiment cannot select it.
    let (_, _, _, msg) = invalid("mujoco:\n  integrator: discrete\n");
    has(&msg, &["`euler`", "`implicit`", "`implicitfast`"]);
    let valid = msg.split("expected one of").nth(1).unwrap();
    assert!(!valid.contains("`discrete`"), "{msg}");
}

#[test]
fn wrong_types_say_what_the_key_wants() {
    let (_, _, field, msg) = invalid("mujoco:\n  iterations: -3\n");
    assert_eq!(field, "mujoco.iterations");
    has(&msg, &["-3", "a whole number (1 to 100000)"]);
    let (_, _, _, msg) = invalid("mujoco:\n  iterations: 2.5\n");
    has(&msg, &["2.5", "a whole number"]);
    let (_, _, _, msg) = invalid("mujoco:\n  tolerance: small\n");
    has(&msg, &["\"small\"", "a number (relative, in [0, 1))"]);
}

#[test]
fn a_key_written_without_a_value_is_refused_not_read_as_absent() {
    // Absent keeps the scene's value; written but empty (`iterations:`, `~`, an empty shell
    // variable in `--set`) used to do the same, silently.
    for key in ["solver", "iterations", "tolerance", "ls_iterations", "ls_tolerance", "noslip_iterations", "noslip_tolerance", "jacobian", "integrator", "cone", "impratio"] {
        for empty in ["", " ~", " null"] {
            let (line, _, field, msg) = invalid(&format!("mujoco:\n  {key}:{empty}\n"));
            assert_eq!(field, format!("mujoco.{key}"), "{key}:{empty}: {msg}");
            // The key's line, or the next one (where the YAML parser notices the missing value).
            assert!(line == 5 || line == 6, "{key}:{empty}: line {line}: {msg}");
            assert!(msg.contains("nothing (an empty value)") || msg.contains("unknown value `"), "{key}:{empty}: {msg}");
        }
    }
    let e = parse("mujoco:\n  iterations: 7\n").unwrap();
    assert_eq!(e.spec.mujoco, MujocoSpec { iterations: Some(7), ..MujocoSpec::default() });
}

#[test]
fn out_of_range_values_give_the_range_and_the_fix() {
    let cases: &[(&str, &str, &[&str])] = &[
        ("iterations: 0", "mujoco.iterations", &["is 0", "from 1 to 100000", "leave it out for the scene's value"]),
        ("ls_iterations: 100001", "mujoco.ls_iterations", &["is 100001", "from 1 to 100000"]),
        ("noslip_iterations: 200000", "mujoco.noslip_iterations", &["from 0 to 100000", "0 turns the no-slip solver off"]),
        ("tolerance: 1.5", "mujoco.tolerance", &["is 1.5", "in [0, 1)"]),
        ("tolerance: -1.0e-9", "mujoco.tolerance", &["in [0, 1)"]),
        ("tolerance: .nan", "mujoco.tolerance", &["NaN", "finite"]),
        ("ls_tolerance: 0", "mujoco.ls_tolerance", &["is 0", "in (0, 1)", "0.01"]),
        ("noslip_tolerance: 1", "mujoco.noslip_tolerance", &["in [0, 1)"]),
        ("impratio: 0", "mujoco.impratio", &["is 0", "(0, 1e6]"]),
        ("impratio: .inf", "mujoco.impratio", &["inf", "(0, 1e6]"]),
    ];
    for (line, key, words) in cases {
        let (l, c, field, msg) = invalid(&format!("mujoco:\n  {line}\n"));
        assert_eq!((l, c, field.as_str()), (5, 3, *key), "{line}: {msg}");
        has(&msg, words);
    }
    // The edges that are allowed.
    parse("mujoco: {iterations: 1, ls_iterations: 100000, noslip_iterations: 0, tolerance: 0, impratio: 1.0e6}\n").unwrap();
}

#[test]
fn rk4_is_refused_with_the_reason() {
    let (line, column, field, msg) = invalid("mujoco:\n  integrator: rk4\n");
    assert_eq!((line, column, field.as_str()), (5, 3, "mujoco.integrator"));
    has(&msg, &["`rk4` cannot be used", "mj_step1 / mj_step2", "plain Euler", "`implicitfast`"]);
}

#[test]
fn set_overrides_go_through_the_same_checks() {
    let set = |key: &str, value: &str| Override { key: key.into(), value: value.into(), origin: format!("--set {key}={value}") };
    let o = Overrides { set: vec![set("mujoco.solver", "cg"), set("mujoco.iterations", "7")], ..Overrides::default() };
    let e = parse("").unwrap().with_overrides(&o).unwrap();
    assert_eq!((e.spec.mujoco.solver, e.spec.mujoco.iterations), (Some(Solver::Cg), Some(7)));
    // Over a value in the file.
    let e = parse("mujoco:\n  solver: pgs\n").unwrap().with_overrides(&o).unwrap();
    assert_eq!(e.spec.mujoco.solver, Some(Solver::Cg));
    for (key, value, words) in [
        ("mujoco.solver", "fast", &["unknown value `fast`", "`newton`"][..]),
        ("mujoco.iterations", "0", &["is 0", "from 1 to 100000"][..]),
        ("mujoco.integrator", "rk4", &["`rk4` cannot be used"][..]),
        ("mujoco.solvr", "cg", &["unknown field `solvr`", "`solver`"][..]),
    ] {
        let o = Overrides { set: vec![set(key, value)], ..Overrides::default() };
        match parse("").unwrap().with_overrides(&o) {
            Err(ExperimentError::Override { origin, field, message, .. }) => {
                assert_eq!(origin, format!("--set {key}={value}"));
                assert_eq!(field, key);
                has(&message, words);
            }
            other => panic!("{key}={value}: expected an Override error, got {other:?}"),
        }
    }
}
