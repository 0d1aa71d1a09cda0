//! Overrides (`coload run --duration`, `--method`; later `--set KEY=VALUE`): applied to the
//! file's YAML tree before the typed parse, so every error in an overridden value, found while
//! parsing, in the checks or against the scene, names the override and not a line of the file
//! (`--method paper` on too many arms names `--method`, not the file's `method:` line).

use std::path::Path;

use coload::distributor::Method;
use coload::experiment::{Experiment, ExperimentError, Override, Overrides};

const FILE: &str = "name: t\nscene: s.xml\nduration: 1.0\ntimestep: 0.01\ndistributor:\n  method: dual\n";

fn exp(text: &str) -> Experiment {
    Experiment::parse(Path::new("x.yaml"), text.to_owned()).unwrap()
}

/// The `Override` error of `overrides` on `text`: `(origin, field, message)`.
#[track_caller]
fn refused(text: &str, overrides: Overrides) -> (String, String, String) {
    match exp(text).with_overrides(&overrides) {
        Err(ExperimentError::Override { origin, field, message, file }) => {
            assert_eq!(file, Path::new("x.yaml"));
            (origin, field, message)
        }
        other => panic!("expected an Override error, got {other:?}"),
    }
}

fn set(key: &str, value: &str) -> Override {
    Override { key: key.into(), value: value.into(), origin: format!("--set {key}={value}") }
}

#[test]
fn overrides_replace_the_values_and_are_kept() {
    let o = Overrides { duration: Some(0.25), method: Some(Method::Socp), set: vec![set("arms.a1.power_cap", "50")] };
    let e = exp(FILE).with_overrides(&o).unwrap();
    assert_eq!((e.spec.duration, e.spec.distributor.method), (0.25, Method::Socp));
    assert_eq!(e.spec.arms["a1"].power_cap, Some(50.0));
    assert_eq!(e.overrides.len(), 3);
    // A later override of the same key wins; the text stays the file's.
    let o = Overrides { set: vec![set("duration", "2"), set("duration", "3")], ..Overrides::default() };
    let e = exp(FILE).with_overrides(&o).unwrap();
    assert_eq!(e.spec.duration, 3.0);
    assert_eq!(e.text, FILE);
    // Untouched fields keep their place in the file.
    assert_eq!(e.invalid("timestep", "x").to_string(), "x.yaml:4:1: `timestep`: x");
}

#[test]
fn a_bad_override_names_the_flag() {
    let (origin, field, message) = refused(FILE, Overrides { duration: Some(0.0), ..Overrides::default() });
    assert_eq!((origin.as_str(), field.as_str()), ("--duration 0", "duration"));
    assert!(message.contains("is 0 s") && message.contains("greater than zero"), "{message}");
    let (origin, _, message) = refused(FILE, Overrides { duration: Some(f64::NAN), ..Overrides::default() });
    assert_eq!(origin, "--duration NaN");
    assert!(message.contains("NaN"), "{message}");
    // Shorter than the file's timestep: the flag is to blame, not `timestep:`.
    let (origin, field, message) = refused(FILE, Overrides { duration: Some(0.001), ..Overrides::default() });
    assert_eq!((origin.as_str(), field.as_str()), ("--duration 0.001", "duration"));
    assert!(message.contains("shorter than the timestep 0.01 s"), "{message}");
    // The whole message: origin, field, message, file.
    let err = exp(FILE).with_overrides(&Overrides { duration: Some(-1.0), ..Overrides::default() }).unwrap_err();
    assert_eq!(err.to_string(), "--duration -1: `duration`: is -1 s; it must be a finite number greater than zero (in x.yaml)");
    // A check after parsing (as the scene's checks do) names the flag too.
    let e = exp(FILE).with_overrides(&Overrides { method: Some(Method::Paper), ..Overrides::default() }).unwrap();
    let err = e.invalid("distributor.method", "too many arms");
    assert_eq!(err.to_string(), "--method paper: `distributor.method`: too many arms (in x.yaml)");
}

#[test]
fn set_style_overrides_fit() {
    // The shape of the coming `--set KEY=VALUE`: dotted keys, YAML scalars or flow lists.
    let text = "name: t\nscene: s.xml\nduration: 1.0\ntrajectory:\n  type: waypoints\n  waypoints:\n    - time: 1\n";
    let o = Overrides { set: vec![set("trajectory.waypoints.0.position", "[0, 0, 0.1]")], ..Overrides::default() };
    let e = exp(text).with_overrides(&o).unwrap();
    assert!(format!("{:?}", e.spec.trajectory).contains("position: [0.0, 0.0, 0.1]"));
    let cases: [(Override, &str, &[&str]); 6] = [
        (set("trajectory.radius", "1"), "trajectory.radius", &["unknown field `radius`"]),
        (set("trajectory.waypoints.0.time", "soon"), "trajectory.waypoints.0.time", &["\"soon\"", "a number (seconds)"]),
        (set("trajectory.waypoints.0.position", "[0, 0]"), "trajectory.waypoints.0.position", &["has 2 entries"]),
        (set("trajectory.waypoints.3.time", "1"), "trajectory.waypoints.3.time", &["has 1 item; there is no item 3"]),
        (set("duration.x", "1"), "duration.x", &["`duration` is a single value"]),
        (set("seed", "[1"), "seed", &["is not a YAML value"]),
    ];
    for (o, want_field, words) in cases {
        let origin = o.origin.clone();
        let (got_origin, field, message) = refused(text, Overrides { set: vec![o], ..Overrides::default() });
        assert_eq!((got_origin.as_str(), field.as_str()), (origin.as_str(), want_field), "{message}");
        for w in words {
            assert!(message.contains(w), "{origin}: message lacks {w:?}: {message}");
        }
    }
}

#[test]
fn set_assignments_split_at_the_first_equals_sign() {
    let o = Override::from_assignment("trajectory.orientation={axis: [0, 0, 1], amplitude_deg: 5, period: 4}").unwrap();
    assert_eq!(o.key, "trajectory.orientation");
    assert_eq!(o.value, "{axis: [0, 0, 1], amplitude_deg: 5, period: 4}");
    assert_eq!(o.origin, "--set trajectory.orientation={axis: [0, 0, 1], amplitude_deg: 5, period: 4}");
    // Only the first `=` splits: a value may hold more.
    let o = Override::from_assignment("description=a=b").unwrap();
    assert_eq!((o.key.as_str(), o.value.as_str()), ("description", "a=b"));
    // An empty value is YAML's null.
    assert_eq!(Override::from_assignment("timestep=").unwrap().value, "");
    let e = Override::from_assignment("arms.a1.power_cap").unwrap_err();
    assert!(e.contains("has no `=`") && e.contains("KEY=VALUE") && e.contains("--set arms.a1.power_cap=300"), "{e}");
    let e = Override::from_assignment("=3").unwrap_err();
    assert!(e.contains("no key before `=`"), "{e}");
}

#[test]
fn keys_the_file_lacks_are_added_when_valid_and_refused_with_the_choices_when_not() {
    // FILE has no `arms:` and no `object:` section.
    let o = Overrides { set: vec![set("arms.a1.power_cap", "300"), set("object.mass", "2.2")], ..Overrides::default() };
    let e = exp(FILE).with_overrides(&o).unwrap();
    assert_eq!(e.spec.arms["a1"].power_cap, Some(300.0));
    assert_eq!(e.spec.object.mass, Some(2.2));
    let (origin, field, message) = refused(FILE, Overrides { set: vec![set("arms.a1.power_cup", "300")], ..Overrides::default() });
    assert_eq!((origin.as_str(), field.as_str()), ("--set arms.a1.power_cup=300", "arms.a1.power_cup"));
    assert!(message.contains("unknown field `power_cup`") && message.contains("`power_cap`, `torque_limit`, `weight`"), "{message}");
    let (_, field, message) = refused(FILE, Overrides { set: vec![set("objekt.mass", "2")], ..Overrides::default() });
    assert_eq!(field, "objekt");
    assert!(message.contains("unknown field `objekt`") && message.contains("`object`") && message.contains("`arms`"), "{message}");
    // A value checked after the parse names the override too.
    let (origin, _, message) = refused(FILE, Overrides { set: vec![set("object.mass", "-1")], ..Overrides::default() });
    assert_eq!(origin, "--set object.mass=-1");
    assert!(message.contains("is -1 kg"), "{message}");
}

#[test]
fn the_deepest_override_on_a_path_is_blamed() {
    // The first override brings the whole trajectory, the second changes one time inside it:
    // an error at that time is the second's. Before, the first override (which made the key
    // `trajectory`) was blamed for everything below it.
    let o = Overrides {
        set: vec![
            set("trajectory", "{type: waypoints, waypoints: [{time: 1}, {time: 2}]}"),
            set("trajectory.waypoints.1.time", "0.5"),
        ],
        ..Overrides::default()
    };
    let e = exp(FILE).with_overrides(&o).unwrap();
    let err = e.invalid("trajectory.waypoints[1].time", "not after 1 s").to_string();
    assert_eq!(err, "--set trajectory.waypoints.1.time=0.5: `trajectory.waypoints[1].time`: not after 1 s (in x.yaml)");
    // Its sibling is still the first override's, and the block as a whole is too.
    let err = e.invalid("trajectory.waypoints[0].time", "m").to_string();
    assert!(err.starts_with("--set trajectory={type"), "{err}");
    let err = e.invalid("trajectory", "m").to_string();
    assert!(err.starts_with("--set trajectory={type"), "{err}");
    // A file value beside an override keeps its line.
    assert_eq!(e.invalid("distributor.method", "m").to_string(), "x.yaml:6:3: `distributor.method`: m");
}
