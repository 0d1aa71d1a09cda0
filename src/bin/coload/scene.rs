//! `coload scene` (write a generated MJCF scene) and `coload validate` (the native model
//! against MuJoCo on a scene).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;

use crate::output::{Format, emit};

/// Write the scene `kind` (with `arms` arms where the kind takes a count, the arm types of
/// `--arm` (`panda`, or `ur5e,ur5e,panda`) and the payload's mass (kg) and full box size (m)
/// where given) to `out`, or to standard output.
pub(crate) fn scene(kind: &str, arms: Option<usize>, arm: Option<&str>, mass: Option<f64>, size: Option<&[f64]>, out: Option<&PathBuf>) -> anyhow::Result<ExitCode> {
    use coload::sim::scene_gen::{ArmKind, Payload, scene_by_name};
    let kinds = arm.map(ArmKind::parse_list).transpose()?.unwrap_or_default();
    let size = match size {
        None => None,
        Some(&[x, y, z]) => Some([x, y, z]),
        Some(s) => anyhow::bail!("--payload-size takes three lengths X,Y,Z in m (the box's full size), not {} numbers", s.len()),
    };
    let xml = scene_by_name(kind, arms, &Payload { mass, size }, &kinds)?;
    match out {
        Some(path) => std::fs::write(path, xml).with_context(|| format!("{}: cannot write the scene", path.display()))?,
        None => emit(&xml)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// Check the native kinematics and dynamics against MuJoCo at `samples` random consistent
/// states. Exit 1 when a quantity disagrees above the threshold (named on stderr).
pub(crate) fn validate(model: &Path, samples: usize, seed: u64, format: Format) -> anyhow::Result<ExitCode> {
    use coload::sim::validate::{self, ValidateOptions};
    let report = validate::validate(model, &ValidateOptions { samples, seed })?;
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n"))?,
        Format::Table => emit(&validate::render_table(&report))?,
    }
    for w in &report.warnings {
        eprintln!("coload: warning: {w}");
    }
    let failures = report.failures();
    if failures.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    eprintln!(
        "coload: {}: the native model disagrees with MuJoCo above {:.0e}: {}",
        model.display(),
        validate::THRESHOLD,
        failures.join(", ")
    );
    Ok(ExitCode::from(1))
}
