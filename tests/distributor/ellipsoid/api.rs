//! The `Ellipsoid` type's own API (`from_quadratic_form`, `scaled`, the sign convention) and
//! the report's output: JSON shape and the text table.

use std::f64::consts::PI;

use approx::assert_relative_eq;
use coload::distributor::ellipsoid::{Ellipsoid, EllipsoidError, ellipsoids, render_table};
use coload::distributor::{Arm, Problem};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{check_structure, problem, rand_jac, rand_vec};

// ---------------------------------------------------------------- Ellipsoid API

#[test]
fn from_quadratic_form_rejects_bad_matrices() {
    let bad = [
        DMatrix::zeros(2, 3),
        DMatrix::zeros(0, 0),
        DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, 0.0, 1.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]),
    ];
    for q in bad {
        assert!(matches!(
            Ellipsoid::from_quadratic_form(&q),
            Err(EllipsoidError::InvalidForm { .. })
        ));
    }
}

#[test]
fn scaling_and_sign_convention() {
    // Q = [[2, -1], [-1, 2]]: eigenvalues 1 (axis (1, 1)/sqrt2) and 3 (axis (1, -1)/sqrt2).
    let q = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]);
    let e = Ellipsoid::from_quadratic_form(&q).unwrap();
    check_structure(&e);
    assert_relative_eq!(
        e.semi_axes,
        DVector::from_vec(vec![1.0, 1.0 / 3f64.sqrt()]),
        max_relative = 1e-14
    );
    let s = 0.5f64.sqrt();
    assert_relative_eq!(
        e.axes,
        DMatrix::from_row_slice(2, 2, &[s, s, s, -s]),
        epsilon = 1e-14
    );
    assert_relative_eq!(e.volume, PI / 3f64.sqrt(), max_relative = 1e-14);
    let big = e.scaled(4.0).unwrap();
    assert_relative_eq!(big.semi_axes, &e.semi_axes * 2.0, max_relative = 1e-14);
    assert_relative_eq!(big.matrix, &q / 4.0, max_relative = 1e-14);
    assert_relative_eq!(big.volume, e.volume * 4.0, max_relative = 1e-14); // level^(m/2)
    assert!(e.scaled(0.0).is_none() && e.scaled(-1.0).is_none() && e.scaled(f64::NAN).is_none());
    // Deterministic: same input, same output, bit for bit.
    assert_eq!(Ellipsoid::from_quadratic_form(&q).unwrap(), e);
}

// ---------------------------------------------------------------- output

#[test]
fn json_shape() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let jacs: Vec<_> = (0..3).map(|_| rand_jac(&mut rng, 6, 6)).collect();
    let r = ellipsoids(&problem(rand_vec(&mut rng, 6, 1.0), &jacs)).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["m"], 6);
    let arm = &v["arms"][1];
    assert_eq!(arm["name"], "a1");
    let axes = arm["manipulability"]["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 6);
    for (c, col) in axes.iter().enumerate() {
        let col: Vec<f64> = col
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(
            col.as_slice(),
            r.arms[1].manipulability.axes.column(c).as_slice(),
            "axes are columns"
        );
    }
    let rows = arm["force"]["matrix"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[0].as_array().unwrap().len(), 6);
    assert_eq!(arm["force"]["semi_axes"].as_array().unwrap().len(), 6);
    assert!(arm["force_at_cap"].is_null());
    assert!(v["team"]["measure_wm"].as_f64().unwrap() > 0.0);
    assert_eq!(v["team"]["alpha"].as_array().unwrap().len(), 6);
}

#[test]
fn table_lists_arms_and_team() {
    let jacs = [
        DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 0.5, 3.0])),
        DMatrix::identity(3, 3),
    ];
    let arms = jacs
        .iter()
        .enumerate()
        .map(|(k, j)| {
            Arm::new(format!("a{k}"), j.clone(), DVector::zeros(3)).with_power_cap(2.0 + k as f64)
        })
        .collect();
    let r =
        ellipsoids(&Problem::new(DVector::from_vec(vec![1.0, 0.0, 0.0]), arms).unwrap()).unwrap();
    let t = render_table(&r);
    println!("{t}"); // shown with --nocapture
    let lines: Vec<&str> = t.lines().collect();
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("a0 ") && l.contains("3.0000e0") && l.contains("6.0000e0"))
    );
    assert!(lines.iter().any(|l| l.starts_with("a1 ")));
    assert!(lines.iter().any(|l| l.starts_with("team ")));
    assert!(t.contains("W_s") && t.contains("W_m") && t.contains("cond"));
    assert!(t.contains("at the caps") && t.contains("at total cap"));
}
