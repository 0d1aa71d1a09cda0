//! The experiment's `mujoco:` block: MuJoCo's solver and integrator options (`mjOption`), each
//! optional, overriding the scene's MJCF `<option>` for this run only. The integration step
//! stays the top-level `timestep` (one key for it; the controller acts every step, so the step
//! is also the control period).
//!
//! [`MujocoSpec`] is what the file says; [`MujocoOptions`] the options the run used (the
//! scene's values with the file's applied: `sim::scene` reads them back from the compiled
//! model), recorded in `summary.json` and the MCAP metadata. The checks here need no scene;
//! `sim/scene/options.rs` applies them to `mjModel.opt`.
//!
//! Every key is documented in `experiments/README.md` (section `mujoco`), with the meaning of
//! MuJoCo's own documentation (`mjOption`, MJCF `<option>`).

use serde::{Deserialize, Serialize};

use super::load::{Experiment, ExperimentError};

/// MuJoCo's constraint solver (`mjtSolver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// Projected Gauss-Seidel (dual).
    Pgs,
    /// Conjugate gradient (primal).
    Cg,
    /// Newton's method (primal); MuJoCo's default.
    Newton,
}

/// How MuJoCo stores constraint Jacobians (`mjtJacobian`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Jacobian {
    /// Dense matrices.
    Dense,
    /// Sparse matrices.
    Sparse,
    /// Dense below 60 dofs, sparse from 60 (MuJoCo's default).
    Auto,
}

/// MuJoCo's integrator (`mjtIntegrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Semi-implicit Euler (MJCF `Euler`).
    Euler,
    /// Fourth-order Runge-Kutta (MJCF `RK4`): refused, see [`RK4_REFUSED`].
    Rk4,
    /// Implicit in velocity, full derivatives.
    Implicit,
    /// Implicit in velocity, symmetric derivatives without the Coriolis terms (the shipped
    /// scenes' choice).
    Implicitfast,
    /// MuJoCo's `discrete` integrator (MJCF `discrete`, new in 3.x): only recorded when a
    /// scene uses it; the experiment cannot select it.
    #[serde(skip_deserializing)]
    Discrete,
}

/// Why `integrator: rk4` is refused (and a scene that uses RK4): the run loop calls
/// `mj_step1`, sets the torques, then `mj_step2`, and `mj_step2` integrates RK4 as Euler
/// (measured with MuJoCo 3.17.0: the split step of an RK4 model equals Euler's to the last
/// digit and differs from `mj_step`'s RK4 by 6e-3 rad on a damped double pendulum).
pub const RK4_REFUSED: &str = "coload steps with mj_step1 / mj_step2 (the controller sets the torques between them), and MuJoCo integrates RK4 there as plain Euler; use `euler`, `implicit` or `implicitfast` (the shipped scenes use `implicitfast`)";

/// MuJoCo's friction cone (`mjtCone`); it matters only for contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cone {
    /// Pyramidal (MuJoCo's default).
    Pyramidal,
    /// Elliptic.
    Elliptic,
}

/// Largest iteration count any `*iterations` key accepts.
pub const MAX_ITERATIONS: u32 = 100_000;

/// Largest `impratio` accepted.
pub const MAX_IMPRATIO: f64 = 1e6;

/// The `mujoco:` block: every key optional; an omitted key keeps the scene's MJCF value.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MujocoSpec {
    /// Constraint solver: `pgs`, `cg` or `newton`.
    #[serde(default, deserialize_with = "present")]
    pub solver: Option<Solver>,
    /// Most iterations of the constraint solver, 1 to [`MAX_ITERATIONS`].
    #[serde(default, deserialize_with = "present")]
    pub iterations: Option<u32>,
    /// Relative improvement of the solver's cost below which it stops, in [0, 1) (0: always
    /// run `iterations`).
    #[serde(default, deserialize_with = "present")]
    pub tolerance: Option<f64>,
    /// Most line-search iterations of `cg` and `newton`, 1 to [`MAX_ITERATIONS`].
    #[serde(default, deserialize_with = "present")]
    pub ls_iterations: Option<u32>,
    /// Line-search tolerance of `cg` and `newton`, in (0, 1).
    #[serde(default, deserialize_with = "present")]
    pub ls_tolerance: Option<f64>,
    /// Iterations of the no-slip solver after the main one, 0 (off) to [`MAX_ITERATIONS`].
    #[serde(default, deserialize_with = "present")]
    pub noslip_iterations: Option<u32>,
    /// Tolerance of the no-slip solver, in [0, 1).
    #[serde(default, deserialize_with = "present")]
    pub noslip_tolerance: Option<f64>,
    /// Constraint Jacobians: `dense`, `sparse` or `auto`.
    #[serde(default, deserialize_with = "present")]
    pub jacobian: Option<Jacobian>,
    /// Integrator: `euler`, `implicit` or `implicitfast` (`rk4` is refused, [`RK4_REFUSED`]).
    #[serde(default, deserialize_with = "present")]
    pub integrator: Option<Integrator>,
    /// Friction cone: `pyramidal` or `elliptic`.
    #[serde(default, deserialize_with = "present")]
    pub cone: Option<Cone>,
    /// Ratio of frictional to normal constraint impedance (elliptic cones), in (0, 1e6].
    #[serde(default, deserialize_with = "present")]
    pub impratio: Option<f64>,
}

/// A key that is written must hold a value: `solver:` with nothing after it (or
/// `--set mujoco.solver=`, an empty shell variable) is refused as "nothing (an empty value)",
/// as everywhere else in the experiment, rather than read as absent (the scene's value).
fn present<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    T::deserialize(d).map(Some)
}

/// The options a run used: the scene's, with the experiment's `mujoco:` applied, as read back
/// from the compiled model (`summary.json`'s and the MCAP metadata's `mujoco`). Same keys and
/// units as [`MujocoSpec`], plus the step.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct MujocoOptions {
    /// Integration step (s): the experiment's `timestep`, else the scene's.
    pub timestep_s: f64,
    pub solver: Solver,
    pub iterations: u32,
    pub tolerance: f64,
    pub ls_iterations: u32,
    pub ls_tolerance: f64,
    pub noslip_iterations: u32,
    pub noslip_tolerance: f64,
    pub jacobian: Jacobian,
    pub integrator: Integrator,
    pub cone: Cone,
    pub impratio: f64,
}

impl MujocoOptions {
    /// `self` (the scene's options) with every key `spec` sets.
    pub fn with(&self, spec: &MujocoSpec) -> MujocoOptions {
        MujocoOptions {
            timestep_s: self.timestep_s,
            solver: spec.solver.unwrap_or(self.solver),
            iterations: spec.iterations.unwrap_or(self.iterations),
            tolerance: spec.tolerance.unwrap_or(self.tolerance),
            ls_iterations: spec.ls_iterations.unwrap_or(self.ls_iterations),
            ls_tolerance: spec.ls_tolerance.unwrap_or(self.ls_tolerance),
            noslip_iterations: spec.noslip_iterations.unwrap_or(self.noslip_iterations),
            noslip_tolerance: spec.noslip_tolerance.unwrap_or(self.noslip_tolerance),
            jacobian: spec.jacobian.unwrap_or(self.jacobian),
            integrator: spec.integrator.unwrap_or(self.integrator),
            cone: spec.cone.unwrap_or(self.cone),
            impratio: spec.impratio.unwrap_or(self.impratio),
        }
    }
}

impl Experiment {
    /// The checks of the `mujoco:` block that need no scene (ranges, `rk4`).
    pub(super) fn check_mujoco(&self) -> Result<(), ExperimentError> {
        let m = &self.spec.mujoco;
        let field = |k: &str| format!("mujoco.{k}");
        for (key, v, lo) in [("iterations", m.iterations, 1), ("ls_iterations", m.ls_iterations, 1), ("noslip_iterations", m.noslip_iterations, 0)] {
            if let Some(n) = v
                && !(lo..=MAX_ITERATIONS).contains(&n)
            {
                let off = if lo == 0 { " (0 turns the no-slip solver off)" } else { "" };
                return Err(self.invalid(field(key), format!("is {n}; it must be a whole number from {lo} to {MAX_ITERATIONS}{off} (leave it out for the scene's value)")));
            }
        }
        // (key, value, lower bound, lower bound included, what it means)
        let ranges = [
            ("tolerance", m.tolerance, true, "0 makes the solver run all `iterations`"),
            ("ls_tolerance", m.ls_tolerance, false, "MuJoCo's default is 0.01"),
            ("noslip_tolerance", m.noslip_tolerance, true, "MuJoCo's default is 1e-6"),
        ];
        for (key, v, closed, note) in ranges {
            if let Some(x) = v
                && !(x.is_finite() && x < 1.0 && (x > 0.0 || (closed && x == 0.0)))
            {
                let range = if closed { "[0, 1)" } else { "(0, 1)" };
                return Err(self.invalid(field(key), format!("is {x}; it must be a finite number in {range}; {note} (leave it out for the scene's value)")));
            }
        }
        if let Some(x) = m.impratio
            && !(x.is_finite() && x > 0.0 && x <= MAX_IMPRATIO)
        {
            return Err(self.invalid(field("impratio"), format!("is {x}; it must be a finite number in (0, {MAX_IMPRATIO:e}]; MuJoCo's default is 1")));
        }
        if m.integrator == Some(Integrator::Rk4) {
            return Err(self.invalid(field("integrator"), format!("`rk4` cannot be used: {RK4_REFUSED}")));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_the_file_sets_wins_and_the_others_stay_the_scenes() {
        let scene = MujocoOptions {
            timestep_s: 0.001,
            solver: Solver::Newton,
            iterations: 100,
            tolerance: 1e-8,
            ls_iterations: 50,
            ls_tolerance: 0.01,
            noslip_iterations: 0,
            noslip_tolerance: 1e-6,
            jacobian: Jacobian::Auto,
            integrator: Integrator::Implicitfast,
            cone: Cone::Pyramidal,
            impratio: 1.0,
        };
        assert_eq!(scene.with(&MujocoSpec::default()), scene);
        let spec = MujocoSpec { solver: Some(Solver::Pgs), iterations: Some(7), cone: Some(Cone::Elliptic), ..MujocoSpec::default() };
        let want = MujocoOptions { solver: Solver::Pgs, iterations: 7, cone: Cone::Elliptic, ..scene };
        assert_eq!(scene.with(&spec), want);
    }
}
