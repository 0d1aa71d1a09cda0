//! `coload`: the command line. Thin: parsing and exit codes; the work is in the library.
//!
//! Exit status: 0 success (`optimal`); 1 `validate` found the native model and MuJoCo
//! disagreeing (the quantities are named on stderr); 2 bad input (message on stderr names the file and
//! field); 3 a valid answer that no distribution exists (`infeasible`, `singular`); 4 the
//! solver stopped at its iteration limit. `run`: 0 `completed`, 5 `diverged`, 6 `failed`,
//! 130 `interrupted` (Ctrl-C); the summary is written in every case.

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
    /// Run an experiment: MuJoCo steps the scene while the distributor supplies the torques.
    /// Writes DIR/summary.json (and DIR/run.mcap) and prints the summary.
    #[cfg(feature = "sim")]
    Run {
        /// Experiment file (YAML, see experiments/README.md).
        experiment: PathBuf,
        /// Output folder (default: the experiment's `record.out`, else runs/<name>).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Override the experiment's duration (s), e.g. for a quick check.
        #[arg(long)]
        duration: Option<f64>,
        /// Override the experiment's distributor method.
        #[arg(long, short, value_parser = parse_method)]
        method: Option<Method>,
        /// Output format of the printed summary.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// List an MCAP file's channels, schemas, message counts, time range and metadata; says
    /// whether it was finished (a killed run's file is not: see `recover`).
    Inspect {
        /// The MCAP file (e.g. runs/NAME/run.mcap).
        file: PathBuf,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
    },
    /// Turn the MCAP file of a killed run into a readable, indexed one holding every complete
    /// chunk (the input is not modified).
    Recover {
        /// The damaged MCAP file.
        input: PathBuf,
        /// Where to write the repaired file.
        output: PathBuf,
        /// Output format of the report.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
    },
    /// Print the versions of coload and of the MuJoCo library it runs with.
    Version,
}

/// Write to standard output; a closed pipe (`coload run .. | head`) is not an error.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush())
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        eprintln!("coload: cannot write to standard output: {e}");
    }
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

/// mimalloc instead of glibc's malloc: with recording on, the loop hands owned messages to the
/// writer thread, which frees them; glibc's cross-thread frees and consolidation took ~5 % of
/// the loop's time (perf), about half of what recording cost the loop.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    #[cfg(feature = "sim")]
    coload::sim::mujoco_log::log_to_console_only();
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("coload: error: {}", error_chain(&e));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes, `: `-joined, leaving out a cause whose text the message already
/// holds (many of our errors print their source themselves; `{:#}` would repeat it).
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Distribute { file, method, format } => {
            let (problem, settings) = spec::load(&file)?;
            // Every result on a capped problem reports s*, whatever the method (the library).
            let d = distributor::distribute(&problem, method, &settings)
                .with_context(|| format!("{}", file.display()))?;
            match format {
                Format::Json => emit(&(serde_json::to_string_pretty(&d)? + "\n")),
                Format::Table => emit(&coload::report::distribution_table(&d)),
            }
            Ok(ExitCode::from(match d.status {
                Status::Optimal => 0,
                Status::Infeasible | Status::Singular => 3,
                Status::IterationLimit => 4,
            }))
        }
        Command::Ellipsoid { file, format } => {
            let (problem, settings) = spec::load(&file)?;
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
                Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n")),
                Format::Table => emit(&ellipsoid::render_table(&report)),
            }
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "sim")]
        Command::Scene { kind, arms, out } => {
            let xml = coload::sim::scene_gen::scene_by_name(&kind, arms)?;
            match out {
                Some(path) => std::fs::write(&path, xml)
                    .with_context(|| format!("{}: cannot write the scene", path.display()))?,
                None => emit(&xml),
            }
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "sim")]
        Command::Validate { model, samples, seed, format } => {
            use coload::sim::validate::{self, ValidateOptions};
            let report = validate::validate(&model, &ValidateOptions { samples, seed })?;
            match format {
                Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n")),
                Format::Table => emit(&validate::render_table(&report)),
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
        #[cfg(feature = "sim")]
        Command::Run { experiment, out, duration, method, format, quiet } => run_experiment(&experiment, out, duration, method, format, quiet),
        Command::Inspect { file, format } => {
            let report = coload::record::inspect(&file)?;
            match format {
                Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n")),
                Format::Table => emit(&report.to_string()),
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Recover { input, output, format } => {
            if input == output {
                anyhow::bail!("{}: recover writes a new file; give an output path other than the input", output.display());
            }
            let report = coload::record::recover(&input, &output)?;
            match format {
                Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n")),
                Format::Table => emit(&report.to_string()),
            }
            Ok(ExitCode::SUCCESS)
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

#[cfg(feature = "sim")]
fn run_experiment(
    file: &std::path::Path,
    out: Option<PathBuf>,
    duration: Option<f64>,
    method: Option<Method>,
    format: Format,
    quiet: bool,
) -> anyhow::Result<ExitCode> {
    use std::io::IsTerminal;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    use coload::experiment::Experiment;
    use coload::report::summary::{RunStatus, render_table};
    use coload::sim::run::{RunOptions, run};
    use coload::sim::run_setup::plan;

    let mut exp = Experiment::load(file)?;
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            anyhow::bail!("--duration {d}: must be a number of seconds greater than zero");
        }
        if let Some(dt) = exp.spec.timestep
            && dt > d
        {
            anyhow::bail!("--duration {d}: shorter than the experiment's timestep {dt} s ({})", file.display());
        }
        exp.spec.duration = d;
    }
    if let Some(m) = method {
        exp.spec.distributor.method = m;
    }
    let plan = plan(exp, out.as_deref())?;
    std::fs::create_dir_all(&plan.out_dir)
        .with_context(|| format!("{}: cannot create the output folder", plan.out_dir.display()))?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C while finishing falls through to the default (the handler stays set,
        // so the run still ends cleanly at the next step).
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let show = !quiet && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
    let bar = show.then(|| {
        let b = indicatif::ProgressBar::new(plan.steps as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} steps  {elapsed} (eta {eta})")
                .expect("static template")
                .progress_chars("=> "),
        );
        b.set_message(plan.experiment.spec.name.clone());
        b
    });
    let progress: Option<Box<dyn FnMut(usize, usize)>> = bar.clone().map(|b| Box::new(move |i: usize, _n: usize| b.set_position(i as u64)) as Box<dyn FnMut(usize, usize)>);
    let mut mcap = plan.experiment.spec.record.mcap.then(|| coload::sim::record_run::McapObserver::new(plan.out_dir.join("run.mcap")));
    let observer = mcap.as_mut().map(|m| m as &mut dyn coload::sim::run::Observer);
    let summary = run(&plan, observer, RunOptions { stop: Some(stop), progress })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let path = plan.out_dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary)?;
    std::fs::write(&path, json + "\n").with_context(|| format!("{}: cannot write the summary", path.display()))?;
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(&summary)? + "\n")),
        Format::Table => {
            emit(&render_table(&summary));
            let dir = plan.out_dir.display();
            emit(&format!("wrote {}\n", summary.files.iter().map(|f| format!("{dir}/{f}")).collect::<Vec<_>>().join(", ")));
        }
    }
    Ok(ExitCode::from(match summary.status {
        RunStatus::Completed => 0,
        RunStatus::Diverged => 5,
        RunStatus::Failed => 6,
        RunStatus::Interrupted => 130,
    }))
}
