//! The checks of keyframe `grasp` when a scene is loaded ([`super::Scene::from_model`]): every
//! arm's task Jacobian at `O` well conditioned, and every weld satisfied (the run starts there).

use nalgebra::DMatrix;

use super::{Scene, SceneError};

/// Largest weld position residual accepted at keyframe `grasp` (m).
pub const WELD_TOLERANCE_M: f64 = 1e-5;

/// Largest weld orientation residual accepted at keyframe `grasp`: `|Im(q)|`, the sine of half
/// the angle (5e-6 is an angle of 1e-5 rad).
pub const WELD_TOLERANCE_ROT: f64 = 5e-6;

/// Condition number of a matrix (infinite when it has fewer columns than rows or is rank-deficient).
pub fn condition_number(j: &DMatrix<f64>) -> f64 {
    if j.ncols() < j.nrows() || j.nrows() == 0 {
        return f64::INFINITY;
    }
    // Non-finite entries would keep nalgebra's SVD iterating for ever; the SVD is bounded too.
    if !j.iter().all(|v| v.is_finite()) {
        return f64::INFINITY;
    }
    let Some(svd) = j.clone().try_svd(false, false, f64::EPSILON, 10_000) else {
        return f64::INFINITY;
    };
    let s = svd.singular_values;
    let (max, min) = s.iter().fold((0.0_f64, f64::INFINITY), |(a, b), &x| (a.max(x), b.min(x)));
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// Refuse a scene whose keyframe `grasp` has an arm past `max_condition` or a broken weld.
///
/// # Errors
/// [`SceneError::SingularKeyframe`] naming the arm; [`SceneError::Invalid`] for the keyframe,
/// naming the arm whose weld is off and by how much.
pub(super) fn check(scene: &Scene, max_condition: f64) -> Result<(), SceneError> {
    let data = scene.grasp_data()?;
    let residuals = scene.weld_residuals(&data);
    let off = |(pos, rot): &(f64, f64)| pos.is_nan() || rot.is_nan() || *pos > WELD_TOLERANCE_M || *rot > WELD_TOLERANCE_ROT;
    for (k, c) in scene.conditions_at(&data).into_iter().enumerate() {
        if c.is_nan() || c > max_condition {
            let arm = scene.layout.arms[k].name.clone();
            // A keyframe that also breaks a weld is usually the cause (a hand-edited scene whose
            // `qpos` no longer follows its body order, say): say so.
            let hint = match residuals.iter().position(off) {
                Some(j) => format!(
                    "; the keyframe also breaks the weld of arm `{}` (off by {:.3e} m): is its qpos in the order of the joints in the file (the object's first when its body comes first)?",
                    scene.layout.arms[j].name, residuals[j].0
                ),
                None => String::new(),
            };
            return Err(SceneError::SingularKeyframe { file: scene.file.clone(), arm, condition: c, limit: max_condition, hint });
        }
    }
    // Every weld must hold at the keyframe: the run starts there, and a weld that is off
    // snaps shut in the first steps (a transient the measurements would blame on the
    // distributor).
    for (arm, &(pos, rot)) in scene.layout.arms.iter().zip(&residuals) {
        if off(&(pos, rot)) {
            return Err(SceneError::Invalid {
                file: scene.file.clone(),
                element: "keyframe",
                name: "grasp".into(),
                reason: format!(
                    "the weld of arm `{}` is off by {pos:.3e} m and {:.3e} rad (tolerance {WELD_TOLERANCE_M:e} m, \
                     {:.0e} rad); the keyframe must satisfy every weld (`coload scene` writes such keyframes, see models/README.md)",
                    arm.name,
                    2.0 * rot.min(1.0).asin(),
                    2.0 * WELD_TOLERANCE_ROT.asin(),
                ),
            });
        }
    }
    Ok(())
}
