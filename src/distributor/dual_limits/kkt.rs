//! Exact KKT solve on a fixed active set, its verification, and the active-set loop built on
//! them (module docs of `dual_limits.rs`, "Active set").
//!
//! For an active set (per arm: rows held at their bound, and whether the cap is held) the
//! KKT equations of the scaled problem are
//! - `r1_k = 2 (1 + l_k) Ah_k x_k + nu + G_k^T mu_k = 0` (stationarity, m per arm),
//! - `r2_k = G_k x_k - 1 - b0_k = 0` (held rows), `r3_k = x_k^T Ah_k x_k - ch_k = 0` (held cap),
//! - `re = sum_k x_k - beta = 0` (the balance (22) / (30)).
//!
//! Newton's method on them: per arm, with `H = 2 (1 + l_k) Ah_k`, `E = [G_k; 2 x_k^T Ah_k]`
//! (q rows) and `y = [mu_k; l_k]`, the step solves `H dx + E^T dy = -r1 - dnu`,
//! `E dx = -r23`. With `V = H^-1`, `Y = V E^T`, `S = E V E^T` (q x q):
//! `dx_k = a_k - P_k dnu`, `a_k = u - Y S^-1 (E u + r23)`, `u = -V r1`,
//! `P_k = V - Y S^-1 Y^T` (the range-space method). The balance gives the one m x m system
//! `(sum_k P_k) dnu = sum_k a_k + re`. Cost per step: O(N (m^3 + q m^2 + q^3)) plus one m x m
//! Cholesky. Without a held cap the equations are linear and one step is exact; with held
//! caps Newton converges quadratically from the interior point or the previous control step.

// Index loops over arms are the clearest form for the block-structured algebra here.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DefaultAllocator, DimName, allocator::Allocator};

use super::data::{Limited, Point};
use super::newton::{ArmStep, NewtonEnd, newton};

/// Which constraints are held at their bound.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct ActiveSet {
    /// Per arm, the indices into `Limited::rows[k]` of the held rows (ascending).
    pub rows: Vec<Vec<usize>>,
    /// Per arm, whether the cap is held.
    pub cap: Vec<bool>,
}

impl ActiveSet {
    /// Nothing held, for `n` arms.
    pub fn empty(n: usize) -> Self {
        ActiveSet { rows: vec![Vec::new(); n], cap: vec![false; n] }
    }

    /// Nothing held, for `n` arms, in place (buffers reused).
    pub fn clear(&mut self, n: usize) {
        self.rows.resize_with(n, Vec::new);
        for r in &mut self.rows {
            r.clear();
        }
        self.cap.clear();
        self.cap.resize(n, false);
    }

    /// Give every arm's list room for all of its rows, so that no later change of the set
    /// allocates (`rows` resized to N first).
    pub fn reserve<D: DimName>(&mut self, lp: &Limited<D>)
    where
        DefaultAllocator: Allocator<D, D> + Allocator<D>,
    {
        self.rows.resize_with(lp.n_arms(), Vec::new);
        for (r, rows) in self.rows.iter_mut().zip(&lp.rows) {
            reserve_to(r, rows.len());
        }
    }

    /// `self = other`, reusing every buffer (a derived `clone_from` would reallocate).
    pub fn assign(&mut self, other: &Self) {
        self.rows.resize_with(other.rows.len(), Vec::new);
        for (a, b) in self.rows.iter_mut().zip(&other.rows) {
            a.clone_from(b);
        }
        self.cap.clone_from(&other.cap);
    }

    /// The set read off a point's multipliers and slacks: a row or cap is held when its
    /// multiplier exceeds its slack (the interior-point indicator).
    pub fn from_indicator<D: DimName>(lp: &Limited<D>, p: &Point<D>) -> Self
    where
        DefaultAllocator: Allocator<D, D> + Allocator<D>,
    {
        let n = lp.n_arms();
        let mut s = ActiveSet::empty(n);
        for k in 0..n {
            if lp.pinned[k] {
                continue;
            }
            for (i, row) in lp.rows[k].iter().enumerate() {
                let slack = -Limited::row_value(row, &p.x[k]);
                if p.mu[k][i] > slack {
                    s.rows[k].push(i);
                }
            }
            if let Some(c) = lp.cap[k] {
                let slack = (c - lp.load(k, &p.x[k])) / c;
                s.cap[k] = p.l[k] > slack;
            }
        }
        s
    }
}

/// Scratch space of [`newton`], [`verify`] and [`active_set_loop`], sized by the first solve
/// of a shape and reused (no allocation after that).
#[derive(Debug, Clone)]
pub(crate) struct KktWork<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    steps: Vec<ArmStep<D>>,
    verdict: Verdict,
}

impl<D: DimName> Default for KktWork<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    fn default() -> Self {
        KktWork { steps: Vec::new(), verdict: Verdict::default() }
    }
}

/// What [`verify`] found: the constraints outside the set that are violated and the held
/// ones whose multiplier has the wrong sign.
#[derive(Debug, Clone, Default)]
pub(crate) struct Verdict {
    /// Violated rows `(arm, row)` and caps `(arm)` outside the set.
    pub violated_rows: Vec<(usize, usize)>,
    pub violated_caps: Vec<usize>,
    /// Held rows and caps with a negative multiplier.
    pub negative_rows: Vec<(usize, usize)>,
    pub negative_caps: Vec<usize>,
}

impl Verdict {
    /// True when the point is a KKT point of the full problem.
    pub fn ok(&self) -> bool {
        self.violated_rows.is_empty()
            && self.violated_caps.is_empty()
            && self.negative_rows.is_empty()
            && self.negative_caps.is_empty()
    }
}

/// Check primal feasibility of every constraint (rows to `feas` in units of the limit, caps
/// to `feas` relative) and the signs of the held multipliers (to `-dual`), into `v` (its
/// lists cleared first, their buffers reused).
pub(crate) fn verify<D: DimName>(lp: &Limited<D>, set: &ActiveSet, p: &Point<D>, feas: f64, dual: f64, v: &mut Verdict)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    v.violated_rows.clear();
    v.violated_caps.clear();
    v.negative_rows.clear();
    v.negative_caps.clear();
    for k in 0..lp.n_arms() {
        if lp.pinned[k] {
            continue;
        }
        for (i, row) in lp.rows[k].iter().enumerate() {
            if set.rows[k].contains(&i) {
                if p.mu[k][i] < -dual {
                    v.negative_rows.push((k, i));
                }
            } else if Limited::row_value(row, &p.x[k]) > feas {
                v.violated_rows.push((k, i));
            }
        }
        if let Some(c) = lp.cap[k] {
            if set.cap[k] {
                if p.l[k] < -dual {
                    v.negative_caps.push(k);
                }
            } else if lp.load(k, &p.x[k]) > c * (1.0 + feas) {
                v.violated_caps.push(k);
            }
        }
    }
}

/// Clamp the held multipliers that are negative within the verification tolerance to 0
/// (their constraints then hold with zero multiplier: still a KKT point to that tolerance).
pub(crate) fn clamp_multipliers<D: DimName>(p: &mut Point<D>)
where
    DefaultAllocator: Allocator<D>,
{
    for mu in p.mu.iter_mut().flatten() {
        *mu = mu.max(0.0);
    }
    for l in p.l.iter_mut() {
        *l = l.max(0.0);
    }
}

/// The primal-dual active-set loop: Newton on `set`, then add every violated constraint
/// and drop every held one with a wrong-sign multiplier, until the verification passes or
/// `max_passes` sets were tried. Returns the number of Newton steps and of sets tried
/// (1: the first set was accepted, solved from the given start), or `None` when a
/// Newton solve failed or the passes ran out (the caller falls back on the interior point).
pub(crate) fn active_set_loop<D: DimName>(
    lp: &Limited<D>,
    set: &mut ActiveSet,
    p: &mut Point<D>,
    tol: Tolerances,
    max_passes: usize,
    work: &mut KktWork<D>,
) -> Option<(usize, usize)>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let mut steps = 0;
    for pass in 0..max_passes {
        let (end, s) = newton(lp, set, p, tol.kkt, 30, &mut work.steps);
        steps += s;
        if end == NewtonEnd::Failed {
            return None;
        }
        let mut v = std::mem::take(&mut work.verdict);
        verify(lp, set, p, tol.feas, tol.dual, &mut v);
        let ok = v.ok();
        if !ok {
            apply(set, &v);
        }
        work.verdict = v;
        if ok {
            clamp_multipliers(p);
            return Some((steps, pass + 1));
        }
    }
    None
}

/// The next active set: drop the wrong-sign held constraints of `v`, add its violated ones.
fn apply(set: &mut ActiveSet, v: &Verdict) {
    for &(k, i) in &v.negative_rows {
        set.rows[k].retain(|&r| r != i);
    }
    for &k in &v.negative_caps {
        set.cap[k] = false;
    }
    for &(k, i) in &v.violated_rows {
        // A joint's two rows are never held together (limits are positive).
        set.rows[k].retain(|&r| r / 2 != i / 2);
        set.rows[k].push(i);
        set.rows[k].sort_unstable();
    }
    for &k in &v.violated_caps {
        set.cap[k] = true;
    }
}

/// The tolerances of the active-set solve, scaled units.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tolerances {
    /// KKT residual target of Newton.
    pub kkt: f64,
    /// Primal feasibility (rows in units of their limit, caps relative).
    pub feas: f64,
    /// Multiplier sign tolerance.
    pub dual: f64,
}

impl Tolerances {
    /// From the relative tolerance of [`crate::distributor::Settings`].
    pub fn from(tol: f64) -> Self {
        Tolerances { kkt: 1e-3 * tol, feas: 10.0 * tol, dual: 10.0 * tol }
    }
}

impl<D: DimName> KktWork<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// The per-arm Newton scratch.
    pub fn steps_mut(&mut self) -> &mut Vec<ArmStep<D>> {
        &mut self.steps
    }

    /// Size the verdict's lists for every row and cap of `lp` (no allocation later).
    pub fn reserve(&mut self, lp: &Limited<D>) {
        let rows: usize = lp.rows.iter().map(Vec::len).sum();
        let v = &mut self.verdict;
        reserve_to(&mut v.violated_rows, rows);
        reserve_to(&mut v.negative_rows, rows);
        reserve_to(&mut v.violated_caps, lp.n_arms());
        reserve_to(&mut v.negative_caps, lp.n_arms());
    }

    /// [`verify`] into this scratch's verdict; true when `p` is a KKT point of the full
    /// problem (to `tol.feas` and `tol.dual`).
    pub fn verifies(&mut self, lp: &Limited<D>, set: &ActiveSet, p: &Point<D>, tol: Tolerances) -> bool {
        verify(lp, set, p, tol.feas, tol.dual, &mut self.verdict);
        self.verdict.ok()
    }
}

/// Make room for `cap` entries in `v` (no-op when it has it).
fn reserve_to<T>(v: &mut Vec<T>, cap: usize) {
    if v.capacity() < cap {
        v.reserve(cap - v.len());
    }
}
