//! What stops the live commands (`sionne replay`, `sionne listen`, `sionne bridge`): each
//! one line naming the option or file and what to do; `main` prints it after `sionne: `
//! and exits with code 1 (a closed stdout ends quietly).

use std::fmt;
use std::net::SocketAddr;
use std::path::PathBuf;

/// A failure of a live command, one line when displayed.
#[derive(Debug)]
pub enum LiveError {
    /// `--speed` not a positive number.
    Speed(f64),
    /// `--count 0`.
    CountZero,
    /// A recording with no message to replay.
    NothingToReplay {
        /// The recording.
        path: PathBuf,
        /// Why reading stopped before the first message (None: the file has none).
        problem: Option<String>,
    },
    /// A recording replayed up to where reading it stopped.
    CutShort {
        /// The recording.
        path: PathBuf,
        /// Messages published before the cut.
        published: u64,
        /// Why reading stopped.
        problem: String,
    },
    /// The `--listen` address cannot be bound or served.
    Listen {
        /// The address (as given, or as bound).
        addr: SocketAddr,
        /// The system's error.
        source: std::io::Error,
    },
    /// Writing to stdout failed.
    Stdout(std::io::Error),
    /// The stop signals cannot be handled.
    Signals(crate::interrupt::InstallError),
    /// The live services or the recording failed (the telemetry layer's line).
    Telemetry(Box<dyn std::error::Error + Send + Sync>),
}

impl LiveError {
    /// A failure of the telemetry layer (its error, or its message).
    pub fn telemetry(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> LiveError {
        LiveError::Telemetry(e.into())
    }
}

impl fmt::Display for LiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LiveError::Speed(s) => write!(f, "--speed {s}: must be a positive number"),
            LiveError::CountZero => f.write_str("--count must be at least 1"),
            LiveError::NothingToReplay {
                path,
                problem: Some(p),
            } => write!(f, "{}: nothing to replay: {p}", path.display()),
            LiveError::NothingToReplay {
                path,
                problem: None,
            } => write!(f, "{}: the recording has no messages", path.display()),
            LiveError::CutShort {
                path,
                published,
                problem,
            } => write!(
                f,
                "{}: replayed {published} messages up to where reading stopped: {problem}",
                path.display()
            ),
            LiveError::Listen { addr, source } => write!(f, "--listen {addr}: {source}"),
            LiveError::Stdout(e) => write!(f, "stdout: {}", crate::error::io_message(e)),
            LiveError::Signals(e) => e.fmt(f),
            LiveError::Telemetry(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for LiveError {}

impl From<crate::interrupt::InstallError> for LiveError {
    fn from(e: crate::interrupt::InstallError) -> Self {
        LiveError::Signals(e)
    }
}

impl From<LiveError> for crate::error::Error {
    fn from(e: LiveError) -> Self {
        match e {
            LiveError::Stdout(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                crate::error::Error::StdoutClosed
            }
            LiveError::Signals(e) => crate::error::Error::Signals(e),
            e => crate::error::Error::Layer(Box::new(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::LiveError;
    use std::io::{Error as IoError, ErrorKind};

    #[test]
    fn a_closed_stdout_ends_quietly_and_a_full_one_says_so() {
        let closed: crate::error::Error =
            LiveError::Stdout(IoError::from(ErrorKind::BrokenPipe)).into();
        assert!(closed.is_quiet());
        let full: crate::error::Error = LiveError::Stdout(IoError::from_raw_os_error(28)).into();
        assert!(!full.is_quiet());
        assert_eq!(
            full.to_string(),
            "stdout: no space left on device: free some space or write elsewhere"
        );
    }

    #[test]
    fn a_telemetry_message_is_shown_as_it_is() {
        let e = LiveError::telemetry("services: no such prefix".to_owned());
        assert_eq!(e.to_string(), "services: no such prefix");
    }
}
