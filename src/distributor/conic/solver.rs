//! Running Clarabel on an assembled [`Form`]: our [`Settings`] as Clarabel settings, one
//! retry on an inconclusive run (module documentation of `conic.rs`, "Statuses"), and the
//! raw primal-dual answer ([`Outcome`], in the scaled variables `g = f / s`, `s` the force
//! scale: `phi` of `socp`, `sigma` of the oracle) with the forces `f_k = s g_k` read back from it (m each, `[force; moment]` units).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};
use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::assembly::Form;
use crate::distributor::status::Settings;

/// What Clarabel returned.
pub(super) struct Outcome {
    pub(super) status: SolverStatus,
    pub(super) x: Vec<f64>,
    pub(super) z: Vec<f64>,
    /// Iterations of all attempts.
    pub(super) iterations: usize,
    /// The status of the first attempt, when this is a retry.
    pub(super) retried: Option<SolverStatus>,
}

/// Clarabel reached a verdict (optimal or infeasible, possibly at reduced accuracy).
fn conclusive(s: SolverStatus) -> bool {
    matches!(
        s,
        SolverStatus::Solved
            | SolverStatus::AlmostSolved
            | SolverStatus::PrimalInfeasible
            | SolverStatus::AlmostPrimalInfeasible
    )
}

impl Form {
    /// Solve with Clarabel; if it ends inconclusively (iteration limit, numerical error, no
    /// progress), retry once without equilibration and with a shorter maximum step, which
    /// rescues the rare problems where the default iteration cycles (seen about once in
    /// 5000 random problems), and keep the retry if it is conclusive.
    pub(super) fn solve(&self, settings: &Settings) -> Result<Outcome, String> {
        let first = self.solve_once(clarabel_settings(settings))?;
        if conclusive(first.status) {
            return Ok(first);
        }
        let mut c = clarabel_settings(settings);
        c.equilibrate_enable = false;
        c.max_step_fraction = 0.95;
        match self.solve_once(c) {
            Ok(mut second) if conclusive(second.status) => {
                second.iterations += first.iterations;
                second.retried = Some(first.status);
                Ok(second)
            }
            _ => Ok(first),
        }
    }

    fn solve_once(&self, c: DefaultSettings<f64>) -> Result<Outcome, String> {
        let m_rows = self.rows.b.len();
        let p = CscMatrix::new_from_triplets(self.n, self.n, self.p.i.clone(), self.p.j.clone(), self.p.v.clone());
        let a = CscMatrix::new_from_triplets(
            m_rows,
            self.n,
            self.rows.a.i.clone(),
            self.rows.a.j.clone(),
            self.rows.a.v.clone(),
        );
        let mut solver =
            DefaultSolver::new(&p, &self.q, &a, &self.rows.b, &self.rows.cones, c).map_err(|e| format!("{e:?}"))?;
        solver.solve();
        let sol = &solver.solution;
        Ok(Outcome {
            status: sol.status,
            x: sol.x.clone(),
            z: sol.z.clone(),
            iterations: sol.iterations as usize,
            retried: None,
        })
    }

    /// `f_k = sigma g_k` (`sigma` the force scale) from the first N m entries of `x`; `None` if any is not finite.
    pub(super) fn forces<D: DimName>(&self, x: &[f64], sigma: f64) -> Option<Vec<OVector<f64, D>>>
    where
        DefaultAllocator: Allocator<D>,
    {
        let m = D::DIM;
        if x.len() < self.n_arms * m {
            return None;
        }
        let f: Vec<OVector<f64, D>> = (0..self.n_arms)
            .map(|k| OVector::<f64, D>::from_iterator(x[k * m..(k + 1) * m].iter().map(|v| sigma * v)))
            .collect();
        f.iter().all(|v| v.iter().all(|x| x.is_finite())).then_some(f)
    }
}

/// Tightest gap / feasibility tolerance handed to Clarabel.
const CLARABEL_MIN_TOL: f64 = 1e-9;

/// Clarabel settings from ours: tolerance as gap (absolute and relative) and feasibility
/// tolerance, iteration limit, silent.
fn clarabel_settings(s: &Settings) -> DefaultSettings<f64> {
    let mut c = DefaultSettings::<f64>::default();
    // Clarabel reaches a 1e-10 gap on only about two thirds of these problems (the rest end
    // AlmostSolved); 1e-9 almost always. The Newton polish supplies the final accuracy.
    let tol = s.tolerance.clamp(CLARABEL_MIN_TOL, 1e-2);
    c.verbose = false;
    c.max_iter = u32::try_from(s.max_iterations.max(1)).unwrap_or(u32::MAX);
    c.tol_gap_abs = tol;
    c.tol_gap_rel = tol;
    c.tol_feas = tol;
    // Infeasibility certificates keep Clarabel's defaults unless ours is looser.
    c.tol_infeas_abs = c.tol_infeas_abs.max(tol);
    c.tol_infeas_rel = c.tol_infeas_rel.max(tol);
    c
}
