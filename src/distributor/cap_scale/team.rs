//! [`scale`]: `s*` of every capped problem in O(N m^2) per Newton step (module doc of
//! `cap_scale.rs`), the treatment of the teams that the plain m-dimensional Newton does not
//! cover. Notation of `balanced.rs`: `p_k = P_k,max`, residuals `r_k` (`reduced.rs`), `rho =
//! max_k r_k / p_k` over the capped arms with `p_k > 0`, `s* >= rho`.
//!
//! - **No capped arm**: [`Scale::NoCaps`].
//! - **Zero caps** (`p_k = 0`): the arm must carry `f_k = 0`; with a residual beyond round-off
//!   (`1e-9` of its bias power, as `balanced.rs`) no scale suffices ([`Scale::Infinite`]);
//!   otherwise it leaves the team. An empty team with `alpha != 0`: infinite.
//! - **`alpha = 0`**, or an **uncapped arm** in the team: every capped arm carries `f_k = 0`
//!   (the uncapped arm takes `alpha` for free), so `s* = rho` exactly (regime (b) of
//!   `balanced.rs`).
//! - **One capped arm**: it carries `alpha`, `s* = (alpha^T A_k alpha + r_k) / p_k`.
//! - **Residuals** (`r_k > 0`): at the scale `t` the caps on `f_k^T A_k f_k` are
//!   `c_k(t) = t p_k - r_k`, and `t >= s*` iff the m-dimensional problem with caps `c(t)` is
//!   feasible at scale 1. At any `z` the certificate of `cap_scale.rs` gives `mu` with
//!   `c(t) . mu = 1` and `phi(mu)`; `mu / (p . mu)` is a point of the balanced dual, so
//!   `g(t) = (phi(mu) + r . mu) / (p . mu) <= s*` (weak duality), and its distribution gives
//!   `max_k (f_k^T A_k f_k + r_k) / p_k >= s*`. With `p . mu = (1 + r . mu) / t`,
//!   `g(t) = t (phi + r . mu) / (1 + r . mu)`: `g(t) > t` iff `phi > 1` iff `t < s*` (at the
//!   maximiser `z`), so the iteration `t <- g(t)` climbs monotonically to `s*` from below
//!   (from any `t > rho`, the first step lands at or below `s*`). With `r = 0` it is exact in
//!   one step (`g = phi(1)`), the covered case of `cap_scale.rs`. Where a step would not land
//!   above `rho`, the team without the arms `J` at ratio `rho` is tried at `t = rho` (regime
//!   (b): `s* = rho` when it meets ratio `rho`), else `t` bisects `(rho, upper)`.
//! - Stop when the bracket `[lower, upper]` closes to the tolerance; otherwise (iteration
//!   limit, no finite certificate) [`Scale::Failed`], and the caller decides (the dense
//!   balanced solve for N up to `DENSE_MAX_ARMS`).

use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::{Certified, bounds, maximiser};
use crate::distributor::reduced::Reduced;
use crate::distributor::status::Settings;

/// Relative size below which a residual `r_k` is round-off (as `balanced/solve.rs`).
const RESIDUAL_NOISE: f64 = 1e-9;
/// Outer iterations on `t` (each one m-dimensional Newton, warm-started).
const MAX_OUTER: usize = 60;

/// What [`scale`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Scale {
    /// No arm has a cap.
    NoCaps,
    /// No scale of the caps suffices (a zero cap with uncancellable bias power, or only
    /// zero-cap arms to carry a non-zero `alpha`).
    Infinite,
    /// `s*` with its bracket (`upper` is the value reported).
    Finite(Certified),
    /// The bracket did not close to the tolerance (numerical trouble): no certified value.
    Failed,
}

/// `s*` of any problem, linear in N (module doc).
pub(crate) fn scale<D: DimName>(r: &Reduced<D>, settings: &Settings) -> Scale
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    if r.cap.iter().all(Option::is_none) {
        return Scale::NoCaps;
    }
    let tol = settings.tolerance;
    // P_k,max = c_k + r_k (reduced.rs); 0 for uncapped arms.
    let pmax: Vec<f64> = (0..n).map(|k| r.cap[k].map_or(0.0, |c| (c + r.residual[k]).max(0.0))).collect();
    let zero_cap = |k: usize| r.cap[k].is_some() && pmax[k] <= 0.0;
    let real_residual = |k: usize| r.residual[k] > RESIDUAL_NOISE * (r.residual[k] + r.load(k, &r.offset[k]));
    if (0..n).any(|k| zero_cap(k) && real_residual(k)) {
        return Scale::Infinite;
    }
    let team: Vec<usize> = (0..n).filter(|&k| !zero_cap(k)).collect();
    let capped: Vec<usize> = team.iter().copied().filter(|&k| r.cap[k].is_some()).collect();
    let rho = capped.iter().map(|&k| r.residual[k] / pmax[k]).fold(0.0, f64::max);
    let exact = |s: f64| Scale::Finite(Certified { lower: s, upper: s, iterations: 0 });
    if r.alpha.iter().all(|&a| a == 0.0) {
        return exact(rho);
    }
    if team.is_empty() {
        return Scale::Infinite;
    }
    if capped.len() < team.len() {
        return exact(rho);
    }
    if team.len() == 1 {
        let k = team[0];
        return exact((r.load(k, &r.alpha) + r.residual[k]) / pmax[k]);
    }
    let caps_at = |t: f64, drop: f64, caps: &mut Vec<f64>| {
        caps.clear();
        caps.extend((0..n).map(|k| {
            let c = if zero_cap(k) { 0.0 } else { t * pmax[k] - r.residual[k] };
            // Arms at ratio >= drop carry nothing (regime (b) test); round-off negatives too.
            if c <= 0.0 || r.residual[k] >= drop * pmax[k] { 0.0 } else { c }
        }));
    };
    let mut caps = Vec::with_capacity(n);
    let (mut lower, mut upper) = (rho, f64::INFINITY);
    let mut iterations = 0;
    let mut z: Option<OVector<f64, D>> = None;
    // Start: t = 1 (exact in one step when r = 0), or above rho.
    let mut t = if rho > 0.0 { (2.0 * rho).max(1.0) } else { 1.0 };
    let mut tried_b = false;
    for _ in 0..MAX_OUTER {
        caps_at(t, f64::INFINITY, &mut caps);
        let Some((zt, it)) = maximiser(r, &caps, z.as_ref(), settings) else { return Scale::Failed };
        iterations += it;
        let Some(b) = bounds(r, &caps, &pmax, &zt) else { return Scale::Failed };
        z = Some(zt);
        upper = upper.min(b.ratio);
        let g = t * (b.phi + b.mu_r) / (1.0 + b.mu_r);
        if g.is_finite() {
            lower = lower.max(g);
        }
        if upper - lower <= tol * upper {
            return Scale::Finite(Certified { lower, upper, iterations });
        }
        if lower > rho * (1.0 + 1e-12) && lower > t {
            t = lower; // climbs monotonically to s*
            continue;
        }
        if !tried_b && rho > 0.0 {
            // Regime (b): does the team without J (the arms at ratio rho) meet ratio rho?
            tried_b = true;
            caps_at(rho, rho * (1.0 - tol), &mut caps);
            if caps.iter().any(|&c| c > 0.0)
                && let Some((zb, it)) = maximiser(r, &caps, None, settings)
            {
                iterations += it;
                if let Some(b) = bounds(r, &caps, &pmax, &zb) {
                    upper = upper.min(b.ratio);
                    if upper - lower <= tol * upper {
                        return Scale::Finite(Certified { lower, upper, iterations });
                    }
                }
            }
        }
        // Bisect (max(lower, rho), upper) (t >= s* when the step did not climb).
        let hi = upper.min(t);
        t = 0.5 * (lower.max(rho) + hi);
    }
    Scale::Failed
}
