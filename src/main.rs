//! `coload`: the command line. Thin: parsing and exit codes; the work is in the library.
//!
//! Exit status: 0 success (`optimal`); 1 `validate` found the native model and MuJoCo
//! disagreeing (the quantities are named on stderr); 2 bad input (message on stderr names the file and
//! field); 3 a valid answer that no distribution exists (`infeasible`, `singular`); 4 the
//! solver stopped at its iteration limit.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};

use coload::distributor::ellipsoid::{self, EllipsoidError};
use coload::distributor::{self, Method, Status, spec};

#[derive(Parser)]
#[command(name = "coload", version, about = "Optimal load distribution among cooperating robot arms")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Format {
    Json,
    Table,
}

#[derive(Subcommand)]
enum Command {
    /// Distribute an object wrench among arms (problem file: JSON or YAML).
    Distribute {
        /// Problem file (see README, "Problem files").
        file: PathBuf,
        /// Method: unconstrained, paper, dual, socp, balanced, equal.
        #[arg(long, short, default_value = "dual", value_parser = parse_method)]
        method: Method,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "json")]
        format: Format,
    },
    /// Single- and multi-arm manipulability and force ellipsoids (1)-(20) of a problem's arms.
    Ellipsoid {
        /// Problem file (the same format as `distribute`).
        file: PathBuf,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "json")]
        format: Format,
    },
    /// Write an MJCF scene of arms holding an object (planar, tri, quad, or ring with --arms N),
    /// with a `grasp` keyframe in which every weld is satisfied.
    #[cfg(feature = "sim")]
    Scene {
        /// planar (3 planar 3-joint arms), tri (3 x 6-joint), quad (4 x 6-joint), ring (N x 6-joint).
        kind: String,
        /// Number of arms (ring: 3..=64).
        #[arg(long)]
        arms: Option<usize>,
        /// Output file (default: standard output).
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Check the native kinematics and dynamics against MuJoCo at random consistent states.
    #[cfg(feature = "sim")]
    Validate {
        /// Scene file (MJCF following models/README.md).
        model: PathBuf,
        /// Number of random states.
        #[arg(long, default_value_t = 20)]
        samples: usize,
        /// Seed of the random states.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "json")]
        format: Format,
    },
    /// Print the versions of coload and of the MuJoCo library it runs with.
    Version,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("coload: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Distribute { file, method, format } => {
            let (problem, settings) = spec::load(&file)?;
            let mut d = distributor::distribute(&problem, method, &settings)
                .with_context(|| format!("{}", file.display()))?;
            // Every result on a capped problem reports s*, whatever the method.
            if problem.has_caps() && d.cap_scale_needed.is_none() && d.status != Status::Singular {
                d.cap_scale_needed =
                    distributor::distribute(&problem, Method::Balanced, &settings)?.cap_scale_needed;
            }
            match format {
                Format::Json => println!("{}", serde_json::to_string_pretty(&d)?),
                Format::Table => print!("{}", coload::report::distribution_table(&d)),
            }
            Ok(ExitCode::from(match d.status {
                Status::Optimal => 0,
                Status::Infeasible | Status::Singular => 3,
                Status::IterationLimit => 4,
            }))
        }
        Command::Ellipsoid { file, format } => {
            let (problem, settings) = spec::load(&file)?;
            let report = match ellipsoid::ellipsoids_with_limit(&problem, settings.max_condition) {
                Ok(r) => r,
                Err(e @ (EllipsoidError::SingularArm { .. } | EllipsoidError::SingularTeam { .. })) => {
                    eprintln!("coload: {}: {e}", file.display());
                    return Ok(ExitCode::from(3));
                }
                Err(e) => return Err(anyhow::anyhow!("{}: {e}", file.display())),
            };
            match format {
                Format::Json => println!("{}", serde_json::to_string_pretty(&report)?),
                Format::Table => print!("{}", ellipsoid::render_table(&report)),
            }
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "sim")]
        Command::Scene { kind, arms, out } => {
            let xml = coload::sim::scene_gen::scene_by_name(&kind, arms)?;
            match out {
                Some(path) => std::fs::write(&path, xml)
                    .with_context(|| format!("{}: cannot write the scene", path.display()))?,
                None => print!("{xml}"),
            }
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "sim")]
        Command::Validate { model, samples, seed, format } => {
            use coload::sim::validate::{self, ValidateOptions};
            let report = validate::validate(&model, &ValidateOptions { samples, seed })?;
            match format {
                Format::Json => println!("{}", serde_json::to_string_pretty(&report)?),
                Format::Table => print!("{}", validate::render_table(&report)),
            }
            let failures = report.failures();
            if failures.is_empty() {
                Ok(ExitCode::SUCCESS)
            } else {
                eprintln!(
                    "coload: {}: the native model disagrees with MuJoCo above {:.0e}: {}",
                    model.display(),
                    validate::THRESHOLD,
                    failures.join(", ")
                );
                Ok(ExitCode::from(1))
            }
        }
        Command::Version => {
            println!("coload {}", env!("CARGO_PKG_VERSION"));
            #[cfg(feature = "sim")]
            println!(
                "MuJoCo {} (built for {})",
                coload::sim::version::mujoco_version(),
                coload::sim::version::EXPECTED_MUJOCO
            );
            #[cfg(not(feature = "sim"))]
            println!("MuJoCo: not linked (built without the `sim` feature)");
            Ok(ExitCode::SUCCESS)
        }
    }
}
