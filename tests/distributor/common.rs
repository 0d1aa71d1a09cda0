//! Shared fixtures for the integration tests: seeded random problems and independent oracles.
#![allow(dead_code)]

use coload::distributor::{Arm, Distribution, Method, Problem, Settings, distribute};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded RNG.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random m x n matrix with entries in [-1, 1] plus `diag` on the leading diagonal, which
/// keeps it well conditioned (the library's generator).
pub fn random_jacobian(rng: &mut ChaCha8Rng, m: usize, n: usize, diag: f64) -> DMatrix<f64> {
    coload::distributor::random::random_jacobian(rng, m, n, diag)
}

/// A random problem with N arms, task dimension m, n joints per arm, non-zero biases (the
/// library's generator, `coload::distributor::random`).
pub fn random_problem(seed: u64, n_arms: usize, m: usize, n: usize) -> Problem {
    coload::distributor::random::random_problem(seed, n_arms, m, n).unwrap()
}

/// Solve with the default settings (which are valid, so this cannot fail on input).
pub fn solve(p: &Problem, m: Method) -> Distribution {
    distribute(p, m, &Settings::default()).unwrap()
}

/// A random well-conditioned m x n Jacobian: entries in [-1, 1] plus 2 on the diagonal,
/// redrawn until its condition number is below 30 (the reduction (23)-(27) works with
/// `A = J W J^T`, whose condition is the square of J's).
pub fn well_conditioned_jacobian(rng: &mut ChaCha8Rng, m: usize, n: usize) -> DMatrix<f64> {
    loop {
        let mut j = DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0));
        for i in 0..m {
            j[(i, i)] += 2.0;
        }
        let sv = j.clone().svd(false, false).singular_values;
        if sv.max() < 30.0 * sv.min() {
            return j;
        }
    }
}

/// `W_k = diag(weights)` (n_k x n_k; identity without weights).
pub fn weight_matrix(arm: &Arm) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_fn(arm.joints(), |j, _| arm.weight_of(j)))
}

/// `tau_k = C_k + J_k^T F_k` (21).
pub fn torque(arm: &Arm, f: &DVector<f64>) -> DVector<f64> {
    &arm.bias + arm.jacobian.transpose() * f
}

/// Arm power `tau^T W tau` for the grasp wrench `f`, in the original variables.
pub fn power(arm: &Arm, f: &DVector<f64>) -> f64 {
    let t = torque(arm, f);
    (t.transpose() * weight_matrix(arm) * &t)[0]
}

/// `A_k = J_k W_k J_k^T`, computed directly.
pub fn a_matrix(arm: &Arm) -> DMatrix<f64> {
    &arm.jacobian * weight_matrix(arm) * arm.jacobian.transpose()
}

/// Independent oracle for the uncapped problem: solve the KKT system of
/// `min sum_k (C_k + J_k^T F_k)^T W_k (C_k + J_k^T F_k)` s.t. `sum_k F_k = w` as one dense
/// linear system in (F_1..F_N, nu) by LU, with no change of variables.
pub fn kkt_oracle(p: &Problem) -> Vec<DVector<f64>> {
    let m = p.m();
    let n = p.n_arms();
    let dim = n * m + m;
    let mut k = DMatrix::zeros(dim, dim);
    let mut rhs = DVector::zeros(dim);
    for (i, arm) in p.arms().iter().enumerate() {
        let nj = arm.joints();
        let w = DMatrix::from_diagonal(&DVector::from_fn(nj, |j, _| arm.weight_of(j)));
        let jw = &arm.jacobian * &w;
        // d/dF_i: 2 J W J^T F_i + 2 J W C_i + nu = 0
        k.view_mut((i * m, i * m), (m, m)).copy_from(&(&jw * arm.jacobian.transpose() * 2.0));
        k.view_mut((i * m, n * m), (m, m)).copy_from(&DMatrix::identity(m, m));
        k.view_mut((n * m, i * m), (m, m)).copy_from(&DMatrix::identity(m, m));
        rhs.rows_mut(i * m, m).copy_from(&(&jw * &arm.bias * -2.0));
    }
    rhs.rows_mut(n * m, m).copy_from(p.object_wrench());
    let x = k.lu().solve(&rhs).expect("KKT system singular");
    (0..n).map(|i| x.rows(i * m, m).into_owned()).collect()
}

/// Relative difference `|a - b| / max(1, |b|)`.
pub fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}
