//! The brute-force oracle: dual coordinate ascent on the closed form `f_i(lambda)` of THEORY.md
//! (bisection per multiplier) with a weak-duality sandwich, and agreement of `paper` with it
//! and with the `dual` and `socp` methods.

use approx::assert_relative_eq;
use coload::distributor::{Method, Problem, Status};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::problems::{a_matrix, feasible_binding_caps, random_arms, with_caps};
use super::{paper, solve};

/// Closed form of THEORY.md for given multipliers (test-side, independent of the crate):
/// `f_i = A_i^-1 M(lambda)^-1 alpha / (1 + lambda_i)`; returns the loads `f_i^T A_i f_i`.
pub(super) struct Oracle {
    a: Vec<DMatrix<f64>>,
    a_inv: Vec<DMatrix<f64>>,
    alpha: DVector<f64>,
    cap: Vec<Option<f64>>,
}

impl Oracle {
    /// Unit weights and n_k = m only (then the residual r_k is zero).
    pub(super) fn new(p: &Problem) -> Self {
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
    pub(super) fn certifies_infeasible(&self) -> bool {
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
