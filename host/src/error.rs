//! The host's run errors: what stops `sionne run` (and the other commands) before or
//! during a run, each one line that names the option or file and what to do; `main` prints
//! it after `sionne: ` and exits with code 1.

use std::fmt;
use std::path::PathBuf;

/// Why an output path is refused before the first step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// The path names a folder.
    Folder,
    /// Its folder does not exist (or is not a folder).
    NoFolder(PathBuf),
    /// Nothing can be written there (permissions, a read-only file system).
    NotWritable(String),
    /// A socket or a block device: neither written to nor replaced.
    Special(&'static str),
    /// A FIFO nobody reads: opening it would block forever.
    FifoWithoutReader,
    /// The same file as another output.
    SameAsOutput(&'static str),
    /// The same file as an input of the run (the scene, its packing).
    SameAsInput(String),
}

/// A failure of the host, one line when displayed.
#[derive(Debug)]
pub enum Error {
    /// An output path refused before the run (`option` is the command-line option).
    Refused {
        /// The option, e.g. `--trace`.
        option: &'static str,
        /// The path as given.
        path: PathBuf,
        /// What is wrong with it.
        why: Refusal,
    },
    /// Writing an output failed during or after the run.
    Write {
        /// The option, e.g. `--summary`, or `stdout`.
        option: &'static str,
        /// The path as given.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// stdout was closed by its reader (`| head`): the command ends quietly (exit 1).
    StdoutClosed,
    /// A command-line usage error (clap's first line).
    Usage(String),
    /// A scene refused (the line names the file, the table and the key).
    Scene(crate::scene::SceneError),
    /// The stop signals cannot be handled.
    Signals(crate::interrupt::InstallError),
    /// No pool of worker threads (`--threads`).
    Threads(crate::threads::ThreadsError),
    /// A typed error of a layer above this one (a sweep's `SweepError`, a pylon scene's
    /// `SettleError`), displayed as its one line; those layers convert into it, so that
    /// this module names none of them.
    Layer(Box<dyn std::error::Error + Send + Sync>),
    /// Any other one-line message (scene, kernel, telemetry).
    Message(String),
}

impl Error {
    /// An I/O failure of `option` writing `path`.
    #[must_use]
    pub fn write(option: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Write {
            option,
            path: path.into(),
            source,
        }
    }

    /// Whether the message is to be left unprinted (a closed stdout).
    #[must_use]
    pub fn is_quiet(&self) -> bool {
        matches!(self, Error::StdoutClosed)
    }
}

/// The system error without its `(os error N)` suffix, lower case as the rest of the line;
/// a full disk says so in words.
#[must_use]
pub fn io_message(e: &std::io::Error) -> String {
    if e.raw_os_error() == Some(28) || e.kind() == std::io::ErrorKind::StorageFull {
        return "no space left on device: free some space or write elsewhere".to_owned();
    }
    let text = e.to_string();
    let text = match text.find(" (os error") {
        Some(at) => text[..at].to_owned(),
        None => text,
    };
    let mut chars = text.chars();
    match chars.next() {
        Some(c) => c.to_lowercase().chain(chars).collect(),
        None => text,
    }
}

/// The message of `e`, or of the I/O error beneath it when it wraps one: a wrapper's text
/// (mcap's "I/O error from writing, or reading a compression stream") hides whether the
/// disk is full.
#[must_use]
pub fn cause_message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        if let Some(io) = c.downcast_ref::<std::io::Error>() {
            return io_message(io);
        }
        cause = c.source();
    }
    e.to_string()
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::Folder => write!(f, "is a folder: give a file name"),
            Refusal::NoFolder(d) => write!(
                f,
                "its folder {} does not exist: create it first",
                d.display()
            ),
            Refusal::NotWritable(e) => write!(f, "cannot be written ({e})"),
            Refusal::Special(kind) => write!(f, "is a {kind}: give a regular file"),
            Refusal::FifoWithoutReader => {
                write!(f, "is a FIFO that nobody reads: start its reader first")
            }
            Refusal::SameAsOutput(o) => {
                write!(f, "is the same file as {o}: give each output its own file")
            }
            Refusal::SameAsInput(what) => write!(
                f,
                "is the same file as the run's {what}: writing it would destroy the input"
            ),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Refused { option, path, why } => {
                write!(f, "{option} {}: {why}", path.display())
            }
            Error::Write {
                option,
                path,
                source,
            } => {
                if path.as_os_str().is_empty() {
                    write!(f, "{option}: {}", io_message(source))
                } else {
                    write!(f, "{option} {}: {}", path.display(), io_message(source))
                }
            }
            Error::StdoutClosed => write!(f, "stdout closed"),
            Error::Scene(e) => e.fmt(f),
            Error::Signals(e) => e.fmt(f),
            Error::Threads(e) => e.fmt(f),
            Error::Layer(e) => e.fmt(f),
            Error::Usage(m) | Error::Message(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

impl From<crate::scene::SceneError> for Error {
    fn from(e: crate::scene::SceneError) -> Error {
        Error::Scene(e)
    }
}

impl From<crate::interrupt::InstallError> for Error {
    fn from(e: crate::interrupt::InstallError) -> Error {
        Error::Signals(e)
    }
}

impl From<crate::threads::ThreadsError> for Error {
    fn from(e: crate::threads::ThreadsError) -> Error {
        Error::Threads(e)
    }
}

impl From<String> for Error {
    fn from(m: String) -> Error {
        Error::Message(m)
    }
}

impl From<&str> for Error {
    fn from(m: &str) -> Error {
        Error::Message(m.to_owned())
    }
}

impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}
