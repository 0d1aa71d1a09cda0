//! Tests of the `paper` method (the paper's active-set algorithm (40)-(49)) through the public
//! API, against independent oracles only: the KKT conditions of the output computed here from
//! `J_k`, `C_k`, hand-derived analytic cases, `unconstrained` when the caps are slack, and a
//! separate dual coordinate-ascent oracle (closed form `f_i(lambda)` of THEORY.md, bisection
//! per multiplier) with a weak-duality sandwich for small problems.

// Index loops over arms read like the formulas they check.
#![allow(clippy::needless_range_loop)]

use approx::assert_relative_eq;
use coload::distributor::{
    Arm, Distribution, Method, Problem, Reduced, Settings, Status, distribute, paper_active_set,
};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn solve(p: &Problem, method: Method) -> Distribution {
    distribute(p, method, &Settings::default()).expect("distribute")
}

fn paper(p: &Problem) -> Distribution {
    solve(p, Method::Paper)
}

/// The `paper` solver called directly on the reduced problem (public module API), bypassing
/// the dispatcher's infeasible policy: (status, number of returned forces, notes).
fn paper_raw(p: &Problem) -> (Status, usize, Vec<String>) {
    fn go<D: nalgebra::DimName>(p: &Problem) -> (Status, usize, Vec<String>)
    where
        nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<D, D> + nalgebra::allocator::Allocator<D>,
    {
        let r = Reduced::<D>::new(p, 1e6).expect("well-conditioned test arms");
        let s = paper_active_set::paper(&r, &Settings::default());
        (s.status, s.f.len(), s.notes)
    }
    use nalgebra::{U1, U2, U3, U4, U5, U6};
    match p.m() {
        1 => go::<U1>(p),
        2 => go::<U2>(p),
        3 => go::<U3>(p),
        4 => go::<U4>(p),
        5 => go::<U5>(p),
        _ => go::<U6>(p),
    }
}

/// True once `balanced` (which the dispatcher uses to fill in an infeasible answer) is
/// implemented; while it is a stub, an infeasible `paper` result cannot go through
/// `distribute` (the dispatcher indexes the empty force list), so those checks are skipped.
fn balanced_available() -> bool {
    let a = arm("a0", DMatrix::identity(1, 1), DVector::zeros(1), Some(10.0));
    let p = Problem::new(DVector::from_element(1, 1.0), vec![a]).unwrap();
    solve(&p, Method::Balanced).wrenches.ncols() == 1
}

/// Assert that `paper` reports `infeasible` (directly, and through `distribute` when the
/// dispatcher can complete the answer); returns the notes.
fn assert_infeasible(p: &Problem) -> Vec<String> {
    let (status, nf, notes) = paper_raw(p);
    assert_eq!(status, Status::Infeasible, "{notes:?}");
    assert_eq!(nf, 0, "an infeasible answer carries no forces");
    if balanced_available() {
        let d = paper(p);
        assert_eq!(d.status, Status::Infeasible, "{:?}", d.notes);
        assert!(d.powers.iter().chain(&d.multipliers.power_caps).all(|x| x.is_finite()));
        assert!(d.cap_scale_needed.is_none_or(|s| s > 1.0));
    } else {
        eprintln!("note: `balanced` is a stub; skipped the dispatcher part of the infeasible check");
    }
    notes
}

/// A well-conditioned random Jacobian, m x n (n >= m).
fn random_jacobian(rng: &mut ChaCha8Rng, m: usize, n: usize) -> DMatrix<f64> {
    loop {
        let j = DMatrix::from_fn(m, n, |r, c| {
            let diag = if r == c { 1.0 + rng.random_range(0.0..2.0) } else { 0.0 };
            diag + rng.random_range(-0.6..0.6)
        });
        let sv = j.clone().svd(false, false).singular_values;
        let cond = sv.max() / sv.min();
        if cond < 30.0 {
            return j;
        }
    }
}

fn random_vector(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.random_range(-scale..scale))
}

/// `A_k = J_k W_k J_k^T` computed here, independently of the crate.
fn a_matrix(arm: &Arm) -> DMatrix<f64> {
    let w = DVector::from_fn(arm.jacobian.ncols(), |j, _| arm.weight.as_ref().map_or(1.0, |w| w[j]));
    &arm.jacobian * DMatrix::from_diagonal(&w) * arm.jacobian.transpose()
}

/// `tau_k = C_k + J_k^T F_k` (21) from the returned wrenches.
fn torque(arm: &Arm, f: &DVector<f64>) -> DVector<f64> {
    &arm.bias + arm.jacobian.transpose() * f
}

fn power(arm: &Arm, tau: &DVector<f64>) -> f64 {
    tau.iter().enumerate().map(|(j, t)| arm.weight.as_ref().map_or(1.0, |w| w[j]) * t * t).sum()
}

/// Check every KKT condition of the capped problem at the returned distribution:
/// primal feasibility (object balance and caps), dual feasibility (`lambda >= 0`, zero for
/// uncapped arms), complementary slackness and stationarity
/// `2 (1 + lambda_i) A_i f_i` (= `2 (1 + lambda_i) J_i W_i tau_i`) equal across arms.
/// For this convex problem they certify the global optimum. Returns the total power.
fn check_kkt(p: &Problem, d: &Distribution, tol: f64) -> f64 {
    assert_eq!(d.status, Status::Optimal, "notes: {:?}", d.notes);
    let n = p.n_arms();
    let m = p.m();
    assert_eq!(d.wrenches.ncols(), n);
    assert_eq!(d.multipliers.power_caps.len(), n);
    // object balance (22)
    let sum: DVector<f64> = (0..n).map(|k| d.wrench(k)).fold(DVector::zeros(m), |a, b| a + b);
    let wn = p.object_wrench().norm().max(1.0);
    assert!((&sum - p.object_wrench()).norm() <= 1e-9 * wn, "sum F = {sum}, w = {}", p.object_wrench());
    let mut total = 0.0;
    let mut stat: Vec<DVector<f64>> = Vec::new();
    for (k, arm) in p.arms().iter().enumerate() {
        let f = d.wrench(k);
        let tau = torque(arm, &f);
        let pk = power(arm, &tau);
        total += pk;
        assert_relative_eq!(pk, d.powers[k], max_relative = 1e-9, epsilon = 1e-9);
        let lam = d.multipliers.power_caps[k];
        assert!(lam.is_finite() && lam >= 0.0, "lambda_{k} = {lam}");
        match arm.power_cap {
            None => assert_eq!(lam, 0.0, "uncapped arm {k} has lambda {lam}"),
            Some(cap) => {
                let sc = cap.max(1e-12);
                assert!(pk <= cap + tol * sc, "arm {k}: P = {pk} > cap {cap}");
                assert!(
                    lam * (pk - cap).abs() <= tol * sc * (1.0 + lam),
                    "slackness arm {k}: lambda {lam}, P {pk}, cap {cap}"
                );
            }
        }
        // f_k = F_k + A_k^-1 J_k W_k C_k, so A_k f_k = A_k F_k + J_k W_k C_k = J_k W_k tau_k.
        let a = a_matrix(arm);
        let wc =
            DVector::from_fn(arm.joints(), |j, _| arm.weight.as_ref().map_or(1.0, |w| w[j]) * arm.bias[j]);
        let af = &a * &f + &arm.jacobian * wc;
        stat.push(af * (2.0 * (1.0 + lam)));
    }
    let smax = stat.iter().map(|v| v.norm()).fold(0.0, f64::max).max(1e-12);
    for (k, v) in stat.iter().enumerate() {
        assert!((v - &stat[0]).norm() <= tol * smax, "stationarity arm {k}: {v} vs {}", stat[0]);
    }
    total
}

fn arm(name: &str, j: DMatrix<f64>, c: DVector<f64>, cap: Option<f64>) -> Arm {
    let mut a = Arm::new(name, j, c);
    a.power_cap = cap;
    a
}

/// Random problem: N arms, m task dimension, n_k = m + extra joints.
fn random_arms(rng: &mut ChaCha8Rng, n: usize, m: usize, extra: usize) -> (DVector<f64>, Vec<Arm>) {
    let w = random_vector(rng, m, 10.0);
    let arms = (0..n)
        .map(|k| {
            let nk = m + extra;
            arm(&format!("a{k}"), random_jacobian(rng, m, nk), random_vector(rng, nk, 3.0), None)
        })
        .collect();
    (w, arms)
}

/// Closed form of THEORY.md for given multipliers (test-side, independent of the crate):
/// `f_i = A_i^-1 M(lambda)^-1 alpha / (1 + lambda_i)`; returns the loads `f_i^T A_i f_i`.
struct Oracle {
    a: Vec<DMatrix<f64>>,
    a_inv: Vec<DMatrix<f64>>,
    alpha: DVector<f64>,
    cap: Vec<Option<f64>>,
}

impl Oracle {
    /// Unit weights and n_k = m only (then the residual r_k is zero).
    fn new(p: &Problem) -> Self {
        let mut alpha = p.object_wrench().clone();
        let mut a = Vec::new();
        let mut a_inv = Vec::new();
        for arm in p.arms() {
            assert_eq!(arm.joints(), p.m());
            let ak = a_matrix(arm);
            let inv = ak.clone().try_inverse().unwrap();
            alpha += &inv * (&arm.jacobian * &arm.bias); // o_k
            a.push(ak);
            a_inv.push(inv);
        }
        Oracle { a, a_inv, alpha, cap: p.arms().iter().map(|a| a.power_cap).collect() }
    }

    fn forces(&self, lam: &[f64]) -> Vec<DVector<f64>> {
        let m = self.alpha.len();
        let mut mm = DMatrix::zeros(m, m);
        for (k, ai) in self.a_inv.iter().enumerate() {
            mm += ai / (1.0 + lam[k]);
        }
        let z = mm.lu().solve(&self.alpha).unwrap();
        self.a_inv.iter().enumerate().map(|(k, ai)| ai * &z / (1.0 + lam[k])).collect()
    }

    fn loads(&self, lam: &[f64]) -> Vec<f64> {
        self.forces(lam).iter().zip(&self.a).map(|(f, a)| f.dot(&(a * f))).collect()
    }

    /// Dual function `d(lambda) = sum (1+lambda_k) P_k - sum lambda_k cap_k`: a lower bound
    /// on the optimal total power for every `lambda >= 0` (weak duality).
    fn dual_value(&self, lam: &[f64]) -> f64 {
        let l = self.loads(lam);
        (0..l.len()).map(|k| (1.0 + lam[k]) * l[k] - lam[k] * self.cap[k].unwrap_or(0.0)).sum()
    }

    /// Weak-duality infeasibility certificate for problems with every arm capped: a
    /// `lambda >= 0` with `d(lambda) > sum_k cap_k >= P(f)` for every feasible `f`. Runs the
    /// coordinate ascent (which diverges upwards on an infeasible problem) until it finds one.
    fn certifies_infeasible(&self) -> bool {
        if self.cap.iter().any(|c| c.is_none_or(|c| c <= 0.0)) {
            return false;
        }
        let bound: f64 = self.cap.iter().map(|c| c.unwrap_or(0.0)).sum::<f64>() * (1.0 + 1e-9);
        let mut lam = vec![0.0; self.a.len()];
        for _ in 0..2000 {
            self.ascent_sweep(&mut lam);
            if self.dual_value(&lam) > bound {
                return true;
            }
        }
        false
    }

    /// Cyclic coordinate ascent on the concave dual, each coordinate by bisection on
    /// `P_i(lambda_i) = cap_i` (P_i decreases in lambda_i), clamped at 0.
    fn coordinate_ascent(&self) -> Vec<f64> {
        let mut lam = vec![0.0; self.a.len()];
        for _ in 0..20000 {
            if self.ascent_sweep(&mut lam) < 1e-13 {
                break;
            }
        }
        lam
    }

    /// One sweep of coordinate ascent; returns the largest change.
    fn ascent_sweep(&self, lam: &mut Vec<f64>) -> f64 {
        let n = self.a.len();
        let mut change: f64 = 0.0;
        for i in 0..n {
            let Some(cap) = self.cap[i] else { continue };
            let load_at = |x: f64, lam: &mut Vec<f64>| {
                lam[i] = x;
                self.loads(lam)[i]
            };
            let old = lam[i];
            let new = if load_at(0.0, lam) <= cap {
                0.0
            } else {
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..100 {
                    if load_at(hi, lam) <= cap {
                        break;
                    }
                    hi *= 2.0;
                }
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if load_at(mid, lam) > cap { lo = mid } else { hi = mid }
                }
                0.5 * (lo + hi)
            };
            lam[i] = new;
            change = change.max((new - old).abs());
        }
        change
    }
}

/// Unconstrained per-arm powers.
fn unconstrained_powers(p: &Problem) -> Vec<f64> {
    solve(p, Method::Unconstrained).powers
}

fn with_caps(w: &DVector<f64>, arms: &[Arm], caps: &[Option<f64>]) -> Problem {
    let arms = arms.iter().zip(caps).map(|(a, c)| {
        let mut a = a.clone();
        a.power_cap = *c;
        a
    });
    Problem::new(w.clone(), arms.collect()).unwrap()
}

/// Caps that bind on a random subset of arms but keep the problem strictly feasible: the
/// caps are `max(frac_k P_unc,k, 1.001 P'_k)` where `P'` is the minimiser of a randomly
/// weighted power `sum omega_k P_k` (a feasible point, computed here by its closed form).
fn feasible_binding_caps(rng: &mut ChaCha8Rng, p: &Problem) -> Vec<Option<f64>> {
    let unc = unconstrained_powers(p);
    let n = p.n_arms();
    let m = p.m();
    // weighted closed form: f_k = A_k^-1 M_w^-1 beta / omega_k, F_k = f_k - o_k (general form)
    let omega: Vec<f64> = (0..n).map(|_| rng.random_range(0.5..4.0)).collect();
    let mut mw = DMatrix::zeros(m, m);
    let mut beta = p.object_wrench().clone();
    let mut offs = Vec::new();
    for (k, arm) in p.arms().iter().enumerate() {
        let a = a_matrix(arm);
        let inv = a.try_inverse().unwrap();
        let o = &inv * (&arm.jacobian * &arm.bias);
        beta += &o;
        mw += &inv / omega[k];
        offs.push((inv, o));
    }
    let z = mw.lu().solve(&beta).unwrap();
    (0..n)
        .map(|k| {
            if rng.random_range(0.0..1.0) < 0.2 {
                return None;
            }
            let (inv, o) = &offs[k];
            let f = inv * &z / omega[k] - o;
            let pk = power(&p.arms()[k], &torque(&p.arms()[k], &f));
            let frac = rng.random_range(0.3..1.5);
            Some((frac * unc[k]).max(1.001 * pk))
        })
        .collect()
}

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

// ---------------------------------------------------------------------------------------------
// Infeasible and edge cases
// ---------------------------------------------------------------------------------------------

/// Three identical arms `J = I`, caps 1 each, `|w| = 9.81 > 3 sqrt(1)`: no distribution
/// meets the caps (`|sum f| <= sum |f| <= 3`).
#[test]
fn infeasible_identical_arms() {
    let arms: Vec<Arm> = (0..3)
        .map(|k| arm(&format!("a{k}"), DMatrix::identity(3, 3), DVector::zeros(3), Some(1.0)))
        .collect();
    let p = Problem::new(DVector::from_vec(vec![0.0, 9.81, 0.0]), arms).unwrap();
    let notes = assert_infeasible(&p);
    assert!(notes.iter().any(|s| s.contains("no subset passed") && s.contains("8 subsets")), "{notes:?}");
}

/// A redundant arm whose bias has a part no grasp wrench can cancel (`r_k = 25 > cap = 10`):
/// the effective cap is negative, so no subset can pass.
#[test]
fn negative_effective_cap_is_infeasible() {
    let j0 = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let a0 = arm("a0", j0, DVector::from_vec(vec![0.0, 5.0]), Some(10.0));
    let a1 = arm("a1", DMatrix::from_element(1, 1, 1.0), DVector::zeros(1), None);
    let p = Problem::new(DVector::from_element(1, 1.0), vec![a0, a1]).unwrap();
    let notes = assert_infeasible(&p);
    assert!(notes.iter().any(|s| s.contains("negative effective cap")), "{notes:?}");
}

#[test]
fn single_arm() {
    let j = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.0, 1.0, 0.3, 0.2, 0.0, 1.5]);
    let c = DVector::from_vec(vec![0.5, -0.2, 1.0]);
    let w = DVector::from_vec(vec![1.0, 2.0, -1.0]);
    let free = Problem::new(w.clone(), vec![arm("a0", j.clone(), c.clone(), None)]).unwrap();
    let p_need = paper(&free).powers[0];
    // slack cap: F = w
    let p = Problem::new(w.clone(), vec![arm("a0", j.clone(), c.clone(), Some(2.0 * p_need))]).unwrap();
    let d = paper(&p);
    assert_eq!(d.status, Status::Optimal);
    assert!((d.wrench(0) - &w).norm() <= 1e-12 * w.norm());
    check_kkt(&p, &d, 1e-9);
    // binding cap: impossible with one arm
    let p = Problem::new(w.clone(), vec![arm("a0", j, c, Some(0.5 * p_need))]).unwrap();
    assert_infeasible(&p);
}

/// A zero cap (arm must carry no load, `tau_0 = 0`): no KKT point exists (Slater fails), the
/// algorithm drives `lambda_0` up until `P_0 <= tol * P_ref`. The result must match the
/// unconstrained optimum of the other arms with arm 0 removed, to about `sqrt(tol)` (the
/// leftover force share of arm 0 is `O(sqrt(tol))` and saves power to first order).
#[test]
fn zero_cap_arm_carries_nothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (w, mut arms) = random_arms(&mut rng, 4, 3, 0);
    arms[0].bias.fill(0.0);
    arms[0].power_cap = Some(0.0);
    let p = Problem::new(w.clone(), arms.clone()).unwrap();
    let d = paper(&p);
    assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
    let rest = Problem::new(w, arms[1..].to_vec()).unwrap();
    let r = solve(&rest, Method::Unconstrained);
    assert!(d.powers[0] <= 1e-8 * r.total_power, "P_0 = {}", d.powers[0]);
    assert_relative_eq!(d.total_power, r.total_power, max_relative = 1e-4);
    assert!(d.total_power <= r.total_power);
    assert!(d.multipliers.power_caps[0] > 1e3);
}

#[test]
fn zero_object_wrench_and_zero_bias() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (_, mut arms) = random_arms(&mut rng, 3, 6, 0);
    for a in &mut arms {
        a.bias.fill(0.0);
        a.power_cap = Some(0.0);
    }
    let p = Problem::new(DVector::zeros(6), arms).unwrap();
    let d = paper(&p);
    assert_eq!(d.status, Status::Optimal);
    assert!(d.wrenches.norm() == 0.0 && d.total_power == 0.0);
}

// ---------------------------------------------------------------------------------------------
// KKT on random problems, N up to 6, m = 6 and m = 3, with binding caps
// ---------------------------------------------------------------------------------------------

#[test]
fn kkt_random_binding_caps() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut binding = 0;
    for &m in &[3usize, 6] {
        for n in 2..=6 {
            for rep in 0..4 {
                let extra = if rep == 3 { 1 } else { 0 }; // redundant arms too
                let (w, mut arms) = random_arms(&mut rng, n, m, extra);
                if rep == 2 {
                    for a in &mut arms {
                        a.weight = Some(DVector::from_fn(a.joints(), |_, _| rng.random_range(0.5..2.0)));
                    }
                }
                let base = Problem::new(w.clone(), arms.clone()).unwrap();
                let caps = feasible_binding_caps(&mut rng, &base);
                let p = with_caps(&w, &arms, &caps);
                let d = paper(&p);
                check_kkt(&p, &d, 1e-7);
                binding += d.active_set.len();
                assert!(d.total_power >= solve(&base, Method::Unconstrained).total_power * (1.0 - 1e-12));
            }
        }
    }
    assert!(binding >= 20, "too few binding caps ({binding}) to exercise the search");
}

/// Badly conditioned arms (cond(J_k) about 1e3, so cond(A_k) about 1e6) and extreme units
/// (object wrench 1e5, Jacobians 1e-2): KKT still holds to a relative 1e-6, and scaling
/// the whole problem does not change the multipliers.
#[test]
fn ill_conditioned_and_scaled() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for n in [3usize, 5] {
        let m = 6;
        let (w, mut arms) = random_arms(&mut rng, n, m, 0);
        for (k, a) in arms.iter_mut().enumerate() {
            let d = DMatrix::from_diagonal(&DVector::from_fn(m, |i, _| if i == k % m { 1e-3 } else { 1.0 }));
            a.jacobian = &a.jacobian * d;
        }
        let base = Problem::new(w.clone(), arms.clone()).unwrap();
        let caps = feasible_binding_caps(&mut rng, &base);
        let p = with_caps(&w, &arms, &caps);
        let d = paper(&p);
        check_kkt(&p, &d, 1e-6);
        // scaled copy: F -> 1e5 F, J -> 1e-2 J, C -> 1e3 C: tau -> 1e3 tau, P -> 1e6 P
        let (sw, sj, sc) = (1e5, 1e-2, 1e3);
        let arms_s: Vec<Arm> = arms
            .iter()
            .zip(&caps)
            .map(|(a, c)| arm(&a.name, &a.jacobian * sj, &a.bias * sc, c.map(|c| c * sc * sc)))
            .collect();
        let ps = Problem::new(&w * sw, arms_s).unwrap();
        let ds = paper(&ps);
        check_kkt(&ps, &ds, 1e-6);
        for k in 0..n {
            let (a, b) = (d.multipliers.power_caps[k], ds.multipliers.power_caps[k]);
            assert!((a - b).abs() <= 1e-6 * (1.0 + a), "lambda_{k}: {a} vs {b}");
        }
        assert!((&ds.wrenches / sw - &d.wrenches).norm() <= 1e-8 * d.wrenches.norm());
    }
}

// ---------------------------------------------------------------------------------------------
// Brute-force oracle: dual coordinate ascent + weak-duality sandwich, N = 2..3, m = 1..3
// ---------------------------------------------------------------------------------------------

#[test]
fn agrees_with_dual_coordinate_ascent_oracle() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut binding = 0;
    for n in 2..=3 {
        for m in 1..=3 {
            for _ in 0..6 {
                let (w, arms) = random_arms(&mut rng, n, m, 0);
                let base = Problem::new(w.clone(), arms.clone()).unwrap();
                let caps = feasible_binding_caps(&mut rng, &base);
                let p = with_caps(&w, &arms, &caps);
                let d = paper(&p);
                assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
                let o = Oracle::new(&p);
                let lam = o.coordinate_ascent();
                // weak duality: d(lambda) <= P* for every lambda >= 0
                let lower = o.dual_value(&lam);
                assert!(
                    d.total_power >= lower * (1.0 - 1e-9),
                    "paper {} < dual bound {lower}",
                    d.total_power
                );
                // the oracle's primal point (possibly infeasible by its bisection error)
                let upper: f64 = o.loads(&lam).iter().sum();
                assert_relative_eq!(d.total_power, upper, max_relative = 1e-7);
                for (k, f) in o.forces(&lam).iter().enumerate() {
                    let fk = d.wrench(k)
                        + p.arms()[k].jacobian.clone().try_inverse().unwrap().transpose() * &p.arms()[k].bias;
                    assert!((fk - f).norm() <= 1e-5 * o.alpha.norm().max(1.0), "N={n} m={m} arm {k}");
                }
                for k in 0..n {
                    assert!(
                        (d.multipliers.power_caps[k] - lam[k]).abs() <= 1e-5 * (1.0 + lam[k]),
                        "lambda_{k}"
                    );
                }
                binding += d.active_set.len();
            }
        }
    }
    assert!(binding >= 10, "too few binding caps ({binding})");
}

/// Agreement with the `dual` method (Newton on the concave dual, written independently) and
/// the `socp` method (Clarabel interior point). Skipped for a method that does not return an
/// optimum on the first problem (a stub).
#[test]
fn agrees_with_dual_and_socp_methods() {
    for (method, rel_power, rel_wrench) in [(Method::Dual, 1e-9, 1e-6), (Method::Socp, 1e-6, 1e-3)] {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (case, n) in (2..=6).chain(2..=6).enumerate() {
            let m = if case < 5 { 6 } else { 3 };
            let (w, arms) = random_arms(&mut rng, n, m, 0);
            let base = Problem::new(w.clone(), arms.clone()).unwrap();
            let caps = feasible_binding_caps(&mut rng, &base);
            let p = with_caps(&w, &arms, &caps);
            let d = paper(&p);
            let q = solve(&p, method);
            if case == 0 && q.status != Status::Optimal {
                eprintln!("note: `{method}` did not return an optimum ({:?}); comparison skipped", q.notes);
                break;
            }
            assert_eq!(q.status, Status::Optimal, "{method}: {:?}", q.notes);
            assert_relative_eq!(d.total_power, q.total_power, max_relative = rel_power);
            assert!(
                (&d.wrenches - &q.wrenches).norm() <= rel_wrench * d.wrenches.norm(),
                "{method} N={n} m={m}"
            );
            assert_eq!(d.active_set, q.active_set, "{method} N={n} m={m}");
            if method == Method::Dual {
                for k in 0..n {
                    let (a, b) = (d.multipliers.power_caps[k], q.multipliers.power_caps[k]);
                    assert!((a - b).abs() <= 1e-6 * (1.0 + a), "lambda_{k}: paper {a}, dual {b}");
                }
            }
        }
    }
}

/// N = 12 (the default `paper_max_arms`) with two binding caps on the last arms, so that
/// every 1-subset and most 2-subsets are visited; N = 13 is refused by the dispatcher.
#[test]
fn twelve_arms_and_the_limit() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (w, mut arms) = random_arms(&mut rng, 12, 6, 0);
    let base = Problem::new(w.clone(), arms.clone()).unwrap();
    let unc = unconstrained_powers(&base);
    for (k, a) in arms.iter_mut().enumerate() {
        a.power_cap = Some(
            unc[k]
                * if k == 10 {
                    0.8
                } else if k == 11 {
                    0.9
                } else {
                    5.0
                },
        );
    }
    let p = Problem::new(w.clone(), arms.clone()).unwrap();
    let d = paper(&p);
    check_kkt(&p, &d, 1e-7);
    assert_eq!(d.active_set_names, vec!["a10:power".to_string(), "a11:power".to_string()]);
    // {}, 12 singletons, then the pairs in lexicographic order up to {10, 11}, the last one
    let subsets = 1 + 12 + 66;
    assert!(d.notes.iter().any(|s| s.contains(&format!("after {subsets} subsets"))), "{:?}", d.notes);
    let mut more = arms.clone();
    more.push(arm("a12", DMatrix::identity(6, 6), DVector::zeros(6), None));
    let p13 = Problem::new(w, more).unwrap();
    assert!(distribute(&p13, Method::Paper, &Settings::default()).is_err());
}

// ---------------------------------------------------------------------------------------------
// Property test
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Random problems with caps set to random fractions of the unconstrained per-arm powers
    /// (kept strictly feasible, see `feasible_binding_caps`): the output satisfies KKT.
    #[test]
    fn prop_kkt(seed in any::<u64>(), n in 2usize..=6, m in prop::sample::select(vec![1usize, 2, 3, 6])) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (w, arms) = random_arms(&mut rng, n, m, 0);
        let base = Problem::new(w.clone(), arms.clone()).unwrap();
        let caps = feasible_binding_caps(&mut rng, &base);
        let p = with_caps(&w, &arms, &caps);
        let d = paper(&p);
        check_kkt(&p, &d, 1e-7);
        prop_assert!(d.iterations >= 1);
    }

    /// Arbitrary caps (often infeasible): never a panic, never a NaN, and an `optimal`
    /// answer always satisfies KKT.
    #[test]
    fn prop_no_nan(seed in any::<u64>(), n in 1usize..=5, m in 1usize..=6) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (w, arms) = random_arms(&mut rng, n, m, 0);
        let base = Problem::new(w.clone(), arms.clone()).unwrap();
        let unc = unconstrained_powers(&base);
        let caps: Vec<Option<f64>> = unc.iter().map(|u| {
            let r: f64 = rng.random_range(0.0..1.0);
            if r < 0.2 { None } else if r < 0.3 { Some(0.0) } else { Some(u * rng.random_range(0.0..2.0)) }
        }).collect();
        let p = with_caps(&w, &arms, &caps);
        let (status, _, notes) = paper_raw(&p);
        prop_assert!(matches!(status, Status::Optimal | Status::Infeasible), "{status}: {notes:?}");
        if status == Status::Infeasible {
            // independent check: with an uncapped arm (and caps >= 0, r_k = 0) the problem is
            // feasible; otherwise weak duality must certify infeasibility
            let any_zero = caps.contains(&Some(0.0));
            prop_assert!(caps.iter().all(|c| c.is_some()), "infeasible with an uncapped arm: {notes:?}");
            prop_assert!(any_zero || Oracle::new(&p).certifies_infeasible(), "no certificate: {notes:?}");
        }
        if status == Status::Infeasible && !balanced_available() {
            return Ok(());
        }
        let d = paper(&p);
        prop_assert!(d.powers.iter().chain(&d.multipliers.power_caps).all(|x| x.is_finite()));
        prop_assert!(d.wrenches.iter().all(|x| x.is_finite()));
        match d.status {
            Status::Optimal => {
                if caps.iter().all(|c| c.is_none_or(|c| c > 0.0)) {
                    check_kkt(&p, &d, 1e-6);
                }
            }
            Status::Infeasible => {}
            s => prop_assert!(false, "unexpected status {s}: {:?}", d.notes),
        }
    }
}
