//! The load-distribution problem: N arms rigidly holding one object (THEORY.md, "Symbols").
//!
//! Arm `k` has `n_k` joints, a Jacobian `J_k` (m x n_k) mapping its joint velocities to the
//! twist `[linear; angular]` of a frame on its end effector coincident with the object
//! reference point `O` (world frame), the load-free inverse dynamics `C_k = M_k qdd_k + h_k`
//! (n_k, N m), and optionally a power cap `P_k,max`, symmetric torque limits `|tau_k,j| <=
//! tau_k,j,max` and per-joint weights `W_k = diag(w_k)`. The object needs the wrench `w_obj`
//! (m; `[force; moment]` at `O`, world frame, Newton-Euler (22)).
//!
//! The general problem (THEORY.md, case 1 "General form", with weights):
//! minimise `sum_k tau_k^T W_k tau_k`, `tau_k = C_k + J_k^T F_k` (21), subject to
//! `sum_k F_k = w_obj` (22), and optionally `tau_k^T W_k tau_k <= P_k,max` (39) and the boxes.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use super::error::{InputError, MAX_MAGNITUDE, check_finite, check_range};

/// One arm of the team, validated by [`Problem::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// Unique name, used in every message and in the output (`a0`, `a1`, ... by default).
    pub name: String,
    /// `J_k`, m x n_k: joint velocities (rad/s or m/s) to the twist of the grasp frame at `O`,
    /// `[linear (m/s); angular (rad/s)]`, world frame.
    pub jacobian: DMatrix<f64>,
    /// `C_k`, n_k: load-free inverse dynamics torques (N m or N), see (21).
    pub bias: DVector<f64>,
    /// `P_k,max`: cap on `tau_k^T W_k tau_k` ((N m)^2 with unit weights, W with copper-loss
    /// weights `R/K_t^2`). `None`: no cap.
    pub power_cap: Option<f64>,
    /// Symmetric torque limits `|tau_k,j| <= torque_limit[j]` (N m or N), n_k entries > 0.
    pub torque_limit: Option<DVector<f64>>,
    /// Per-joint weights `w_k` (n_k entries > 0), `W_k = diag(w_k)`; `None` means all ones.
    pub weight: Option<DVector<f64>>,
    /// Grasp point relative to `O`, world frame (`[x, y, z]` for m = 6; `[x, z]` for m = 3, the
    /// vertical x-z plane whose wrenches are `[fx, fz, my]`), used only
    /// to split the wrench into its manipulating and internal parts (see `internal.rs`).
    /// `None`: the grasp is taken to be at `O`.
    pub grasp_point: Option<DVector<f64>>,
}

impl Arm {
    /// An arm with no cap, limits or weights, named `a{index}` until [`Problem::new`] is told
    /// otherwise.
    pub fn new(name: impl Into<String>, jacobian: DMatrix<f64>, bias: DVector<f64>) -> Self {
        Arm {
            name: name.into(),
            jacobian,
            bias,
            power_cap: None,
            torque_limit: None,
            weight: None,
            grasp_point: None,
        }
    }

    /// Builder: set the power cap.
    pub fn with_power_cap(mut self, cap: f64) -> Self {
        self.power_cap = Some(cap);
        self
    }

    /// Builder: set symmetric torque limits.
    pub fn with_torque_limit(mut self, limit: DVector<f64>) -> Self {
        self.torque_limit = Some(limit);
        self
    }

    /// Builder: set per-joint weights.
    pub fn with_weight(mut self, weight: DVector<f64>) -> Self {
        self.weight = Some(weight);
        self
    }

    /// Builder: set the grasp point relative to `O`.
    pub fn with_grasp_point(mut self, p: DVector<f64>) -> Self {
        self.grasp_point = Some(p);
        self
    }

    /// Number of joints `n_k`.
    pub fn joints(&self) -> usize {
        self.jacobian.ncols()
    }

    /// Weight of joint `j` (1 when no weights are given).
    pub fn weight_of(&self, j: usize) -> f64 {
        self.weight.as_ref().map_or(1.0, |w| w[j])
    }

    /// The power `tau^T W_k tau` of a torque vector (n_k).
    pub fn power(&self, tau: &[f64]) -> f64 {
        tau.iter().enumerate().map(|(j, t)| self.weight_of(j) * t * t).sum()
    }

    fn validate(&self, m: usize) -> Result<(), InputError> {
        let arm = self.name.as_str();
        let n = self.jacobian.ncols();
        super::limits::check_joints(arm, n)?;
        if self.jacobian.nrows() != m {
            return Err(InputError::Shape {
                arm: arm.into(),
                field: "jacobian",
                expected: format!("{m} rows (the length of object_wrench)"),
                got: format!("{} rows", self.jacobian.nrows()),
            });
        }
        if n < m {
            return Err(InputError::Underactuated { arm: arm.into(), joints: n, m });
        }
        check_jacobian(arm, &self.jacobian)?;
        if let Some(idx) = self.jacobian.iter().position(|v| v.abs() > MAX_MAGNITUDE) {
            return Err(InputError::OutOfRange {
                arm: Some(arm.into()),
                field: jacobian_field(&self.jacobian, idx),
                value: self.jacobian.as_slice()[idx],
                limit: MAX_MAGNITUDE,
                inverse: false,
            });
        }
        if self.bias.len() != n {
            return Err(InputError::Shape {
                arm: arm.into(),
                field: "bias",
                expected: format!("{n} entries (one per jacobian column)"),
                got: format!("{} entries", self.bias.len()),
            });
        }
        check_finite(Some(arm), "bias", self.bias.as_slice())?;
        check_range(Some(arm), "bias", self.bias.as_slice(), false)?;
        if let Some(cap) = self.power_cap {
            check_finite(Some(arm), "power_cap", &[cap])?;
            if cap < 0.0 {
                return Err(InputError::NegativeCap { arm: arm.into(), value: cap });
            }
            // Bounded as every other magnitude: a cap of 1e300 would swamp the others' in the
            // solvers' sums (THEORY.md case 2 adds P_k,max across arms). Omit a cap that
            // should not bind.
            // A positive cap is at least 1 / MAX_MAGNITUDE (below, `dual` and `balanced`
            // lose s* to round-off); exactly 0 is allowed (the arm carries nothing).
            check_range(Some(arm), "power_cap", &[cap], cap != 0.0)?;
        }
        for (field, v) in [("torque_limit", &self.torque_limit), ("weight", &self.weight)] {
            let Some(v) = v else { continue };
            if v.len() != n {
                return Err(InputError::Shape {
                    arm: arm.into(),
                    field,
                    expected: format!("{n} entries (one per joint)"),
                    got: format!("{} entries", v.len()),
                });
            }
            check_finite(Some(arm), field, v.as_slice())?;
            if let Some(index) = v.iter().position(|x| *x <= 0.0) {
                return Err(InputError::NotPositive { arm: arm.into(), field, index, value: v[index] });
            }
            // Weights within [1 / MAX_MAGNITUDE, MAX_MAGNITUDE], torque limits at most
            // MAX_MAGNITUDE (entry `torque_limit[j]` names the joint).
            check_range(Some(arm), field, v.as_slice(), field == "weight")?;
        }
        if let Some(p) = &self.grasp_point {
            let want = grasp_point_len(m);
            if want == 0 || p.len() != want {
                return Err(InputError::Shape {
                    arm: arm.into(),
                    field: "grasp_point",
                    expected: if want == 0 {
                        "no grasp_point (only m = 6 and m = 3 define one)".into()
                    } else {
                        format!("{want} entries (position relative to O, world frame, m)")
                    },
                    got: format!("{} entries", p.len()),
                });
            }
            check_finite(Some(arm), "grasp_point", p.as_slice())?;
            check_range(Some(arm), "grasp_point", p.as_slice(), false)?;
        }
        Ok(())
    }
}

/// The first non-finite entry of `J_k`, named `jacobian[r][c]` (column-major scan, no
/// allocation unless there is an error).
fn check_jacobian(arm: &str, j: &DMatrix<f64>) -> Result<(), InputError> {
    if super::error::all_finite(j.as_slice()) {
        return Ok(());
    }
    match j.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(idx) => Err(InputError::NotFinite { arm: Some(arm.to_owned()), field: jacobian_field(j, idx), value: j.as_slice()[idx] }),
    }
}

/// The field name of entry `idx` (column-major) of a Jacobian: `jacobian[r][c]`, or
/// `jacobian[r]` for a single column.
fn jacobian_field(j: &DMatrix<f64>, idx: usize) -> String {
    let (r, c) = (idx % j.nrows(), idx / j.nrows());
    if j.ncols() > 1 { format!("jacobian[{r}][{c}]") } else { format!("jacobian[{r}]") }
}

/// Length of a grasp point for task dimension `m`: 3 (spatial), 2 (planar), 0 (undefined).
pub fn grasp_point_len(m: usize) -> usize {
    match m {
        6 => 3,
        3 => 2,
        _ => 0,
    }
}

/// A validated problem: finite numbers, consistent dimensions, unique names.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    object_wrench: DVector<f64>,
    arms: Vec<Arm>,
    names: Arc<[String]>,
}

impl Problem {
    /// Validate and build a problem.
    ///
    /// # Errors
    /// [`InputError`] naming the arm and field: wrong dimensions, NaN or infinity, negative
    /// caps, weights or torque limits that are not positive, fewer joints than `m`, duplicate
    /// names, or `m` outside 1..=6.
    pub fn new(object_wrench: DVector<f64>, arms: Vec<Arm>) -> Result<Self, InputError> {
        let m = object_wrench.len();
        if !(1..=6).contains(&m) {
            return Err(InputError::TaskDimension { got: m });
        }
        check_finite(None, "object_wrench", object_wrench.as_slice())?;
        check_range(None, "object_wrench", object_wrench.as_slice(), false)?;
        if arms.is_empty() {
            return Err(InputError::NoArms);
        }
        super::limits::check_arms(arms.len())?;
        for (k, arm) in arms.iter().enumerate() {
            arm.validate(m)?;
            if arms[..k].iter().any(|a| a.name == arm.name) {
                return Err(InputError::DuplicateName { name: arm.name.clone() });
            }
        }
        let names = arms.iter().map(|a| a.name.clone()).collect();
        Ok(Problem { object_wrench, arms, names })
    }

    /// Overwrite the terms that change every control step, in place and without allocating:
    /// `w_obj` from `object_wrench` (m entries), then `fill(k, J_k, C_k, grasp_point_k)` for
    /// every arm, writing into the existing storage (shapes cannot change; the grasp point is
    /// `Some` only when the arm was built with one). Names, caps, limits and weights stay.
    /// Every number written is then checked to be finite.
    ///
    /// # Errors
    /// [`InputError::Shape`] when `object_wrench` has the wrong length; [`InputError::NotFinite`]
    /// naming the arm and entry. The problem then holds the partly updated values and must
    /// not be solved.
    pub fn update_terms(
        &mut self,
        object_wrench: &[f64],
        mut fill: impl FnMut(usize, &mut DMatrix<f64>, &mut DVector<f64>, Option<&mut DVector<f64>>),
    ) -> Result<(), InputError> {
        let m = self.m();
        if object_wrench.len() != m {
            return Err(InputError::Shape {
                arm: "(object)".into(),
                field: "object_wrench",
                expected: format!("{m} entries"),
                got: format!("{} entries", object_wrench.len()),
            });
        }
        self.object_wrench.copy_from_slice(object_wrench);
        check_finite(None, "object_wrench", self.object_wrench.as_slice())?;
        for (k, arm) in self.arms.iter_mut().enumerate() {
            fill(k, &mut arm.jacobian, &mut arm.bias, arm.grasp_point.as_mut());
            check_jacobian(&arm.name, &arm.jacobian)?;
            check_finite(Some(&arm.name), "bias", arm.bias.as_slice())?;
            if let Some(p) = &arm.grasp_point {
                check_finite(Some(&arm.name), "grasp_point", p.as_slice())?;
            }
        }
        Ok(())
    }

    /// Task dimension m (6 spatial, 3 planar).
    pub fn m(&self) -> usize {
        self.object_wrench.len()
    }

    /// Number of arms N.
    pub fn n_arms(&self) -> usize {
        self.arms.len()
    }

    /// `w_obj` (m), `[force; moment]` at `O`, world frame.
    pub fn object_wrench(&self) -> &DVector<f64> {
        &self.object_wrench
    }

    /// The arms, in input order.
    pub fn arms(&self) -> &[Arm] {
        &self.arms
    }

    /// The arm names, in input order (shared, cheap to clone).
    pub fn names(&self) -> &Arc<[String]> {
        &self.names
    }

    /// True when any arm has a power cap.
    pub fn has_caps(&self) -> bool {
        self.arms.iter().any(|a| a.power_cap.is_some())
    }

    /// True when any arm has torque limits.
    pub fn has_torque_limits(&self) -> bool {
        self.arms.iter().any(|a| a.torque_limit.is_some())
    }

    /// Total joints `sum_k n_k`.
    pub fn total_joints(&self) -> usize {
        self.arms.iter().map(Arm::joints).sum()
    }
}
