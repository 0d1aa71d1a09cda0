//! Test problems (random well-conditioned arms, strictly feasible binding caps) and their
//! independent evaluation: `A_k`, torques (21), powers, and the KKT check of the capped
//! problem, all computed here from `J_k`, `C_k`, `W_k`.

use approx::assert_relative_eq;
use coload::distributor::{Arm, Distribution, Method, Problem, Status};
use nalgebra::{DMatrix, DVector};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::solve;

/// A well-conditioned random Jacobian, m x n (n >= m).
pub(super) fn random_jacobian(rng: &mut ChaCha8Rng, m: usize, n: usize) -> DMatrix<f64> {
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

pub(super) fn random_vector(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.random_range(-scale..scale))
}

/// `A_k = J_k W_k J_k^T` computed here, independently of the crate.
pub(super) fn a_matrix(arm: &Arm) -> DMatrix<f64> {
    let w = DVector::from_fn(arm.jacobian.ncols(), |j, _| arm.weight.as_ref().map_or(1.0, |w| w[j]));
    &arm.jacobian * DMatrix::from_diagonal(&w) * arm.jacobian.transpose()
}

/// `tau_k = C_k + J_k^T F_k` (21) from the returned wrenches.
pub(super) fn torque(arm: &Arm, f: &DVector<f64>) -> DVector<f64> {
    &arm.bias + arm.jacobian.transpose() * f
}

pub(super) fn power(arm: &Arm, tau: &DVector<f64>) -> f64 {
    tau.iter().enumerate().map(|(j, t)| arm.weight.as_ref().map_or(1.0, |w| w[j]) * t * t).sum()
}

/// Check every KKT condition of the capped problem at the returned distribution:
/// primal feasibility (object balance and caps), dual feasibility (`lambda >= 0`, zero for
/// uncapped arms), complementary slackness and stationarity
/// `2 (1 + lambda_i) A_i f_i` (= `2 (1 + lambda_i) J_i W_i tau_i`) equal across arms.
/// For this convex problem they certify the global optimum. Returns the total power.
pub(super) fn check_kkt(p: &Problem, d: &Distribution, tol: f64) -> f64 {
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

pub(super) fn arm(name: &str, j: DMatrix<f64>, c: DVector<f64>, cap: Option<f64>) -> Arm {
    let mut a = Arm::new(name, j, c);
    a.power_cap = cap;
    a
}

/// Random problem: N arms, m task dimension, n_k = m + extra joints.
pub(super) fn random_arms(rng: &mut ChaCha8Rng, n: usize, m: usize, extra: usize) -> (DVector<f64>, Vec<Arm>) {
    let w = random_vector(rng, m, 10.0);
    let arms = (0..n)
        .map(|k| {
            let nk = m + extra;
            arm(&format!("a{k}"), random_jacobian(rng, m, nk), random_vector(rng, nk, 3.0), None)
        })
        .collect();
    (w, arms)
}

/// Unconstrained per-arm powers.
pub(super) fn unconstrained_powers(p: &Problem) -> Vec<f64> {
    solve(p, Method::Unconstrained).powers
}

pub(super) fn with_caps(w: &DVector<f64>, arms: &[Arm], caps: &[Option<f64>]) -> Problem {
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
pub(super) fn feasible_binding_caps(rng: &mut ChaCha8Rng, p: &Problem) -> Vec<Option<f64>> {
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
