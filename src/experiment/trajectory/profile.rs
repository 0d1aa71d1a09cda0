//! Scalar time profiles with their exact first and second time derivatives: the minimum-jerk
//! blend of a waypoint segment, the smoothstep ramp envelope, the ramped circle phase, and
//! sinusoids. Everything the trajectories need is composed from these by the product and
//! chain rules, so no derivative is ever taken numerically.

/// A scalar function of time and its first two time derivatives at one instant:
/// `value`, `rate = d value / dt`, `accel = d^2 value / dt^2` (units of the value per s, per s^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Jet {
    pub value: f64,
    pub rate: f64,
    pub accel: f64,
}

impl Jet {
    /// A constant.
    pub(crate) fn constant(value: f64) -> Jet {
        Jet { value, rate: 0.0, accel: 0.0 }
    }

    /// `c * self`.
    pub(crate) fn scale(self, c: f64) -> Jet {
        Jet { value: c * self.value, rate: c * self.rate, accel: c * self.accel }
    }

    /// Product rule: `(f g)' = f' g + f g'`, `(f g)'' = f'' g + 2 f' g' + f g''`.
    pub(crate) fn mul(self, g: Jet) -> Jet {
        Jet {
            value: self.value * g.value,
            rate: self.rate * g.value + self.value * g.rate,
            accel: self.accel * g.value + 2.0 * self.rate * g.rate + self.value * g.accel,
        }
    }

    /// Chain rule for `sin(f)`: `cos f f'` and `-sin f f'^2 + cos f f''`.
    pub(crate) fn sin(self) -> Jet {
        let (s, c) = self.value.sin_cos();
        Jet { value: s, rate: c * self.rate, accel: -s * self.rate * self.rate + c * self.accel }
    }

    /// Chain rule for `cos(f)`: `-sin f f'` and `-cos f f'^2 - sin f f''`.
    pub(crate) fn cos(self) -> Jet {
        let (s, c) = self.value.sin_cos();
        Jet { value: c, rate: -s * self.rate, accel: -c * self.rate * self.rate - s * self.accel }
    }
}

/// The quintic smoothstep (also the minimum-jerk blend) `S(u) = 10u^3 - 15u^4 + 6u^5` and its
/// derivatives in `u`: `S' = 30u^2 (1 - u)^2`, `S'' = 60u - 180u^2 + 120u^3`, for `u` in `[0, 1]`.
/// `S(0) = 0`, `S(1) = 1`, `S'` and `S''` vanish at both ends.
pub(crate) fn smoothstep(u: f64) -> (f64, f64, f64) {
    let u2 = u * u;
    let s = u2 * u * (10.0 + u * (-15.0 + 6.0 * u));
    let ds = 30.0 * u2 * (1.0 - u) * (1.0 - u);
    let dds = u * (60.0 + u * (-180.0 + 120.0 * u));
    (s, ds, dds)
}

/// Minimum-jerk blend of a rest-to-rest segment of duration `duration` (s) at `elapsed` s into
/// it: `s(u) = S(u)` with `u = elapsed / duration`, `ds/dt = S'(u) / T`, `d2s/dt2 = S''(u) / T^2`.
/// Clamped to `0` before and `1` after the segment.
pub(crate) fn min_jerk(elapsed: f64, duration: f64) -> Jet {
    if elapsed <= 0.0 {
        return Jet::constant(0.0);
    }
    if elapsed >= duration {
        return Jet::constant(1.0);
    }
    let (s, ds, dds) = smoothstep(elapsed / duration);
    Jet { value: s, rate: ds / duration, accel: dds / duration / duration }
}

/// The ramp envelope `E(t) = S(t / ramp)` for `t < ramp`, `1` afterwards (`ramp` in s; a zero
/// ramp gives `E = 1` throughout): `E' = S'(x) / ramp`, `E'' = S''(x) / ramp^2`, `x = t / ramp`.
pub(crate) fn envelope(t: f64, ramp: f64) -> Jet {
    if ramp <= 0.0 || t >= ramp {
        return Jet::constant(1.0);
    }
    let x = (t / ramp).max(0.0);
    let (s, ds, dds) = smoothstep(x);
    Jet { value: s, rate: ds / ramp, accel: dds / ramp / ramp }
}

/// Phase (rad) of a rotation whose rate rises smoothly from 0 to `omega` (rad/s) over `ramp` s:
/// `phase' = omega S(t / ramp)`, so for `x = t / ramp < 1`
/// `phase = omega ramp P(x)` with `P(x) = int_0^x S = 2.5x^4 - 3x^5 + x^6`,
/// `phase'' = omega S'(x) / ramp`; after the ramp (`P(1) = 1/2`) `phase = omega (t - ramp / 2)`,
/// `phase' = omega`, `phase'' = 0`. A zero ramp gives `phase = omega t` from the start.
pub(crate) fn ramped_phase(t: f64, omega: f64, ramp: f64) -> Jet {
    if ramp <= 0.0 {
        return Jet { value: omega * t, rate: omega, accel: 0.0 };
    }
    if t >= ramp {
        return Jet { value: omega * (t - 0.5 * ramp), rate: omega, accel: 0.0 };
    }
    let x = (t / ramp).max(0.0);
    let p = x * x * x * x * (2.5 + x * (-3.0 + x));
    let (s, ds, _) = smoothstep(x);
    Jet { value: omega * ramp * p, rate: omega * s, accel: omega * ds / ramp }
}

/// `sin(omega t + phase)` with `omega` in rad/s and `phase` in rad.
pub(crate) fn sinusoid(t: f64, omega: f64, phase: f64) -> Jet {
    Jet { value: omega * t + phase, rate: omega, accel: 0.0 }.sin()
}
