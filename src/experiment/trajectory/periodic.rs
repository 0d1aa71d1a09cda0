//! Periodic trajectories that never end: the ramped circle, the Lissajous figure, and the
//! orientation oscillation either may carry. Each quantity is a [`Jet`] built by the product
//! and chain rules from the profiles in [`super::profile`].

use std::f64::consts::TAU;

use nalgebra::{Matrix3, Vector3};

use super::error::{ROOT, TrajectoryError, finite, non_negative, positive};
use super::profile::{Jet, envelope, ramped_phase, sinusoid};
use super::spec::{CirclePlane, OrientationSpec};
use crate::robot::math::so3_exp;

/// A validated orientation oscillation `R(t) = exp([a] theta(t)) R_start`,
/// `theta = amplitude E(t) sin(omega t)`; world angular velocity `a theta'`, acceleration
/// `a theta''`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Oscillation {
    /// Unit rotation axis `a` (world frame).
    axis: Vector3<f64>,
    /// Peak angle (rad), `>= 0`.
    amplitude: f64,
    /// Angular frequency `2 pi / period` (rad/s).
    omega: f64,
}

impl Oscillation {
    /// Validate `spec` (field paths under `trajectory.orientation`).
    pub(crate) fn new(spec: &OrientationSpec) -> Result<Oscillation, TrajectoryError> {
        let field = |name: &str| format!("{ROOT}.orientation.{name}");
        let mut axis = Vector3::zeros();
        for i in 0..3 {
            axis[i] = finite(&|| format!("{}[{i}]", field("axis")), spec.axis[i])?;
        }
        let norm = axis.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(TrajectoryError::ZeroAxis { field: field("axis") });
        }
        let amplitude = non_negative(
            &|| field("amplitude_deg"),
            spec.amplitude_deg,
            "deg",
            "give the peak angle as a magnitude; negate `axis` to reverse the rotation",
        )?
        .to_radians();
        let period =
            positive(&|| field("period"), spec.period, "s", "the period is the duration of one full oscillation")?;
        Ok(Oscillation { axis: axis / norm, amplitude, omega: TAU / period })
    }

    /// `theta(t)` (rad) and its derivatives, with `env` the ramp envelope `E(t)`:
    /// `theta' = A (E' sin + E omega cos)`, `theta'' = A (E'' sin + 2 E' omega cos - E omega^2 sin)`.
    fn angle(&self, t: f64, env: Jet) -> Jet {
        env.mul(sinusoid(t, self.omega, 0.0)).scale(self.amplitude)
    }

    /// Orientation `exp([a] theta) R_start`, world angular velocity and acceleration.
    pub(crate) fn sample(&self, t: f64, env: Jet, start: &Matrix3<f64>) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
        let th = self.angle(t, env);
        (so3_exp(&(self.axis * th.value)) * start, self.axis * th.rate, self.axis * th.accel)
    }

    /// Whether the oscillation turns about world y only (or not at all).
    pub(crate) fn is_planar(&self, tol: f64) -> bool {
        self.amplitude <= tol || (self.axis.x.abs() <= tol && self.axis.z.abs() <= tol)
    }
}

/// Validate an optional oscillation.
fn oscillation(spec: Option<&OrientationSpec>) -> Result<Option<Oscillation>, TrajectoryError> {
    spec.map(Oscillation::new).transpose()
}

/// Validate a ramp duration (s), `>= 0`.
fn ramp(value: f64) -> Result<f64, TrajectoryError> {
    non_negative(&|| format!("{ROOT}.ramp"), value, "s", "use 0 to start at full speed without a ramp")
}

/// A position offset (m, world) with its first and second time derivatives.
pub(crate) type Offset = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

/// A validated circle: `p = p0 + r (cos phase - 1) e1 + r sin phase e2` with
/// `phase' = omega S(t / ramp)` (see [`ramped_phase`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CirclePath {
    /// Radius (m).
    radius: f64,
    /// Full-speed angular rate `2 pi / period` (rad/s).
    omega: f64,
    /// World plane.
    plane: CirclePlane,
    /// Ramp duration (s), `>= 0`.
    ramp: f64,
    /// Optional orientation oscillation.
    pub(crate) orientation: Option<Oscillation>,
}

impl CirclePath {
    /// Validate the circle's fields (`ramp` defaults to one `period`).
    pub(crate) fn new(
        radius: f64,
        period: f64,
        plane: CirclePlane,
        ramp_s: Option<f64>,
        orientation: Option<&OrientationSpec>,
    ) -> Result<CirclePath, TrajectoryError> {
        let radius = non_negative(
            &|| format!("{ROOT}.radius"),
            radius,
            "m",
            "give the radius as a length; `plane` fixes where the circle lies",
        )?;
        let period =
            positive(&|| format!("{ROOT}.period"), period, "s", "the period is the duration of one revolution")?;
        let ramp = ramp(ramp_s.unwrap_or(period))?;
        Ok(CirclePath { radius, omega: TAU / period, plane, ramp, orientation: oscillation(orientation)? })
    }

    /// The ramp envelope `E(t)` (shared with the orientation oscillation).
    pub(crate) fn envelope(&self, t: f64) -> Jet {
        envelope(t, self.ramp)
    }

    /// Offset of `O` from the start position and its derivatives (chain rule on
    /// `cos phase`, `sin phase`):
    /// `v = r phase' (-sin e1 + cos e2)`,
    /// `a = r phase'' (-sin e1 + cos e2) - r phase'^2 (cos e1 + sin e2)`.
    pub(crate) fn offset(&self, t: f64) -> Offset {
        let phase = ramped_phase(t, self.omega, self.ramp);
        let c = phase.cos();
        let s = phase.sin();
        let (i1, i2) = self.plane.axes();
        let mut out = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        out.0[i1] = self.radius * (c.value - 1.0);
        out.1[i1] = self.radius * c.rate;
        out.2[i1] = self.radius * c.accel;
        out.0[i2] = self.radius * s.value;
        out.1[i2] = self.radius * s.rate;
        out.2[i2] = self.radius * s.accel;
        out
    }

    /// Whether the circle lies in the x-z plane (or has zero radius) and any oscillation
    /// turns about world y only.
    pub(crate) fn is_planar(&self, tol: f64) -> bool {
        (self.plane == CirclePlane::Xz || self.radius <= tol)
            && self.orientation.as_ref().is_none_or(|o| o.is_planar(tol))
    }
}

/// A validated Lissajous figure: per world axis `i`,
/// `p_i = p0_i + E(t) A_i (sin(2 pi f_i t + phi_i) - sin phi_i)`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LissajousPath {
    /// Amplitudes (m).
    amplitude: [f64; 3],
    /// Angular frequencies `2 pi f_i` (rad/s).
    omega: [f64; 3],
    /// Phases (rad).
    phase: [f64; 3],
    /// `sin phi_i`, the offset that starts the figure at `p0` (computed once).
    sin_phase: [f64; 3],
    /// Envelope ramp duration (s), `>= 0`.
    ramp: f64,
    /// Optional orientation oscillation.
    pub(crate) orientation: Option<Oscillation>,
}

impl LissajousPath {
    /// Validate the figure's fields (`ramp` defaults to `1 / min f_i` over nonzero `f_i`).
    pub(crate) fn new(
        amplitude: &[f64; 3],
        frequency_hz: &[f64; 3],
        phase_deg: &[f64; 3],
        ramp_s: Option<f64>,
        orientation: Option<&OrientationSpec>,
    ) -> Result<LissajousPath, TrajectoryError> {
        let mut out =
            LissajousPath { amplitude: [0.0; 3], omega: [0.0; 3], phase: [0.0; 3], sin_phase: [0.0; 3], ramp: 0.0, orientation: None };
        for i in 0..3 {
            out.amplitude[i] = non_negative(
                &|| format!("{ROOT}.amplitude[{i}]"),
                amplitude[i],
                "m",
                "give the amplitude as a magnitude; add 180 to `phase_deg` to reverse the axis",
            )?;
            out.omega[i] = TAU
                * non_negative(
                    &|| format!("{ROOT}.frequency_hz[{i}]"),
                    frequency_hz[i],
                    "Hz",
                    "give the frequency as a magnitude; add 180 to `phase_deg` to reverse the axis",
                )?;
            out.phase[i] = finite(&|| format!("{ROOT}.phase_deg[{i}]"), phase_deg[i])?.to_radians();
            out.sin_phase[i] = out.phase[i].sin();
        }
        let slowest = frequency_hz.iter().copied().filter(|f| *f > 0.0).fold(f64::INFINITY, f64::min);
        let default_ramp = if slowest.is_finite() { 1.0 / slowest } else { 0.0 };
        out.ramp = ramp(ramp_s.unwrap_or(default_ramp))?;
        out.orientation = oscillation(orientation)?;
        Ok(out)
    }

    /// The ramp envelope `E(t)` (shared with the orientation oscillation).
    pub(crate) fn envelope(&self, t: f64) -> Jet {
        envelope(t, self.ramp)
    }

    /// Offset of `O` and its derivatives: with `g = A (sin(omega t + phi) - sin phi)`,
    /// `p' = E' g + E g'`, `p'' = E'' g + 2 E' g' + E g''` (product rule).
    pub(crate) fn offset(&self, t: f64) -> Offset {
        let env = self.envelope(t);
        let mut out = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        for i in 0..3 {
            let mut g = sinusoid(t, self.omega[i], self.phase[i]);
            g.value -= self.sin_phase[i];
            let p = env.mul(g.scale(self.amplitude[i]));
            out.0[i] = p.value;
            out.1[i] = p.rate;
            out.2[i] = p.accel;
        }
        out
    }

    /// Whether the figure has no y motion and any oscillation turns about world y only.
    pub(crate) fn is_planar(&self, tol: f64) -> bool {
        (self.amplitude[1] <= tol || self.omega[1] == 0.0) && self.orientation.as_ref().is_none_or(|o| o.is_planar(tol))
    }
}
