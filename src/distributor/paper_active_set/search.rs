//! [`paper`]: the search of the flowchart (Fig. 2) over the subsets of capped arms, the
//! acceptance test of step 4 and the answer of step 7 (module docs of `paper_active_set.rs`).

use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::newton::{Newton, Root, solve_subset};
use super::null_space::{NullSpace, Point};
use crate::distributor::cap_scale::{self, Scale};
use crate::distributor::reduced::Reduced;
use crate::distributor::solution::ReducedSolution;
use crate::distributor::status::{Settings, Status};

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
    // Feasibility is decided by s* (`cap_scale.rs`, certified to the tolerance), as by every
    // capped method: infeasible iff its certified lower bound exceeds 1 + tol. (The search
    // alone accepts roots at the floating-point floor, up to sqrt(tol) relative, which let
    // s* up to 1 + 5e-6 pass as optimal.)
    match cap_scale::scale(r, settings) {
        Scale::Finite(c) if c.lower > 1.0 + tol => {
            out.status = Status::Infeasible;
            out.f.clear();
            out.cap_scale_needed = Some(c.upper);
            out.notes.push(format!("paper: s* = {:.12} > 1 + tolerance: no subset can pass step 4, search skipped", c.upper));
            return out;
        }
        Scale::Infinite => {
            out.status = Status::Infeasible;
            out.f.clear();
            out.notes.push("paper: no cap scale suffices (s* infinite): search skipped".into());
            return out;
        }
        Scale::Finite(c) => out.cap_scale_needed = Some(c.upper),
        Scale::NoCaps | Scale::Failed => {}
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

#[cfg(test)]
mod tests {
    use super::*;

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
