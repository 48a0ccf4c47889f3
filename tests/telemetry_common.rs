//! Shared by the telemetry tests: the `sionne` command run as a child process, scratch
//! folders and per-test service prefixes.
//!
//! The child is this very test binary, re-executed to run only the `child` test below with the
//! command line in an environment variable: that test then runs `sionne_host::cli` and
//! exits with the binary's exit code. So the tests need no separately built `sionne`
//! binary and a child can be interrupted (SIGINT) or killed like the real one.

#![allow(dead_code)]

use clap::Parser;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const CHILD_ARGS: &str = "SIONNE_TEST_CHILD_ARGS";

/// The body of the `child` test: runs the command line from the
/// environment as `sionne` would and exits; without it, does nothing.
pub fn child_main() {
    let Ok(args) = std::env::var(CHILD_ARGS) else {
        return;
    };
    let argv = std::iter::once("sionne".to_owned()).chain(args.split('\u{1f}').map(str::to_owned));
    let code = match sionne_host::cli::Cli::try_parse_from(argv) {
        Ok(cli) => match sionne_host::cli::execute(cli) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("sionne: {e}");
                1
            }
        },
        Err(e) => {
            eprintln!("{e}");
            2
        }
    };
    std::process::exit(code);
}

/// `sionne ARGS…` as a child process (stdout and stderr piped).
pub fn sionne(args: &[&str]) -> Command {
    let mut c = Command::new(std::env::current_exe().expect("test binary path"));
    c.args([
        "--exact",
        "telemetry_common::child",
        "--nocapture",
        "--test-threads=1",
    ])
    .env(CHILD_ARGS, args.join("\u{1f}"))
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    c
}

/// Run `sionne ARGS…` to completion: (exit code, stdout, stderr).
pub fn sionne_output(args: &[&str]) -> (i32, String, String) {
    let out = sionne(args).output().expect("spawn the child");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Wait for a child, killing it after `guard` (a hang guard, not a timing assertion).
pub fn wait_guarded(child: &mut Child, guard: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().expect("wait for the child") {
            return s;
        }
        if start.elapsed() > guard {
            let _ = child.kill();
            panic!("child still running after {guard:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Send SIGINT to a child.
pub fn interrupt(child: &Child) {
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("run kill")
        .success();
    assert!(ok, "kill -INT failed");
}

/// A unique iceoryx2 service prefix for one test.
pub fn prefix(test: &str) -> String {
    format!("sionne-test-{}-{test}", std::process::id())
}

/// A scratch folder under the system temp dir, unique per test, removed on drop.
pub use sionne_tests::Scratch;

/// A path as a `&str` argument.
pub fn arg(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// Not a test of its own: the entry point of a child started by [`sionne`] (it does nothing
/// when run by the harness without the child's environment variable).
#[test]
fn child() {
    child_main();
}
