//! Slack caps and no caps (the unconstrained closed form), and hand-derived cases with one or
//! two binding caps on identical or diagonal arms.

use approx::assert_relative_eq;
use coload::distributor::{Arm, Method, Problem, Status};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::problems::{arm, check_kkt, random_arms, with_caps};
use super::{paper, solve};

// ---------------------------------------------------------------------------------------------
// Slack caps and no caps: the unconstrained closed form
// ---------------------------------------------------------------------------------------------

#[test]
fn slack_caps_agree_with_unconstrained() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for &m in &[3usize, 6] {
        for n in 1..=6 {
            let (w, arms) = random_arms(&mut rng, n, m, 0);
            let base = Problem::new(w.clone(), arms.clone()).unwrap();
            let unc = solve(&base, Method::Unconstrained);
            let caps: Vec<Option<f64>> =
                unc.powers.iter().enumerate().map(|(k, p)| (k % 3 != 1).then_some(2.0 * p + 1.0)).collect();
            let p = with_caps(&w, &arms, &caps);
            let d = paper(&p);
            assert_eq!(d.status, Status::Optimal);
            let scale = unc.wrenches.norm();
            assert!((&d.wrenches - &unc.wrenches).norm() <= 1e-8 * scale, "N={n} m={m}");
            assert!(d.multipliers.power_caps.iter().all(|l| *l == 0.0));
            assert!(d.active_set.is_empty());
            assert_eq!(d.iterations, 1, "only the empty subset is tried");
            assert!(d.notes.iter().any(|s| s.contains("accepted subset {}")), "{:?}", d.notes);
            check_kkt(&p, &d, 1e-8);
        }
    }
}

#[test]
fn no_caps_agrees_with_unconstrained() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (w, arms) = random_arms(&mut rng, 4, 6, 1);
    let p = Problem::new(w, arms).unwrap();
    let d = paper(&p);
    let unc = solve(&p, Method::Unconstrained);
    assert_eq!(d.status, Status::Optimal);
    assert!((&d.wrenches - &unc.wrenches).norm() <= 1e-8 * unc.wrenches.norm());
    assert_relative_eq!(d.total_power, unc.total_power, max_relative = 1e-10);
}

// ---------------------------------------------------------------------------------------------
// Analytic cases
// ---------------------------------------------------------------------------------------------

/// N identical arms `J = c I`, no bias, object wrench `w`. Unconstrained: every arm `w / N`.
/// Cap `P_0 < c^2 |w|^2 / N^2` on arm 0 only: by symmetry and stationarity every `f_k` is
/// parallel to `w`; arm 0 carries `s w` with `c^2 s^2 |w|^2 = P_0`, the others `(1-s) w/(N-1)`,
/// and `(1 + lambda_0) s = (1 - s) / (N - 1)`.
#[test]
fn identical_arms_one_binding_cap() {
    for &(n, m) in &[(2usize, 3usize), (3, 3), (4, 6), (6, 6), (3, 1)] {
        let c = 1.7;
        let w = DVector::from_fn(m, |i, _| 1.0 + i as f64);
        let p_unc = c * c * w.norm_squared() / (n * n) as f64;
        let cap0 = 0.25 * p_unc;
        let arms: Vec<Arm> = (0..n)
            .map(|k| {
                let a = arm(&format!("arm{k}"), DMatrix::identity(m, m) * c, DVector::zeros(m), None);
                // arm 1 has a slack cap, arm 0 a binding one
                match k {
                    0 => a.with_power_cap(cap0),
                    1 => a.with_power_cap(10.0 * p_unc),
                    _ => a,
                }
            })
            .collect();
        let p = Problem::new(w.clone(), arms).unwrap();
        let d = paper(&p);
        check_kkt(&p, &d, 1e-8);
        let s = cap0.sqrt() / (c * w.norm());
        let lam0 = (1.0 - s) / ((n - 1) as f64 * s) - 1.0;
        assert_relative_eq!(d.multipliers.power_caps[0], lam0, max_relative = 1e-8);
        assert_eq!(d.multipliers.power_caps[1], 0.0);
        assert!((d.wrench(0) - &w * s).norm() <= 1e-9 * w.norm());
        for k in 1..n {
            assert!((d.wrench(k) - &w * ((1.0 - s) / (n - 1) as f64)).norm() <= 1e-9 * w.norm());
        }
        assert_relative_eq!(d.powers[0], cap0, max_relative = 1e-9);
        assert_eq!(d.active_set_names, vec!["arm0:power".to_string()]);
        // subsets tried: {} then {0}
        assert!(
            d.notes.iter().any(|s| s.contains("accepted subset {arm0}") && s.contains("after 2 subsets")),
            "{:?}",
            d.notes
        );
    }
}

/// Diagonal `A_k = diag(a_k)`, no bias, cap on arm 0: `z_j = alpha_j / sum_k 1/(a_kj (1+lambda_k))`,
/// `P_0 = sum_j z_j^2 / (a_0j (1+lambda_0)^2)`; `lambda_0` by bisection on `P_0 = cap`.
#[test]
fn diagonal_arms_one_binding_cap() {
    let a: [[f64; 3]; 3] = [[1.0, 4.0, 0.5], [2.0, 1.0, 3.0], [0.7, 2.5, 1.2]];
    let w = DVector::from_vec(vec![3.0, -2.0, 1.0]);
    let arms: Vec<Arm> = (0..3)
        .map(|k| {
            let j = DMatrix::from_diagonal(&DVector::from_fn(3, |i, _| a[k][i].sqrt()));
            arm(&format!("a{k}"), j, DVector::zeros(3), None)
        })
        .collect();
    let load0 = |lam: f64| -> (f64, Vec<DVector<f64>>) {
        let lams = [lam, 0.0, 0.0];
        let z =
            DVector::from_fn(3, |j, _| w[j] / (0..3).map(|k| 1.0 / (a[k][j] * (1.0 + lams[k]))).sum::<f64>());
        let f: Vec<DVector<f64>> =
            (0..3).map(|k| DVector::from_fn(3, |j, _| z[j] / (a[k][j] * (1.0 + lams[k])))).collect();
        let p0 = (0..3).map(|j| a[0][j] * f[0][j] * f[0][j]).sum();
        (p0, f)
    };
    let p_unc = load0(0.0).0;
    let cap = 0.3 * p_unc;
    let (mut lo, mut hi) = (0.0, 1e6);
    for _ in 0..300 {
        let mid = 0.5 * (lo + hi);
        if load0(mid).0 > cap { lo = mid } else { hi = mid }
    }
    let lam = 0.5 * (lo + hi);
    let f_ref = load0(lam).1;
    let mut arms_c = arms.clone();
    arms_c[0].power_cap = Some(cap);
    let p = Problem::new(w.clone(), arms_c).unwrap();
    let d = paper(&p);
    check_kkt(&p, &d, 1e-8);
    assert_relative_eq!(d.multipliers.power_caps[0], lam, max_relative = 1e-8);
    for k in 0..3 {
        assert!((d.wrench(k) - &f_ref[k]).norm() <= 1e-9 * w.norm(), "arm {k}");
    }
}

/// Two binding caps on identical arms (N = 4, J = I): arms 0 and 1 carry `s_i w` with
/// `|s_i w|^2 = cap_i`, the other two share the rest equally.
#[test]
fn identical_arms_two_binding_caps() {
    let m = 3;
    let w = DVector::from_vec(vec![2.0, -1.0, 0.5]);
    let p_unc = w.norm_squared() / 16.0;
    let caps = [0.2 * p_unc, 0.5 * p_unc];
    let arms: Vec<Arm> = (0..4)
        .map(|k| {
            let a = arm(&format!("a{k}"), DMatrix::identity(m, m), DVector::zeros(m), None);
            if k < 2 { a.with_power_cap(caps[k]) } else { a }
        })
        .collect();
    let p = Problem::new(w.clone(), arms).unwrap();
    let d = paper(&p);
    check_kkt(&p, &d, 1e-8);
    let s: Vec<f64> = caps.iter().map(|c| c.sqrt() / w.norm()).collect();
    let rest = (1.0 - s[0] - s[1]) / 2.0;
    for k in 0..4 {
        let want = if k < 2 { s[k] } else { rest };
        assert!((d.wrench(k) - &w * want).norm() <= 1e-9 * w.norm(), "arm {k}");
    }
    for k in 0..2 {
        // (1 + lambda_k) s_k = rest
        assert_relative_eq!(d.multipliers.power_caps[k], rest / s[k] - 1.0, max_relative = 1e-8);
    }
    // {}, {0}, {1}, {0,1}
    assert!(
        d.notes.iter().any(|s| s.contains("accepted subset {a0, a1}") && s.contains("after 4 subsets")),
        "{:?}",
        d.notes
    );
}
