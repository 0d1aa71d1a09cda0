//! `paper`: the active-set algorithm of the paper, (40)-(49) and the flowchart (Fig. 2),
//! reproduced faithfully in the paper's null-space variables.
//!
//! # The parametrisation (40)-(41)
//! Stack `f = [f_1; ...; f_N]` (Nm), `W = [I ... I]` (m x Nm), `Q = blockdiag(A_k)` and
//! `R_k = A_k` in diagonal block k (40). Every `f` with `W f = alpha` is `f = f_0 + B y`:
//!
//! - `f_0 = W^+ alpha = W^T (W W^T)^-1 alpha`; since `W W^T = N I`, every block is `alpha / N`.
//! - `B` (Nm x (N-1)m, **erratum**: the paper prints m columns) is an orthonormal basis of
//!   `null(W)`. We build it in closed form as `B = H_N (x) I_m`, with `H_N` (N x (N-1)) the
//!   normalised Helmert contrasts: column `j = 1..N-1` has `1/sqrt(j(j+1))` in rows `1..j`,
//!   `-j/sqrt(j(j+1))` in row `j+1` and zeros below. Its columns are orthonormal and
//!   orthogonal to the all-ones vector, so `B^T B = I` and `W B = (1^T H_N) (x) I_m = 0`.
//!   The paper instead normalises independent columns of `I - W^+ W`; any basis of `null(W)`
//!   gives the same `f = f_0 + B y0` from (45), orthonormality only keeps `H(lambda)` below
//!   as well conditioned as `Q` itself. Block `B_k` is rows `k m .. (k+1) m` of `B`.
//!
//! With `y` in R^{(N-1)m} the caps are `g_i(y) = (f_0 + B y)^T R_i (f_0 + B y) - P_i,max`
//! (41), `P_i,max` being the effective cap [`Reduced::cap`] (`P_i,max - r_i`).
//!
//! # For given multipliers (42)-(48)
//! The Lagrangian (42) is quadratic in `y`; its stationary point (43) is
//! `y0(lambda) = -H(lambda)^-1 b(lambda)` (45)/(48) with
//! `H(lambda) = B^T (Q + sum_k lambda_k R_k) B = sum_k (1 + lambda_k) B_k^T A_k B_k` and
//! `b(lambda) = sum_k (1 + lambda_k) B_k^T A_k f_{0,k}`, solved with a Cholesky factorisation
//! of `H(lambda)`. Then `f = f_0 + B y0`. (The closed form of THEORY.md is *not* used here.)
//!
//! # The search (flowchart, Fig. 2)
//! For `k = 0, 1, ..., N_c` (`N_c` = number of arms with a cap; an uncapped arm can never be
//! active, its `lambda` is 0), for each of the `C(N_c, k)` subsets `S` of capped arms in
//! lexicographic order of arm index: set `lambda_i = 0` outside `S`, solve the k equations
//! `g_i(y0(lambda)) = 0, i in S` for `lambda_S` (step 3), and accept the **first** candidate
//! (step 4) with
//! - `lambda_i >= -lambda_tol` for `i in S` (tiny negatives are reported as 0),
//! - `g_i <= tol * scale_i` for every capped arm outside `S` (inside `S` it is 0 by
//!   construction, to the root-finding tolerance),
//! - `H(lambda) = B^T (Q + sum lambda_k R_k) B` positive definite: its Cholesky factorisation
//!   succeeds (the one used to compute `y0`).
//!
//! Then `f* = f_0 + B y0` (step 7). If no subset passes (step 9) the status is
//! [`Status::Infeasible`] with `f` empty (the dispatcher in `mod.rs` fills in the balanced
//! distribution and `s*`). Because the objective is strictly convex, any candidate that passes
//! is a KKT point and hence *the* global optimum (43)-(44), (47)/(49), so the first passing
//! subset is as good as any later one.
//!
//! # How the k equations are solved (the paper leaves this open)
//! Damped Newton on `lambda_S` with the analytic Jacobian. Implicit differentiation of
//! `H(lambda) y0 = -b(lambda)` gives `H dy0/dlambda_j = -B_j^T A_j f_j`, hence
//!
//! `dg_i/dlambda_j = 2 f_i^T A_i B_i dy0/dlambda_j = -2 u_i^T H^-1 u_j`, `u_j = B_j^T A_j f_j`,
//!
//! a symmetric negative semidefinite k x k matrix `J = -2 U^T H^-1 U` (it is the Hessian of
//! the concave dual function `d(lambda) = min_y L(y, lambda)` whose gradient is `g`). The
//! Newton step solves `(-J) dlambda = g` by Cholesky (with a growing Levenberg-Marquardt
//! shift `mu I` if `-J` is numerically singular), and a backtracking line search halves the
//! step until `||g / scale||_2` decreases by the Armijo factor `1 - 1e-4 t` and `H(lambda)`
//! stays positive definite (outside that domain `y0` is a saddle, not a minimiser, and the
//! candidate would fail step 4 anyway). Iterations stop when `max_i |g_i| / scale_i <= tol`
//! ([`Settings::tolerance`]). When the residual is below `sqrt(tol)` but stops improving (the
//! line search fails, the residual does not halve within 10 steps, or
//! [`Settings::max_iterations`] steps are used up) the root is accepted at that
//! floating-point floor, and the note of an accepted subset says so; this happens with zero
//! caps, whose multipliers grow to ~1e9 and make `H(lambda)` badly conditioned. Otherwise the
//! subset is declared rootless: line search stalled, iteration limit, or a multiplier beyond
//! `1e12` in magnitude. `scale_i` is `P_i,max` for a positive cap, and the
//! unconstrained total load `f^T Q f` at `lambda = 0` for a zero or negative cap (1 if that
//! is 0 too).
//!
//! Starting points, tried in order until one converges: `lambda_S = 0`, then the "scaling"
//! guess `lambda_i = sqrt(P_i(0) / P_i,max) - 1` (exact if arm i's share of the common
//! stationarity vector did not change with `lambda_i`, as for one weak arm among strong ones).
//!
//! # Several roots (the paper leaves this open)
//! On the convex set where `H(lambda)` is positive definite, `g` restricted to `lambda_S` is
//! the gradient of the concave `d`, which is strictly concave for `|S| < N` whenever every
//! `f_j`, `j in S`, is nonzero (true for `alpha != 0` and `1 + lambda_j != 0`): the columns
//! `u_j = h_j (x) A_j f_j` of `U` are then independent because any N-1 rows `h_j` of `H_N`
//! are. So each subset has **at most one** root in that domain, and the
//! iterates never leave it: several starting points can only find the same root, and roots
//! with `H` indefinite (which step 4 rejects anyway) are never produced. The first converged
//! root is therefore taken; roots with some `lambda_i < 0` are rejected by step 4.
//!
//! `S` = all N arms (every arm capped) is special: `y0` depends only on the ratios of the
//! weights `1 + lambda_k`, so `g` is constant along the ray `(1 + lambda) -> t (1 + lambda)`
//! and `J` is singular in that direction. The Newton step is then the minimum-norm
//! (pseudo-inverse) step, and a converged root is moved along its ray to the representative
//! with `min_k lambda_k = 0` (the smallest multipliers; it satisfies `lambda >= 0` iff any
//! representative does). That representative also solves the subset without the arm whose
//! `lambda` is 0, which was tried before, so this level can only supply the answer if that
//! solve failed numerically, or when all N caps bind at the optimum: then the objective
//! equals `sum_k P_k,max`, its largest value on the feasible set, so the feasible set is a
//! single point (`s* = 1`) and the N equations in effectively N-1 unknowns are consistent.
//! Otherwise they have no root and the least-squares iteration stalls.
//!
//! # Shortcuts and edge cases
//! - A negative effective cap (`r_i > P_i,max`, beyond `-tol * scale_i`) makes `g_i > 0`
//!   for every `f`, so every subset fails step 4: the search is skipped and the status is
//!   `infeasible` (0 subsets). A cap negative only by rounding (`P_i,max = 0` minus a residual
//!   `r_i` of order 1e-16) is treated like a zero cap.
//! - A zero cap with `alpha != 0` has no KKT point (Slater fails: `f_i = 0` forces `nu = 0`);
//!   Newton drives `lambda_i` up geometrically (about x1.5 per step) until `P_i <= tol *
//!   scale_i` and the other equations of the subset have converged, so the result is optimal
//!   to the tolerance (total power within about `sqrt(tol)` relative) and the reported
//!   `lambda_i` is large (1e5 to 1e10), not a true multiplier.
//! - `N = 1`: `B` has no columns, `f = f_0 = alpha`; accepted at `k = 0` if the cap holds,
//!   otherwise the `k = 1` equation does not depend on `lambda` and the status is infeasible.
//!
//! # Cost
//! Each function evaluation factors the (N-1)m x (N-1)m matrix `H(lambda)`; the search visits
//! up to `2^N_c` subsets (the dispatcher refuses N > [`Settings::paper_max_arms`]).
//! `iterations` counts subsets tried plus Newton steps.

use nalgebra::{Cholesky, DMatrix, DVector, DefaultAllocator, DimName, Dyn, OVector, allocator::Allocator};

use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::{Settings, Status};

/// Multipliers beyond this magnitude (dimensionless) are taken as "no finite root".
const LAMBDA_MAX: f64 = 1e12;
/// Halvings of the Newton step before the line search gives up.
const MAX_HALVINGS: usize = 40;
/// Armijo constant of the line search on `||g / scale||_2`.
const ARMIJO: f64 = 1e-4;
/// Newton steps over which a residual below `sqrt(tol)` must halve, or the solve is taken to
/// have reached the floating-point floor.
const FLOOR_WINDOW: usize = 10;

/// The paper's active-set method (40)-(49), see the module documentation.
///
/// Input: the reduced problem `r`: `A_k` (m x m) with `f_k^T A_k f_k` a power ((N m)^2 with
/// unit weights), effective caps `P_k,max - r_k` in the same units, `alpha` (m, wrench units
/// N and N m) as in (26). Uses
/// [`Settings::tolerance`] (relative residual of the cap equations and of step 4) and
/// [`Settings::max_iterations`] (Newton steps per subset and starting point).
///
/// Output: on success status `optimal`, `f_k` (m each) `= f_0,k + B_k y0` (45), the cap
/// multipliers `lambda_k >= 0` (N entries, dimensionless, THEORY.md normalisation), the
/// iteration count (subsets tried + Newton steps) and a note naming the accepted subset.
/// When no subset passes: status `infeasible` with `f` empty.
pub fn paper<D: DimName>(r: &Reduced<D>, settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    let tol = settings.tolerance.max(f64::EPSILON);
    let lambda_tol = (100.0 * tol).max(1e-12);
    let mut out = ReducedSolution::optimal(Vec::new());
    out.cap_multipliers = vec![0.0; n];

    let ns = NullSpace::new(r);
    let zero = vec![0.0; n];
    let Some(p0) = ns.eval(&zero) else {
        // H(0) = B^T Q B is positive definite for positive definite A_k; only overflow gets here.
        out.status = Status::Singular;
        out.notes.push("paper: B^T Q B is not positive definite (overflow?)".into());
        return out;
    };
    let p_ref: f64 = p0.load.iter().sum();
    let scale: Vec<f64> = r
        .cap
        .iter()
        .map(|c| match c {
            Some(c) if *c > 0.0 => *c,
            _ if p_ref > 0.0 && p_ref.is_finite() => p_ref,
            _ => 1.0,
        })
        .collect();
    // Shortcut: an effective cap below -tol * scale_i can never be met even within the
    // tolerance of step 4 (P_i >= 0), so step 4 would reject every subset. (Caps that are
    // negative only by rounding, e.g. P_max = 0 minus a residual r_i of 1e-16, are kept: they
    // behave as zero caps.)
    if let Some(i) = (0..n).find(|&i| r.cap[i].is_some_and(|c| c < -tol * scale[i])) {
        out.status = Status::Infeasible;
        out.f.clear();
        out.notes.push(format!(
            "paper: arm #{i} has a negative effective cap (P_max - r = {:.6e} < 0): no subset can \
             pass step 4, search skipped",
            r.cap[i].unwrap_or(0.0)
        ));
        return out;
    }
    let capped: Vec<usize> = (0..n).filter(|&i| r.cap[i].is_some()).collect();
    let solver = Newton { ns: &ns, scale: &scale, tol, max_iterations: settings.max_iterations };

    let mut subsets = 0usize;
    let mut newton_steps = 0usize;
    let mut rootless = 0usize;
    for k in 0..=capped.len() {
        // Lexicographic enumeration of the k-subsets of `capped` (indices into it).
        let mut c: Vec<usize> = (0..k).collect();
        loop {
            subsets += 1;
            let s: Vec<usize> = c.iter().map(|&j| capped[j]).collect();
            let root = if k == 0 {
                Some(Root { point: p0.clone(), residual: 0.0 })
            } else {
                solve_subset(&solver, r, &s, &p0, &mut newton_steps)
            };
            match root {
                None => rootless += 1,
                Some(root) => {
                    if accept(r, &root.point, &s, &scale, tol, lambda_tol) {
                        return finish(out, &ns, root, &r.arm_list(&s), k, subsets, newton_steps, tol);
                    }
                }
            }
            if !next_combination(&mut c, capped.len()) {
                break;
            }
        }
    }
    // Step 9: no subset passed.
    out.status = Status::Infeasible;
    out.f.clear();
    out.iterations = subsets + newton_steps;
    out.notes.push(format!(
        "paper: no subset passed step 4 after {subsets} subsets and {newton_steps} Newton steps \
         ({rootless} without a root found): no KKT point exists (step 9)"
    ));
    out
}

/// Step 4 of the flowchart for a converged root of subset `s`.
fn accept<D: DimName>(
    r: &Reduced<D>,
    p: &Point,
    s: &[usize],
    scale: &[f64],
    tol: f64,
    lambda_tol: f64,
) -> bool
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    // lambda_i >= 0 (47)/(49).
    // (Written so that a NaN fails every test.)
    if !s.iter().all(|&i| p.lambda[i] >= -lambda_tol) {
        return false;
    }
    // g_i(y0) <= 0 for every capped arm outside S (41).
    let g_ok = |i: usize, cap: f64| s.contains(&i) || p.load[i] - cap <= tol * scale[i];
    if !r.cap.iter().enumerate().all(|(i, cap)| cap.is_none_or(|c| g_ok(i, c))) {
        return false;
    }
    // B^T (Q + sum lambda_k R_k) B positive definite: its Cholesky factorisation succeeded
    // (`NullSpace::eval` returns no point otherwise; for N = 1 the matrix is 0 x 0).
    p.chol.is_some() || r.n_arms() == 1
}

/// Step 7: `f* = f_0 + B y0`, multipliers, notes.
#[allow(clippy::too_many_arguments)]
fn finish<D: DimName>(
    mut out: ReducedSolution<D>,
    ns: &NullSpace,
    root: Root,
    subset: &str,
    k: usize,
    subsets: usize,
    newton_steps: usize,
    tol: f64,
) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = ns.m;
    let p = root.point;
    out.status = Status::Optimal;
    out.f = (0..ns.n).map(|k| OVector::<f64, D>::from_iterator(p.f.rows(k * m, m).iter().copied())).collect();
    out.cap_multipliers = p.lambda.iter().map(|l| l.max(0.0)).collect();
    out.iterations = subsets + newton_steps;
    out.notes.push(format!(
        "paper: accepted subset {{{subset}}} (k = {k}) after {subsets} subsets and \
         {newton_steps} Newton steps"
    ));
    if root.residual > tol {
        out.notes.push(format!(
            "paper: the cap equations of the accepted subset were solved only to a relative \
             residual of {:.1e} (floating-point floor; tolerance {tol:.1e})",
            root.residual
        ));
    }
    out
}

/// Advance `c` (strictly increasing indices in `0..n`) to the next combination in
/// lexicographic order; false after the last one.
fn next_combination(c: &mut [usize], n: usize) -> bool {
    let k = c.len();
    let Some(i) = (0..k).rev().find(|&i| c[i] < n - k + i) else { return false };
    c[i] += 1;
    for j in i + 1..k {
        c[j] = c[j - 1] + 1;
    }
    true
}

/// The null-space parametrisation `f = f_0 + B y` of (40)-(41) and the precomputed blocks of
/// (48).
struct NullSpace {
    /// Number of arms N.
    n: usize,
    /// Task dimension m.
    m: usize,
    /// `f_0 = W^+ alpha` (Nm): every block `alpha / N`.
    f0: DVector<f64>,
    /// `B` (Nm x (N-1)m), orthonormal basis of `null(W)`.
    b: DMatrix<f64>,
    /// `A_k` (m x m).
    a: Vec<DMatrix<f64>>,
    /// `B_k^T A_k B_k` ((N-1)m square), the blocks of `H(lambda)` (48).
    kk: Vec<DMatrix<f64>>,
    /// `B_k^T A_k f_{0,k}` ((N-1)m), the blocks of `b(lambda)` (48).
    vk: Vec<DVector<f64>>,
    /// Effective caps (`None`: uncapped).
    cap: Vec<Option<f64>>,
}

/// `y0(lambda)` and everything derived from it.
#[derive(Clone)]
struct Point {
    /// Multipliers (N; zero outside the subset).
    lambda: Vec<f64>,
    /// Cholesky factor of `H(lambda)` (`None` when `(N-1)m = 0`, i.e. N = 1).
    chol: Option<Cholesky<f64, Dyn>>,
    /// `f = f_0 + B y0` (Nm).
    f: DVector<f64>,
    /// `A_k f_k` per arm (m each).
    af: Vec<DVector<f64>>,
    /// `f_k^T A_k f_k` per arm.
    load: Vec<f64>,
}

/// A converged root of a subset's equations.
struct Root {
    point: Point,
    /// Largest `|g_i| / scale_i` over the subset at the root.
    residual: f64,
}

/// `B = H_N (x) I_m` with `H_N` the normalised Helmert contrasts (N x (N-1)).
fn helmert_basis(n: usize, m: usize) -> DMatrix<f64> {
    let mut b = DMatrix::zeros(n * m, (n - 1) * m);
    for j in 1..n {
        let norm = ((j * (j + 1)) as f64).sqrt();
        for row in 0..=j {
            let h = if row < j { 1.0 / norm } else { -(j as f64) / norm };
            for d in 0..m {
                b[(row * m + d, (j - 1) * m + d)] = h;
            }
        }
    }
    b
}

impl NullSpace {
    fn new<D: DimName>(r: &Reduced<D>) -> Self
    where
        DefaultAllocator: Allocator<D, D> + Allocator<D>,
    {
        let n = r.n_arms();
        let m = D::DIM;
        let b = helmert_basis(n, m);
        // f_0 = W^T (W W^T)^-1 alpha = W^T alpha / N: every block alpha / N.
        let mut f0 = DVector::zeros(n * m);
        for k in 0..n {
            for d in 0..m {
                f0[k * m + d] = r.alpha[d] / n as f64;
            }
        }
        let a: Vec<DMatrix<f64>> =
            r.a.iter().map(|a| DMatrix::from_column_slice(m, m, a.as_slice())).collect();
        let mut kk = Vec::with_capacity(n);
        let mut vk = Vec::with_capacity(n);
        for (k, ak) in a.iter().enumerate() {
            let bk = b.rows(k * m, m);
            let abk = ak * bk; // A_k B_k, m x (N-1)m
            let mut kmat = bk.transpose() * &abk; // B_k^T A_k B_k (48)
            kmat = (&kmat + kmat.transpose()) * 0.5;
            kk.push(kmat);
            vk.push(abk.transpose() * f0.rows(k * m, m)); // B_k^T A_k f_{0,k} (48)
        }
        NullSpace { n, m, f0, b, a, kk, vk, cap: r.cap.clone() }
    }

    /// `y0(lambda)` (45)/(48) and `f = f_0 + B y0`; `None` if `H(lambda)` is not positive
    /// definite or anything is not finite.
    fn eval(&self, lambda: &[f64]) -> Option<Point> {
        let (n, m) = (self.n, self.m);
        let ny = (n - 1) * m;
        let mut f = self.f0.clone();
        let mut chol = None;
        if ny > 0 {
            // H(lambda) = sum_k (1 + lambda_k) B_k^T A_k B_k,
            // b(lambda) = sum_k (1 + lambda_k) B_k^T A_k f_{0,k}  (48)
            let mut h = DMatrix::zeros(ny, ny);
            let mut rhs = DVector::zeros(ny);
            for (k, l) in lambda.iter().enumerate() {
                let w = 1.0 + l;
                h.zip_apply(&self.kk[k], |x, y| *x += w * y);
                rhs.axpy(-w, &self.vk[k], 1.0);
            }
            // y0 = -H(lambda)^-1 b(lambda)  (45)
            let c = Cholesky::new(h)?;
            let y = c.solve(&rhs);
            f.gemv(1.0, &self.b, &y, 1.0); // f = f_0 + B y0
            chol = Some(c);
        }
        let mut af = Vec::with_capacity(n);
        let mut load = Vec::with_capacity(n);
        for k in 0..n {
            let fk = f.rows(k * m, m);
            let a_f = &self.a[k] * fk;
            load.push(fk.dot(&a_f)); // f_k^T A_k f_k, so g_k = load_k - P_k,max (41)
            af.push(a_f);
        }
        if !f.iter().chain(load.iter()).all(|x| x.is_finite()) {
            return None;
        }
        Some(Point { lambda: lambda.to_vec(), chol, f, af, load })
    }

    /// `g_i = f_i^T A_i f_i - P_i,max` for `i in s` (41).
    fn residuals(&self, p: &Point, s: &[usize]) -> Vec<f64> {
        s.iter().map(|&i| p.load[i] - self.cap[i].unwrap_or(f64::INFINITY)).collect()
    }

    /// `J_ij = dg_i/dlambda_j = -2 u_i^T H^-1 u_j`, `u_j = B_j^T A_j f_j` (implicit
    /// differentiation of (48)), symmetric.
    fn jacobian(&self, p: &Point, s: &[usize]) -> DMatrix<f64> {
        let k = s.len();
        let Some(chol) = &p.chol else { return DMatrix::zeros(k, k) };
        let m = self.m;
        let ny = (self.n - 1) * m;
        let mut u = DMatrix::zeros(ny, k);
        for (c, &j) in s.iter().enumerate() {
            let bj = self.b.rows(j * m, m);
            u.column_mut(c).copy_from(&(bj.transpose() * &p.af[j]));
        }
        let x = chol.solve(&u); // H^-1 U, so dy0/dlambda_j = -x_j
        u.transpose() * x * -2.0
    }
}

/// Damped Newton on the cap equations of one subset.
struct Newton<'a> {
    ns: &'a NullSpace,
    scale: &'a [f64],
    tol: f64,
    max_iterations: usize,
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
fn solve_subset<D: DimName>(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helmert_basis_is_orthonormal_null_space_of_w() {
        for n in 1..=6 {
            for m in [1, 3, 6] {
                let b = helmert_basis(n, m);
                assert_eq!(b.shape(), (n * m, (n - 1) * m));
                let btb = b.transpose() * &b;
                assert!((btb - DMatrix::identity((n - 1) * m, (n - 1) * m)).norm() < 1e-13);
                let mut w = DMatrix::zeros(m, n * m);
                for k in 0..n {
                    w.view_mut((0, k * m), (m, m)).fill_with_identity();
                }
                assert!((w * &b).norm() < 1e-13);
            }
        }
    }

    #[test]
    fn combinations_are_lexicographic() {
        let mut c = vec![0, 1];
        let mut all = vec![c.clone()];
        while next_combination(&mut c, 4) {
            all.push(c.clone());
        }
        assert_eq!(all, vec![vec![0, 1], vec![0, 2], vec![0, 3], vec![1, 2], vec![1, 3], vec![2, 3]]);
        let mut e: Vec<usize> = vec![];
        assert!(!next_combination(&mut e, 3));
    }
}
