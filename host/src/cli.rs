//! The command line.

use crate::run::{self, Length, RunOptions};
use crate::scene;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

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
    /// Worker threads (results are bit-identical for any number).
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
}

/// Run the parsed command; `Err` is the one-line message for stderr.
pub fn execute(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Scenes => {
            for (name, what) in scene::presets() {
                println!("{name:<12} {what}");
            }
            Ok(())
        }
        Command::Run(args) => run_command(&args),
    }
}

fn run_command(args: &RunArgs) -> Result<(), String> {
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!(
                "--duration {d}: must be a positive number of seconds"
            ));
        }
    }
    if args.threads == 0 {
        return Err("--threads must be at least 1".into());
    }
    if args.trace_every == 0 {
        return Err("--trace-every must be at least 1".into());
    }
    let scene = scene::load(&args.scene).map_err(|e| e.to_string())?;
    let opts = RunOptions {
        length: args
            .steps
            .map(Length::Steps)
            .or(args.duration.map(Length::Duration)),
        threads: args.threads,
        trace: args.trace.clone(),
        trace_every: args.trace_every,
        progress: !args.quiet,
    };
    let summary = run::run(&scene, &opts)?;
    if let Some(path) = &args.summary {
        let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
        std::fs::write(path, text + "\n")
            .map_err(|e| format!("--summary {}: {e}", path.display()))?;
    }
    if !args.quiet {
        if let Some(report) = &summary.pylon {
            print!("{}", crate::pylon::flow::format_report(report));
        }
        println!(
            "{}: {} particles, {} steps ({:.4} s simulated) in {:.2} s wall, {:.3e} particle-steps/s, {} thread(s), state {}",
            summary.scene,
            summary.particles,
            summary.steps,
            summary.time_s,
            summary.wall_s,
            summary.particle_steps_per_s,
            summary.threads,
            summary.state_hash
        );
    }
    match summary.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
