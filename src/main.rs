//! `coload`: the command line. Thin: parsing and exit codes; the work is in the library.
//!
//! Exit status: 0 success (`optimal`); 1 `validate` found the native model and MuJoCo
//! disagreeing (the quantities are named on stderr); 2 bad input (message on stderr names the file and
//! field); 3 a valid answer that no distribution exists (`infeasible`, `singular`); 4 the
//! solver stopped at its iteration limit. `run`: 0 `completed` (also with warnings, unless
//! `--strict`: then 7), 5 `diverged`, 6 `failed` (or the summary could not be written), 8
//! `disk_full`, 128 + the signal for `interrupted` (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP); 2
//! also when the output folder is in use by another run. The summary is written (atomically)
//! and printed in every case.
//!
//! `sweep`: 0 every point of the study (or shard) completed, 5 some point did not (diverged,
//! failed, disk_full, or could not run: listed), 128 + the signal when interrupted, 2 bad
//! input (the study, its points, the output folder, `--shard`; nothing ran).
//!
//! `recover`: 0 every complete chunk kept (a killed run's cut-off open chunk was never
//! complete), 1 corrupt chunks were skipped and are listed (the rest was kept).
//! `inspect --verify`: 0 every chunk intact and the counts agree, 1 problems found (listed).
//! `report`: 0 written; 2 when the study is not whole (missing or duplicated points, listed;
//! `--partial` reports it anyway), its folders hold different studies, or a file is bad.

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
        /// Override any experiment key by its dotted path (repeatable, applied in order after
        /// --duration and --method): `--set arms.a1.power_cap=300`, `--set object.mass=2.2`,
        /// `--set trajectory.waypoints.0.position=[0,0,0.1]`. VALUE is a YAML scalar or flow list.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = coload::experiment::Override::from_assignment)]
        set: Vec<coload::experiment::Override>,
        /// Output format of the printed summary.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
        /// Exit 7 when the run completed with warnings (infeasible caps, caps or torque limits
        /// exceeded, clamped actuators, iteration limits, a short settle phase).
        #[arg(long)]
        strict: bool,
    },
    /// Run every point of a study (studies/README.md) in parallel: DIR/study.json, then
    /// DIR/runs/<point>/ for each point (summary.json, point.json, series.csv, run.mcap).
    /// Started again with the same command, it skips complete points and redoes the rest.
    #[cfg(feature = "sim")]
    Sweep(SweepArgs),
    /// List an MCAP file's channels, schemas, message counts, time range and metadata; says
    /// whether it was finished (a killed run's file is not: see `recover`).
    Inspect {
        /// The MCAP file (e.g. runs/NAME/run.mcap).
        file: PathBuf,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
        /// Also read every chunk: check its CRC, decompress it, and check the message counts
        /// and time ranges against the summary (exit 1 if anything is wrong).
        #[arg(long)]
        verify: bool,
    },
    /// Turn the MCAP file of a killed run (or a damaged one) into a readable, indexed one holding
    /// every complete, intact chunk; corrupt chunks are skipped and listed (exit 1). The input is
    /// not modified.
    Recover {
        /// The damaged MCAP file.
        input: PathBuf,
        /// Where to write the repaired file.
        output: PathBuf,
        /// Output format of the report.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
    },
    /// Results and report of a study: merge the folders `coload sweep` wrote (shards of one
    /// study), check every point ran exactly once, and write results.csv, results.jsonl,
    /// report.md, report.html, paired.tex and figures/ (see studies/README.md).
    Report {
        /// Study folder(s) (`coload sweep --out DIR`; several for shards written apart).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default: the first study folder).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Report a study with missing or duplicated points, saying so at the top.
        #[arg(long)]
        partial: bool,
    },
    /// Solver time against the number of arms on seeded random capped problems: median and
    /// 99th percentile per method and N, written to DIR/scaling.csv, DIR/scaling.md and a
    /// log-log figure DIR/scaling.png and .svg.
    Scaling(ScalingArgs),
    /// Print the versions of coload and of the MuJoCo library it runs with.
    Version,
}

/// `coload scaling`'s arguments.
#[derive(clap::Args)]
struct ScalingArgs {
    /// Output folder (created; the four files are replaced).
    #[arg(long, short)]
    out: PathBuf,
    /// Methods, comma-separated (default: all).
    #[arg(long, value_delimiter = ',', value_parser = parse_method)]
    methods: Option<Vec<Method>>,
    /// Numbers of arms, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "3,4,8,16,32,64")]
    arms: Vec<usize>,
    /// Problems timed per method and N.
    #[arg(long, default_value_t = 200)]
    samples: usize,
    /// Seed of the first problem (the others: seed + 1, seed + 2, ...).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// `coload sweep`'s arguments.
#[cfg(feature = "sim")]
#[derive(clap::Args)]
struct SweepArgs {
    /// Study file (YAML, see studies/README.md).
    study: PathBuf,
    /// Output folder (new, empty, or holding this study's earlier sweep).
    #[arg(long, short)]
    out: PathBuf,
    /// Worker threads (default: the available cores).
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Run only the points whose index is I mod N (`I/N`), or `auto`: from a Slurm job
    /// array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) or a Kubernetes indexed Job
    /// (JOB_COMPLETION_INDEX with --shard-count).
    #[arg(long)]
    shard: Option<String>,
    /// The shard count of `--shard auto` with JOB_COMPLETION_INDEX.
    #[arg(long)]
    shard_count: Option<usize>,
    /// Demand that OUT already holds this study's sweep (a matching OUT is resumed
    /// without the flag too; this only refuses to start a new one).
    #[arg(long)]
    resume: bool,
    /// Allow a study of more points than its limit (max_points, default 1000).
    #[arg(long)]
    max_points: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Do not write the report at the end (a Slurm array's tasks: the dependent report job
    /// writes it once every shard has finished).
    #[arg(long)]
    no_report: bool,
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

/// A progress bar on stderr drawn with `template`: hidden with `quiet`, when stderr is not a
/// terminal, or when `CI` is set.
fn progress_bar(quiet: bool, template: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let bar = indicatif::ProgressBar::hidden();
    if !quiet && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none() {
        bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        bar.set_style(indicatif::ProgressStyle::with_template(template).expect("static template").progress_chars("=> "));
    }
    bar
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

/// mimalloc instead of the system allocator: with recording on, the loop hands owned messages
/// to the writer thread, which frees them, and mimalloc's cross-thread frees are cheap.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    #[cfg(feature = "sim")]
    coload::sim::log_to_console_only();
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
        Command::Run { experiment, out, duration, method, set, format, quiet, strict } => {
            let overrides = coload::experiment::Overrides { duration, method, set };
            run_experiment(&experiment, out, &overrides, format, quiet, strict)
        }
        #[cfg(feature = "sim")]
        Command::Sweep(args) => sweep(&args),
        Command::Inspect { file, format, verify } => {
            let mut report = coload::record::inspect(&file)?;
            if verify {
                report.verification = Some(coload::record::verify(&file)?);
            }
            match format {
                Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n")),
                Format::Table => emit(&report.to_string()),
            }
            Ok(if report.verification.as_ref().is_some_and(|v| !v.ok()) { ExitCode::from(1) } else { ExitCode::SUCCESS })
        }
        Command::Recover { input, output, format } => {
            let report = coload::record::recover(&input, &output)?;
            match format {
                Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n")),
                Format::Table => emit(&report.to_string()),
            }
            // 1: corrupt chunks were skipped (listed in the report); the rest was kept.
            Ok(if report.dropped.is_empty() { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        Command::Report { dirs, out, partial } => {
            let done = coload::report::study::report(&dirs, &coload::report::study::ReportOptions { out, partial })?;
            if !done.problems.is_empty() {
                eprintln!("coload: warning: partial report: {}", done.problems);
            }
            emit(&format!("reported {} runs ({} pairs) in {}: {} files\n", done.runs, done.pairs, done.out.display(), done.files.len()));
            Ok(ExitCode::SUCCESS)
        }
        Command::Scaling(args) => scaling(&args),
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
    overrides: &coload::experiment::Overrides,
    format: Format,
    quiet: bool,
    strict: bool,
) -> anyhow::Result<ExitCode> {
    use std::sync::atomic::Ordering;

    use coload::experiment::Experiment;
    use coload::report::summary::render_table;
    use coload::sim::run::{RunOptions, run_in_folder};
    use coload::sim::run::plan;

    let exp = Experiment::load(file)?.with_overrides(overrides)?;
    let plan = plan(exp, out.as_deref())?;
    let caught_signal = stop_flag();
    let bar = progress_bar(quiet, "{msg} [{bar:40}] {pos}/{len} steps  {elapsed} (eta {eta})");
    bar.set_length(plan.steps as u64);
    bar.set_message(plan.experiment.spec.name.clone());
    let progress: Option<Box<dyn FnMut(usize, usize) + Send>> = (!bar.is_hidden()).then(|| {
        let b = bar.clone();
        Box::new(move |i: usize, _n: usize| b.set_position(i as u64)) as Box<dyn FnMut(usize, usize) + Send>
    });
    let done = run_in_folder(&plan, RunOptions { interrupt: Some(caught_signal.clone()), progress })?;
    bar.finish_and_clear();
    // The figures are printed whatever happened to the summary file.
    let summary = &done.summary;
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(summary)? + "\n")),
        Format::Table => {
            emit(&render_table(summary));
            let dir = done.dir.display();
            if !summary.files.is_empty() {
                emit(&format!("wrote {}\n", summary.files.iter().map(|f| format!("{dir}/{f}")).collect::<Vec<_>>().join(", ")));
            }
        }
    }
    if let Some(e) = &done.summary_error {
        eprintln!("coload: error: {e}");
    }
    Ok(ExitCode::from(done.exit_code(strict, caught_signal.load(Ordering::Relaxed))))
}

/// SIGINT (Ctrl-C), SIGTERM (timeout, kill, Slurm, container stops) and SIGHUP set the
/// returned flag to the signal's number (the runs stop cleanly after their current step); a
/// second one of the same kind while finishing falls through to the default action
/// (terminate).
#[cfg(feature = "sim")]
fn stop_flag() -> std::sync::Arc<std::sync::atomic::AtomicUsize> {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicUsize};

    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let stop = Arc::new(AtomicUsize::new(0));
    let armed = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM, SIGHUP] {
        // In this order: the first signal finds `armed` false (no default action), then arms it.
        let _ = signal_hook::flag::register_conditional_default(sig, armed.clone())
            .and_then(|_| signal_hook::flag::register(sig, armed.clone()))
            .and_then(|_| signal_hook::flag::register_usize(sig, stop.clone(), sig as usize));
    }
    stop
}

#[cfg(feature = "sim")]
fn sweep(args: &SweepArgs) -> anyhow::Result<ExitCode> {
    use coload::study::{SweepEvent, SweepOptions, parse_shard, prepare, sweep};

    let SweepArgs { study, out, jobs, shard, shard_count, resume, max_points, quiet, no_report } = args;
    let shard = parse_shard(shard.as_deref(), *shard_count, &|v| std::env::var(v).ok())?;
    let prepared = prepare(study, out, *max_points)?;
    for note in &prepared.notes {
        eprintln!("coload: note: {note}");
    }
    let stop = stop_flag();
    let bar = progress_bar(*quiet, "{msg} [{bar:40}] {pos}/{len} points  {elapsed} (eta {eta})");
    let b = bar.clone();
    let on_event = Box::new(move |e: SweepEvent<'_>| match e {
        SweepEvent::Start { to_run, .. } => {
            b.set_length(to_run as u64);
            b.set_message("sweep");
        }
        SweepEvent::Finished { point, status, .. } => {
            if status != "completed" {
                b.println(format!("point {} {}: {status}", point.index, point.id));
            }
            b.inc(1);
        }
    });
    let jobs = jobs.unwrap_or(0);
    let outcome = sweep(&prepared, SweepOptions { jobs, shard, resume: *resume, interrupt: Some(stop), on_event: Some(on_event) })?;
    bar.finish_and_clear();
    for e in &outcome.errors {
        eprintln!("coload: point {} ({}): {}", e.index, e.id, e.message);
    }
    emit(&format!("{}\n", outcome.line()));
    let mut code = outcome.exit_code();
    if !*no_report && outcome.signal == 0 {
        use coload::report::study::{ReportOptions, StudyError, report};
        match report(&[out.to_owned()], &ReportOptions { out: None, partial: false }) {
            Ok(done) => emit(&format!("reported {} runs ({} pairs): {}/report.html\n", done.runs, done.pairs, done.out.display())),
            // Other shards' points are still to come: their last shard, or `coload report`,
            // writes the report.
            Err(StudyError::Incomplete(_)) if outcome.shard.count > 1 => {
                eprintln!("coload: note: not reporting yet: other shards' points are missing; when every shard has finished: coload report {}", out.display());
            }
            Err(e) => {
                eprintln!("coload: error: the report: {e}");
                if code == 0 {
                    code = 6;
                }
            }
        }
    }
    Ok(ExitCode::from(code))
}

fn scaling(args: &ScalingArgs) -> anyhow::Result<ExitCode> {
    use coload::report::scaling::{self, ScalingOptions};

    let defaults = ScalingOptions::default();
    let opts = ScalingOptions {
        methods: args.methods.clone().unwrap_or(defaults.methods),
        arms: args.arms.clone(),
        samples: args.samples,
        seed: args.seed,
        ..defaults
    };
    opts.check()?;
    let bar = progress_bar(args.quiet, "scaling [{bar:40}] {pos}/{len} (method, N)  {elapsed} (eta {eta})");
    bar.set_length((opts.methods.len() * opts.arms.len()) as u64);
    let rows = scaling::measure(&opts, |done, _| bar.set_position(done as u64)).map_err(scaling::ScalingError::from)?;
    bar.finish_and_clear();
    let w = scaling::write(&args.out, &rows, &opts)?;
    emit(&scaling::to_markdown(&rows, &opts.methods, &opts.arms));
    emit(&format!("wrote {}, {}, {}, {}\n", w.csv.display(), w.markdown.display(), w.png.display(), w.svg.display()));
    Ok(ExitCode::SUCCESS)
}
