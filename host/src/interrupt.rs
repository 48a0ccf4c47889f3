//! SIGINT (Ctrl-C), SIGTERM and SIGHUP as a request to stop: the run loop ends at the next
//! step — in the settling too — and finishes its outputs, and the summary names the signal;
//! `listen` and `replay` stop at their next poll. A second signal exits at once (exit code
//! 130).
//!
//! [`install`] blocks the three signals in the calling thread (and so in every thread it
//! starts afterwards: call it before the worker threads exist, as `main` does) and waits
//! for them on a thread of its own, which is how the signal's name is known. A process
//! handler for SIGINT (the `ctrlc` crate) also catches Ctrl-C in threads started before
//! (a test harness's); SIGTERM and SIGHUP delivered to such a thread end the process.

use nix::sys::signal::{SigSet, Signal};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);
/// Which signal: an index into [`NAMES`] + 1 (0: none yet).
static WHICH: AtomicU8 = AtomicU8::new(0);
static INSTALLED: OnceLock<Result<(), InstallError>> = OnceLock::new();

/// The signals, as the messages name them.
const NAMES: [(Signal, &str); 3] = [
    (Signal::SIGINT, "Ctrl-C"),
    (Signal::SIGTERM, "SIGTERM"),
    (Signal::SIGHUP, "SIGHUP"),
];

/// Why the stop signals cannot be handled (the system refused; nothing in a scene or an
/// option fixes it, so the message says what failed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum InstallError {
    /// Blocking SIGINT, SIGTERM and SIGHUP in the calling thread failed.
    Block(nix::errno::Errno),
    /// The thread that waits for the signals could not be started.
    Thread(String),
    /// The process-wide Ctrl-C handler could not be installed.
    Handler(String),
}

impl std::fmt::Display for InstallError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InstallError::Block(e) => write!(f, "cannot block the stop signals: {e}"),
            InstallError::Thread(e) => write!(f, "cannot start the signal thread: {e}"),
            InstallError::Handler(e) => write!(f, "cannot install the Ctrl-C handler: {e}"),
        }
    }
}

impl std::error::Error for InstallError {}

fn on_signal(which: u8) {
    if REQUESTED.load(Ordering::SeqCst) {
        std::process::exit(130);
    }
    WHICH.store(which, Ordering::SeqCst);
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Install the handling (once per process; later calls return the first call's result).
///
/// # Errors
///
/// One line when the handler cannot be installed.
pub fn install() -> Result<(), InstallError> {
    INSTALLED
        .get_or_init(|| {
            let mut set = SigSet::empty();
            for (s, _) in NAMES {
                set.add(s);
            }
            set.thread_block().map_err(InstallError::Block)?;
            std::thread::Builder::new()
                .name("sionne-signals".into())
                .spawn(move || {
                    while let Ok(s) = set.wait() {
                        let k = NAMES.iter().position(|(n, _)| *n == s).map_or(0, |k| k + 1);
                        on_signal(k as u8);
                    }
                })
                .map_err(|e| InstallError::Thread(e.to_string()))?;
            ctrlc::set_handler(|| on_signal(1)).map_err(|e| InstallError::Handler(e.to_string()))
        })
        .clone()
}

/// Whether a stop was requested since the handler was installed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// The signal that requested a stop, by name (`Ctrl-C` for SIGINT, `SIGTERM`, `SIGHUP`),
/// if one did.
pub fn received() -> Option<&'static str> {
    if !requested() {
        return None;
    }
    Some(match WHICH.load(Ordering::SeqCst) {
        0 => "a signal",
        k => NAMES[usize::from(k) - 1].1,
    })
}
