//! The error norms and accumulators every comparison in coload uses: the native model against
//! MuJoCo (`coload validate`, the run's measurement), planned against transmitted wrenches,
//! the recorder's residuals and the tests. NaN never hides: it counts as infinite.

/// `max_i |a_i - b_i| / max(1, max_i |b_i|)` over the entries: absolute for quantities below
/// 1, relative above; `b` is the reference (MuJoCo's value). Infinite when the lengths differ
/// or an entry is NaN.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    let diff = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, worse);
    let scale = b.iter().map(|x| x.abs()).fold(1.0, worse);
    let e = diff / scale;
    if e.is_nan() { f64::INFINITY } else { e }
}

/// The larger of two errors, NaN counting as infinite.
pub fn worse(a: f64, b: f64) -> f64 {
    let f = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    f(a).max(f(b))
}

/// RMS and maximum of a stream of non-negative numbers (absolute values are taken; NaN counts
/// as infinite).
#[derive(Debug, Clone, Copy, Default)]
pub struct RmsMax {
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl RmsMax {
    /// Add one value.
    pub fn push(&mut self, v: f64) {
        let v = if v.is_nan() { f64::INFINITY } else { v.abs() };
        self.sum_sq += v * v;
        self.max = self.max.max(v);
        self.n += 1;
    }
    /// Root mean square; `None` when nothing was pushed.
    pub fn rms(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sum_sq / self.n as f64).sqrt())
    }
    /// Maximum; `None` when nothing was pushed.
    pub fn max(&self) -> Option<f64> {
        (self.n > 0).then_some(self.max)
    }
    /// Number of values.
    pub fn count(&self) -> usize {
        self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_never_hides() {
        assert_eq!(rel_err(&[f64::NAN], &[1.0]), f64::INFINITY);
        assert_eq!(rel_err(&[1.0], &[1.0, 2.0]), f64::INFINITY);
        assert_eq!(worse(f64::NAN, 1.0), f64::INFINITY);
        let mut r = RmsMax::default();
        r.push(f64::NAN);
        assert_eq!(r.max(), Some(f64::INFINITY));
    }

    #[test]
    fn absolute_below_one_relative_above() {
        assert!((rel_err(&[0.5], &[0.25]) - 0.25).abs() < 1e-15);
        assert!((rel_err(&[110.0], &[100.0]) - 0.1).abs() < 1e-15);
    }

    #[test]
    fn rms_and_max() {
        let mut r = RmsMax::default();
        assert_eq!((r.rms(), r.max()), (None, None));
        for v in [3.0, -4.0] {
            r.push(v);
        }
        assert!((r.rms().unwrap() - (12.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(r.max(), Some(4.0));
    }
}
