//! The [`Ellipsoid`] type, `{x : x^T Q x <= 1}` with its semi-axes, principal axes and
//! volume, and the unit-ball volume `D(m)` (3) that volumes are measured in. Units: those of
//! the ellipsoid described (module docs of `ellipsoid.rs`).

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Serialize, Serializer};

use super::EllipsoidError;

/// `Gamma(k / 2)` for a positive integer `k`, exact up to floating-point rounding (no
/// approximation formula): `Gamma(1) = 1`, `Gamma(1/2) = sqrt(pi)` and `Gamma(x + 1) =
/// x Gamma(x)`. `k = 0` is the pole at 0 and gives `+inf`; so does overflow (`k > 342`).
pub fn gamma_half_integer(k: u32) -> f64 {
    if k == 0 {
        return f64::INFINITY;
    }
    // Start at Gamma(1) (k even) or Gamma(1/2) (k odd) and climb in unit steps.
    let (mut x, mut g) = if k.is_multiple_of(2) {
        (1.0, 1.0)
    } else {
        (0.5, std::f64::consts::PI.sqrt())
    };
    while 2.0 * x < f64::from(k) {
        g *= x;
        x += 1.0;
    }
    g
}

/// `D(m) = pi^(m/2) / Gamma(m/2 + 1)` (3): the volume of the unit ball in R^m
/// (`D(0) = 1`, `D(1) = 2`, `D(2) = pi`, `D(3) = 4 pi / 3`, `D(6) = pi^3 / 6`).
///
/// Evaluated as the product `D(m) = D(m - 2) * 2 pi / m`, which is (3) with the powers of pi
/// and the factors of [`gamma_half_integer`] interleaved: the same number, but it never
/// overflows (for large m it underflows gracefully towards 0).
pub fn unit_ball_volume(m: usize) -> f64 {
    let mut d = if m.is_multiple_of(2) { 1.0 } else { 2.0 };
    let mut j = if m.is_multiple_of(2) { 2 } else { 3 };
    while j <= m {
        d *= 2.0 * std::f64::consts::PI / j as f64;
        j += 2;
    }
    d
}

/// The ellipsoid `{x in R^m : x^T Q x <= 1}` (its boundary `x^T Q x = 1`), `Q` symmetric
/// positive definite, m x m. Units: those of the ellipsoid it describes (see the module docs).
///
/// JSON: `matrix` as a list of rows, `semi_axes` as a list, `axes` as a list of the m unit
/// principal directions (the columns), `volume` a number.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ellipsoid {
    /// The quadratic-form matrix `Q` of `x^T Q x = 1` (m x m, symmetric).
    #[serde(serialize_with = "rows")]
    pub matrix: DMatrix<f64>,
    /// Semi-axis lengths `1/sqrt(eig(Q))`, descending (m).
    #[serde(serialize_with = "vector")]
    pub semi_axes: DVector<f64>,
    /// Columns: unit principal directions (eigenvectors of `Q`), in the order of `semi_axes`.
    /// Sign convention: each column's largest-magnitude component is positive (the first of
    /// equal-magnitude ones). Directions of repeated semi-axes are any orthonormal basis of
    /// their eigenspace.
    #[serde(serialize_with = "columns")]
    pub axes: DMatrix<f64>,
    /// Volume `D(m) prod_i semi_axes_i = D(m) / sqrt(det Q)`, cf. (2), (6), (20).
    pub volume: f64,
}

impl Ellipsoid {
    /// The ellipsoid `x^T Q x = 1` of a symmetric positive definite `Q` (symmetrised as
    /// `(Q + Q^T)/2`), via nalgebra's `SymmetricEigen`.
    ///
    /// # Errors
    /// [`EllipsoidError::InvalidForm`] when `Q` is empty, not square, not finite or not
    /// positive definite (smallest eigenvalue <= 0).
    pub fn from_quadratic_form(q: &DMatrix<f64>) -> Result<Ellipsoid, EllipsoidError> {
        let bad = |reason: String| Err(EllipsoidError::InvalidForm { reason });
        if q.nrows() != q.ncols() || q.nrows() == 0 {
            return bad(format!(
                "matrix is {} x {}, expected m x m with m >= 1",
                q.nrows(),
                q.ncols()
            ));
        }
        if q.iter().any(|x| !x.is_finite()) {
            return bad("matrix has a NaN or infinite entry".into());
        }
        let sym = (q + q.transpose()) * 0.5;
        let eig = SymmetricEigen::new(sym);
        let smallest = eig.eigenvalues.min();
        if smallest.is_nan() || smallest <= 0.0 {
            return bad(format!(
                "matrix is not positive definite (smallest eigenvalue {smallest:e})"
            ));
        }
        let semi: Vec<f64> = eig.eigenvalues.iter().map(|l| 1.0 / l.sqrt()).collect();
        Ok(Ellipsoid::from_semi_axes(&semi, &eig.eigenvectors))
    }

    /// Build from semi-axes and their unit directions (columns of `dirs`, same order, any
    /// order overall): sorts descending, fixes signs, forms `Q = V diag(1/s^2) V^T`.
    pub(super) fn from_semi_axes(semi: &[f64], dirs: &DMatrix<f64>) -> Ellipsoid {
        let m = semi.len();
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| semi[b].total_cmp(&semi[a]));
        let mut axes = DMatrix::<f64>::zeros(m, m);
        let mut semi_axes = DVector::<f64>::zeros(m);
        for (c, &i) in order.iter().enumerate() {
            let mut v = dirs.column(i).into_owned();
            let n = v.norm();
            if n > 0.0 {
                v /= n;
            }
            let big = v.amax();
            // First component within rounding of the largest magnitude decides the sign.
            if let Some(p) = v.iter().position(|x| x.abs() >= big * (1.0 - 1e-9))
                && v[p] < 0.0
            {
                v = -v;
            }
            axes.set_column(c, &v);
            semi_axes[c] = semi[i];
        }
        let mut matrix = DMatrix::<f64>::zeros(m, m);
        for c in 0..m {
            let v = axes.column(c);
            let q = 1.0 / (semi_axes[c] * semi_axes[c]);
            matrix += (v * v.transpose()) * q;
        }
        matrix = (&matrix + matrix.transpose()) * 0.5;
        let volume = unit_ball_volume(m) * semi_axes.iter().product::<f64>();
        Ellipsoid {
            matrix,
            semi_axes,
            axes,
            volume,
        }
    }

    /// Dimension m.
    pub fn dim(&self) -> usize {
        self.semi_axes.len()
    }

    /// `x^T Q x` (1 on the boundary, < 1 inside). `x` has m entries.
    pub fn quadratic(&self, x: &DVector<f64>) -> f64 {
        x.dot(&(&self.matrix * x))
    }

    /// True when `x^T Q x <= 1`.
    pub fn contains(&self, x: &DVector<f64>) -> bool {
        self.quadratic(x) <= 1.0
    }

    /// The boundary point `semi_axes[i] * axes[:, i]` at the end of the i-th principal
    /// semi-axis (0 = largest).
    ///
    /// # Panics
    /// If `i >= m`.
    pub fn boundary_point(&self, i: usize) -> DVector<f64> {
        self.axes.column(i) * self.semi_axes[i]
    }

    /// Largest over smallest semi-axis (>= 1; 1 for a ball): the isotropy ratio. For an arm's
    /// ellipsoids it is `cond(J_k W_k^{1/2})`; for the team's it is `cond(M)^{1/2}`.
    pub fn axis_ratio(&self) -> f64 {
        self.semi_axes.max() / self.semi_axes.min()
    }

    /// The level set `{x : x^T Q x <= level}`: semi-axes times `sqrt(level)`, `Q / level`,
    /// volume times `level^(m/2)`. `None` unless `level` is finite and > 0 (level 0 is a
    /// point, which this type cannot represent).
    pub fn scaled(&self, level: f64) -> Option<Ellipsoid> {
        if !(level > 0.0 && level.is_finite()) {
            return None;
        }
        let s = level.sqrt();
        let semi: Vec<f64> = self.semi_axes.iter().map(|a| a * s).collect();
        let e = Ellipsoid::from_semi_axes(&semi, &self.axes);
        e.is_finite().then_some(e)
    }

    pub(super) fn is_finite(&self) -> bool {
        self.volume.is_finite()
            && self.volume > 0.0
            && self.matrix.iter().all(|x| x.is_finite())
            && self.semi_axes.iter().all(|x| x.is_finite() && *x > 0.0)
    }
}

fn rows<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    let v: Vec<Vec<f64>> = m.row_iter().map(|r| r.iter().copied().collect()).collect();
    v.serialize(s)
}

fn columns<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    let v: Vec<Vec<f64>> = m
        .column_iter()
        .map(|c| c.iter().copied().collect())
        .collect();
    v.serialize(s)
}

/// Serialise a vector as a JSON list.
pub(super) fn vector<S: Serializer>(v: &DVector<f64>, s: S) -> Result<S::Ok, S::Error> {
    v.as_slice().serialize(s)
}
