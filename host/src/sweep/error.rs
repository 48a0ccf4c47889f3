//! What stops `sionne sweep`: each one line that names the file, case or option and what
//! to do; `main` prints it after `sionne: ` and exits with code 1.

use super::binary::BinaryError;
use super::spec::SpecError;
use crate::interrupt::InstallError;
use crate::scene::SceneError;
use std::fmt;
use std::path::PathBuf;

/// A failure of a sweep, one line when displayed.
#[derive(Debug)]
pub enum SweepError {
    /// The sweep file is refused (the line names the file, the table and the key).
    Spec(SpecError),
    /// A case's scene is refused (the line names the sweep file and the case).
    Scene(SceneError),
    /// A case's overrides cannot make a scene file.
    Overrides {
        /// The sweep file and the case, as messages name them.
        origin: String,
        /// What is wrong with the keys.
        why: OverrideConflict,
    },
    /// A replicated case's packing cannot be varied by its seed.
    Replicas {
        /// The sweep file and the case, as messages name them.
        origin: String,
        /// What stands in the way.
        why: ReplicaProblem,
    },
    /// A case's build is not there.
    Binary {
        /// The sweep file, as messages name it.
        origin: String,
        /// The case.
        case: String,
        /// Where it was looked for and how to make it (boxed: the largest variant).
        why: Box<BinaryError>,
    },
    /// This executable cannot be found (to run the cases with, or to name in a script).
    CurrentExe(std::io::Error),
    /// The output folder cannot be resolved or made.
    Out {
        /// `--out` as given.
        out: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A file or folder of the sweep cannot be read or written.
    File {
        /// The path.
        path: PathBuf,
        /// What failed (`"cannot read"`, `"cannot write"`, or `""` when the system's
        /// message says it).
        doing: &'static str,
        /// The system's error.
        source: std::io::Error,
    },
    /// A case folder holds a result for a different scene than this sweep makes.
    OtherScene {
        /// The case folder, relative to the output folder.
        folder: PathBuf,
        /// The case.
        case: String,
    },
    /// A case's `result.json` is not one line of JSON.
    BadResult {
        /// The result file, relative to the output folder.
        file: PathBuf,
    },
    /// Waiting for a case's `sionne run` failed.
    Wait {
        /// The case.
        case: String,
        /// The system's error.
        source: std::io::Error,
    },
    /// `--task K` beyond the cases.
    NoSuchTask {
        /// K.
        task: usize,
        /// How many cases the sweep has.
        cases: usize,
    },
    /// A `--task` run was stopped by a signal.
    TaskInterrupted {
        /// The case.
        case: String,
    },
    /// A local sweep was stopped by a signal before every case ran.
    Interrupted {
        /// Cases without a result.
        not_run: usize,
    },
    /// The stop signals cannot be handled.
    Signals(InstallError),
    /// An error naming a path relative to the output folder, with the folder (as given)
    /// in front.
    InOut {
        /// `--out` as given.
        out: String,
        /// The error.
        inner: Box<SweepError>,
    },
}

/// Why a case's dotted keys cannot all be set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OverrideConflict {
    /// An empty key.
    Empty,
    /// `key` goes below `at`, which is a value.
    BelowValue {
        /// The key set.
        key: String,
        /// The key holding a value.
        at: String,
    },
    /// `key` is a table of other keys already.
    AboveKeys {
        /// The key set.
        key: String,
    },
    /// The scene file cannot be written as TOML.
    Write(String),
}

impl SweepError {
    /// `self` with the output folder `out` (as given) in front when it names a path
    /// relative to that folder (a case folder, its result); any other error as it is.
    #[must_use]
    pub fn in_out(self, out: &std::path::Path) -> SweepError {
        let relative = match &self {
            SweepError::OtherScene { .. } | SweepError::BadResult { .. } => true,
            SweepError::File { path, .. } => path.is_relative(),
            _ => false,
        };
        if !relative {
            return self;
        }
        SweepError::InOut {
            out: out.display().to_string(),
            inner: Box::new(self),
        }
    }

    /// A file error of `path`.
    #[must_use]
    pub fn file(path: impl Into<PathBuf>, doing: &'static str, source: std::io::Error) -> Self {
        SweepError::File {
            path: path.into(),
            doing,
            source,
        }
    }
}

impl fmt::Display for OverrideConflict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OverrideConflict::Empty => f.write_str("empty key"),
            OverrideConflict::BelowValue { key, at } => {
                write!(
                    f,
                    "{key}: conflicts with the key {at} (a value, not a table)"
                )
            }
            OverrideConflict::AboveKeys { key } => {
                write!(f, "{key}: conflicts with keys below it ({key}.…)")
            }
            OverrideConflict::Write(e) => write!(f, "cannot write the scene: {e}"),
        }
    }
}

/// Why a sweep's `replicas` cannot vary a case's packing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplicaProblem {
    /// The scene's particles are read from a file, so there is no seed to vary.
    PackingFromFile,
    /// The first replica's seed plus the replica count passes the largest seed.
    SeedOverflow {
        /// Replica 0's seed.
        seed: u64,
        /// Replicas per case.
        replicas: usize,
    },
}

impl fmt::Display for ReplicaProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReplicaProblem::PackingFromFile => f.write_str(
                "replicas: the scene's particles come from a file, not from a seed; give a \
                 generated packing or remove replicas",
            ),
            ReplicaProblem::SeedOverflow { seed, replicas } => write!(
                f,
                "replicas: seed {seed} + {replicas} replicas passes the largest seed"
            ),
        }
    }
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Spec(e) => e.fmt(f),
            SweepError::Scene(e) => e.fmt(f),
            SweepError::Overrides { origin, why } => write!(f, "{origin}: {why}"),
            SweepError::Replicas { origin, why } => write!(f, "{origin}: {why}"),
            SweepError::Binary { origin, case, why } => {
                write!(f, "{origin}: case {case}: {why}")
            }
            SweepError::CurrentExe(e) => write!(f, "cannot find this executable: {e}"),
            SweepError::Out { out, source } => write!(f, "--out {}: {source}", out.display()),
            SweepError::File {
                path,
                doing,
                source,
            } => {
                if doing.is_empty() {
                    write!(f, "{}: {source}", path.display())
                } else {
                    write!(f, "{}: {doing}: {source}", path.display())
                }
            }
            SweepError::OtherScene { folder, case } => write!(
                f,
                "{}: holds a result for a different scene than this sweep makes for case {case} \
                 (the sweep changed since it ran): use another --out folder, or remove that \
                 case folder to rerun it",
                folder.display()
            ),
            SweepError::BadResult { file } => write!(
                f,
                "{}: not a one-line JSON result (remove it to rerun the case)",
                file.display()
            ),
            SweepError::Wait { case, source } => {
                write!(f, "case {case}: waiting for the run: {source}")
            }
            SweepError::NoSuchTask { task, cases } => write!(
                f,
                "--task {task}: the sweep has {cases} cases (0 to {})",
                cases.saturating_sub(1)
            ),
            SweepError::TaskInterrupted { case } => {
                write!(f, "case {case}: interrupted; run the task again to redo it")
            }
            SweepError::Interrupted { not_run } => write!(
                f,
                "interrupted: {not_run} case(s) not run; the same command resumes"
            ),
            SweepError::Signals(e) => e.fmt(f),
            SweepError::InOut { out, inner } => write!(f, "{out}/{inner}"),
        }
    }
}

impl std::error::Error for SweepError {}

impl From<SweepError> for crate::error::Error {
    fn from(e: SweepError) -> Self {
        crate::error::Error::Layer(Box::new(e))
    }
}

impl From<SpecError> for SweepError {
    fn from(e: SpecError) -> Self {
        SweepError::Spec(e)
    }
}

impl From<SceneError> for SweepError {
    fn from(e: SceneError) -> Self {
        SweepError::Scene(e)
    }
}

impl From<InstallError> for SweepError {
    fn from(e: InstallError) -> Self {
        SweepError::Signals(e)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_sweep_error_stays_small() {
        // The host's `Error` carries it; clippy's large-error bound is 128 bytes.
        assert!(std::mem::size_of::<super::SweepError>() <= 96);
    }
}
