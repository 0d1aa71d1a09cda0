//! Shared helpers of the `socp` tests: random arms and wrenches, the KKT check from the raw
//! problem data, the finiteness check, and the feasibility read-outs (`s_tau` from the notes,
//! `s*` from [`cap_scale_socp`]; both dimensionless).

use coload::distributor::{Arm, Distribution, Method, Problem, Reduced, Settings, Status, cap_scale_socp, distribute};
use nalgebra::{DMatrix, DVector, U1, U2, U3, U4, U5, U6};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

pub(super) fn settings() -> Settings {
    Settings::default()
}

pub(super) fn solve(p: &Problem, method: Method) -> Distribution {
    distribute(p, method, &settings()).expect("valid settings")
}

/// Random arm with `n >= m` joints: a well-conditioned Jacobian, a bias, optional weights.
pub(super) fn random_arm(rng: &mut ChaCha8Rng, name: String, m: usize, n: usize, weighted: bool) -> Arm {
    let mut j = DMatrix::<f64>::from_fn(m, n, |_, _| rng.random_range(-0.5..0.5));
    let scale = rng.random_range(0.5..2.0);
    for i in 0..m {
        j[(i, i)] += 1.5;
    }
    j *= scale;
    let c = DVector::<f64>::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
    let mut arm = Arm::new(name, j, c);
    if weighted {
        arm = arm.with_weight(DVector::from_fn(n, |_, _| rng.random_range(0.5..2.0)));
    }
    arm
}

pub(super) fn random_wrench(rng: &mut ChaCha8Rng, m: usize) -> DVector<f64> {
    DVector::from_fn(m, |_, _| rng.random_range(-3.0..3.0))
}

/// What `kkt` measured.
pub(super) struct Kkt {
    pub(super) total_power: f64,
}

/// Check the KKT conditions of
/// `min sum tau_k^T W_k tau_k` s.t. `sum F_k = w`, `tau_k^T W_k tau_k <= P_k,max`,
/// `|tau_k,j| <= limit_k,j`, with `tau_k = C_k + J_k^T F_k`, from the raw problem data only.
///
/// Stationarity in the crate's convention, `2 (1 + lambda_k) A_k f_k + nu + J_k mu_k = 0`,
/// is written in joint space: `A_k f_k = J_k W_k tau_k` (as `f_k = F_k + A_k^-1 J_k W_k C_k`),
/// so the check needs neither `o_k` nor `f_k`.
pub(super) fn kkt(p: &Problem, d: &Distribution, tol: f64) -> Kkt {
    assert_eq!(d.status, Status::Optimal, "notes: {:?}", d.notes);
    let m = p.m();
    let n_arms = p.n_arms();
    assert_eq!(d.wrenches.ncols(), n_arms);
    let nu = DVector::from_column_slice(&d.multipliers.equality);
    assert_eq!(nu.len(), m);
    let lambda = &d.multipliers.power_caps;
    let mu = d
        .multipliers
        .torque_limits
        .as_ref()
        .expect("socp reports torque multipliers");
    // Primal feasibility: (22).
    let sum: DVector<f64> = d.wrenches.column_sum();
    let w = p.object_wrench();
    assert!(
        (&sum - w).norm() <= 1e-7 * (1.0 + w.norm() + d.wrenches.norm()),
        "sum F = {sum}, w_obj = {w}"
    );
    let mut total_power = 0.0;
    let mut taus = Vec::new();
    for (k, arm) in p.arms().iter().enumerate() {
        let f = d.wrench(k);
        let tau = &arm.bias + arm.jacobian.transpose() * &f;
        assert!((&tau - &d.torques[k]).norm() <= 1e-9 * (1.0 + tau.norm()));
        let power = arm.power(tau.as_slice());
        total_power += power;
        taus.push(tau);
    }
    let scale = total_power.max(1e-12);
    let mut stat_scale = nu.norm();
    let mut residuals = Vec::new();
    for (k, arm) in p.arms().iter().enumerate() {
        let tau = &taus[k];
        let power = arm.power(tau.as_slice());
        let lam = lambda[k];
        assert!(lam >= 0.0 && lam.is_finite(), "lambda_{k} = {lam}");
        match arm.power_cap {
            Some(cap) => {
                assert!(
                    power <= cap * (1.0 + tol) + tol * scale,
                    "arm {k}: P = {power} > cap {cap}"
                );
                // Complementary slackness, in units of the total power.
                assert!(
                    lam * (cap - power).abs() <= tol * scale,
                    "arm {k}: lambda {lam}, slack {}",
                    cap - power
                );
            }
            None => assert!(lam == 0.0, "uncapped arm {k} has lambda {lam}"),
        }
        let mu_k = DVector::from_column_slice(&mu[k]);
        assert_eq!(mu_k.len(), arm.joints());
        match &arm.torque_limit {
            Some(lim) => {
                for j in 0..arm.joints() {
                    let (t, l, u) = (tau[j], lim[j], mu_k[j]);
                    assert!(
                        t.abs() <= l * (1.0 + tol) + 1e-12,
                        "arm {k} joint {j}: |tau| = {} > {l}",
                        t.abs()
                    );
                    // Sign: + upper bound, - lower bound (mu tau >= 0 up to tolerance).
                    assert!(u * t >= -tol * scale, "arm {k} joint {j}: mu {u} tau {t}");
                    assert!(
                        u.abs() * (l - t.abs()) <= tol * scale,
                        "arm {k} joint {j}: mu {u}, slack {}",
                        l - t.abs()
                    );
                }
            }
            None => assert!(mu_k.iter().all(|x| *x == 0.0)),
        }
        // Stationarity: 2 (1 + lambda) J W tau + nu + J mu = 0.
        let wt = DVector::from_fn(arm.joints(), |j, _| arm.weight_of(j) * tau[j]);
        let a = &arm.jacobian * wt * (2.0 * (1.0 + lam));
        let b = &arm.jacobian * &mu_k;
        stat_scale = stat_scale.max(a.norm()).max(b.norm());
        residuals.push(a + &nu + b);
    }
    for (k, res) in residuals.iter().enumerate() {
        assert!(
            res.norm() <= tol * stat_scale.max(1e-12),
            "arm {k}: stationarity residual {} (scale {stat_scale})",
            res.norm()
        );
    }
    Kkt { total_power }
}

pub(super) fn finite(d: &Distribution) {
    assert!(d.wrenches.iter().all(|x| x.is_finite()));
    assert!(d.torques.iter().all(|t| t.iter().all(|x| x.is_finite())));
    assert!(d.powers.iter().all(|x| x.is_finite()));
    assert!(d.multipliers.equality.iter().all(|x| x.is_finite()));
    assert!(d.multipliers.power_caps.iter().all(|x| x.is_finite()));
    if let Some(t) = &d.multipliers.torque_limits {
        assert!(t.iter().flatten().all(|x| x.is_finite()));
    }
}

/// Identical-arm team: `N` arms with `J = c I_m`, zero bias.
pub(super) fn identical(n_arms: usize, m: usize, c: f64) -> Vec<Arm> {
    (0..n_arms)
        .map(|k| Arm::new(format!("a{k}"), DMatrix::identity(m, m) * c, DVector::zeros(m)))
        .collect()
}

pub(super) fn e(m: usize, i: usize, v: f64) -> DVector<f64> {
    let mut x = DVector::zeros(m);
    x[i] = v;
    x
}

/// The torque-limit scale `s_tau` reported by a torque-caused infeasibility note.
pub(super) fn torque_scale_in_notes<S: AsRef<str>>(notes: &[S]) -> Option<f64> {
    let n = notes
        .iter()
        .map(AsRef::as_ref)
        .find(|n: &&str| n.contains("would have to be scaled by"))?;
    let rest = n.split("scaled by ").nth(1)?;
    rest.split([' ', ',']).next()?.parse().ok()
}

pub(super) fn with_limits_scaled(p: &Problem, s: f64) -> Problem {
    let arms = p
        .arms()
        .iter()
        .map(|a| Arm {
            torque_limit: a.torque_limit.as_ref().map(|l| l * s),
            ..a.clone()
        })
        .collect();
    Problem::new(p.object_wrench().clone(), arms).unwrap()
}

pub(super) fn cap_scale_of(p: &Problem) -> Option<f64> {
    let st = settings();
    match p.m() {
        1 => cap_scale_socp(&Reduced::<U1>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        2 => cap_scale_socp(&Reduced::<U2>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        3 => cap_scale_socp(&Reduced::<U3>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        4 => cap_scale_socp(&Reduced::<U4>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        5 => cap_scale_socp(&Reduced::<U5>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        6 => cap_scale_socp(&Reduced::<U6>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        _ => unreachable!(),
    }
}
