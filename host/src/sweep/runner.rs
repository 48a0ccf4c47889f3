//! Running cases: one subprocess of the build's binary per case
//! (`BIN run cases/<id>/scene.toml --summary cases/<id>/summary.json --quiet --threads T`,
//! from the output folder, so that nothing it writes names this machine's paths), a job
//! queue over a few worker threads, resume (a case with a `result.json` is skipped, also
//! one that a `--task K` run finished after this sweep started), one
//! progress bar, and Ctrl-C (no new case starts; running cases are stopped and stay
//! pending, every finished result is kept).

use super::binary::{self, Binary};
use super::case::{self, Case, Stored, STDERR_FILE, SUMMARY_FILE};
use super::error::SweepError;
use super::results::{self, Status};
use crate::scene_file::LoadedScene;
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::{HashMap, VecDeque};
use std::ffi::OsString;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::{mpsc, Mutex};
use std::time::{Duration, Instant};

/// How often a worker looks at its running case (and at Ctrl-C).
const POLL: Duration = Duration::from_millis(20);

/// The extra arguments of `sionne run` for a case in `case_dir` (relative to the output
/// folder, the run's working directory) whose scene is `scene`: the force-chain section
/// and the plan view at mid-height (velocity field and force chains) for a pylon scene.
#[must_use]
pub fn extra_run_args(case_dir: &Path, scene: &LoadedScene) -> Vec<OsString> {
    if scene.pylon().is_some() {
        vec![
            OsString::from("--force-chains"),
            case_dir.join("force_chains.csv").into_os_string(),
            OsString::from("--plan-view"),
            case_dir.join("plan_view.csv").into_os_string(),
            OsString::from("--plan-chains"),
            case_dir.join("plan_chains.csv").into_os_string(),
        ]
    } else {
        Vec::new()
    }
}

/// How one case ended.
#[derive(Clone, Debug)]
pub enum Outcome {
    /// It finished (ok, stopped or refused): its result line.
    Finished(Status, String),
    /// Ctrl-C stopped it: nothing recorded, the case stays pending.
    Interrupted,
    /// Another process (a `--task K` run) finished it after this sweep listed it as
    /// pending: its stored result line; nothing was run.
    FoundDone(String),
}

/// The executables of every build the cases name, resolved before anything runs.
///
/// # Errors
///
/// One line naming the sweep file, the first case of a missing build and the cargo
/// command that makes it.
pub fn binaries(origin: &str, cases: &[Case]) -> Result<HashMap<String, Binary>, SweepError> {
    let mut out = HashMap::new();
    for c in cases {
        if !out.contains_key(&c.build) {
            let b = binary::resolve(Some(&c.build)).map_err(|why| SweepError::Binary {
                origin: origin.to_owned(),
                case: c.id.clone(),
                why: Box::new(why),
            })?;
            out.insert(c.build.clone(), b);
        }
    }
    Ok(out)
}

/// Run `case` in `out` (absolute) with `binary` and `threads`; its folder must be laid
/// out ([`case::lay_out`]). Writes `result.json` when it finished.
///
/// # Errors
///
/// One line when a file of the case cannot be written or read back.
pub fn run_case(
    out: &Path,
    case: &Case,
    binary: &Path,
    threads: usize,
) -> Result<Outcome, SweepError> {
    let folder = case.folder();
    let dir = out.join(&folder);
    let stderr_path = dir.join(STDERR_FILE);
    let stderr =
        std::fs::File::create(&stderr_path).map_err(|e| SweepError::file(&stderr_path, "", e))?;
    let mut cmd = Command::new(binary);
    cmd.current_dir(out)
        .arg("run")
        .arg(folder.join(case::SCENE_FILE))
        .arg("--summary")
        .arg(folder.join(SUMMARY_FILE))
        .arg("--quiet")
        .arg("--threads")
        .arg(threads.to_string())
        .args(extra_run_args(&folder, &case.scene))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(stderr));
    let (exit_code, died) = match cmd.spawn() {
        Err(e) => {
            let line = format!("cannot start {}: {e}", binary.display());
            let (status, text) = results::result_line(case, -1, None, "", Some(&line));
            return finish(&dir, status, text);
        }
        Ok(mut child) => loop {
            match child.try_wait() {
                Ok(Some(status)) => {
                    if let Some(signal) = signal_of(status) {
                        if crate::interrupt::requested() || [2, 15].contains(&signal) {
                            return Ok(Outcome::Interrupted);
                        }
                        break (
                            128 + signal,
                            Some(format!("killed by {}", signal_name(signal))),
                        );
                    }
                    if crate::interrupt::requested() && !status.success() {
                        return Ok(Outcome::Interrupted);
                    }
                    break (status.code().unwrap_or(-1), None);
                }
                Ok(None) if crate::interrupt::requested() => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Ok(Outcome::Interrupted);
                }
                Ok(None) => std::thread::sleep(POLL),
                Err(source) => {
                    return Err(SweepError::Wait {
                        case: case.id.clone(),
                        source,
                    })
                }
            }
        },
    };
    let summary = match std::fs::read_to_string(dir.join(SUMMARY_FILE)) {
        Ok(text) => serde_json::from_str::<serde_json::Value>(&text).ok(),
        Err(_) => None,
    };
    let stderr = std::fs::read_to_string(&stderr_path).unwrap_or_default();
    let (status, text) =
        results::result_line(case, exit_code, summary.as_ref(), &stderr, died.as_deref());
    finish(&dir, status, text)
}

/// Run `case` as [`run_case`] does, unless it has a result by now: a sweep lists its
/// pending cases once, at the start, and a `--task K` run may finish one of them
/// meanwhile.
///
/// # Errors
///
/// As [`case::stored`] and [`run_case`].
pub fn run_if_pending(
    out: &Path,
    case: &Case,
    binary: &Path,
    threads: usize,
) -> Result<Outcome, SweepError> {
    match case::stored(out, case)? {
        Stored::Done(line) => Ok(Outcome::FoundDone(line)),
        Stored::Pending => run_case(out, case, binary, threads),
    }
}

fn finish(dir: &Path, status: Status, text: String) -> Result<Outcome, SweepError> {
    case::write_atomic(&dir.join(case::RESULT_FILE), &format!("{text}\n"))?;
    Ok(Outcome::Finished(status, text))
}

/// A signal by its name (`SIGKILL`), else its number.
fn signal_name(signal: i32) -> String {
    nix::sys::signal::Signal::try_from(signal).map_or_else(
        |_| format!("signal {signal}"),
        |s| format!("{} (signal {signal})", s.as_str()),
    )
}

#[cfg(unix)]
fn signal_of(status: std::process::ExitStatus) -> Option<i32> {
    use std::os::unix::process::ExitStatusExt;
    status.signal()
}

#[cfg(not(unix))]
fn signal_of(_: std::process::ExitStatus) -> Option<i32> {
    None
}

/// The counts of a sweep invocation, for the closing table.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Per status (ok, stopped, refused, failed): cases run now.
    pub run: [usize; 4],
    /// Per status: cases skipped because they had a result.
    pub skipped: [usize; 4],
    /// Cases not run (Ctrl-C).
    pub not_run: usize,
}

impl Tally {
    fn add(counts: &mut [usize; 4], status: Status) {
        if let Some(k) = Status::ALL.iter().position(|s| *s == status) {
            counts[k] += 1;
        }
    }

    /// The closing table.
    #[must_use]
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<10}{:>6}{:>9}{:>7}\n",
            "status", "run", "skipped", "total"
        );
        for (k, st) in Status::ALL.iter().enumerate() {
            let _ = writeln!(
                s,
                "{:<10}{:>6}{:>9}{:>7}",
                st.name(),
                self.run[k],
                self.skipped[k],
                self.run[k] + self.skipped[k]
            );
        }
        if self.not_run > 0 {
            let _ = writeln!(
                s,
                "{:<10}{:>6}{:>9}{:>7}",
                "not run", self.not_run, "", self.not_run
            );
        }
        s
    }
}

/// Options of a local sweep run.
#[derive(Clone, Debug)]
pub struct LocalOptions {
    /// Parallel runs (None: available cores / threads per run, at least 1).
    pub jobs: Option<usize>,
    /// Threads per run.
    pub threads: usize,
    /// Progress bar and a line per finished case.
    pub progress: bool,
}

/// Run every pending case of `cases` in `out` (absolute) on the local cores, skipping
/// those with a result (`stored[k]`, see [`case::stored`]), and keep `results.jsonl` and
/// `results.csv` up to date as each finishes.
///
/// # Errors
///
/// A file that cannot be written, or Ctrl-C (after the table: the message says how to
/// resume).
pub fn run_local(
    out: &Path,
    cases: &[Case],
    stored: Vec<Stored>,
    bins: &HashMap<String, Binary, impl std::hash::BuildHasher + Sync>,
    opts: &LocalOptions,
) -> Result<Tally, SweepError> {
    crate::interrupt::install()?;
    let mut tally = Tally::default();
    let mut lines: Vec<Option<String>> = Vec::with_capacity(cases.len());
    let mut pending = VecDeque::new();
    for (k, s) in stored.into_iter().enumerate() {
        match s {
            Stored::Done(line) => {
                if let Some(st) = Status::of_line(&line) {
                    Tally::add(&mut tally.skipped, st);
                }
                lines.push(Some(line));
            }
            Stored::Pending => {
                case::lay_out(out, &cases[k])?;
                pending.push_back(k);
                lines.push(None);
            }
        }
    }
    results::write_all(out, cases, &lines)?;
    let jobs = opts
        .jobs
        .unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, usize::from) / opts.threads.max(1)
        })
        .clamp(1, pending.len().max(1));
    let skipped = cases.len() - pending.len();
    let bar = progress_bar(cases.len(), skipped, opts.progress);
    let say = |text: String| match &bar {
        Some(b) => b.println(text),
        None if opts.progress => super::tell(&format!("{text}\n")),
        None => {}
    };
    if skipped > 0 {
        say(format!("{skipped} case(s) have a result already: skipped"));
    }
    let queue = Mutex::new(pending);
    let (tx, rx) = mpsc::channel::<(usize, Result<Outcome, SweepError>, Duration)>();
    let mut failure = None;
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let queue = &queue;
            scope.spawn(move || loop {
                if crate::interrupt::requested() {
                    break;
                }
                let next = queue.lock().map_or(None, |mut q| q.pop_front());
                let Some(k) = next else { break };
                let c = &cases[k];
                let bin = &bins[&c.build].path;
                let start = Instant::now();
                let outcome = run_if_pending(out, c, bin, opts.threads);
                if tx.send((k, outcome, start.elapsed())).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        let mut done = skipped;
        for (k, outcome, took) in rx {
            let (line, said) = match outcome {
                Ok(Outcome::Finished(status, line)) => {
                    Tally::add(&mut tally.run, status);
                    let said = format!("{} ({:.1} s)", status.name(), took.as_secs_f64());
                    (line, said)
                }
                Ok(Outcome::FoundDone(line)) => {
                    if let Some(st) = Status::of_line(&line) {
                        Tally::add(&mut tally.skipped, st);
                    }
                    let said = "finished meanwhile by another process: skipped".to_owned();
                    (line, said)
                }
                Ok(Outcome::Interrupted) => continue,
                Err(e) => {
                    failure.get_or_insert(e);
                    continue;
                }
            };
            lines[k] = Some(line);
            done += 1;
            if let Err(e) = results::write_all(out, cases, &lines) {
                failure.get_or_insert(e);
            }
            say(format!("[{done}/{}] {}: {said}", cases.len(), cases[k].id));
            if let Some(b) = &bar {
                b.inc(1);
            }
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    tally.not_run = lines.iter().filter(|l| l.is_none()).count();
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(tally)
}

fn progress_bar(total: usize, done: usize, enabled: bool) -> Option<ProgressBar> {
    if !(enabled && std::io::stderr().is_terminal()) {
        return None;
    }
    let bar = ProgressBar::new(total as u64).with_position(done as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {elapsed}  ETA {eta}")
    {
        bar.set_style(style);
    }
    bar.reset_eta();
    // Redrawn twice a second, so that the elapsed time and the ETA move between cases.
    bar.enable_steady_tick(Duration::from_millis(500));
    Some(bar)
}

/// `--task K`: run case `k` alone (a Slurm array task): lay out and run its folder unless
/// it has a result; `results.jsonl`/`results.csv` are not touched, so tasks never race.
/// Returns the case's status and whether it was skipped.
///
/// # Errors
///
/// A conflicting stored result, a file error, or Ctrl-C.
pub fn run_task(
    out: &Path,
    case: &Case,
    binary: &Path,
    threads: usize,
) -> Result<(Option<Status>, bool), SweepError> {
    crate::interrupt::install()?;
    if let Stored::Done(line) = case::stored(out, case)? {
        return Ok((Status::of_line(&line), true));
    }
    case::lay_out(out, case)?;
    match run_case(out, case, binary, threads)? {
        Outcome::Finished(status, _) => Ok((Some(status), false)),
        Outcome::FoundDone(line) => Ok((Status::of_line(&line), true)),
        Outcome::Interrupted => Err(SweepError::TaskInterrupted {
            case: case.id.clone(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::spec;

    /// A case listed as pending that another process finished meanwhile is not run
    /// again: its stored line comes back, and the (unstartable) binary is never tried.
    #[test]
    fn a_case_finished_meanwhile_is_not_run_again() {
        let root = std::env::temp_dir().join(format!("sionne-runner-{}", std::process::id()));
        let s = spec::parse(
            "scene = 'mini-plug'\n[grid]\n'flow.velocity' = [2.0]\n",
            "s.toml",
            Path::new("."),
            "s",
        )
        .expect("parses");
        let cases = case::prepare(&s, &root).expect("prepares");
        let c = &cases[0];
        let missing = root.join("no-such-binary");
        case::lay_out(&root, c).expect("lays out");
        // Pending: it runs, and the binary that cannot start is reported as such.
        match run_if_pending(&root, c, &missing, 1) {
            Ok(Outcome::Finished(_, line)) => assert!(line.contains("cannot start"), "{line}"),
            other => panic!("expected a run: {other:?}"),
        }
        // Finished by someone else after the sweep listed it: found, not run.
        case::lay_out(&root, c).expect("lays out");
        let line = "{\"case\":\"by a task\",\"status\":\"ok\"}";
        std::fs::write(
            root.join(c.folder()).join(case::RESULT_FILE),
            format!("{line}\n"),
        )
        .expect("write");
        match run_if_pending(&root, c, &missing, 1) {
            Ok(Outcome::FoundDone(found)) => assert_eq!(found, line),
            other => panic!("expected the stored result: {other:?}"),
        }
        let _ = std::fs::remove_dir_all(&root);
    }
}
