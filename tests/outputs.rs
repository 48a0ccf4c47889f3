//! The run's outputs a user can trust, through the real binary: every output path is
//! checked before the first step; devices, FIFOs and links are never replaced; one
//! output's failure never loses the summary; trace rows are whole under SIGKILL; signals
//! are named (in the settling too); a closed or full stdout never panics; a full disk says
//! so; usage errors are one line and exit code 1; the summary round-trips through the
//! study's reader.

use sionne_host::output::summary::{Stop, Summary};
use sionne_tests::{sionne_bin, Scratch};
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn sionne(args: &[&str]) -> Output {
    Command::new(sionne_bin!())
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run sionne")
}

/// `sionne run bed-small --steps STEPS --quiet ARGS` to completion.
fn bed(steps: u64, args: &[&str]) -> Output {
    let steps = steps.to_string();
    let mut all = vec!["run", "bed-small", "--steps", &steps, "--quiet"];
    all.extend_from_slice(args);
    sionne(&all)
}

/// `sionne ARGS` started (stdin closed, stderr piped).
fn spawn(args: &[&str]) -> std::process::Child {
    Command::new(sionne_bin!())
        .args(args)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sionne")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code 1 and one line on stderr containing every one of `parts`; returns the line.
#[track_caller]
fn fails_with(o: &Output, parts: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
    for p in parts {
        assert!(err.contains(p), "{err:?} lacks {p:?}");
    }
    err
}

fn summary(path: &Path) -> Summary {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Summary::from_json(&text).expect("the summary reads back")
}

/// A pylon scene on the pylon tests' shared packing cache (settled once per geometry),
/// its measurement window open from the start of the flow so that the tests' few steps
/// hold samples (a window that holds none is refused).
fn pylon_scene(dir: &Scratch, extra: &str) -> PathBuf {
    let cache = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pylon-tests/cache");
    std::fs::create_dir_all(&cache).unwrap();
    dir.write(
        "pylon.toml",
        &format!(
            "base = \"mini-plug\"\n{extra}\n[sensors]\nstart = 0.0\n[particles]\ncache = \"{}\"\n",
            cache.display()
        ),
    )
}

// Defect 1: a device, a FIFO or a link given as an output is written to, never replaced.
#[test]
fn devices_fifos_and_links_are_never_replaced() {
    let dir = Scratch::new("special");
    let o = bed(5, &["--summary", "/dev/null", "--trace", "/dev/null"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta = std::fs::metadata("/dev/null").unwrap();
    assert!(
        meta.file_type().is_char_device(),
        "/dev/null is still a device"
    );
    // /dev/full: written to directly, so the write fails and says why.
    let o = bed(5, &["--summary", "/dev/full"]);
    fails_with(&o, &["--summary /dev/full: no space left on device"]);
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // A symbolic link: its target gets the summary, the link stays a link.
    let target = dir.write("target.json", "old");
    let link = dir.path("link.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let o = bed(5, &["--summary", s(&link)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(link.symlink_metadata().unwrap().file_type().is_symlink());
    assert_eq!(summary(&target).steps, 5);
    // A FIFO without a reader is refused before the run (opening it would hang).
    let fifo = dir.path("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let o = bed(5, &["--trace", s(&fifo)]);
    fails_with(&o, &["--trace", "FIFO that nobody reads"]);
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    // With a reader, the trace goes down the FIFO and the FIFO stays one.
    let reader = Command::new("cat")
        .arg(&fifo)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait (by the file, not the clock) until the reader has it open: a non-blocking
    // open for writing succeeds only then. The test keeps its end open until the run is
    // done, so that the reader does not see an end of file in between.
    let hold = loop {
        use std::os::unix::fs::OpenOptionsExt;
        if let Ok(f) = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(nix::fcntl::OFlag::O_NONBLOCK.bits())
            .open(&fifo)
        {
            break f;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let o = bed(5, &["--trace", s(&fifo), "--trace-every", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    drop(hold);
    let read = reader.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&read.stdout);
    assert_eq!(text.lines().count(), 7, "header and steps 0..=5: {text}");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

// Defect 1 on a pylon scene: `--force-chains /dev/full` fails naming it, the device stays,
// the summary is still written and says what failed.
#[test]
fn force_chains_on_a_full_device_fail_but_the_summary_is_written() {
    let dir = Scratch::new("chains-full");
    let scene = pylon_scene(&dir, "");
    let sum = dir.path("s.json");
    // 20 steps of 56 µs: the 1 kHz window holds a sample.
    let o = sionne(&[
        "run",
        s(&scene),
        "--steps",
        "20",
        "--threads",
        "2",
        "--quiet",
        "--force-chains",
        "/dev/full",
        "--summary",
        s(&sum),
    ]);
    fails_with(&o, &["--force-chains /dev/full: no space left on device"]);
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    let s = summary(&sum);
    assert_eq!(s.steps, 20, "every step ran");
    assert_eq!(s.stop, Some(Stop::Output));
    assert!(s
        .error
        .as_deref()
        .unwrap()
        .contains("--force-chains /dev/full"));
    assert!(s.pylon.is_some(), "the pylon part is there");
}

// Defect 2: a later write's failure never loses the summary; a summary path that cannot
// be written is refused before the first step.
#[test]
fn the_summary_survives_a_failing_output_and_is_checked_first() {
    let dir = Scratch::new("later");
    let sum = dir.path("s.json");
    for (option, msg) in [
        ("--trace", "--trace /dev/full"),
        ("--record", "--record /dev/full"),
    ] {
        let o = bed(20, &[option, "/dev/full", "--summary", s(&sum)]);
        // Defect 8: a full disk says so, naming the output.
        fails_with(&o, &[msg, "no space left on device"]);
        let s = summary(&sum);
        assert_eq!(s.stop, Some(Stop::Output), "{option}");
        assert!(s.error.as_deref().unwrap().contains(msg), "{:?}", s.error);
    }
    // Nothing runs (the trace is not even created) when the summary cannot be written.
    let trace = dir.path("t.csv");
    let o = bed(
        20,
        &["--trace", s(&trace), "--summary", "/nonexistent/s.json"],
    );
    fails_with(&o, &["--summary /nonexistent/s.json", "does not exist"]);
    assert!(!trace.exists(), "refused before the run");
    let o = bed(20, &["--summary", s(&dir.0)]);
    fails_with(&o, &["--summary", "is a folder"]);
}

// Defect 3: trace rows are whole and on disk as the run goes: a SIGKILL leaves complete
// rows only.
#[test]
fn a_killed_run_leaves_whole_trace_rows() {
    let dir = Scratch::new("kill-trace");
    let trace = dir.path("t.csv");
    let mut child = spawn(&[
        "run",
        "bed-small",
        "--steps",
        "100000000",
        "--quiet",
        "--trace-every",
        "1",
        "--trace",
        s(&trace),
    ]);
    // Wait (by the file) until a few thousand rows are there.
    while std::fs::metadata(&trace).map_or(0, |m| m.len()) < 200_000 {
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success());
    let text = std::fs::read_to_string(&trace).unwrap();
    assert!(
        text.ends_with('\n'),
        "the last row is whole: {:?}",
        &text[text.len() - 80..]
    );
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(sionne_host::trace::COLUMNS));
    for (k, row) in lines.enumerate() {
        let fields: Vec<&str> = row.split(',').collect();
        assert_eq!(fields.len(), 10, "row {k}: {row}");
        assert_eq!(
            fields[0].parse::<u64>().ok(),
            Some(k as u64),
            "row {k}: {row}"
        );
    }
}

// Defect 4: an output on another output or on an input is refused, and the input is kept.
#[test]
fn an_output_on_an_input_or_on_another_output_is_refused() {
    let dir = Scratch::new("same");
    dir.write("p.csv", "x,y,z,r\n0.5,0.5,0.5,0.04\n");
    let scene_text = "[domain]\nlo = [0.0, 0.0, 0.0]\nhi = [1.0, 1.0, 1.0]\n[particles]\npacking = \"p.csv\"\n\
                      [contact]\nlaw = \"hooke\"\nkn = 6283.0\nkt = 2513.0\ngamma_n = 20.0\ngamma_t = 10.0\nmu = 0.5\n\
                      [run]\ndt = 1.0e-4\ngravity = [0.0, 0.0, 0.0]\nsteps = 10\n";
    let scene = dir.write("scene.toml", scene_text);
    let both = dir.path("s.csv");
    let o = sionne(&[
        "run",
        s(&scene),
        "--quiet",
        "--trace",
        s(&both),
        "--summary",
        s(&both),
    ]);
    fails_with(&o, &["same file as --summary"]);
    let o = sionne(&["run", s(&scene), "--quiet", "--trace", s(&scene)]);
    fails_with(&o, &["--trace", "the run's scene file"]);
    assert_eq!(
        std::fs::read_to_string(&scene).unwrap(),
        scene_text,
        "the scene is intact"
    );
    let o = sionne(&[
        "run",
        s(&scene),
        "--quiet",
        "--summary",
        s(&dir.path("./p.csv")),
    ]);
    fails_with(&o, &["--summary", "the run's packing file"]);
    let o = sionne(&["run", s(&scene), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Send `signal` to `child`.
fn send(child: &std::process::Child, signal: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{signal}");
}

// Defect 6: SIGTERM and SIGHUP are named as they are, and during the pylon settling the
// run still stops cleanly with a summary.
#[test]
fn signals_are_named_and_stop_the_settling_cleanly() {
    let dir = Scratch::new("signals");
    for signal in ["TERM", "HUP"] {
        let sum = dir.path(&format!("{signal}.json"));
        let trace = dir.path(&format!("{signal}.csv"));
        let child = spawn(&[
            "run",
            "bed-small",
            "--steps",
            "100000000",
            "--quiet",
            "--summary",
            s(&sum),
            "--trace",
            s(&trace),
        ]);
        // Wait (by the file) until it steps.
        while std::fs::metadata(&trace).map_or(0, |m| m.len()) < 2_000 {
            std::thread::sleep(Duration::from_millis(5));
        }
        send(&child, signal);
        let o = child.wait_with_output().unwrap();
        fails_with(
            &o,
            &[&format!("interrupted (SIG{signal}) during the run at step")],
        );
        let s = summary(&sum);
        assert_eq!(s.stop, Some(Stop::Signal));
        assert!(s.steps > 0);
    }
    // A settling that lasts (a long settle time, its own cache) is stopped by SIGTERM.
    let scene = dir.write(
        "settle.toml",
        &format!(
            "base = \"mini-plug\"\n[flow]\nsettle_time = 1000.0\n[particles]\ncache = \"{}\"\n",
            dir.path("cache").display()
        ),
    );
    let sum = dir.path("settle.json");
    let mut child = spawn(&[
        "run",
        s(&scene),
        "--steps",
        "10",
        "--quiet",
        "--summary",
        s(&sum),
    ]);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "still settling");
    send(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    fails_with(&o, &["interrupted (SIGTERM) during the settling at step"]);
    let s = summary(&sum);
    assert_eq!(s.stop, Some(Stop::Signal));
    assert!(s.pylon.is_none(), "no flow ran");
}

// Defect 7: a full stdout says so in one line; a closed pipe ends quietly with exit 1.
#[test]
fn a_full_or_closed_stdout_never_panics() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = Command::new(sionne_bin!())
        .arg("scenes")
        .stdout(full)
        .output()
        .unwrap();
    fails_with(&o, &["stdout: no space left on device"]);
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/mini-plug.mcap");
    // A pipe whose reader is gone before anything is written (what `| head -1` does to
    // the rest of the output): every write fails with a broken pipe.
    let (reader, writer) = nix::unistd::pipe().unwrap();
    drop(reader);
    let child = Command::new(sionne_bin!())
        .args(["inspect", s(&shipped), "--window", "0.0001"])
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(stderr(&o), "", "quiet");
}

// Issue 19 items 4 and 10: `--threads` has an upper bound; usage errors are one line and
// exit code 1.
#[test]
fn usage_errors_are_one_line_and_exit_1() {
    for (args, part) in [
        (
            &["run", "bed-small", "--threads", "10000"][..],
            "--threads 10000: at most 1024",
        ),
        (
            &["run", "bed-small", "--threads", "18446744073709551615"][..],
            "--threads",
        ),
        (&["run", "bed-small", "--steps", "-1"][..], "'-1'"),
        (&["run", "bed-small", "--steps", "1e99"][..], "'1e99'"),
        (&["run", "bed-small", "--threads", "-1"][..], "'-1'"),
        (&["run"][..], "<SCENE>"),
        (&["frobnicate"][..], "'frobnicate'"),
        (&[][..], "no command given"),
    ] {
        let o = sionne(args);
        let line = fails_with(&o, &[part]);
        // The argument parser's errors point at the help.
        assert!(
            part.starts_with("--threads") || line.contains("--help"),
            "{line}"
        );
    }
    let o = sionne(&["run", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(
        help.contains("[sensors] rate"),
        "--sample-every's help says what is true: {help}"
    );
}

// Defect 5 lives in `tests/sweep.rs` (a killed case is failed and rerun on resume).

/// The summary of each kind (plain, pylon, failed) reads back through the study's types
/// exactly as the run wrote it.
#[test]
fn summaries_of_each_kind_round_trip_through_the_study_reader() {
    let dir = Scratch::new("round-trip");
    let plain = dir.path("plain.json");
    let o = bed(10, &["--summary", s(&plain)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let failed = dir.path("failed.json");
    let o = bed(10, &["--summary", s(&failed), "--trace", "/dev/full"]);
    assert_eq!(o.status.code(), Some(1));
    let scene = pylon_scene(&dir, "");
    let pylon = dir.path("pylon.json");
    let o = sionne(&[
        "run",
        s(&scene),
        "--steps",
        "30",
        "--threads",
        "2",
        "--quiet",
        "--summary",
        s(&pylon),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (path, is_pylon, failed) in [
        (&plain, false, false),
        (&failed, false, true),
        (&pylon, true, false),
    ] {
        let text = std::fs::read_to_string(path).unwrap();
        let s: sionne_host::study::load::RunSummary = serde_json::from_str(&text).unwrap();
        assert_eq!(
            s.schema_version,
            sionne_host::output::summary::SCHEMA_VERSION
        );
        assert_eq!(s.pylon.is_some(), is_pylon, "{}", path.display());
        assert_eq!(s.error.is_some(), failed);
        // Written again from the types, the same JSON value.
        let again: serde_json::Value = serde_json::from_str(&s.to_json()).unwrap();
        let first: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(again, first, "{}", path.display());
    }
}

/// Every committed summary (each case's `summary.json` and each `results.jsonl` line of
/// the study) loads through the same types.
#[test]
fn every_committed_summary_loads() {
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/study");
    let mut n = 0;
    for sweep in std::fs::read_dir(&study).unwrap() {
        let sweep = sweep.unwrap().path();
        if !sweep.join("results.jsonl").is_file() {
            continue;
        }
        let loaded = sionne_host::study::load::study(&sweep)
            .unwrap_or_else(|e| panic!("{}: {e}", sweep.display()));
        for c in &loaded.cases {
            let path = sweep.join("cases").join(&c.case).join("summary.json");
            if path.is_file() {
                summary(&path);
                n += 1;
            }
            assert!(c.summary.is_some() || c.status != sionne_host::sweep::results::Status::Ok);
        }
    }
    assert!(n >= 300, "{n} summaries");
}
