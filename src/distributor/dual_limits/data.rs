//! The torque-limited problem in scaled variables (module docs of `dual_limits.rs`,
//! "Scaling"): per arm the scaled `A_k`, the scaled effective cap and the torque rows, all
//! O(1) whatever the units; and the conversions of a solution back to the crate's variables.

use nalgebra::{DVector, DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

use crate::distributor::problem::Problem;
use crate::distributor::reduced::Reduced;

/// One torque row `g^T x <= 1 + b0` (normal mode) or `g^T x - s <= b0` (scale mode):
/// `+-(phi / t_j) (J_k^T x)_j` against the limit `t_j` (N m), `b0 = -+ d_j / t_j`.
#[derive(Debug, Clone)]
pub(crate) struct Row<D: DimName>
where
    DefaultAllocator: Allocator<D>,
{
    /// `+-(phi / t_j) J_k[.., j]` (m, dimensionless).
    pub g: OVector<f64, D>,
    /// `-d_j / t_j` (upper row) or `+d_j / t_j` (lower row), dimensionless.
    pub b0: f64,
    /// Joint index j.
    pub joint: usize,
    /// True for `tau_j <= t_j`, false for `-tau_j <= t_j`.
    pub upper: bool,
}

/// The scaled problem: minimise `sum_k x_k^T Ah_k x_k` s.t. `sum_k x_k = beta`,
/// `x_k^T Ah_k x_k <= ch_k` (capped arms), rows (arms with limits); `x_k = f_k / phi`.
/// Arms with a zero effective cap (`pinned`) are fixed at `x_k = 0` and carry no variables.
#[derive(Debug, Clone)]
pub(crate) struct Limited<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// Force scale (N or N m): `f = phi x`.
    pub phi: f64,
    /// Power scale ((N m)^2 with unit weights): objective `= pi * scaled objective`.
    pub pi: f64,
    /// `Ah_k = A_k phi^2 / pi`.
    pub a: Vec<OMatrix<f64, D, D>>,
    /// `Ah_k^-1 = A_k^-1 pi / phi^2` (from the reduction's `A_k^-1`: Newton needs no
    /// factorisation of its own).
    pub a_inv: Vec<OMatrix<f64, D, D>>,
    /// `ch_k = c_k / pi` for capped arms with a positive effective cap.
    pub cap: Vec<Option<f64>>,
    /// Torque rows per arm (two per limited joint, upper then lower; empty without limits).
    pub rows: Vec<Vec<Row<D>>>,
    /// The torque limits per arm and joint (N m), for the multiplier conversion.
    pub limit: Vec<Vec<f64>>,
    /// `beta = alpha / phi`.
    pub beta: OVector<f64, D>,
    /// Arms fixed at `x_k = 0` (effective cap at most `tol * P_k,max`).
    pub pinned: Vec<bool>,
    /// `d_k = C_k - J_k^T o_k` per arm (N m): `tau_k = d_k + J_k^T f_k` (21).
    pub d: Vec<Vec<f64>>,
}

impl<D: DimName> Limited<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// An empty problem (no arms), to be filled by [`Limited::rebuild`].
    pub fn empty() -> Self {
        Limited {
            phi: 1.0,
            pi: 1.0,
            a: Vec::new(),
            a_inv: Vec::new(),
            cap: Vec::new(),
            rows: Vec::new(),
            limit: Vec::new(),
            beta: OVector::<f64, D>::zeros(),
            pinned: Vec::new(),
            d: Vec::new(),
        }
    }

    /// Build from the problem and its reduction, in place (every buffer reused: nothing is
    /// allocated once this value has held a problem of the same shape). `f_ref` (N forces,
    /// e.g. the cap-only optimum) sets the force scale `phi = max_k |f_k|` (else `|alpha|`,
    /// else 1) and `pi = sum_k f_k^T A_k f_k` (else `phi^2 max_k |A_k|`, else 1).
    pub fn rebuild(&mut self, problem: &Problem, r: &Reduced<D>, f_ref: &[OVector<f64, D>], tol: f64) {
        let n = r.n_arms();
        let mut phi = f_ref.iter().map(|f| f.amax()).fold(0.0, f64::max);
        if !(phi > 0.0 && phi.is_finite()) {
            phi = r.alpha.amax();
        }
        if !(phi > 0.0 && phi.is_finite()) {
            phi = 1.0;
        }
        let mut pi: f64 = (0..n.min(f_ref.len())).map(|k| r.load(k, &f_ref[k])).sum();
        if !(pi > 0.0 && pi.is_finite()) {
            pi = phi * phi * r.a.iter().map(|a| a.amax()).fold(0.0, f64::max);
        }
        if !(pi > 0.0 && pi.is_finite()) {
            pi = 1.0;
        }
        let s2 = phi * phi / pi;
        self.phi = phi;
        self.pi = pi;
        // In place (a fresh matrix per arm and a copy into the list cost 3x as much).
        self.a.resize_with(n, OMatrix::<f64, D, D>::zeros);
        for (dst, src) in self.a.iter_mut().zip(&r.a) {
            for (d, s) in dst.as_mut_slice().iter_mut().zip(src.as_slice()) {
                *d = s * s2;
            }
        }
        // (Products with reciprocals here and below: a division costs 5-20 times a product,
        // and this runs on every control step.)
        let inv_s2 = 1.0 / s2;
        self.a_inv.resize_with(n, OMatrix::<f64, D, D>::zeros);
        for (dst, src) in self.a_inv.iter_mut().zip(&r.a_inv) {
            for (d, s) in dst.as_mut_slice().iter_mut().zip(src.as_slice()) {
                *d = s * inv_s2;
            }
        }
        self.beta.copy_from(&r.alpha);
        self.beta /= phi;
        self.cap.clear();
        self.pinned.clear();
        self.rows.resize_with(n, Vec::new);
        self.limit.resize_with(n, Vec::new);
        self.d.resize_with(n, Vec::new);
        for (k, arm) in problem.arms().iter().enumerate() {
            let pmax = r.cap[k].map_or(0.0, |c| c + r.residual[k]);
            let pinned = r.cap[k].is_some_and(|c| c <= tol * pmax);
            self.pinned.push(pinned);
            self.cap.push(r.cap[k].filter(|_| !pinned).map(|c| c / pi));
            // Column j of the m x n_k Jacobian is `jac[j m..(j + 1) m]` (column-major).
            let m = D::DIM;
            let jac = arm.jacobian.as_slice();
            let offset = r.offset[k].as_slice();
            let d = &mut self.d[k];
            d.clear();
            d.extend(jac.chunks_exact(m).zip(arm.bias.iter()).map(|(col, b)| b - col.iter().zip(offset).map(|(j, o)| j * o).sum::<f64>()));
            let rows = &mut self.rows[k];
            let limit = &mut self.limit[k];
            limit.clear();
            match &arm.torque_limit {
                Some(lim) => {
                    // Rows rewritten in place: upper (2 j), lower (2 j + 1).
                    let blank = || Row { g: OVector::<f64, D>::zeros(), b0: 0.0, joint: 0, upper: true };
                    rows.resize_with(2 * lim.len(), blank);
                    for (j, ((col, (&t, &dj)), pair)) in jac.chunks_exact(m).zip(lim.iter().zip(d.iter())).zip(rows.chunks_exact_mut(2)).enumerate() {
                        let [up, lo] = pair else { continue };
                        let inv_t = 1.0 / t;
                        let scale = phi * inv_t;
                        for ((gu, gl), x) in up.g.iter_mut().zip(lo.g.iter_mut()).zip(col) {
                            let v = x * scale;
                            *gu = v;
                            *gl = -v;
                        }
                        let b = dj * inv_t;
                        (up.b0, up.joint, up.upper) = (-b, j, true);
                        (lo.b0, lo.joint, lo.upper) = (b, j, false);
                    }
                    limit.extend(lim.iter().copied());
                }
                None => rows.clear(),
            }
        }
    }

    /// Number of arms (pinned included).
    pub fn n_arms(&self) -> usize {
        self.a.len()
    }

    /// Normal-mode row value `g^T x - 1 - b0` (<= 0 when the limit holds).
    pub fn row_value(row: &Row<D>, x: &OVector<f64, D>) -> f64 {
        row.g.dot(x) - 1.0 - row.b0
    }

    /// `x^T Ah_k x` (the scaled load of arm k).
    pub fn load(&self, k: usize, x: &OVector<f64, D>) -> f64 {
        (&self.a[k] * x).dot(x)
    }

    /// Largest `|tau_k,j| / t_k,j` of the pinned arms (`x_k = 0`: `tau_k = d_k`), 0 if none.
    pub fn pinned_torque_ratio(&self) -> f64 {
        let mut s: f64 = 0.0;
        for k in 0..self.n_arms() {
            if self.pinned[k] {
                for (d, t) in self.d[k].iter().zip(&self.limit[k]) {
                    s = s.max(d.abs() / t);
                }
            }
        }
        s
    }
}

/// A point of the scaled problem with its multipliers (stationarity
/// `2 (1 + l_k) Ah_k x_k + nu + sum_i mu_i g_i = 0`, rows of arm k).
#[derive(Debug, Clone)]
pub(crate) struct Point<D: DimName>
where
    DefaultAllocator: Allocator<D>,
{
    /// `x_k` (N, zero for pinned arms).
    pub x: Vec<OVector<f64, D>>,
    /// Scaled multiplier of the balance `sum x = beta`.
    pub nu: OVector<f64, D>,
    /// Cap multipliers `l_k` (N; equal to the crate's `lambda_k`).
    pub l: Vec<f64>,
    /// Row multipliers per arm (one per row of `Limited::rows[k]`, >= 0).
    pub mu: Vec<Vec<f64>>,
}

impl<D: DimName> Point<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// An empty point (no arms), to be filled by [`Point::set_from_forces`] or
    /// [`Point::assign`].
    pub fn empty() -> Self {
        Point { x: Vec::new(), nu: OVector::<f64, D>::zeros(), l: Vec::new(), mu: Vec::new() }
    }

    /// The point of the crate's forces `f` (multipliers zero but `nu` from `nu_f`, the
    /// crate's balance multiplier, and `lambda`), written in place (buffers reused).
    pub fn set_from_forces(&mut self, lp: &Limited<D>, f: &[OVector<f64, D>], nu_f: Option<&OVector<f64, D>>, lambda: &[f64]) {
        let n = lp.n_arms();
        self.x.clear();
        self.x.extend(f.iter().map(|f| f / lp.phi));
        match nu_f {
            Some(nu) => {
                self.nu.copy_from(nu);
                self.nu *= lp.phi / lp.pi;
            }
            None => self.nu.fill(0.0),
        }
        self.l.clear();
        self.l.extend((0..n).map(|k| if lp.cap[k].is_some() { lambda.get(k).copied().unwrap_or(0.0).max(0.0) } else { 0.0 }));
        self.mu.resize_with(n, Vec::new);
        for (mu, rows) in self.mu.iter_mut().zip(&lp.rows) {
            mu.clear();
            mu.resize(rows.len(), 0.0);
        }
    }

    /// `self = other`, reusing every buffer (a derived `clone_from` would reallocate).
    pub fn assign(&mut self, other: &Self) {
        self.x.clone_from(&other.x);
        self.nu.copy_from(&other.nu);
        self.l.clone_from(&other.l);
        self.mu.resize_with(other.mu.len(), Vec::new);
        for (a, b) in self.mu.iter_mut().zip(&other.mu) {
            a.clone_from(b);
        }
    }

    /// Re-express the point from the scales `(phi0, pi0)` in `(phi, pi)` (the same forces and
    /// crate multipliers: `x = f / phi`, `nu = nu_crate phi / pi`, `mu = mu_crate t / pi`,
    /// `l` unchanged).
    pub fn rescale(&mut self, phi0: f64, pi0: f64, phi: f64, pi: f64) {
        let sx = phi0 / phi;
        for x in &mut self.x {
            *x *= sx;
        }
        self.nu *= (pi0 / phi0) * (phi / pi);
        let smu = pi0 / pi;
        for mu in self.mu.iter_mut().flatten() {
            *mu *= smu;
        }
    }

    /// `self = 2 self - prev` in every entry (linear extrapolation from `prev` through
    /// `self`, both in the same scales and shape).
    pub fn extrapolate_from(&mut self, prev: &Self) {
        for (x, x0) in self.x.iter_mut().zip(&prev.x) {
            *x *= 2.0;
            *x -= x0;
        }
        self.nu *= 2.0;
        self.nu -= &prev.nu;
        for (l, l0) in self.l.iter_mut().zip(&prev.l) {
            *l = 2.0 * *l - l0;
        }
        for (mu, mu0) in self.mu.iter_mut().zip(&prev.mu) {
            for (a, b) in mu.iter_mut().zip(mu0) {
                *a = 2.0 * *a - b;
            }
        }
    }

    /// The crate's forces `f_k = phi x_k`.
    pub fn forces(&self, lp: &Limited<D>) -> Vec<OVector<f64, D>> {
        self.x.iter().map(|x| x * lp.phi).collect()
    }

    /// [`Point::forces`] into `f` (buffer reused).
    pub fn forces_into(&self, lp: &Limited<D>, f: &mut Vec<OVector<f64, D>>) {
        f.clear();
        f.extend(self.x.iter().map(|x| x * lp.phi));
    }

    /// The crate's balance multiplier `nu = (pi / phi) nu_hat`.
    pub fn nu_crate(&self, lp: &Limited<D>) -> OVector<f64, D> {
        &self.nu * (lp.pi / lp.phi)
    }

    /// The crate's signed torque multipliers per arm and joint (`mu+ - mu-`, power per unit
    /// torque: `pi mu_row / t_j`); n_k zeros for arms without limits. Written into `out`,
    /// whose vectors are reused when their lengths match.
    pub fn torque_multipliers_into(&self, lp: &Limited<D>, problem: &Problem, out: &mut Option<Vec<DVector<f64>>>) {
        let v = zero_torque_multipliers(problem, out);
        for (((vk, rows), mus), limit) in v.iter_mut().zip(&lp.rows).zip(&self.mu).zip(&lp.limit) {
            for (row, mu) in rows.iter().zip(mus) {
                let s = if row.upper { 1.0 } else { -1.0 };
                vk[row.joint] += s * lp.pi * mu / limit[row.joint];
            }
        }
    }
}

/// Set `out` to `Some` of n_k zeros per arm, reusing its vectors where their lengths match.
pub(crate) fn zero_torque_multipliers<'a>(problem: &Problem, out: &'a mut Option<Vec<DVector<f64>>>) -> &'a mut Vec<DVector<f64>> {
    let v = out.get_or_insert_with(Vec::new);
    let arms = problem.arms();
    v.truncate(arms.len());
    for (k, a) in arms.iter().enumerate() {
        if k == v.len() {
            v.push(DVector::zeros(a.joints()));
        } else if v[k].len() != a.joints() {
            v[k] = DVector::zeros(a.joints());
        } else {
            v[k].as_mut_slice().fill(0.0);
        }
    }
    v
}
