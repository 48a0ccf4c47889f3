//! The command line.

use crate::error::Error;
use crate::output::{self, stdout};
use crate::probe::{ProbeOptions, DEFAULT_SAMPLE_EVERY};
use crate::run::{self, Length, RunOptions};
use crate::scene;
use crate::scene_file;
use crate::telemetry::{TelemetryOptions, DEFAULT_PREFIX};
use clap::{Parser, Subcommand};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

/// sionne: a DEM simulator of dense snow avalanches against an instrumented pylon.
#[derive(Parser, Debug)]
#[command(name = "sionne", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scene (a TOML file or a preset name).
    Run(RunArgs),
    /// List the shipped preset scenes.
    Scenes,
    /// Publish a recording on the live services with its original timing.
    Replay(ReplayArgs),
    /// Live terminal view of the streams (pressure and velocity by height, run status).
    Listen(ListenArgs),
    /// Channels, message counts, time span and per-cell statistics of a recording.
    Inspect(InspectArgs),
    /// Serve the live streams over the Foxglove WebSocket protocol (Foxglove, Lichtblick).
    Bridge(BridgeArgs),
    /// Run a parametric sweep: a sweep file (or a shipped sweep's name), one run per case.
    Sweep(SweepArgs),
    /// List the shipped sweeps.
    Sweeps,
    /// Analyse a sweep folder: charts into DIR/charts/, the report into DIR/report.md.
    Report(ReportArgs),
}

/// Arguments of `sionne sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Sweep file (a scene file it names is relative to it) or shipped sweep name.
    pub sweep: String,
    /// Output folder (`cases/<id>/`, `results.jsonl`, `results.csv`, …).
    #[arg(long)]
    pub out: PathBuf,
    /// Runs in parallel (default: available cores / threads per run).
    #[arg(long, conflicts_with_all = ["task", "collect", "emit_slurm"])]
    pub jobs: Option<usize>,
    /// Write OUT/sweep.slurm, a Slurm job array (task k runs case k), and run nothing.
    #[arg(long, conflicts_with_all = ["task", "collect"])]
    pub emit_slurm: bool,
    /// Rebuild results.jsonl and results.csv from the case folders, and run nothing.
    #[arg(long, conflicts_with = "task")]
    pub collect: bool,
    /// Run case K only (what a Slurm array task does); results.jsonl/csv are left alone.
    #[arg(long, value_name = "K")]
    pub task: Option<usize>,
    /// No progress bar, no line per case.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `sionne report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The sweep folder (with sweep.toml and results.jsonl).
    pub dir: PathBuf,
    /// Thresholds of the mobilized domain, multiples of the median contact force (the
    /// first is charted against Fr).
    #[arg(long, value_delimiter = ',', default_values_t = crate::study::DEFAULT_THRESHOLDS)]
    pub thresholds: Vec<f64>,
    /// Density of the inertial part ρu²/2, kg/m³ (default: the measured bulk density of
    /// the cohesionless run at each velocity).
    #[arg(long)]
    pub density: Option<f64>,
    /// Several sweep folders: DIR is then the study-level page's folder (DIR/report.md,
    /// DIR/charts/: plug and shear together), and the sweeps' own reports are left alone.
    #[arg(long, value_delimiter = ',')]
    pub sweeps: Vec<PathBuf>,
}

/// Arguments of `sionne replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The MCAP recording.
    pub file: PathBuf,
    /// Time scale (2 = twice as fast as recorded).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Start over at the end, until Ctrl-C.
    #[arg(long = "loop")]
    pub looped: bool,
    /// Start at once instead of waiting for a first subscriber.
    #[arg(long)]
    pub no_wait: bool,
    /// First component of the service names.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub service_prefix: String,
}

/// Arguments of `sionne listen`.
#[derive(clap::Args, Debug)]
pub struct ListenArgs {
    /// First component of the service names.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub service_prefix: String,
    /// Exit after N samples (pressure, velocity and status together).
    #[arg(long)]
    pub count: Option<u64>,
    /// Exit once one sample of each stream has been shown.
    #[arg(long)]
    pub once: bool,
}

/// Arguments of `sionne bridge`.
#[derive(clap::Args, Debug)]
pub struct BridgeArgs {
    /// First component of the service names.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub service_prefix: String,
    /// Address to listen on (port 0: any free port).
    #[arg(long, default_value = "127.0.0.1:8765")]
    pub listen: std::net::SocketAddr,
}

/// Arguments of `sionne inspect`.
#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// The MCAP recording.
    pub file: PathBuf,
    /// Also the cell pressures' means over consecutive windows of this many seconds of
    /// simulated time, s.
    #[arg(long)]
    pub window: Option<f64>,
}

/// Arguments of `sionne run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Scene file (paths inside are relative to it) or preset name.
    pub scene: String,
    /// Number of steps.
    #[arg(long, conflicts_with = "duration")]
    pub steps: Option<u64>,
    /// Simulated duration, s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Worker threads, 1 to 1024 (results are bit-identical for any number).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Write a CSV trace here.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Trace every K steps.
    #[arg(long, default_value_t = 100)]
    pub trace_every: u64,
    /// Write a JSON summary here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// No progress bar, no report on stdout.
    #[arg(long)]
    pub quiet: bool,
    /// Publish the samples live on iceoryx2 (`PREFIX/pylon/pressure`, …).
    #[arg(long)]
    pub publish: bool,
    /// First component of the service names.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub service_prefix: String,
    /// Record the samples to this MCAP file.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Steps between run-status samples and, for a scene without instruments, the
    /// stand-in pressure and velocity samples; a pylon scene's cells and probes are sampled
    /// at its `[sensors] rate` instead (step 0 included).
    #[arg(long, default_value_t = DEFAULT_SAMPLE_EVERY)]
    pub sample_every: u64,
    /// Steps between particle frames (none by default).
    #[arg(long)]
    pub particles_every: Option<u64>,
    /// Write the force-chain section in front of the pylon at the end of the run, CSV
    /// (pylon scenes).
    #[arg(long)]
    pub force_chains: Option<PathBuf>,
    /// Write the window-averaged velocity field on a plan grid at mid-height around the
    /// pylon at the end of the run, CSV `x_m,y_m,u_mps,v_mps,samples` (pylon scenes).
    #[arg(long)]
    pub plan_view: Option<PathBuf>,
    /// Write the force chains of a horizontal slab at mid-height around the pylon at the
    /// end of the run, CSV as `--force-chains` (pylon scenes).
    #[arg(long)]
    pub plan_chains: Option<PathBuf>,
}

/// Run the parsed command; `Err` is the one-line message for stderr.
///
/// # Errors
///
/// The command's failure, one line.
pub fn execute(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Scenes => stdout::print(&listing(scene::presets())),
        Command::Run(args) => run_command(&args),
        Command::Sweeps => stdout::print(&listing(crate::sweep::spec::shipped())),
        Command::Sweep(args) => sweep_command(&args),
        Command::Replay(args) => {
            let opts = crate::replay::ReplayOptions {
                speed: args.speed,
                looped: args.looped,
                service_prefix: args.service_prefix,
                linger: Duration::from_millis(500),
                wait_for_subscriber: !args.no_wait,
            };
            crate::replay::replay(&args.file, &opts)?;
            Ok(())
        }
        Command::Listen(args) => Ok(crate::listen::listen(&crate::listen::ListenOptions {
            service_prefix: args.service_prefix,
            count: args.count,
            once: args.once,
        })?),
        Command::Bridge(args) => Ok(crate::bridge::bridge(&crate::bridge::BridgeOptions {
            service_prefix: args.service_prefix,
            listen: args.listen,
        })?),
        Command::Report(args) => {
            let opts = crate::study::ReportOptions {
                thresholds: args.thresholds,
                density_kg_m3: args.density,
            };
            if args.sweeps.is_empty() {
                report_command(&args.dir, &opts)
            } else {
                let outcome = crate::study::across::across(&args.sweeps, &args.dir, &opts)?;
                stdout::print(&format!(
                    "{}: {} charts from {} sweeps\n",
                    outcome.report.display(),
                    outcome.charts.len() / 2,
                    args.sweeps.len()
                ))
            }
        }
        Command::Inspect(args) => match crate::inspect::inspect(&args.file, args.window) {
            Ok(text) => stdout::print(&text),
            Err(e) => {
                if let Some(t) = e.report() {
                    stdout::print(t)?;
                }
                Err(e.into())
            }
        },
    }
}

/// `name  what` lines of a listing.
fn listing<'a>(items: impl IntoIterator<Item = (&'a str, &'a str)>) -> String {
    let mut s = String::new();
    for (name, what) in items {
        let _ = writeln!(s, "{name:<12} {what}");
    }
    s
}

/// A command-line usage error as one line (clap's first line, without its `error: `),
/// and whether it is help or version text to print as it is instead (exit code 0).
fn usage_line(e: &clap::Error) -> Option<String> {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        return None;
    }
    if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        return Some(
            "no command given: try `sionne scenes`, then `sionne run NAME` (see `sionne --help`)"
                .to_owned(),
        );
    }
    let text = e.to_string();
    // The first paragraph (a list of missing arguments follows its line), on one line.
    let first: Vec<&str> = text
        .lines()
        .map(str::trim)
        .skip_while(|l| l.is_empty())
        .take_while(|l| !l.is_empty())
        .collect();
    let first = first.join(" ");
    let first = first.strip_prefix("error: ").unwrap_or(&first);
    // `Usage: sionne run [OPTIONS] <SCENE>` names the command whose help to see.
    let command: Vec<&str> = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("Usage: "))
        .map(|u| {
            u.split_whitespace()
                .take_while(|w| !w.starts_with(['<', '[']))
                .collect()
        })
        .unwrap_or_default();
    let command = if command.is_empty() {
        "sionne".to_owned()
    } else {
        command.join(" ")
    };
    Some(format!("{first} (see `{command} --help`)"))
}

/// Parse the process's arguments, run them, and turn the outcome into the exit code: 0,
/// or 1 with one line on stderr after `sionne: ` (a usage error included; nothing for a
/// closed stdout).
pub fn main() -> std::process::ExitCode {
    // Before any thread starts, so that every thread leaves the stop signals to the
    // signal thread (which names them).
    if let Err(e) = crate::interrupt::install() {
        eprintln!("sionne: {e}");
        return std::process::ExitCode::FAILURE;
    }
    let outcome = match Cli::try_parse() {
        Ok(cli) => execute(cli),
        Err(e) => match usage_line(&e) {
            None => stdout::print(&e.to_string()),
            Some(line) => Err(Error::Usage(line)),
        },
    };
    match outcome {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            if !e.is_quiet() {
                eprintln!("sionne: {e}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

/// Write the study report of sweep folder `dir` and say where it went.
fn report_command(dir: &std::path::Path, opts: &crate::study::ReportOptions) -> Result<(), Error> {
    let outcome = crate::study::report(dir, opts)?;
    let mut text = format!(
        "{}: {} charts in {}\n",
        outcome.report.display(),
        outcome.charts.len() / 2,
        dir.join("charts").display()
    );
    if outcome.wrong_not_caught > 0 {
        let _ = writeln!(
            text,
            "{} point(s) are wrong but not caught (see the report)",
            outcome.wrong_not_caught
        );
    }
    stdout::print(&text)
}

/// Run a sweep; a local run that finished every case ends with its study report.
fn sweep_command(args: &SweepArgs) -> Result<(), Error> {
    use crate::sweep::Action;
    if args.jobs == Some(0) {
        return Err("--jobs must be at least 1".into());
    }
    let action = if let Some(k) = args.task {
        Action::Task(k)
    } else if args.collect {
        Action::Collect
    } else if args.emit_slurm {
        Action::EmitSlurm
    } else {
        Action::Local { jobs: args.jobs }
    };
    let whole = matches!(action, Action::Local { .. } | Action::Collect);
    crate::sweep::sweep(&crate::sweep::SweepOptions {
        sweep: args.sweep.clone(),
        out: args.out.clone(),
        action,
        quiet: args.quiet,
    })?;
    if whole && !crate::interrupt::requested() {
        report_command(
            &args.out,
            &crate::study::ReportOptions {
                thresholds: crate::study::DEFAULT_THRESHOLDS.to_vec(),
                density_kg_m3: None,
            },
        )?;
    }
    Ok(())
}

/// The run's inputs that no output may overwrite: the scene file and its packing file.
fn inputs(args: &RunArgs, scene: &scene::Scene) -> Vec<(String, PathBuf)> {
    let mut v = Vec::new();
    let given = std::path::Path::new(&args.scene);
    if given.is_file() {
        v.push(("scene file".to_owned(), given.to_path_buf()));
    }
    if let scene::ParticleSource::Packing(p) = &scene.particles.source {
        v.push(("packing file".to_owned(), p.clone()));
    }
    v
}

fn run_command(args: &RunArgs) -> Result<(), Error> {
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!("--duration {d}: must be a positive number of seconds").into());
        }
    }
    if args.threads == 0 {
        return Err("--threads must be at least 1".into());
    }
    if args.threads > crate::threads::MAX_THREADS {
        return Err(format!(
            "--threads {}: at most {}",
            args.threads,
            crate::threads::MAX_THREADS
        )
        .into());
    }
    if args.trace_every == 0 {
        return Err("--trace-every must be at least 1".into());
    }
    if args.sample_every == 0 {
        return Err("--sample-every must be at least 1".into());
    }
    if args.particles_every == Some(0) {
        return Err("--particles-every must be at least 1".into());
    }
    let loaded = scene_file::load(&args.scene)?;
    for (option, given) in [
        ("--force-chains", args.force_chains.is_some()),
        ("--plan-view", args.plan_view.is_some()),
        ("--plan-chains", args.plan_chains.is_some()),
    ] {
        if given && loaded.pylon().is_none() {
            return Err(format!(
                "{option}: {} is not a pylon scene (no [flow] section)",
                loaded.scene().origin
            )
            .into());
        }
    }
    // Every output is checked before the first step (and the settling).
    let named: Vec<(&'static str, &std::path::Path)> = [
        ("--summary", args.summary.as_deref()),
        ("--trace", args.trace.as_deref()),
        ("--record", args.record.as_deref()),
        ("--force-chains", args.force_chains.as_deref()),
        ("--plan-view", args.plan_view.as_deref()),
        ("--plan-chains", args.plan_chains.as_deref()),
    ]
    .into_iter()
    .filter_map(|(o, p)| p.map(|p| (o, p)))
    .collect();
    let checked = output::check(&named, &inputs(args, loaded.scene()))?;
    let summary_path = checked.iter().find(|o| o.option == "--summary");
    let opts = RunOptions {
        length: args
            .steps
            .map(Length::Steps)
            .or(args.duration.map(Length::Duration)),
        threads: args.threads,
        trace: args.trace.clone(),
        trace_every: args.trace_every,
        progress: !args.quiet,
        force_chains: args.force_chains.clone(),
        plan_view: args.plan_view.clone(),
        plan_chains: args.plan_chains.clone(),
    };
    let telemetry = TelemetryOptions {
        publish: args.publish,
        service_prefix: args.service_prefix.clone(),
        record: args.record.clone(),
        particles_every: args.particles_every,
    };
    let probe = telemetry.active().then_some(ProbeOptions {
        telemetry,
        sample_every: args.sample_every,
    });
    let summary = run::run_with(&loaded, &opts, probe.as_ref())?;
    if let Some(path) = summary_path {
        path.write_whole(summary.to_json().as_bytes())?;
    }
    if !args.quiet {
        let mut text = String::new();
        if let Some(report) = &summary.pylon {
            text += &crate::pylon::flow::format_report(report);
        }
        let _ = writeln!(
            text,
            "{}: {} particles, {} steps ({:.4} s simulated) in {:.2} s wall, {} particle-steps/s, {} thread(s), state {}",
            summary.scene,
            summary.particles,
            summary.steps,
            summary.time_s,
            summary.wall_s,
            summary
                .particle_steps_per_s
                .map_or_else(|| "n/a".to_owned(), |r| format!("{r:.3e}")),
            summary.threads,
            summary.state_hash
        );
        stdout::print(&text)?;
    }
    match summary.error {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
