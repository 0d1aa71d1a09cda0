//! Pure-force sections of the force ellipsoids at a power level: the arm's (5) and the
//! team's (19), (28) restricted to wrenches with zero moment. This is what a viewer draws in
//! force space (3-D for m = 6, the x-z plane for m = 3), e.g. the MCAP recorder's
//! `/viz/ellipsoids`.
//!
//! # Definitions
//! A wrench at `O` is `[force; moment]` (m = 6: `[fx, fy, fz, mx, my, mz]`; m = 3, planar:
//! `[fx, fz, my]`). The force rows are the first `r` ([`force_rows`]: 3 for m = 6, 2 for
//! m = 3). For an m x m quadratic form `Q` and a level `P > 0` the section is
//!
//! `{f in R^r : [f; 0]^T Q [f; 0] <= P} = {f : f^T Q_ff f <= P}`,
//!
//! `Q_ff` the top-left r x r block of `Q`; its semi-axes are `sqrt(P / eig(Q_ff))` along the
//! eigenvectors of `Q_ff`. It is a section (moment held at zero), not a projection: the
//! projection would use `((Q^-1)_ff)^-1`.
//!
//! - Arm k, [`arm_force_section`]: `Q = A_k = J_k W_k J_k^T` (27) ([`arm_matrix`]), the force
//!   ellipsoid (5) at power `P`: the pure equivalent forces `f_k` with `f_k^T A_k f_k <= P`.
//!   The offset `o_k` of the load-free torques is not included (the set shows directions of
//!   capability, not the operating point); for `C_k = 0` it is the set of pure forces the
//!   arm applies with power at most `P`.
//! - Team, [`team_force_section`]: `Q = M^-1`, `M = sum_k A_k^-1`, the team force ellipsoid
//!   (19) at total power `P`; by (28) the pure total equivalent forces the team produces with
//!   total power at most `P` under the optimal distribution (36).
//!
//! Units: forces in N (the force rows' unit) per the power's square root, as in the module
//! docs of `ellipsoid.rs`; the level in power units.

use nalgebra::DMatrix;

use super::Ellipsoid;
use crate::distributor::problem::Arm;

/// The number of force rows of a wrench of task dimension `m`: 3 for m = 6
/// (`[force; moment]`), 2 for m = 3 (planar `[fx, fz, my]`), `None` for any other m (no
/// force/moment split is defined).
pub fn force_rows(m: usize) -> Option<usize> {
    match m {
        6 => Some(3),
        3 => Some(2),
        _ => None,
    }
}

/// `A_k = J_k W_k J_k^T` (27), m x m, exactly symmetric (each entry summed once over the
/// joints, `sum_i J_ri w_i J_ci`, and mirrored). Units: (wrench unit)^-2 times power.
pub fn arm_matrix(arm: &Arm) -> DMatrix<f64> {
    let j = &arm.jacobian;
    let m = j.nrows();
    let mut a = DMatrix::<f64>::zeros(m, m);
    for r in 0..m {
        for c in 0..=r {
            let v: f64 = (0..arm.joints())
                .map(|i| j[(r, i)] * arm.weight_of(i) * j[(c, i)])
                .sum();
            a[(r, c)] = v;
            a[(c, r)] = v;
        }
    }
    a
}

/// The pure-force section `{f : [f; 0]^T q [f; 0] <= level}` of an m x m quadratic form `q`
/// (module docs), an r x r [`Ellipsoid`] with `r = force_rows(m)`. `None` when `q` is not
/// square of m = 3 or 6, its force block is not finite and positive definite, or `level` is
/// not finite and > 0.
pub fn force_section(q: &DMatrix<f64>, level: f64) -> Option<Ellipsoid> {
    if !q.is_square() {
        return None;
    }
    let r = force_rows(q.nrows())?;
    let block = q.view((0, 0), (r, r)).into_owned();
    Ellipsoid::from_quadratic_form(&block).ok()?.scaled(level)
}

/// Arm k's force ellipsoid (5) at power `level`, restricted to pure forces:
/// `{f : [f; 0]^T A_k [f; 0] <= level}` with `a_k = A_k` ([`arm_matrix`]). `None` as for
/// [`force_section`] (in particular for a singular force block or `level <= 0`).
pub fn arm_force_section(a_k: &DMatrix<f64>, level: f64) -> Option<Ellipsoid> {
    force_section(a_k, level)
}

/// The team force ellipsoid (19) at total power `level` (28), restricted to pure forces:
/// `{f : [f; 0]^T M^-1 [f; 0] <= level}`, `M = sum_k A_k^-1` from the arms' `A_k` (`a`, all
/// m x m). `None` when `a` is empty, the shapes differ, some `A_k` or `M` is not positive
/// definite (Cholesky fails), or as for [`force_section`].
pub fn team_force_section(a: &[DMatrix<f64>], level: f64) -> Option<Ellipsoid> {
    let m = a.first()?.nrows();
    let mut team = DMatrix::<f64>::zeros(m, m);
    for a_k in a {
        if a_k.shape() != (m, m) {
            return None;
        }
        team += a_k.clone().cholesky()?.inverse();
    }
    let m_inv = team.cholesky()?.inverse();
    force_section(&m_inv, level)
}
