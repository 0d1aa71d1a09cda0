//! `object.perturb`: a payload belief drawn from the experiment's `seed`, for model-error
//! studies. The controller believes the payload to be the base (the scene's object, or the
//! `object.mass`, `com`, `inertia` the file gives) perturbed by seeded uniform draws within
//! the stated bounds; what MuJoCo simulates stays the scene's object.
//!
//! With bounds `mass` (relative), `com` (m) and `inertia` (relative), from the
//! [`Stream::Payload`] stream of [`Draws`], in this order:
//!
//! - `mass' = mass_0 (1 + mass u)`, `u` uniform on `[-1, 1)`;
//! - `com' = com_0 + com b`, `b` uniform in the unit ball (body frame, m);
//! - `inertia' = Q diag(l_i (1 + inertia u_i)) Q^T` with `inertia_0 = Q diag(l_i) Q^T` (the
//!   principal axes `Q` kept, each principal moment `l_i` scaled), `u_i` uniform on `[-1, 1)`.
//!   A draw whose moments break the triangle inequality `l_a + l_b >= l_c` (no rigid body has
//!   such an inertia) is **drawn again**, up to [`MAX_INERTIA_DRAWS`] times; then the
//!   perturbation is refused (a base inertia on the edge of the inequality, a rod or a plate,
//!   with a large bound). Bounds below 1 keep mass and moments positive.
//!
//! A bound of 0 leaves its quantity exactly as the base (the draws are still taken, so the
//! other quantities do not change with it).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::draws::{Draws, Stream};

/// Most draws of the three principal moments before the perturbation is refused.
pub const MAX_INERTIA_DRAWS: usize = 1000;

/// `object.perturb`: the bounds of the draws. Every key optional (default 0: not perturbed).
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerturbSpec {
    /// Relative bound of the mass, in `[0, 1)`: `mass' / mass_0 - 1` uniform on `[-mass, mass)`.
    pub mass: f64,
    /// Bound (m, >= 0) of the centre of mass's displacement, uniform in the ball of this radius.
    pub com: f64,
    /// Relative bound of each principal moment of inertia, in `[0, 1)`.
    pub inertia: f64,
}

/// Mass (kg), centre of mass (m, body frame) and inertia about it (kg m^2, body frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Matrix3<f64>,
}

/// Why no perturbed belief could be drawn.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PerturbError {
    /// No draw of the moments in [`MAX_INERTIA_DRAWS`] met the triangle inequality.
    #[error(
        "no draw of {draws} within +-{bound} of the principal moments {moments:?} kg m^2 satisfies the triangle inequality (a + b >= c) of a rigid body; the base inertia is (nearly) that of a rod or a plate: give a smaller bound"
    )]
    Inertia { bound: f64, moments: [f64; 3], draws: usize },
    /// The base inertia is not symmetric positive definite with finite moments.
    #[error("the base inertia has principal moments {moments:?} kg m^2; it must be positive definite to be perturbed")]
    BaseInertia { moments: [f64; 3] },
}

/// Whether the moments `l` satisfy `l_a + l_b >= l_c` for every order.
fn triangle(l: &[f64; 3]) -> bool {
    l[0] + l[1] >= l[2] && l[1] + l[2] >= l[0] && l[0] + l[2] >= l[1]
}

/// `base` perturbed within `spec` by the draws of `seed` (bounds already checked: finite,
/// `mass` and `inertia` in `[0, 1)`, `com >= 0`).
///
/// # Errors
/// [`PerturbError`] when no valid inertia was drawn or the base inertia is not positive definite.
pub fn perturb(base: &Payload, spec: &PerturbSpec, seed: u64) -> Result<Payload, PerturbError> {
    let mut d = Draws::new(seed, Stream::Payload);
    let mass = base.mass * (1.0 + spec.mass * d.symmetric());
    let com = base.com + d.in_unit_ball() * spec.com;
    let inertia = if spec.inertia == 0.0 {
        base.inertia
    } else {
        let eig = SymmetricEigen::new(base.inertia);
        let l = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
        if !l.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(PerturbError::BaseInertia { moments: l });
        }
        let mut drawn = None;
        for _ in 0..MAX_INERTIA_DRAWS {
            let m = [0, 1, 2].map(|i| l[i] * (1.0 + spec.inertia * d.symmetric()));
            if triangle(&m) {
                drawn = Some(m);
                break;
            }
        }
        let m = drawn.ok_or(PerturbError::Inertia { bound: spec.inertia, moments: l, draws: MAX_INERTIA_DRAWS })?;
        let q = eig.eigenvectors;
        let i = q * Matrix3::from_diagonal(&Vector3::from(m)) * q.transpose();
        // Exactly symmetric (the product is only to rounding).
        (i + i.transpose()) * 0.5
    };
    Ok(Payload { mass, com, inertia })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_triangle_inequality_is_checked_in_every_order() {
        assert!(triangle(&[1.0, 1.0, 2.0]));
        assert!(!triangle(&[1.0, 1.0, 2.1]));
        assert!(!triangle(&[2.1, 1.0, 1.0]));
        assert!(!triangle(&[1.0, 2.1, 1.0]));
    }
}
