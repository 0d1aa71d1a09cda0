//! The Newton polish of Clarabel's answer (module documentation of `conic.rs`, "Accuracy
//! and the Newton polish"): the primal-dual point [`KktPoint`] (`f_k` m each in
//! `[force; moment]` units, `nu` m, `lambda_k` dimensionless, `mu_k` n_k each, signed) and
//! Newton's method on the KKT equations of an active set, with active-set correction.

use nalgebra::{DMatrix, DVector, DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::assembly::torque_offset;
use crate::distributor::problem::{Arm, Problem};
use crate::distributor::reduced::Reduced;
use crate::distributor::status::Settings;

/// A primal-dual point in the convention of the module documentation.
#[derive(Clone)]
pub(super) struct KktPoint<D: DimName>
where
    DefaultAllocator: Allocator<D>,
{
    pub(super) f: Vec<OVector<f64, D>>,
    pub(super) nu: OVector<f64, D>,
    pub(super) lambda: Vec<f64>,
    pub(super) mu: Vec<DVector<f64>>,
}

/// Largest relative slack of a constraint of Clarabel's answer that may still be taken as
/// active (the indicator test in [`polish`] decides below it).
const POLISH_ACTIVE: f64 = 1e-3;

/// Polish Clarabel's answer: Newton's method on the KKT equations restricted to an active
/// set, starting from Clarabel's point:
///
/// `2 (1 + lambda_k) A_k f_k + nu + J_k,T mu_k,T = 0`, `sum f_k = alpha` (30),
/// `f_k^T A_k f_k = cap_k` for active caps (39), `tau_k,j = +-limit_k,j` for active limits.
///
/// Why: an interior-point answer is accurate to the tolerance in the objective but only to
/// about its square root in `f` along the curved boundary of an active SOC (measured: ~1e-6
/// relative at a 1e-10 gap). Newton from there converges quadratically to machine precision.
///
/// Active set: caps and limits of relative slack at most [`POLISH_ACTIVE`] whose relative
/// multiplier (sensitivity `lambda_k cap_k / P`, `|mu_kj| limit_kj / P`, `P` the total load)
/// exceeds that slack, with the right sign. Corrections: if Newton fails (near-dependent
/// gradients) the weakest active constraint is dropped; if the Newton point violates an
/// inactive constraint it is added; if an active one gets a multiplier of the wrong sign it
/// is dropped; each time Newton restarts from Clarabel's point (at most [`POLISH_ROUNDS`]
/// rounds). Each Newton step eliminates every arm's local block (size `m + |S_k| + |T_k|`)
/// and solves the m x m Schur complement for `nu`: O(N) work. The polished point is
/// returned only if the relative KKT residual is below `settings.tolerance`, every
/// multiplier has the right sign and every constraint holds (to 1e-12 relative); otherwise
/// the reason. Arms with an effective cap of 0 stay at `f_k = 0`.
pub(super) fn polish<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    start: &KktPoint<D>,
    settings: &Settings,
) -> Result<(KktPoint<D>, usize), String>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n_arms = r.n_arms();
    let arms = problem.arms();
    let ctx = PolishContext {
        arms,
        r,
        offsets: (0..n_arms).map(|k| torque_offset(problem, r, k)).collect(),
        fixed: (0..n_arms).map(|k| r.cap[k] == Some(0.0)).collect(),
    };
    // Sensitivity of the optimum to a relative change of each constraint, in units of the
    // total load: lambda_k cap_k / P and |mu_kj| limit_kj / P (Clarabel's values).
    let total: f64 = (0..n_arms)
        .map(|k| r.load(k, &start.f[k]))
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let weight_cap = |k: usize| start.lambda[k] * r.cap[k].unwrap_or(0.0) / total;
    let weight_lim = |k: usize, j: usize, target: f64| start.mu[k][j].abs() * target.abs() / total;
    // Initial active set from Clarabel's answer: relative slack below POLISH_ACTIVE and, as
    // the interior-point indicator (slack x multiplier ~ mu, so the larger one tells the
    // side), a relative multiplier larger than the relative slack (and of the right sign).
    // Degenerate constraints (both ~ 0) come back through the violation check below.
    let mut active = Active {
        cap: (0..n_arms)
            .map(|k| match r.cap[k] {
                Some(cap) if cap > 0.0 => {
                    let slack = (cap - r.load(k, &start.f[k])) / cap;
                    slack <= POLISH_ACTIVE && weight_cap(k) > slack
                }
                _ => false,
            })
            .collect(),
        limit: (0..n_arms)
            .map(|k| {
                let Some(lim) = &arms[k].torque_limit else {
                    return Vec::new();
                };
                if ctx.fixed[k] {
                    return Vec::new();
                }
                let tau = ctx.tau(k, &start.f[k]);
                (0..arms[k].joints())
                    .map(|j| (j, tau[j].signum() * lim[j]))
                    .filter(|&(j, target)| {
                        let slack = (lim[j] - tau[j].abs()) / lim[j];
                        slack <= POLISH_ACTIVE && start.mu[k][j] * target >= 0.0 && weight_lim(k, j, target) > slack
                    })
                    .collect()
            })
            .collect(),
    };
    let mut total_steps = 0;
    let mut last_err = String::new();
    for _ in 0..POLISH_ROUNDS {
        let newton = ctx
            .newton(&active, start, settings.max_iterations.min(20))
            .and_then(|(x, res, steps)| {
                total_steps += steps;
                if res.is_nan() || res > settings.tolerance {
                    Err(format!("Newton stalled at relative KKT residual {res:.2e}"))
                } else if !x.all_finite() {
                    Err("non-finite polished point".into())
                } else {
                    Ok(x)
                }
            });
        let mut x = match newton {
            Ok(x) => x,
            Err(e) => {
                // Near-degenerate active sets (dependent gradients, e.g. caps near s* = 1)
                // make Newton fail; retry without the weakest active constraint.
                let weakest_cap = (0..n_arms).filter(|&k| active.cap[k]).map(|k| (weight_cap(k), k, None));
                let weakest_lim = (0..n_arms)
                    .flat_map(|k| active.limit[k].iter().map(move |&(j, t)| (k, j, t)))
                    .map(|(k, j, t)| (weight_lim(k, j, t), k, Some(j)));
                let Some((_, k, j)) = weakest_cap.chain(weakest_lim).min_by(|a, b| a.0.total_cmp(&b.0)) else {
                    return Err(e);
                };
                match j {
                    None => active.cap[k] = false,
                    Some(j) => active.limit[k].retain(|(a, _)| *a != j),
                }
                last_err = e;
                continue;
            }
        };
        // Consistency: multiplier signs on the active set, feasibility off it.
        let mut changed = false;
        let lam_scale = 1.0 + x.lambda.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let mu_scale = 1.0 + x.mu.iter().fold(0.0f64, |a, v| a.max(v.amax()));
        for k in 0..n_arms {
            if active.cap[k] && x.lambda[k] < -SIGN_TOL * lam_scale {
                active.cap[k] = false;
                changed = true;
                last_err = format!("cap of arm `{}` kept a negative multiplier", arms[k].name);
            }
            if let Some(cap) = r.cap[k]
                && !active.cap[k]
                && !ctx.fixed[k]
                && r.load(k, &x.f[k]) > cap * (1.0 + FEAS_TOL)
            {
                active.cap[k] = true;
                changed = true;
                last_err = format!("cap of arm `{}` stayed violated", arms[k].name);
            }
            let before = active.limit[k].len();
            active.limit[k].retain(|&(j, target)| x.mu[k][j] * target.signum() >= -SIGN_TOL * mu_scale);
            if active.limit[k].len() != before {
                changed = true;
                last_err = format!("a torque limit of arm `{}` kept a wrong-sign multiplier", arms[k].name);
            }
            if let (Some(lim), false) = (&arms[k].torque_limit, ctx.fixed[k]) {
                let tau = ctx.tau(k, &x.f[k]);
                for j in 0..arms[k].joints() {
                    if !active.limit[k].iter().any(|(a, _)| *a == j) && tau[j].abs() > lim[j] * (1.0 + FEAS_TOL) {
                        active.limit[k].push((j, tau[j].signum() * lim[j]));
                        changed = true;
                        last_err = format!("torque limit {j} of arm `{}` stayed violated", arms[k].name);
                    }
                }
            }
        }
        if !changed {
            for k in 0..n_arms {
                x.lambda[k] = x.lambda[k].max(0.0);
                for &(j, target) in &active.limit[k] {
                    if x.mu[k][j] * target.signum() < 0.0 {
                        x.mu[k][j] = 0.0;
                    }
                }
            }
            return Ok((x, total_steps));
        }
    }
    Err(format!(
        "active set not settled after {POLISH_ROUNDS} rounds: {last_err}"
    ))
}

/// Rounds of active-set correction in [`polish`].
const POLISH_ROUNDS: usize = 6;
/// Relative tolerance for a wrong-sign multiplier in [`polish`].
const SIGN_TOL: f64 = 1e-8;
/// Relative violation of an inactive constraint tolerated in [`polish`].
const FEAS_TOL: f64 = 1e-12;

/// An active set: which caps hold with equality, which joints sit at which bound.
struct Active {
    cap: Vec<bool>,
    /// Per arm: (joint, signed bound `+-limit`).
    limit: Vec<Vec<(usize, f64)>>,
}

/// Problem data the polish needs.
struct PolishContext<'a, D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    arms: &'a [Arm],
    r: &'a Reduced<D>,
    offsets: Vec<DVector<f64>>,
    fixed: Vec<bool>,
}

impl<D: DimName> KktPoint<D>
where
    DefaultAllocator: Allocator<D>,
{
    fn all_finite(&self) -> bool {
        self.f.iter().all(|v| v.iter().all(|e| e.is_finite()))
            && self.nu.iter().all(|e| e.is_finite())
            && self.lambda.iter().all(|e| e.is_finite())
            && self.mu.iter().all(|v| v.iter().all(|e| e.is_finite()))
    }
}

impl<D: DimName> PolishContext<'_, D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `tau_k = d_k + J_k^T f_k` (21).
    fn tau(&self, k: usize, f: &OVector<f64, D>) -> DVector<f64> {
        let j = &self.arms[k].jacobian;
        DVector::from_fn(j.ncols(), |c, _| {
            self.offsets[k][c] + (0..D::DIM).map(|i| j[(i, c)] * f[i]).sum::<f64>()
        })
    }

    /// Stationarity residual of arm k, `2 (1 + lambda_k) A_k f_k + nu + J_k mu_k`, and the
    /// size of its largest term.
    fn stationarity(&self, k: usize, x: &KktPoint<D>) -> (OVector<f64, D>, f64) {
        let a = (&self.r.a[k] * &x.f[k]) * (2.0 * (1.0 + x.lambda[k]));
        let jac = &self.arms[k].jacobian;
        let jm = OVector::<f64, D>::from_fn(|i, _| (0..jac.ncols()).map(|c| jac[(i, c)] * x.mu[k][c]).sum::<f64>());
        let terms = a.norm().max(jm.norm());
        (a + &x.nu + jm, terms)
    }

    /// Largest relative KKT residual on the active set (stationarity, (30), active rows).
    fn residual(&self, active: &Active, x: &KktPoint<D>) -> f64 {
        let r = self.r;
        let mut worst: f64 = 0.0;
        let mut sum = -r.alpha.clone();
        let mut scale = r.alpha.norm();
        let mut stat_scale = x.nu.norm();
        let mut stat: f64 = 0.0;
        for k in 0..r.n_arms() {
            sum += &x.f[k];
            scale += x.f[k].norm();
            if self.fixed[k] {
                continue;
            }
            let (g, terms) = self.stationarity(k, x);
            stat_scale = stat_scale.max(terms);
            stat = stat.max(g.norm());
            if active.cap[k] {
                let cap = r.cap[k].unwrap_or(1.0);
                worst = worst.max((r.load(k, &x.f[k]) - cap).abs() / cap);
            }
            let tau = self.tau(k, &x.f[k]);
            for &(j, target) in &active.limit[k] {
                worst = worst.max((tau[j] - target).abs() / target.abs());
            }
        }
        let tiny = f64::MIN_POSITIVE;
        worst.max(sum.norm() / scale.max(tiny)).max(stat / stat_scale.max(tiny))
    }

    /// Newton on the active-set KKT equations from `start`; returns the best point, its
    /// residual and the number of steps.
    fn newton(
        &self,
        active: &Active,
        start: &KktPoint<D>,
        max_steps: usize,
    ) -> Result<(KktPoint<D>, f64, usize), String> {
        let m = D::DIM;
        let r = self.r;
        let n_arms = r.n_arms();
        let mut x = start.clone();
        for k in 0..n_arms {
            if self.fixed[k] {
                x.f[k].fill(0.0);
            }
            if !active.cap[k] {
                x.lambda[k] = 0.0;
            }
            x.mu[k].fill(0.0);
            for &(j, _) in &active.limit[k] {
                x.mu[k][j] = start.mu[k][j];
            }
        }
        let mut res = self.residual(active, &x);
        let mut steps = 0;
        while res > 1e-15 && steps < max_steps {
            steps += 1;
            // Local blocks K_k = [[2 (1 + lambda_k) A_k, 2 A_k f_k, J_T], [2 f_k^T A_k, 0, 0],
            // [J_T^T, 0, 0]], right-hand sides r_k; K_k d_k + E dnu = -r_k with E = [I; 0].
            // Then d_k = -y_k - Y_k dnu (y_k = K_k^-1 r_k, Y_k = K_k^-1 E) and
            // sum_k E^T d_k = -(sum f - alpha) gives (sum_k E^T Y_k) dnu = R_eq - sum E^T y_k.
            let mut schur = DMatrix::<f64>::zeros(m, m);
            let mut rhs = DVector::<f64>::from_fn(m, |i, _| (0..n_arms).map(|k| x.f[k][i]).sum::<f64>() - r.alpha[i]);
            let mut local = Vec::with_capacity(n_arms);
            for k in 0..n_arms {
                if self.fixed[k] {
                    local.push(None);
                    continue;
                }
                let s = usize::from(active.cap[k]);
                let t = active.limit[k].len();
                let dim = m + s + t;
                let mut kk = DMatrix::<f64>::zeros(dim, dim);
                let mut rl = DVector::<f64>::zeros(dim);
                let a = &r.a[k];
                let (g, _) = self.stationarity(k, &x);
                for i in 0..m {
                    rl[i] = g[i];
                    for j in 0..m {
                        kk[(i, j)] = 2.0 * (1.0 + x.lambda[k]) * a[(i, j)];
                    }
                }
                if s == 1 {
                    let af = a * &x.f[k];
                    for i in 0..m {
                        kk[(i, m)] = 2.0 * af[i];
                        kk[(m, i)] = 2.0 * af[i];
                    }
                    rl[m] = r.load(k, &x.f[k]) - r.cap[k].unwrap_or(0.0);
                }
                let tau = self.tau(k, &x.f[k]);
                for (c, &(j, target)) in active.limit[k].iter().enumerate() {
                    for i in 0..m {
                        kk[(i, m + s + c)] = self.arms[k].jacobian[(i, j)];
                        kk[(m + s + c, i)] = self.arms[k].jacobian[(i, j)];
                    }
                    rl[m + s + c] = tau[j] - target;
                }
                let lu = kk.lu();
                let e = DMatrix::<f64>::from_fn(dim, m, |i, j| if i == j { 1.0 } else { 0.0 });
                let (Some(y_mat), Some(y)) = (lu.solve(&e), lu.solve(&rl)) else {
                    return Err(format!("singular active-set block for arm `{}`", self.arms[k].name));
                };
                for i in 0..m {
                    rhs[i] -= y[i];
                    for j in 0..m {
                        schur[(i, j)] += y_mat[(i, j)];
                    }
                }
                local.push(Some((y_mat, y, s)));
            }
            let Some(dnu) = schur.lu().solve(&rhs) else {
                return Err("singular Schur complement".into());
            };
            let mut next = x.clone();
            for i in 0..m {
                next.nu[i] += dnu[i];
            }
            for (k, l) in local.iter().enumerate() {
                let Some((y_mat, y, s)) = l else { continue };
                let d = -(y + y_mat * &dnu);
                for i in 0..m {
                    next.f[k][i] += d[i];
                }
                if *s == 1 {
                    next.lambda[k] += d[m];
                }
                for (c, &(j, _)) in active.limit[k].iter().enumerate() {
                    next.mu[k][j] += d[m + s + c];
                }
            }
            let next_res = self.residual(active, &next);
            if next_res.is_nan() || next_res >= res {
                break;
            }
            x = next;
            res = next_res;
        }
        Ok((x, res, steps))
    }
}
