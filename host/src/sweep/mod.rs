//! `sionne sweep`: a parametric study of a scene, one run per case.
//!
//! One phase per file:
//! - [`spec`]: the sweep file (parsing, checking, expansion into cases), shipped sweeps;
//! - [`binary`]: which executable runs a case (its `build`);
//! - [`case`]: case ids, folders, scene files, what a folder holds already (resume);
//! - [`runner`]: running cases as subprocesses, in parallel on the local cores, or one
//!   (`--task`), with Ctrl-C;
//! - [`results`]: `result.json`, `results.jsonl`, `results.csv`, `cases.json`, `--collect`;
//! - [`slurm`]: the job-array script of `--emit-slurm`.
//!
//! The whole sweep is checked before anything runs: the file's keys and types, every
//! case's scene (loaded as `sionne run` would), every build's executable, and, for a
//! case folder that has a result, that it is this case's scene.

pub mod binary;
pub mod case;
pub mod error;
pub mod results;
pub mod runner;
pub mod slurm;
pub mod spec;

pub use error::SweepError;
use std::path::{Path, PathBuf};

/// What `sionne sweep` does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Action {
    /// Run every pending case on the local cores (`jobs` in parallel; None: cores / threads).
    Local {
        /// Parallel runs.
        jobs: Option<usize>,
    },
    /// Run case K only (a Slurm array task).
    Task(usize),
    /// Write the Slurm job-array script.
    EmitSlurm,
    /// Rebuild `results.jsonl` and `results.csv` from the case folders.
    Collect,
}

/// Options of `sionne sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The sweep file, or a shipped sweep's name.
    pub sweep: String,
    /// The output folder.
    pub out: PathBuf,
    /// What to do.
    pub action: Action,
    /// No progress bar and no line per case.
    pub quiet: bool,
}

/// Run `sionne sweep`; `Err` is the one-line message for stderr (exit code 1). A sweep
/// whose cases stopped or were refused still succeeds: the table and the results say so.
///
/// # Errors
///
/// A bad sweep file, a case scene that does not load, a missing build, a case folder
/// holding another scene's result, a file that cannot be written, or Ctrl-C.
pub fn sweep(opts: &SweepOptions) -> Result<(), SweepError> {
    let spec = spec::load(&opts.sweep)?;
    let out = std::path::absolute(&opts.out)
        .map(|p| crate::scene::normalize(&p))
        .map_err(|source| out_error(&opts.out, source))?;
    let cases = case::prepare(&spec, &out)?;
    let shown = opts.out.display();
    match opts.action {
        Action::Collect => {
            let missing = results::collect(&out, &spec, &cases).map_err(|e| e.in_out(&opts.out))?;
            note_strangers(&out, &opts.out, &cases);
            let done = cases.len() - missing.len();
            tell(&format!(
                "collected {done} of {} cases into {shown}/{} and {shown}/{}\n",
                cases.len(),
                results::RESULTS_JSONL,
                results::RESULTS_CSV
            ));
            if !missing.is_empty() {
                let first: Vec<&str> = missing.iter().take(5).map(String::as_str).collect();
                let more = if missing.len() > 5 { ", …" } else { "" };
                tell(&format!(
                    "{} missing: {}{more}\n",
                    missing.len(),
                    first.join(", ")
                ));
            }
            Ok(())
        }
        Action::EmitSlurm => {
            std::fs::create_dir_all(&out).map_err(|source| out_error(&opts.out, source))?;
            results::write_index(&out, &spec, &cases)?;
            let binary = match std::env::var("SIONNE") {
                Ok(s) if !s.is_empty() => s,
                _ => std::env::current_exe()
                    .map_err(SweepError::CurrentExe)?
                    .display()
                    .to_string(),
            };
            let sweep_arg = sweep_argument(&spec)?;
            let text = slurm::script(&spec, cases.len(), &binary, &sweep_arg, &out);
            let path = out.join(slurm::SCRIPT);
            case::write_atomic(&path, &text)?;
            tell(&format!(
                "wrote {shown}/{}: {} array tasks; sbatch it, then: sionne sweep {} --out {shown} --collect\n",
                slurm::SCRIPT,
                cases.len(),
                opts.sweep
            ));
            Ok(())
        }
        Action::Task(k) => {
            let Some(case) = cases.get(k) else {
                return Err(SweepError::NoSuchTask {
                    task: k,
                    cases: cases.len(),
                });
            };
            let bins = runner::binaries(&spec.origin, std::slice::from_ref(case))?;
            std::fs::create_dir_all(out.join(case::CASES))
                .map_err(|source| out_error(&opts.out, source))?;
            let (status, skipped) =
                runner::run_task(&out, case, &bins[&case.build].path, spec.threads)
                    .map_err(|e| e.in_out(&opts.out))?;
            let status = status.map_or("unknown", results::Status::name);
            let how = if skipped {
                " (had a result: skipped)"
            } else {
                ""
            };
            tell(&format!("case {k} ({}): {status}{how}\n", case.id));
            Ok(())
        }
        Action::Local { jobs } => {
            let bins = runner::binaries(&spec.origin, &cases)?;
            let stored = cases
                .iter()
                .map(|c| case::stored(&out, c))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| e.in_out(&opts.out))?;
            std::fs::create_dir_all(out.join(case::CASES))
                .map_err(|source| out_error(&opts.out, source))?;
            results::write_index(&out, &spec, &cases)?;
            note_strangers(&out, &opts.out, &cases);
            let tally = runner::run_local(
                &out,
                &cases,
                stored,
                &bins,
                &runner::LocalOptions {
                    jobs,
                    threads: spec.threads,
                    progress: !opts.quiet,
                },
            )?;
            tell(&format!(
                "sweep '{}': {} cases in {shown} (results.jsonl, results.csv)\n{}",
                spec.name,
                cases.len(),
                tally.table()
            ));
            if tally.not_run > 0 {
                return Err(SweepError::Interrupted {
                    not_run: tally.not_run,
                });
            }
            Ok(())
        }
    }
}

/// How the Slurm task names the sweep: a shipped name as is, a file by absolute path.
fn sweep_argument(spec: &spec::Spec) -> Result<String, SweepError> {
    if spec.origin.starts_with("sweep:") {
        return Ok(spec.argument.clone());
    }
    std::path::absolute(Path::new(&spec.argument))
        .map(|p| crate::scene::normalize(&p).display().to_string())
        .map_err(|e| SweepError::file(&spec.argument, "", e))
}

fn out_error(out: &Path, source: std::io::Error) -> SweepError {
    SweepError::Out {
        out: out.to_owned(),
        source,
    }
}

/// Text for the user on stdout. Its reader going away (a closed pipe: `| head`) does not
/// stop a sweep or its collection midway: their results go to files, and the report after
/// them is still written (whose own line then ends the command quietly, with exit code 1,
/// as [`crate::output::stdout`] does). What cannot be written here is dropped.
pub(crate) fn tell(text: &str) {
    let _ = crate::output::stdout::print(text);
}

/// Say how many folders in `out/cases` are not cases of this sweep (they are ignored).
fn note_strangers(out: &Path, shown: &Path, cases: &[case::Case]) {
    let Ok(entries) = std::fs::read_dir(out.join(case::CASES)) else {
        return;
    };
    let strangers = entries
        .filter_map(Result::ok)
        .filter(|e| {
            let name = e.file_name();
            !cases.iter().any(|c| std::ffi::OsStr::new(&c.id) == name)
        })
        .count();
    if strangers > 0 {
        eprintln!(
            "note: {strangers} folder(s) in {}/{} are not cases of this sweep (ignored)",
            shown.display(),
            case::CASES
        );
    }
}
