//! Problem assembly: the scales ([`Scales`], and `sigma` of the `s*` oracle), the torque
//! offsets `d_k`, and the sparse Clarabel data (`P`, `q`, `A`, `b`, cones) of [`build`] in
//! the layout of the module documentation of `conic.rs` ("Cone layout of `socp`"). Variables
//! are the scaled reduced forces `g_k = f_k / phi` (m each, dimensionless), stacked in arm
//! order, plus one dimensionless scale variable for the feasibility formulations.

use clarabel::solver::{
    SupportedConeT,
    SupportedConeT::{NonnegativeConeT, SecondOrderConeT, ZeroConeT},
};
use nalgebra::{DVector, DefaultAllocator, DimName, allocator::Allocator};

use crate::distributor::closed_form;
use crate::distributor::problem::Problem;
use crate::distributor::reduced::Reduced;

/// `d_k = C_k - J_k^T o_k`, so that `tau_k = d_k + J_k^T f_k` (21).
pub(super) fn torque_offset<D: DimName>(problem: &Problem, r: &Reduced<D>, k: usize) -> DVector<f64>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let arm = &problem.arms()[k];
    DVector::from_fn(arm.joints(), |j, _| {
        arm.bias[j] - (0..D::DIM).map(|i| arm.jacobian[(i, j)] * r.offset[k][i]).sum::<f64>()
    })
}

/// What a formulation minimises.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    /// `sum f^T A f` under caps and torque limits (the `socp` method).
    Power,
    /// The common torque-limit scale `s_tau` under the caps (infeasibility diagnosis); one
    /// extra variable `s_tau` after the forces.
    TorqueScale,
}

/// Sparse triplets.
#[derive(Default)]
pub(super) struct Triplets {
    pub(super) i: Vec<usize>,
    pub(super) j: Vec<usize>,
    pub(super) v: Vec<f64>,
}

/// Constraint rows `A x + s = b` with their cones.
#[derive(Default)]
pub(super) struct Rows {
    pub(super) a: Triplets,
    pub(super) b: Vec<f64>,
    pub(super) cones: Vec<SupportedConeT<f64>>,
}

impl Rows {
    pub(super) fn row(&mut self, b: f64) -> usize {
        self.b.push(b);
        self.b.len() - 1
    }

    pub(super) fn entry(&mut self, row: usize, col: usize, v: f64) {
        if v != 0.0 {
            self.a.i.push(row);
            self.a.j.push(col);
            self.a.v.push(v);
        }
    }
}

/// Append the zero cone of the object balance, `sum_k g_k = alpha / sigma` (26), (30) (`sigma` the force scale), with
/// the stacked scaled forces `g_k` in columns `k m .. (k + 1) m`, and `g_k = 0` for every arm
/// in `zero_arms` (caps of exactly 0).
pub(super) fn push_balance_rows<D: DimName>(rows: &mut Rows, r: &Reduced<D>, sigma: f64, zero_arms: &[usize])
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let n_arms = r.n_arms();
    for i in 0..m {
        let row = rows.row(r.alpha[i] / sigma);
        for k in 0..n_arms {
            rows.entry(row, k * m + i, 1.0);
        }
    }
    for &k in zero_arms {
        for i in 0..m {
            let row = rows.row(0.0);
            rows.entry(row, k * m + i, 1.0);
        }
    }
    rows.cones.push(ZeroConeT(m * (1 + zero_arms.len())));
}

/// Append the m rows `sign * L_k^T g_k` (row i: `sum_{j >= i} L_k[j, i] g_k,j`); `sign` is
/// any factor (the per-cone normalisation of [`build`]).
pub(super) fn push_chol_rows<D: DimName>(rows: &mut Rows, r: &Reduced<D>, k: usize, sign: f64)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let l = &r.a_chol[k];
    for i in 0..m {
        let row = rows.row(0.0);
        for j in i..m {
            rows.entry(row, k * m + j, sign * l[(j, i)]);
        }
    }
}

/// One conic program plus where its arm-specific rows start.
pub(super) struct Form {
    /// Number of arms (the first `n_arms * m` variables are the `g_k`).
    pub(super) n_arms: usize,
    /// Number of variables.
    pub(super) n: usize,
    pub(super) p: Triplets,
    pub(super) q: Vec<f64>,
    pub(super) rows: Rows,
    /// First row of arm k's SOC (its `t` row), when it has a positive cap.
    pub(super) soc_row: Vec<Option<usize>>,
    /// First row of arm k's torque rows (upper, lower per joint), when it has limits.
    pub(super) torque_row: Vec<Option<usize>>,
}

/// `sigma = sqrt(P_min)`, `P_min = alpha^T M^-1 alpha` (29); 1 when that is 0 or abnormal.
pub(super) fn force_scale<D: DimName>(r: &Reduced<D>) -> f64
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let u = closed_form::unconstrained(r);
    if u.f.len() != r.n_arms() {
        return 1.0;
    }
    let p: f64 = u.f.iter().enumerate().map(|(k, f)| r.load(k, f)).sum();
    let s = p.sqrt();
    if s.is_normal() { s } else { 1.0 }
}

/// The scales of the `socp` formulations (module documentation of `conic.rs`, "Scaling"):
/// forces are divided by `force` (N or N m, the largest unconstrained `|f_k|`), powers by
/// `power` (the unconstrained optimum `P_min` (29), in power units), so that the data Clarabel
/// sees are O(1) whatever the units. Both are positive normal numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Scales {
    pub(super) force: f64,
    pub(super) power: f64,
}

/// [`Scales`] of `r`: `force = max_k |f_k|` of the unconstrained optimum (36) (else `|alpha|`,
/// else 1); `power = P_min` (29) (else `force^2 max_k max |A_k|`, else 1).
pub(super) fn scales<D: DimName>(r: &Reduced<D>) -> Scales
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let u = closed_form::unconstrained(r);
    let solved = u.f.len() == r.n_arms();
    let largest = if solved { u.f.iter().map(|f| f.norm()).fold(0.0, f64::max) } else { 0.0 };
    let force = [largest, r.alpha.norm()].into_iter().find(|v| v.is_normal()).unwrap_or(1.0);
    let p_min: f64 = if solved { u.f.iter().enumerate().map(|(k, f)| r.load(k, f)).sum() } else { 0.0 };
    let a_max = r.a.iter().flat_map(|a| a.iter().map(|v| v.abs())).fold(0.0, f64::max);
    let power = [p_min, force * force * a_max].into_iter().find(|v| v.is_normal()).unwrap_or(1.0);
    Scales { force, power }
}

/// The formulation of the module documentation (`Mode::Power`), or its torque-scale variant,
/// in the scales `sc`.
pub(super) fn build<D: DimName>(problem: &Problem, r: &Reduced<D>, sc: Scales, mode: Mode) -> Form
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let n_arms = r.n_arms();
    let s_col = n_arms * m;
    let n = if mode == Mode::TorqueScale { s_col + 1 } else { s_col };
    let mut rows = Rows::default();
    let mut soc_row = vec![None; n_arms];
    let mut torque_row = vec![None; n_arms];

    let phi = sc.force;
    // 1. Zero cone: sum_k g_k = alpha / phi (26), (30); g_k = 0 for zero caps.
    let zero_arms: Vec<usize> = (0..n_arms).filter(|&k| r.cap[k] == Some(0.0)).collect();
    push_balance_rows(&mut rows, r, phi, &zero_arms);

    // 2. Nonnegative cone: torque boxes, tau_k = d_k + J_k^T f_k (21), d_k = C_k - J_k^T o_k,
    //    each row divided by its limit: (phi / limit_j) (J_k^T g_k)_j <= 1 - d_k,j / limit_j.
    let first = rows.b.len();
    for (k, arm) in problem.arms().iter().enumerate() {
        let Some(limit) = &arm.torque_limit else { continue };
        torque_row[k] = Some(rows.b.len());
        let jac = &arm.jacobian;
        let offset = torque_offset(problem, r, k);
        for j in 0..arm.joints() {
            let (c, d) = (phi / limit[j], offset[j] / limit[j]);
            let (bu, bl) = match mode {
                Mode::Power => (1.0 - d, 1.0 + d),
                Mode::TorqueScale => (-d, d),
            };
            let up = rows.row(bu);
            let lo = rows.row(bl);
            for i in 0..m {
                rows.entry(up, k * m + i, c * jac[(i, j)]);
                rows.entry(lo, k * m + i, -c * jac[(i, j)]);
            }
            if mode == Mode::TorqueScale {
                rows.entry(up, s_col, -1.0);
                rows.entry(lo, s_col, -1.0);
            }
        }
    }
    if rows.b.len() > first {
        rows.cones.push(NonnegativeConeT(rows.b.len() - first));
    }

    // 3. Second-order cones, each divided by sqrt(cap_k): ||(phi / sqrt(cap_k)) L_k^T g_k||
    //    <= 1, i.e. (39).
    for k in 0..n_arms {
        let Some(cap) = r.cap[k] else { continue };
        if cap <= 0.0 {
            continue;
        }
        soc_row[k] = Some(rows.row(1.0));
        push_chol_rows(&mut rows, r, k, -phi / cap.sqrt());
        rows.cones.push(SecondOrderConeT(m + 1));
    }

    // Objective.
    let mut p = Triplets::default();
    let mut q = vec![0.0; n];
    match mode {
        Mode::Power => {
            // 1/2 x^T P x = sum_k f_k^T A_k f_k / power: P = blockdiag(2 A_k phi^2 / power),
            // upper triangle.
            let c = 2.0 * (phi / sc.power) * phi;
            for (k, a) in r.a.iter().enumerate() {
                for col in 0..m {
                    for row in 0..=col {
                        let v = c * a[(row, col)];
                        if v != 0.0 {
                            p.i.push(k * m + row);
                            p.j.push(k * m + col);
                            p.v.push(v);
                        }
                    }
                }
            }
        }
        Mode::TorqueScale => q[s_col] = 1.0,
    }
    Form {
        n_arms,
        n,
        p,
        q,
        rows,
        soc_row,
        torque_row,
    }
}
