//! The wording of shape errors (a wrong type, a list of the wrong length, an unknown or
//! missing key): what each field wants, in the user's words and with the unit of
//! `experiments/README.md` ("a number (seconds)", "a list of 3 numbers (m, ...)"), instead of
//! serde's type names ("expected f64").

use crate::yaml_guard::de::DeErrorKind;

/// What a field wants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    /// A number, with its unit.
    Num(&'static str),
    /// A whole number, with its range.
    Int(&'static str),
    /// A list of this many numbers, with their unit and meaning.
    List(usize, &'static str),
    /// One number for every joint or one per joint, with the unit.
    PerJoint(&'static str),
    /// `true` or `false`.
    Bool,
    /// Text, described.
    Text(&'static str),
}

impl Want {
    fn describe(self) -> String {
        match self {
            Want::Num(u) => format!("a number ({u})"),
            Want::Int(r) => format!("a whole number ({r})"),
            Want::List(n, u) => format!("a list of {n} numbers ({u})"),
            Want::PerJoint(u) => format!("a number ({u}, the same for every joint) or a list of numbers (one per joint)"),
            Want::Bool => "`true` or `false`".to_owned(),
            Want::Text(t) => t.to_owned(),
        }
    }

    /// What one item of a list wants.
    fn item(self) -> Option<Want> {
        match self {
            Want::List(_, u) | Want::PerJoint(u) => Some(Want::Num(u)),
            _ => None,
        }
    }
}

/// The fields with a unit or a fixed shape; `*` stands for any one segment.
const FIELDS: &[(&str, Want)] = &[
    ("name", Want::Text("a name (one folder name)")),
    ("description", Want::Text("text")),
    ("scene", Want::Text("a path to the MJCF scene")),
    ("duration", Want::Num("seconds")),
    ("timestep", Want::Num("seconds")),
    ("seed", Want::Int("0 or more")),
    ("object.body", Want::Text("a body name")),
    ("object.reference_point", Want::List(3, "m, body frame")),
    ("object.mass", Want::Num("kg")),
    ("object.com", Want::List(3, "m, body frame")),
    ("object.inertia", Want::List(6, "[ixx, iyy, izz, ixy, ixz, iyz], kg m^2")),
    ("object.perturb.mass", Want::Num("relative, in [0, 1)")),
    ("object.perturb.com", Want::Num("m")),
    ("object.perturb.inertia", Want::Num("relative, in [0, 1)")),
    ("arms.*.power_cap", Want::Num("units of tau^T W tau: (N m)^2 with unit weights")),
    ("arms.*.torque_limit", Want::PerJoint("N m or N")),
    ("arms.*.weight", Want::PerJoint("no unit")),
    ("trajectory.waypoints.*.time", Want::Num("seconds")),
    ("trajectory.waypoints.*.position", Want::List(3, "m, offset from the start position, world frame")),
    ("trajectory.waypoints.*.rotation_deg", Want::List(3, "deg, rotation vector, world frame")),
    ("trajectory.radius", Want::Num("m")),
    ("trajectory.count", Want::Int("1 or more")),
    ("trajectory.segment_time", Want::Num("seconds")),
    ("trajectory.rotation", Want::Num("rad")),
    ("trajectory.period", Want::Num("seconds")),
    ("trajectory.ramp", Want::Num("seconds")),
    ("trajectory.amplitude", Want::List(3, "m, one per world axis x, y, z")),
    ("trajectory.frequency_hz", Want::List(3, "Hz, one per world axis x, y, z")),
    ("trajectory.phase_deg", Want::List(3, "deg, one per world axis x, y, z")),
    ("trajectory.orientation.axis", Want::List(3, "world frame")),
    ("trajectory.orientation.amplitude_deg", Want::Num("deg")),
    ("trajectory.orientation.period", Want::Num("seconds")),
    ("control.null_space_damping", Want::Num("1/s")),
    ("control.joint_limit_gain", Want::Num("rad/s^2")),
    ("control.on_joint_limit", Want::Text("`warn` or `stop`")),
    ("control.settle", Want::Num("seconds")),
    ("control.reach_check", Want::Bool),
    ("control.feedback.*.kp", Want::Num("1/s^2")),
    ("control.feedback.*.kd", Want::Num("1/s")),
    ("control.divergence.position_error_m", Want::Num("m")),
    ("control.divergence.orientation_error_rad", Want::Num("rad")),
    ("record.rate_hz", Want::Num("Hz")),
    ("record.visual_rate_hz", Want::Num("Hz")),
    ("record.out", Want::Text("a folder path")),
    ("record.mcap", Want::Bool),
    ("record.writer_thread", Want::Bool),
    ("record.series", Want::Bool),
    ("record.ellipsoid_scale", Want::Num("a factor, > 0")),
    ("record.wrench_scale", Want::Num("a factor, > 0")),
    ("record.time_origin", Want::Text("`zero` or `wall`")),
    ("mujoco.solver", Want::Text("`pgs`, `cg` or `newton`")),
    ("mujoco.iterations", Want::Int("1 to 100000")),
    ("mujoco.tolerance", Want::Num("relative, in [0, 1)")),
    ("mujoco.ls_iterations", Want::Int("1 to 100000")),
    ("mujoco.ls_tolerance", Want::Num("relative, in (0, 1)")),
    ("mujoco.noslip_iterations", Want::Int("0 to 100000")),
    ("mujoco.noslip_tolerance", Want::Num("relative, in [0, 1)")),
    ("mujoco.jacobian", Want::Text("`dense`, `sparse` or `auto`")),
    ("mujoco.integrator", Want::Text("`euler`, `implicit` or `implicitfast`")),
    ("mujoco.cone", Want::Text("`pyramidal` or `elliptic`")),
    ("mujoco.impratio", Want::Num("no unit, in (0, 1e6]")),
];

fn matches(pattern: &str, path: &[String]) -> bool {
    let p: Vec<&str> = pattern.split('.').collect();
    p.len() == path.len() && p.iter().zip(path).all(|(a, b)| *a == "*" || a == b)
}

/// What the field at `path` wants, from the table (an item of a list: the list's item).
fn want(path: &[String]) -> Option<Want> {
    let find = |path: &[String]| FIELDS.iter().find(|(p, _)| matches(p, path)).map(|(_, w)| *w);
    find(path).or_else(|| {
        let (last, parent) = path.split_last()?;
        last.parse::<usize>().ok()?;
        find(parent)?.item()
    })
}

/// serde's description of an expected type, in the user's words.
fn plain_words(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".to_owned(),
        "u64" | "u32" | "u16" | "u8" | "usize" => "a whole number (0 or more)".to_owned(),
        "i64" | "i32" | "i16" | "i8" | "isize" => "a whole number".to_owned(),
        "a boolean" => "`true` or `false`".to_owned(),
        "a string" => "text".to_owned(),
        "a sequence" => "a list".to_owned(),
        e if e.starts_with("struct ") || e == "a map" => "a block of `key: value` entries".to_owned(),
        e => match e.strip_prefix("an array of length ") {
            Some(n) => format!("a list of {n} numbers"),
            None => e.to_owned(),
        },
    }
}

/// The message of a shape error at `path` (without the field, which the error prints), and
/// the path to name: a missing key's own path (`trajectory.waypoints.1.time`).
pub(crate) fn message(path: &[String], kind: &DeErrorKind) -> (Vec<String>, String) {
    let wanted = |expected: &str| want(path).map_or_else(|| plain_words(expected), Want::describe);
    match kind {
        DeErrorKind::InvalidType { found, expected } | DeErrorKind::InvalidValue { found, expected } => {
            (path.to_vec(), format!("is {found}; expected {}{}", wanted(expected), decimal_for_whole(found, expected)))
        }
        DeErrorKind::InvalidLength { len, expected } => {
            let entries = if *len == 1 { "entry" } else { "entries" };
            (path.to_vec(), format!("has {len} {entries}; expected {}", wanted(expected)))
        }
        DeErrorKind::UnknownField { field, expected } => {
            // The step has one key, the top-level one (it is also the control period).
            let hint = if field == "timestep" && path.first().is_some_and(|p| p == "mujoco") {
                "; the integration step is the top-level `timestep`, not a `mujoco` key"
            } else if path.len() == 1 && field == "object_wrench" {
                // (`path` holds the field itself at the top level.)
                "; this looks like a distribution problem file (`object_wrench`, arms with `jacobian` and `bias`): `coload distribute` reads those, `coload run` experiments"
            } else {
                ""
            };
            (path.to_vec(), format!("unknown field `{field}`, {}{hint}{}", one_of(expected), did_you_mean(field, expected)))
        }
        DeErrorKind::UnknownVariant { variant, expected } => {
            (path.to_vec(), format!("unknown value `{variant}`, {}{}", one_of(expected), did_you_mean(variant, expected)))
        }
        DeErrorKind::MissingField { field } => {
            let mut full = path.to_vec();
            full.push((*field).to_owned());
            let what = want(&full).map_or_else(String::new, |w| format!(": give {}", w.describe()));
            (full, format!("is missing (a required key){what}"))
        }
        other => (path.to_vec(), other.to_string()),
    }
}

/// The hint for a whole number written as a decimal (`1e3`, `1000.0`): YAML reads those as
/// decimals, which an integer key refuses although the value is whole. Empty otherwise.
fn decimal_for_whole(found: &str, expected: &str) -> String {
    let integer = matches!(expected, "u64" | "u32" | "u16" | "u8" | "usize" | "i64" | "i32" | "i16" | "i8" | "isize");
    // A decimal prints with its point or exponent (`the number 1000.0`, `yaml_guard`), an
    // integer without (an integer out of range is refused for its range, not this).
    let text = found.strip_prefix("the number ").unwrap_or("");
    match text.parse::<f64>() {
        Ok(x) if integer && text.contains(['.', 'e']) && x.is_finite() && x.fract() == 0.0 && x.abs() < 1e16 => {
            format!(" (YAML reads `1e3` and `1000.0` as decimals: write the digits, `{}`)", x as i64)
        }
        _ => String::new(),
    }
}

fn one_of(names: &[&str]) -> String {
    let list: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    format!("expected one of {}", list.join(", "))
}

use crate::suggest::did_you_mean;

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Vec<String> {
        s.split('.').map(str::to_owned).collect()
    }

    #[test]
    fn a_whole_decimal_for_an_integer_key_says_how_to_write_it() {
        let k = |found: &str, expected: &str| message(&p("seed"), &DeErrorKind::InvalidType { found: found.into(), expected: expected.into() }).1;
        assert!(k("the number 1000.0", "u32").ends_with("(YAML reads `1e3` and `1000.0` as decimals: write the digits, `1000`)"));
        assert!(!k("the number 1e20", "u64").contains("write the digits"), "beyond 1e16 no hint: {}", k("the number 1e20", "u64"));
        for (found, expected) in [("the number 2.5", "u32"), ("the number 4294967297", "u32"), ("the number 1000.0", "f64"), ("the string \"x\"", "u32")] {
            assert!(!k(found, expected).contains("write the digits"), "{found} for {expected}: {}", k(found, expected));
        }
    }

    #[test]
    fn an_unknown_value_gets_the_suggestion() {
        let msg = message(&p("mujoco"), &DeErrorKind::UnknownVariant { variant: "sprase".into(), expected: &["dense", "sparse", "auto"] }).1;
        assert_eq!(msg, "unknown value `sprase`, expected one of `dense`, `sparse`, `auto`; did you mean `sparse`?");
    }

    #[test]
    fn units_come_from_the_table() {
        let t = DeErrorKind::InvalidType { found: "the string \"fast\"".into(), expected: "f64".into() };
        assert_eq!(message(&p("duration"), &t).1, "is the string \"fast\"; expected a number (seconds)");
        assert_eq!(message(&p("trajectory.amplitude.1"), &t).1, "is the string \"fast\"; expected a number (m, one per world axis x, y, z)");
        assert_eq!(message(&p("distributor.settings.tolerance"), &t).1, "is the string \"fast\"; expected a number");
        let b = DeErrorKind::InvalidType { found: "the number 1".into(), expected: "a boolean".into() };
        assert_eq!(message(&p("record.mcap"), &b).1, "is the number 1; expected `true` or `false`");
        let u = DeErrorKind::InvalidType { found: "the number -1".into(), expected: "u64".into() };
        assert_eq!(message(&p("seed"), &u).1, "is the number -1; expected a whole number (0 or more)");
        let l = DeErrorKind::InvalidLength { len: 2, expected: "an array of length 3".into() };
        assert_eq!(message(&p("trajectory.phase_deg"), &l).1, "has 2 entries; expected a list of 3 numbers (deg, one per world axis x, y, z)");
        let m = DeErrorKind::MissingField { field: "time" };
        let (path, msg) = message(&p("trajectory.waypoints.1"), &m);
        assert_eq!((path.join("."), msg.as_str()), ("trajectory.waypoints.1.time".into(), "is missing (a required key): give a number (seconds)"));
    }
}
