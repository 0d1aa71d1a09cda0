//! `coload distribute` and `coload ellipsoid`: one problem file, one answer.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Context;

use coload::distributor::ellipsoid::{self, EllipsoidError};
use coload::distributor::{self, Method, Status, spec};

use crate::output::{Format, emit};

/// Distribute the problem's object wrench among its arms with `method`. Exit 0 `optimal`, 3
/// `infeasible` or `singular`, 4 the iteration limit.
pub(crate) fn distribute(file: &Path, method: Method, format: Format) -> anyhow::Result<ExitCode> {
    let (problem, settings) = spec::load(file)?;
    // Every result on a capped problem reports s*, whatever the method (the library).
    let d = distributor::distribute(&problem, method, &settings).with_context(|| format!("{}", file.display()))?;
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(&d)? + "\n"))?,
        Format::Table => emit(&coload::report::distribution_table(&d))?,
    }
    Ok(ExitCode::from(match d.status {
        Status::Optimal => 0,
        Status::Infeasible | Status::Singular => 3,
        Status::IterationLimit => 4,
    }))
}

/// The single- and multi-arm ellipsoids (1)-(20) of the problem's arms. Exit 3 when an arm or
/// the team is singular.
pub(crate) fn ellipsoids(file: &Path, format: Format) -> anyhow::Result<ExitCode> {
    let (problem, settings) = spec::load(file)?;
    settings.check().map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let report = match ellipsoid::ellipsoids_with_limit(&problem, settings.max_condition) {
        Ok(r) => r,
        Err(e @ (EllipsoidError::SingularArm { .. } | EllipsoidError::SingularTeam { .. })) => {
            eprintln!("coload: {}: {e}", file.display());
            return Ok(ExitCode::from(3));
        }
        Err(e) => return Err(anyhow::anyhow!("{}: {e}", file.display())),
    };
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n"))?,
        Format::Table => emit(&ellipsoid::render_table(&report))?,
    }
    Ok(ExitCode::SUCCESS)
}
