//! Names of active constraints as in JSON (`a0:power`, `a1:j3:upper`, `a2:j1:lower`), written
//! on every solve that reports an active set (the control loop's too), so without `fmt`.
//! Joints are numbered from 1 in the arm's order, as the scenes name them (`a1:j3` is joint
//! `a1_j3`, the arm's third; `models/README.md`).

use super::Active;

/// The name of `a` among `arms`.
pub(super) fn active_name(arms: &[String], a: &Active) -> String {
    let mut s = String::new();
    write_active_name(arms, a, &mut s);
    s
}

/// Append the name of `a` (`a0:power`, `a1:j3:upper`, ...) to `out`.
/// (Pieces pushed directly: `write!` costs about 3x as much, on every control step.)
pub(super) fn write_active_name(arms: &[String], a: &Active, out: &mut String) {
    let (arm, joint, side) = match a {
        Active::PowerCap { arm } => (*arm, None, ":power"),
        Active::TorqueUpper { arm, joint } => (*arm, Some(*joint), ":upper"),
        Active::TorqueLower { arm, joint } => (*arm, Some(*joint), ":lower"),
    };
    out.push_str(&arms[arm]);
    if let Some(j) = joint {
        out.push_str(":j");
        push_decimal(out, j + 1);
    }
    out.push_str(side);
}

/// Append the decimal digits of `v`.
fn push_decimal(out: &mut String, v: usize) {
    if v >= 10 {
        push_decimal(out, v / 10);
    }
    out.push(char::from(b'0' + (v % 10) as u8));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn active_names_match_format() {
        let arms: Vec<String> = vec!["a0".into(), "left_arm".into()];
        for joint in [0, 7, 8, 9, 10, 42, 99, 100, 12345] {
            for arm in 0..2 {
                let cases = [
                    (Active::PowerCap { arm }, format!("{}:power", arms[arm])),
                    (Active::TorqueUpper { arm, joint }, format!("{}:j{}:upper", arms[arm], joint + 1)),
                    (Active::TorqueLower { arm, joint }, format!("{}:j{}:lower", arms[arm], joint + 1)),
                ];
                for (a, want) in cases {
                    assert_eq!(active_name(&arms, &a), want);
                }
            }
        }
    }
}
