//! `s*` (THEORY.md "Feasibility") by Newton in the m task-space variables instead of the N
//! balanced multipliers of `balanced.rs`, for the common case: every arm capped with
//! `p_k = P_k,max > 0` and no residual power (`r_k = 0`, as for `n_k = m`), `alpha != 0`,
//! N >= 2. Each step costs O(N m^2 + m^3) instead of O(N^2 m + N^3); the answer carries the
//! same certificate as the balanced solve, so `s*` agrees with it to the tolerance.
//!
//! **Reduction to m variables.** With `r = 0` the balanced dual (`balanced.rs`) is
//! `s* = max { phi(mu) : mu >= 0, p . mu = 1 }`, `phi(mu) = alpha^T M(mu)^-1 alpha`,
//! `M(mu) = sum_k A_k^-1 / mu_k`. For positive definite `M`,
//! `alpha^T M^-1 alpha = max_z 2 alpha . z - z^T M z`, so with `q_k(z) = z^T A_k^-1 z`
//! `s* = max_z [2 alpha . z - min_mu sum_k q_k / mu_k]`, and by Cauchy-Schwarz
//! (`(sum q_k / mu_k)(sum p_k mu_k) >= (sum sqrt(p_k q_k))^2`, equality at
//! `mu_k = sqrt(q_k / p_k) / h`):
//!
//! `s* = max_z F(z)`, `F(z) = 2 alpha . z - h(z)^2`, `h(z) = sum_k sqrt(p_k q_k(z))`.
//!
//! `h` is a norm (a sum of the norms `sqrt(p_k) ||z||_{A_k^-1}`), the support function of
//! the Minkowski sum of the cap ellipsoids `{f : f^T A_k f <= p_k}`: this is the statement
//! that `alpha` lies in `sqrt(t)` times that sum iff `t >= s*` (THEORY.md), and
//! `s* = (max_z alpha . z / h(z))^2` (the support-function bound of `tests/distributor/balanced.rs`).
//!
//! **Derivatives.** With `w_k = A_k^-1 z`, `e_k = sqrt(p_k / q_k)`: `grad h = g = sum_k e_k
//! w_k`, `hess h = S = sum_k e_k (A_k^-1 - w_k w_k^T / q_k)` (positive semidefinite, null
//! along `z`), so `grad F = 2 (alpha - h g)` and `-hess F = 2 (g g^T + h S)`, positive
//! definite for `z != 0` (`g . z = h > 0` covers the null direction of `S`): `F` is strictly
//! concave with one maximiser. Newton `d = (g g^T + h S)^-1 (alpha - h g)` with Armijo
//! backtracking, from the unconstrained `z0 = M^-1 alpha` (36) scaled to the best multiple
//! (`c = alpha . z0 / h(z0)^2`). Stop after a full step below `1e-9 |z|` (quadratic
//! convergence: the error is then at round-off) or when the predicted gain `grad F . d` is
//! below `1e-14 F` (round-off of `F`).
//!
//! **Certificate** (as `balanced.rs`): at `mu_k = 1 / (e_k h)` (so `p . mu = 1`),
//! `z' = M(mu)^-1 alpha` gives the distribution `f_k = A_k^-1 z' / mu_k` (it sums to
//! `alpha`) and `g(mu) = alpha . z' <= s* <= max_k f_k^T A_k f_k / p_k`. The bracket is
//! returned when its relative width is within the tolerance (the balanced solve's stopping
//! rule), otherwise `None` and the caller solves the balanced problem. Both ends are valid
//! bounds at *any* `z`, converged or not: the certificate never overstates its precision.
//!
//! **Every other team** (`cap_scale/team.rs`, [`scale`]): uncapped arms, zero caps,
//! residual power `r_k > 0` (redundant arms or weights), `alpha = 0`, N = 1, all in O(N m^2)
//! per Newton step as well. The Newton above runs on *effective* caps `c_k >= 0` (an arm with
//! `c_k = 0` carries `f_k = 0`), which is what the outer iteration of `team.rs` needs.

use nalgebra::{DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

use super::closed_form::mat_vec;
use super::reduced::Reduced;
use super::spd;
use super::status::Settings;

mod team;

pub(crate) use team::{Scale, scale};

/// `s*` with its certificate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Certified {
    /// `g(mu) <= s*`, dimensionless.
    pub lower: f64,
    /// `max_k P_k / P_k,max >= s*` of a distribution that meets `sum f = alpha`: the value
    /// reported as `s*` (as `balanced.rs` reports the upper end).
    pub upper: f64,
    /// Newton steps.
    pub iterations: usize,
}

/// Armijo sufficient-increase fraction.
const ARMIJO: f64 = 1e-4;
/// Relative step below which Newton has converged.
const STEP_TOL: f64 = 1e-9;
/// Relative predicted gain `grad F . d / F` below which Newton has converged (round-off).
const FLAT: f64 = 1e-14;

/// `h(z)`, `g = grad h` and the lower triangle of `S = hess h` (column-major) at a point.
struct Point<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    h: f64,
    g: OVector<f64, D>,
    s: OMatrix<f64, D, D>,
}

/// [`Point`] at `z` in one pass over the arms (module doc), `p_k` = `caps[k]` (>= 0; an arm
/// with 0 adds nothing). `None` when a value is not finite or `h = 0`.
fn point<D: DimName>(r: &Reduced<D>, caps: &[f64], z: &OVector<f64, D>) -> Option<Point<D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let mut h = 0.0;
    let mut g = OVector::<f64, D>::zeros();
    let mut s = OMatrix::<f64, D, D>::zeros();
    let mut w = OVector::<f64, D>::zeros();
    for (ai, &cap) in r.a_inv.iter().zip(caps) {
        if cap <= 0.0 {
            continue;
        }
        mat_vec(ai, z, &mut w);
        let q = z.dot(&w);
        let e = (cap / q).sqrt();
        h += e * q; // sqrt(p_k q_k)
        let c = e / q;
        let (gs, ws, ss, bs) = (&mut g.as_mut_slice()[..m], &w.as_slice()[..m], &mut s.as_mut_slice()[..m * m], &ai.as_slice()[..m * m]);
        for (gi, wi) in gs.iter_mut().zip(ws) {
            *gi += e * wi; // g += e_k w_k
        }
        spd::unroll!(j in 0..m => {
            let cj = c * ws[j];
            for i in j..m {
                ss[j * m + i] += e * bs[j * m + i] - cj * ws[i]; // S += e_k (A_k^-1 - w_k w_k^T / q_k)
            }
        });
    }
    (h.is_finite() && h > 0.0).then_some(Point { h, g, s })
}

/// The maximiser `z` of `F(z) = 2 alpha . z - h(z)^2` (module doc) for the effective caps
/// `caps` (N entries >= 0, at least one > 0), by Newton from `start` (or from the
/// unconstrained `z0 = M^-1 alpha` (36)), scaled to the best multiple along it. Returns the
/// last iterate and the Newton steps; `None` when no finite iterate exists (then the caller
/// has no certificate). A non-converged iterate is still a valid point for [`bounds`].
fn maximiser<D: DimName>(
    r: &Reduced<D>,
    caps: &[f64],
    start: Option<&OVector<f64, D>>,
    settings: &Settings,
) -> Option<(OVector<f64, D>, usize)>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let mut z = match start {
        Some(z) => z.clone(),
        None => {
            // z0 = M^-1 alpha (36).
            let mut m_total = OMatrix::<f64, D, D>::zeros();
            for ai in &r.a_inv {
                m_total += ai;
            }
            let mut z = r.alpha.clone();
            if !spd::solve_spd_mut(&m_total, &mut z) {
                return None;
            }
            z
        }
    };
    // Scale to the maximiser c = alpha . z / h(z)^2 of F along z; h is homogeneous of degree
    // 1, so h(c z) = c h(z), g(c z) = g(z), S(c z) = S(z) / c.
    let mut cur = point(r, caps, &z)?;
    let c = r.alpha.dot(&z) / (cur.h * cur.h);
    if !(c > 0.0 && c.is_finite()) {
        return None;
    }
    z *= c;
    cur.h *= c;
    cur.s /= c;
    let max_it = settings.max_iterations.min(100);
    let mut it = 0;
    loop {
        let f = 2.0 * r.alpha.dot(&z) - cur.h * cur.h;
        // Newton: (g g^T + h S) d = alpha - h g (lower triangles).
        let mut k_mat = &cur.s * cur.h;
        {
            let (ks, gs) = (&mut k_mat.as_mut_slice()[..m * m], &cur.g.as_slice()[..m]);
            spd::unroll!(j in 0..m => {
                for i in j..m {
                    ks[j * m + i] += gs[i] * gs[j];
                }
            });
        }
        let mut rhs = r.alpha.clone();
        rhs.axpy(-cur.h, &cur.g, 1.0);
        let mut d = rhs.clone();
        if !spd::solve_spd_mut(&k_mat, &mut d) {
            return Some((z, it));
        }
        let slope = 2.0 * rhs.dot(&d); // grad F . d
        if !(slope >= 0.0 && f.is_finite()) {
            return Some((z, it));
        }
        it += 1;
        // Near the maximum the predicted gain F* - F ~ slope / 2 is at the round-off of F
        // (the step itself may not shrink further along the flattest direction of F, where
        // it does not change F): take the full step and stop.
        if slope <= FLAT * f.abs() {
            let mut trial = z.clone();
            trial += d;
            if point(r, caps, &trial).is_some() {
                z = trial;
            }
            return Some((z, it));
        }
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..60 {
            let mut trial = z.clone();
            trial.axpy(t, &d, 1.0);
            if let Some(next) = point(r, caps, &trial) {
                let ft = 2.0 * r.alpha.dot(&trial) - next.h * next.h;
                if ft >= f + ARMIJO * t * slope {
                    z = trial;
                    cur = next;
                    accepted = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !accepted || (t == 1.0 && d.amax() <= STEP_TOL * z.amax()) || it >= max_it {
            return Some((z, it));
        }
    }
}

/// The certificate at a point `z` (module doc), for the effective caps `caps` (as in
/// [`maximiser`]) of the cap scale `t` (`caps[k] = t p_k - r_k` for the arms in the team).
#[derive(Debug, Clone, Copy)]
struct Bounds {
    /// `phi(mu) = alpha . z'` at `mu_k = 1 / (e_k h)` (`sum_k mu_k caps_k = 1`): a lower bound
    /// on the smallest scale of `caps` that is feasible.
    phi: f64,
    /// `max_k f_k^T A_k f_k / caps_k` of the distribution `f_k = A_k^-1 z' / mu_k` (which sums
    /// to `alpha`; arms with `caps_k = 0` carry `f_k = 0`): an upper bound on that scale.
    load_ratio: f64,
    /// `max_k (f_k^T A_k f_k + r_k) / p_k` of that distribution over the arms with `p_k > 0`:
    /// an upper bound on `s*`.
    ratio: f64,
    /// `sum_k mu_k r_k` (meaningful when every `caps_k > 0`).
    mu_r: f64,
}

fn bounds<D: DimName>(r: &Reduced<D>, caps: &[f64], pmax: &[f64], z: &OVector<f64, D>) -> Option<Bounds>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let (n, m) = (r.n_arms(), D::DIM);
    // M(mu) = sum_k e_k h A_k^-1 = h T, T = sum e_k A_k^-1.
    let mut q = vec![0.0; n];
    let mut e = vec![0.0; n];
    let mut h = 0.0;
    let mut t_mat = OMatrix::<f64, D, D>::zeros();
    let mut w = OVector::<f64, D>::zeros();
    for (k, ai) in r.a_inv.iter().enumerate() {
        if caps[k] <= 0.0 {
            continue;
        }
        mat_vec(ai, z, &mut w);
        q[k] = z.dot(&w);
        e[k] = (caps[k] / q[k]).sqrt();
        h += e[k] * q[k];
        let (ts, bs) = (&mut t_mat.as_mut_slice()[..m * m], &ai.as_slice()[..m * m]);
        let ek = e[k];
        spd::unroll!(j in 0..m => {
            for i in j..m {
                ts[j * m + i] += ek * bs[j * m + i];
            }
        });
    }
    let mut zc = r.alpha.clone();
    if !h.is_finite() || h <= 0.0 || !spd::solve_spd_mut(&(t_mat * h), &mut zc) {
        return None;
    }
    let phi = r.alpha.dot(&zc); // phi(mu)
    let (mut load_ratio, mut ratio, mut mu_r) = (0.0f64, 0.0f64, 0.0);
    for k in 0..n {
        let load = if caps[k] > 0.0 {
            mat_vec(&r.a_inv[k], &zc, &mut w);
            // f_k^T A_k f_k = q_k(z') / mu_k^2 = (e_k h)^2 q_k(z'), and / caps_k = h^2 q_k(z') / q_k(z)
            let lr = h * h * zc.dot(&w) / q[k];
            load_ratio = load_ratio.max(lr);
            let mu = 1.0 / (e[k] * h);
            mu_r += mu * r.residual[k];
            lr * caps[k]
        } else {
            0.0
        };
        if pmax[k] > 0.0 {
            ratio = ratio.max((load + r.residual[k]) / pmax[k]);
        }
    }
    let ok = [phi, load_ratio, ratio].iter().all(|x| x.is_finite());
    ok.then_some(Bounds { phi, load_ratio, ratio, mu_r })
}

/// `s*` by Newton on `F(z)` (module doc) when the problem is of the covered kind (every arm
/// capped with a positive cap, `r_k = 0`, `alpha != 0`, N >= 2) and the certificate closes
/// to `settings.tolerance`; `None` otherwise (then solve the balanced problem).
pub(crate) fn certified<D: DimName>(r: &Reduced<D>, settings: &Settings) -> Option<Certified>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    let covered = n >= 2
        && r.cap.iter().all(|c| c.is_some_and(|c| c > 0.0 && c.is_finite()))
        && r.residual.iter().all(|&x| x == 0.0)
        && r.alpha.iter().any(|&a| a != 0.0);
    if !covered {
        return None;
    }
    let caps: Vec<f64> = r.cap.iter().map(|c| c.unwrap_or(0.0)).collect();
    let (z, iterations) = maximiser(r, &caps, None, settings)?;
    let b = bounds(r, &caps, &caps, &z)?;
    let (lower, upper) = (b.phi, b.load_ratio);
    (upper - lower <= settings.tolerance * upper).then_some(Certified { lower, upper, iterations })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributor::balanced;
    use crate::distributor::dual::Phi;
    use crate::distributor::problem::{Arm, Problem};
    use nalgebra::{DMatrix, DVector, U3, U6};

    /// A seeded team of n_k = m arms with caps at `frac` of a unit share.
    fn problem(seed: u64, n: usize, m: usize, frac: &[f64]) -> Problem {
        let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut rnd = move || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let arms = (0..n)
            .map(|k| {
                let j = DMatrix::from_fn(m, m, |a, b| rnd() + if a == b { 2.0 } else { 0.0 });
                let c = DVector::from_fn(m, |_, _| 3.0 * rnd());
                Arm::new(format!("a{k}"), j, c).with_power_cap(frac[k % frac.len()] * (1.0 + rnd().abs()))
            })
            .collect();
        Problem::new(DVector::from_fn(m, |_, _| 10.0 * rnd()), arms).unwrap()
    }

    fn full<D: DimName>(r: &Reduced<D>, s: &Settings) -> (f64, f64)
    where
        DefaultAllocator: Allocator<D, D> + Allocator<D>,
    {
        let mut ev = Phi::new(r.n_arms());
        let b = balanced::solve_with(r, s, &mut ev, None).unwrap();
        (b.lower, b.scale)
    }

    /// Against the full balanced solve, feasible and infeasible, m = 6 and 3, N up to 64.
    #[test]
    fn matches_the_balanced_solve() {
        let s = Settings::default();
        let mut worst: f64 = 0.0;
        for seed in 0..40u64 {
            for &n in &[2usize, 3, 5, 8, 17, 64] {
                let fracs: &[&[f64]] = &[&[1.0], &[20.0, 200.0, 50.0], &[0.05, 1e3], &[1e4]];
                let frac = fracs[(seed % 4) as usize];
                let p6 = problem(seed, n, 6, frac);
                let r6 = Reduced::<U6>::new(&p6, 1e8).unwrap();
                let c = certified(&r6, &s).expect("covered and certified");
                let (lo, up) = full(&r6, &s);
                // (At convergence the ends meet up to round-off, either way round.)
                assert!((c.upper - c.lower).abs() <= 1e-10 * c.upper, "{c:?}");
                // Both brackets contain s* (up to round-off): they overlap.
                assert!(c.lower <= up * (1.0 + 1e-12) && lo <= c.upper * (1.0 + 1e-12), "{c:?} {lo} {up} seed {seed} n {n}");
                worst = worst.max((c.upper - up).abs() / up);
                let p3 = problem(seed + 1000, n, 3, frac);
                let r3 = Reduced::<U3>::new(&p3, 1e8).unwrap();
                let c = certified(&r3, &s).expect("covered and certified");
                let (_, up) = full(&r3, &s);
                worst = worst.max((c.upper - up).abs() / up);
            }
        }
        assert!(worst <= 1e-9, "largest relative difference {worst:e}");
    }

    /// Outside the covered case the caller must solve the balanced problem.
    #[test]
    fn declines_uncovered_problems() {
        let s = Settings::default();
        let p = problem(7, 3, 6, &[1.0]);
        let mut arms = p.arms().to_vec();
        arms[1] = Arm::new("a1", arms[1].jacobian.clone(), arms[1].bias.clone());
        let uncapped = Problem::new(p.object_wrench().clone(), arms).unwrap();
        assert!(certified(&Reduced::<U6>::new(&uncapped, 1e8).unwrap(), &s).is_none());
        let one = Problem::new(p.object_wrench().clone(), p.arms()[..1].to_vec()).unwrap();
        assert!(certified(&Reduced::<U6>::new(&one, 1e8).unwrap(), &s).is_none());
        let mut zero = p.arms().to_vec();
        zero[0] = zero[0].clone().with_power_cap(0.0);
        let zero = Problem::new(p.object_wrench().clone(), zero).unwrap();
        assert!(certified(&Reduced::<U6>::new(&zero, 1e8).unwrap(), &s).is_none());
    }
}
