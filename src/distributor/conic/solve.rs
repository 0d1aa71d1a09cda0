//! The `socp` method: the driver [`socp`] (size checks, negative effective caps, the main
//! Clarabel solve, status mapping, polish) and the conversion of Clarabel's primal-dual
//! answer to our variables and multiplier convention (module documentation of `conic.rs`,
//! "Multipliers": `f_k` m each in `[force; moment]` units, `nu` m, `lambda_k`
//! dimensionless, `mu_k` n_k each, signed).

use clarabel::solver::SolverStatus;
use nalgebra::{DVector, DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::assembly::{Form, Mode, Scales, build, scales};
use super::diagnosis::{diagnose_failure, diagnose_infeasible, failed, infeasible_empty};
use super::polish::{KktPoint, polish};
use super::solver::Outcome;
use crate::distributor::cap_scale::{self, Scale};
use crate::distributor::problem::Problem;
use crate::distributor::reduced::Reduced;
use crate::distributor::solution::ReducedSolution;
use crate::distributor::status::{Settings, Status};

/// Minimum power with power caps and torque limits together (see the module documentation
/// for the formulation, the exact cone layout, the multiplier conversion and the statuses).
///
/// Returns `f_k` (m each, the reduced variables of `reduced.rs`; `[force; moment]` units),
/// `cap_multipliers` `lambda_k >= 0` (N, dimensionless, THEORY.md case 2 normalisation),
/// `equality_multiplier` `nu` (m; power per unit of wrench, e.g. N m^2 on force rows with
/// unit weights; same convention as `closed_form.rs`: `nu = -2 M^-1 alpha` (36) when nothing
/// binds), `torque_multipliers` (per arm, n_k each, signed: `+` upper bound active, `-`
/// lower, zeros for arms without limits; power per unit torque, N m with unit weights), and
/// Clarabel's iteration count (plus those of the diagnostic second solve on infeasibility;
/// Newton polish steps are in the notes). No `cap_scale_needed` (the dispatcher computes it).
///
/// `problem` must be the problem `r` was built from (torque limits, Jacobians and biases are
/// read from it).
pub fn socp<D: DimName>(problem: &Problem, r: &Reduced<D>, settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n_arms = r.n_arms();
    if problem.n_arms() != n_arms || problem.m() != D::DIM {
        return failed("socp: problem and reduced problem disagree in size", 0);
    }
    // (39) with f^T A f >= 0: a negative effective cap can never be met.
    let negative: Vec<String> = (0..n_arms)
        .filter(|&k| r.cap[k].is_some_and(|c| c < 0.0))
        .map(|k| {
            format!(
                "arm `{}`: power cap {:.6e} is below the bias power r_k = {:.6e} that no grasp \
                 wrench can cancel",
                problem.arms()[k].name,
                r.cap[k].unwrap_or(0.0) + r.residual[k],
                r.residual[k]
            )
        })
        .collect();
    if !negative.is_empty() {
        let mut s = infeasible_empty(n_arms, 0);
        s.notes.extend(negative);
        s.notes
            .push("caps are infeasible by themselves (no solve needed)".into());
        return s;
    }

    // The caps alone decide infeasibility when s* (`cap_scale.rs`, certified to the
    // tolerance) exceeds 1 + tol, as for every capped method (torque limits only shrink the
    // feasible set). Clarabel's own decision near s* = 1 is at its accuracy, ~1e-8.
    if let Scale::Finite(c) = cap_scale::scale(r, settings)
        && c.lower > 1.0 + settings.tolerance
    {
        let mut s = infeasible_empty(n_arms, 0);
        s.cap_scale_needed = Some(c.upper);
        s.notes.push(format!("caps are infeasible by themselves: s* = {:.12} > 1 + tolerance (no solve needed)", c.upper));
        return s;
    }

    let sc = scales(r);
    let form = build(problem, r, sc, Mode::Power);
    let out = match form.solve(settings) {
        Ok(o) => o,
        Err(e) => return failed(&format!("socp: Clarabel refused the problem: {e}"), 0),
    };
    let mut notes = Vec::new();
    if let Some(first) = out.retried {
        notes.push(format!(
            "Clarabel: first attempt ended {first}; retried without equilibration"
        ));
    }
    let status = match out.status {
        SolverStatus::Solved => Status::Optimal,
        SolverStatus::AlmostSolved => Status::Optimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            if out.status == SolverStatus::AlmostPrimalInfeasible {
                notes.push("Clarabel: AlmostPrimalInfeasible (reduced accuracy)".into());
            }
            let mut s = diagnose_infeasible(problem, r, sc, settings, out.iterations);
            notes.append(&mut s.notes);
            s.notes = notes;
            return s;
        }
        SolverStatus::MaxIterations => {
            match diagnose_failure(problem, r, sc, settings, out.status, out.iterations) {
                Ok(s) => return s,
                Err(why) => {
                    notes.push(format!(
                        "Clarabel: iteration limit ({}) reached; wrenches are the last iterate ({why})",
                        settings.max_iterations
                    ));
                    Status::IterationLimit
                }
            }
        }
        other => match diagnose_failure(problem, r, sc, settings, other, out.iterations) {
            Ok(s) => return s,
            Err(why) => {
                notes.push(format!(
                    "Clarabel stopped with status {other}; wrenches are the last iterate ({why})"
                ));
                Status::IterationLimit
            }
        },
    };
    let Some(mut kkt) = clarabel_point(problem, r, &form, &out, sc) else {
        notes.push("socp: Clarabel returned a non-finite iterate".into());
        let mut s = failed("socp: no finite iterate", out.iterations);
        s.notes = notes;
        return s;
    };
    for (k, arm) in problem.arms().iter().enumerate() {
        if r.cap[k] == Some(0.0) {
            notes.push(format!(
                "arm `{}`: effective cap 0 forces f_k = 0; its multiplier is undefined and \
                 reported as 0",
                arm.name
            ));
        }
    }
    if status == Status::Optimal {
        let almost = if out.status == SolverStatus::AlmostSolved {
            " (AlmostSolved: Clarabel's reduced accuracy)"
        } else {
            ""
        };
        match polish(problem, r, &kkt, settings) {
            Ok((p, steps)) => {
                notes.push(format!(
                    "Clarabel: {} iterations{almost}; Newton polish on the active set: {steps} steps",
                    out.iterations
                ));
                kkt = p;
            }
            Err(why) => notes.push(format!(
                "Clarabel: {} iterations{almost}; not polished ({why}): expect about \
                 sqrt(tolerance) relative accuracy in the wrenches",
                out.iterations
            )),
        }
    }
    let mut s = ReducedSolution::optimal(kkt.f);
    s.status = status;
    s.cap_multipliers = kkt.lambda;
    s.equality_multiplier = Some(kkt.nu);
    s.torque_multipliers = Some(kkt.mu);
    s.iterations = out.iterations;
    s.notes = notes;
    s
}

/// Clarabel's primal-dual answer in our variables and multiplier convention (module
/// documentation, "Multipliers"); `None` if the primal iterate is not finite. Non-finite
/// multipliers become 0.
fn clarabel_point<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    form: &Form,
    out: &Outcome,
    sc: Scales,
) -> Option<KktPoint<D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let f = form.forces::<D>(&out.x, sc.force)?;
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    // nu = (power / phi) z_eq.
    let nu = OVector::<f64, D>::from_iterator(out.z[..D::DIM].iter().map(|z| finite(sc.power / sc.force * z)));
    // lambda_k = power z0 / (2 cap_k).
    let lambda = (0..r.n_arms())
        .map(|k| match (form.soc_row[k], r.cap[k]) {
            (Some(row), Some(cap)) if cap > 0.0 => finite(sc.power / cap * out.z[row] / 2.0).max(0.0),
            _ => 0.0,
        })
        .collect();
    // mu_k,j = power (z_upper - z_lower) / limit_k,j.
    let mu = problem
        .arms()
        .iter()
        .enumerate()
        .map(|(k, arm)| match (form.torque_row[k], &arm.torque_limit) {
            (Some(row), Some(limit)) => DVector::from_iterator(
                arm.joints(),
                (0..arm.joints()).map(|j| finite(sc.power / limit[j] * (out.z[row + 2 * j] - out.z[row + 2 * j + 1]))),
            ),
            _ => DVector::zeros(arm.joints()),
        })
        .collect();
    Some(KktPoint { f, nu, lambda, mu })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributor::problem::Arm;
    use nalgebra::{DMatrix, U3};

    /// The raw SOC-dual conversion `lambda_k = power z0 / (2 cap_k)` (before the
    /// polish): it must agree with the polished (exact) multiplier to the interior-point
    /// accuracy, and with the alternative reading `z0 = -z1.u / |u|^2` of the same dual.
    #[test]
    fn raw_soc_dual_conversion() {
        let j = |s: f64, t: f64| DMatrix::from_row_slice(3, 3, &[s, 0.2, 0.0, 0.1, s, 0.3, 0.0, -0.2, t]);
        let arms = vec![
            Arm::new("a0", j(1.0, 2.0), DVector::from_vec(vec![0.1, 0.0, -0.2])).with_power_cap(2.0),
            Arm::new("a1", j(2.0, 1.0), DVector::zeros(3)).with_power_cap(3.0),
            Arm::new("a2", j(1.5, 1.5), DVector::from_vec(vec![0.0, 0.3, 0.0])),
        ];
        let p = Problem::new(DVector::from_vec(vec![6.0, -4.0, 3.0]), arms).unwrap();
        let r = Reduced::<U3>::new(&p, 1e6).unwrap();
        let settings = Settings::default();
        let sc = scales(&r);
        assert!((sc.force - 1.0).abs() > 0.1 && (sc.power - 1.0).abs() > 0.1, "the test needs scales != 1 to see the factors");
        let form = build(&p, &r, sc, Mode::Power);
        let out = form.solve(&settings).unwrap();
        assert_eq!(out.status, SolverStatus::Solved);
        let raw = clarabel_point(&p, &r, &form, &out, sc).unwrap();
        let (exact, _) = polish(&p, &r, &raw, &settings).unwrap();
        for k in 0..2 {
            let row = form.soc_row[k].unwrap();
            let m = 3;
            let z1 = &out.z[row + 1..row + 1 + m];
            // u = (phi / sqrt(cap)) L^T g and t = 1: z0 = -z1.u / |u|^2 at complementarity.
            let cap = r.cap[k].unwrap();
            let c = sc.force / cap.sqrt();
            let u: Vec<f64> = (0..m)
                .map(|i| (i..m).map(|jj| c * r.a_chol[k][(jj, i)] * out.x[k * m + jj]).sum())
                .collect();
            let zu: f64 = z1.iter().zip(&u).map(|(a, b)| a * b).sum();
            let uu: f64 = u.iter().map(|a| a * a).sum();
            let alt = -zu / uu * sc.power / (2.0 * cap);
            assert!(exact.lambda[k] > 0.1, "cap {k} binds");
            assert!(
                (raw.lambda[k] - exact.lambda[k]).abs() <= 1e-5 * exact.lambda[k],
                "{} vs {}",
                raw.lambda[k],
                exact.lambda[k]
            );
            assert!(
                (alt - raw.lambda[k]).abs() <= 1e-7 * raw.lambda[k],
                "{alt} vs {}",
                raw.lambda[k]
            );
        }
        assert!((raw.nu - exact.nu).norm() <= 1e-5 * exact.nu.norm());
    }
}
