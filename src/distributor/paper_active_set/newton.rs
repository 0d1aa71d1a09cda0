//! The damped Newton solve of one subset's cap equations `g_i(y0(lambda)) = 0, i in S`, with
//! its starting points, line search, floating-point floor and the minimum-norm step for `S` =
//! all arms (module docs of `paper_active_set.rs`, "How the k equations are solved").

use nalgebra::{Cholesky, DMatrix, DVector, DefaultAllocator, DimName, allocator::Allocator};

use super::null_space::{NullSpace, Point};
use crate::distributor::reduced::Reduced;

/// Multipliers beyond this magnitude (dimensionless) are taken as "no finite root".
const LAMBDA_MAX: f64 = 1e12;
/// Halvings of the Newton step before the line search gives up.
const MAX_HALVINGS: usize = 40;
/// Armijo constant of the line search on `||g / scale||_2`.
const ARMIJO: f64 = 1e-4;
/// Newton steps over which a residual below `sqrt(tol)` must halve, or the solve is taken to
/// have reached the floating-point floor.
const FLOOR_WINDOW: usize = 10;

/// A converged root of a subset's equations.
pub(super) struct Root {
    pub(super) point: Point,
    /// Largest `|g_i| / scale_i` over the subset at the root.
    pub(super) residual: f64,
}

/// Damped Newton on the cap equations of one subset.
pub(super) struct Newton<'a> {
    pub(super) ns: &'a NullSpace,
    pub(super) scale: &'a [f64],
    pub(super) tol: f64,
    pub(super) max_iterations: usize,
}

/// Why a Newton solve ended.
enum Outcome {
    Converged(Root),
    Failed,
}

impl Newton<'_> {
    /// `max_i |g_i| / scale_i` and `||g / scale||_2`.
    fn measure(&self, g: &[f64], s: &[usize]) -> (f64, f64) {
        let mut max = 0.0f64;
        let mut sq = 0.0;
        for (gi, &i) in g.iter().zip(s) {
            let x = gi / self.scale[i];
            max = max.max(x.abs());
            sq += x * x;
        }
        (max, sq.sqrt())
    }

    /// Solve `g_i(y0(lambda)) = 0, i in s` from `start` (N entries, zero outside `s`).
    fn solve(&self, s: &[usize], start: Vec<f64>, steps: &mut usize) -> Outcome {
        let Some(mut p) = self.ns.eval(&start) else { return Outcome::Failed };
        let all = s.len() == self.ns.n;
        let mut g = self.ns.residuals(&p, s);
        let mut history: Vec<f64> = Vec::new();
        for _ in 0..self.max_iterations {
            let (res, merit) = self.measure(&g, s);
            if res <= self.tol {
                return Outcome::Converged(self.finish(p, s, res));
            }
            // Floating-point floor: below sqrt(tol) but less than halved in FLOOR_WINDOW steps.
            if history.len() >= FLOOR_WINDOW
                && res <= self.tol.sqrt()
                && res > 0.5 * history[history.len() - FLOOR_WINDOW]
            {
                return Outcome::Converged(self.finish(p, s, res));
            }
            history.push(res);
            *steps += 1;
            let jac = self.ns.jacobian(&p, s);
            let ray: Option<DVector<f64>> =
                all.then(|| DVector::from_iterator(s.len(), s.iter().map(|&i| 1.0 + p.lambda[i])));
            let Some(step) = newton_step(&jac, &g, ray.as_ref()) else { return Outcome::Failed };
            if step.iter().all(|x| *x == 0.0) {
                return self.stalled(p, s, res);
            }
            // Backtracking line search on ||g / scale||_2 inside the domain H(lambda) > 0.
            let mut t = 1.0;
            let mut next = None;
            for _ in 0..MAX_HALVINGS {
                let mut trial = p.lambda.clone();
                for (c, &i) in s.iter().enumerate() {
                    trial[i] += t * step[c];
                }
                if trial.iter().all(|l| l.abs() <= LAMBDA_MAX)
                    && let Some(q) = self.ns.eval(&trial)
                {
                    let gq = self.ns.residuals(&q, s);
                    if self.measure(&gq, s).1 <= (1.0 - ARMIJO * t) * merit {
                        next = Some((q, gq));
                        break;
                    }
                }
                t *= 0.5;
            }
            match next {
                Some((q, gq)) => {
                    p = q;
                    g = gq;
                }
                None => return self.stalled(p, s, res),
            }
        }
        let res = self.measure(&g, s).0;
        self.stalled(p, s, res)
    }

    /// No further progress: accept at the floating-point floor `sqrt(tol)`, else no root.
    fn stalled(&self, p: Point, s: &[usize], res: f64) -> Outcome {
        if res <= self.tol.sqrt() { Outcome::Converged(self.finish(p, s, res)) } else { Outcome::Failed }
    }

    /// For `S` = all arms, move the root along its ray `t (1 + lambda)` to `min lambda = 0`
    /// (`f`, `g` unchanged: `y0` depends only on the ratios of the weights).
    fn finish(&self, mut p: Point, s: &[usize], residual: f64) -> Root {
        if s.len() == self.ns.n {
            let w_min = p.lambda.iter().map(|l| 1.0 + l).fold(f64::INFINITY, f64::min);
            if w_min > 0.0 && w_min.is_finite() {
                let t = 1.0 / w_min;
                for l in &mut p.lambda {
                    *l = t * (1.0 + *l) - 1.0;
                }
                if let Some(q) = self.ns.eval(&p.lambda) {
                    p = q;
                }
            }
        }
        Root { point: p, residual }
    }
}

/// Solve one subset from the documented starting points; the first converged root is taken
/// (at most one root exists where `H(lambda)` is positive definite, see the module doc).
pub(super) fn solve_subset<D: DimName>(
    solver: &Newton<'_>,
    r: &Reduced<D>,
    s: &[usize],
    p0: &Point,
    steps: &mut usize,
) -> Option<Root>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    let mut starts = vec![vec![0.0; n]];
    // Scaling guess: P_i ~ P_i(0) / (1 + lambda_i)^2.
    let mut guess = vec![0.0; n];
    for &i in s {
        if let Some(cap) = r.cap[i]
            && cap > 0.0
        {
            guess[i] = (p0.load[i] / cap).sqrt() - 1.0;
        }
    }
    if guess.iter().any(|x| *x != 0.0) && guess.iter().all(|x| x.is_finite()) {
        starts.push(guess);
    }
    for start in starts {
        if let Outcome::Converged(root) = solver.solve(s, start, steps) {
            return Some(root);
        }
    }
    None
}

/// Newton step: solve `(-J) d = g` (`-J` symmetric positive semidefinite). With `ray` (S =
/// all arms) the minimum-norm step: `(-J + s r r^T / |r|^2) d = P g`, `P` projecting out
/// `r`, whose solution is the pseudo-inverse step because `J r = 0`. A Levenberg-Marquardt
/// shift is added if the factorisation fails. `None` if nothing works.
fn newton_step(jac: &DMatrix<f64>, g: &[f64], ray: Option<&DVector<f64>>) -> Option<DVector<f64>> {
    let k = g.len();
    let mut a = -jac;
    a = (&a + a.transpose()) * 0.5;
    let mut rhs = DVector::from_column_slice(g);
    let trace = (0..k).map(|i| a[(i, i)].abs()).sum::<f64>();
    let shift_base = if trace > 0.0 && trace.is_finite() { trace / k as f64 } else { 1.0 };
    if let Some(r) = ray {
        let rn = r.norm_squared();
        if rn > 0.0 && rn.is_finite() {
            let rhat = r / rn.sqrt();
            rhs -= &rhat * rhat.dot(&rhs);
            a.ger(shift_base, &rhat, &rhat, 1.0);
        }
    }
    let mut mu = 0.0;
    for _ in 0..8 {
        let mut am = a.clone();
        for i in 0..k {
            am[(i, i)] += mu;
        }
        if let Some(c) = Cholesky::new(am) {
            let d = c.solve(&rhs);
            if d.iter().all(|x| x.is_finite()) {
                return Some(d);
            }
        }
        mu = if mu == 0.0 { 1e-12 * shift_base } else { mu * 100.0 };
    }
    None
}
