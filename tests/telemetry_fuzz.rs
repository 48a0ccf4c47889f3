//! Damaged recordings: a recording cut at many byte offsets (a deterministic, bounded set),
//! with bytes overwritten, or not MCAP at all, is never a panic for `inspect` or the replay
//! reader — it is read up to the damage with a one-line reason, or refused with one line —
//! and the command line exits non-zero with one line on stderr.

use crate::telemetry_common;

use sionne_host::replay::{replay, ReplayOptions};
use sionne_host::telemetry::read;
use sionne_host::telemetry::{RunInfo, Telemetry, TelemetryOptions};
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::Duration;
use telemetry_common::{arg, prefix, sionne_output, Scratch};

/// A small recording of every kind of message, several chunks long.
fn recording(path: &Path) -> usize {
    let opts = TelemetryOptions {
        record: Some(path.to_owned()),
        ..TelemetryOptions::default()
    };
    let info = RunInfo {
        scene_origin: "fuzz".into(),
        scene_text: "[run]\ndt = 1e-4\n".into(),
        ..RunInfo::default()
    };
    let mut t = Telemetry::open(&opts, &info).expect("open");
    let mut n = 0;
    for k in 0..60u64 {
        let time_s = k as f64 * 1e-3;
        let mut p = PressureSample {
            time_s,
            step: k,
            count: 4,
            ..PressureSample::ZERO
        };
        p.pressure_pa[..4].copy_from_slice(&[k as f64, 1.5, 2.5, 1.0 / 3.0]);
        t.pressure(&p).expect("pressure");
        t.velocity(&VelocitySample {
            time_s,
            step: k,
            ..VelocitySample::ZERO
        })
        .expect("velocity");
        if k % 10 == 0 {
            let frame: Vec<ParticleRecord> = (0..200)
                .map(|i| ParticleRecord {
                    position_m: [i as f32, 0.0, 1.0],
                    radius_m: 0.04,
                    velocity_mps: [0.0; 3],
                    id: i,
                })
                .collect();
            t.particles(time_s, k, &frame).expect("frame");
            n += 1;
        }
        t.status(&RunStatus {
            step: k,
            time_s,
            ..RunStatus::ZERO
        })
        .expect("status");
        n += 3;
    }
    t.finish().expect("finish");
    n
}

/// SplitMix64, for deterministic offsets and garbage.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// Read `bytes` as `inspect` and replay do; the messages read, or the refusal. Panics are
/// caught and reported as test failures naming the case.
fn read_case(bytes: &[u8], case: &str) -> Result<(usize, Option<String>), String> {
    let r = catch_unwind(AssertUnwindSafe(|| read::read_bytes(bytes)))
        .unwrap_or_else(|_| panic!("{case}: the reader panicked"));
    match r {
        Ok(rec) => {
            let text = catch_unwind(AssertUnwindSafe(|| {
                sionne_host::inspect::report(case, &rec)
                    + &sionne_host::inspect::window_report(&rec, 0.01)
            }))
            .unwrap_or_else(|_| panic!("{case}: the inspect report panicked"));
            assert!(text.contains("channels:"), "{case}");
            if let Some(p) = &rec.problem {
                assert!(
                    !p.contains('\n') && !p.is_empty(),
                    "{case}: one line: {p:?}"
                );
            }
            Ok((rec.messages.len(), rec.problem))
        }
        Err(e) => {
            let e = e.to_string();
            assert!(
                !e.contains('\n') && !e.is_empty(),
                "{case}: one line: {e:?}"
            );
            Err(e)
        }
    }
}

#[test]
fn truncated_recordings_are_read_up_to_the_cut() {
    let dir = Scratch::new("cut");
    let path = dir.path("whole.mcap");
    let total = recording(&path);
    let bytes = std::fs::read(&path).expect("read");
    assert_eq!(read_case(&bytes, "whole"), Ok((total, None)));

    // Every offset in the first 600 bytes (header, schemas, metadata, attachment), every
    // 97th after, and 200 pseudo-random ones.
    let mut offsets: Vec<usize> = (0..600.min(bytes.len())).collect();
    offsets.extend((600..bytes.len()).step_by(97));
    let mut rng = Rng(5);
    offsets.extend((0..200).map(|_| (rng.next() % bytes.len() as u64) as usize));
    let mut previous = 0;
    offsets.sort_unstable();
    offsets.dedup();
    for &cut in &offsets {
        let case = format!("cut at {cut} of {}", bytes.len());
        match read_case(&bytes[..cut], &case) {
            Ok((n, problem)) => {
                assert!(problem.is_some(), "{case}: a cut file must say so");
                assert!(n <= total, "{case}");
                // Cutting later never reads fewer messages.
                assert!(n >= previous, "{case}: {n} < {previous}");
                previous = n;
            }
            Err(e) => assert!(cut < 8 || e.contains("MCAP"), "{case}: {e}"),
        }
    }
    // A cut near the end keeps all but the last chunk's messages.
    assert!(previous + 10 >= total, "{previous} of {total}");
}

#[test]
fn corrupted_and_foreign_files_never_panic() {
    let dir = Scratch::new("garbage");
    let path = dir.path("whole.mcap");
    recording(&path);
    let bytes = std::fs::read(&path).expect("read");
    let mut rng = Rng(11);
    for k in 0..300 {
        let mut b = bytes.clone();
        let flips = 1 + (rng.next() % 8) as usize;
        for _ in 0..flips {
            let at = (rng.next() % b.len() as u64) as usize;
            b[at] = rng.next() as u8;
        }
        let _ = read_case(&b, &format!("corruption {k}"));
    }
    let mut garbage = vec![0u8; 4096];
    for x in &mut garbage {
        *x = rng.next() as u8;
    }
    let mut magic_then_garbage = b"\x89MCAP0\r\n".to_vec();
    magic_then_garbage.extend_from_slice(&garbage);
    for (name, b) in [
        ("empty", Vec::new()),
        ("text", b"[domain]\nlo = [0, 0, 0]\n".to_vec()),
        ("garbage", garbage),
        ("magic then garbage", magic_then_garbage),
    ] {
        let r = read_case(&b, name);
        match r {
            Ok((n, problem)) => assert!(n == 0 && problem.is_some(), "{name}: {problem:?}"),
            Err(e) => assert!(e.contains("MCAP"), "{name}: {e}"),
        }
    }
}

#[test]
fn command_line_refuses_damaged_files_with_one_line() {
    let dir = Scratch::new("cli");
    let path = dir.path("whole.mcap");
    recording(&path);
    let bytes = std::fs::read(&path).expect("read");
    let cut = dir.path("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).expect("write");
    let text = dir.path("scene.toml");
    std::fs::write(&text, "[domain]\n").expect("write");

    let (code, out, err) = sionne_output(&["inspect", arg(&cut)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        out.contains("NOT finished"),
        "what was readable is shown: {out}"
    );
    let err_lines: Vec<&str> = err.lines().filter(|l| l.starts_with("sionne: ")).collect();
    assert_eq!(err_lines.len(), 1, "{err}");
    assert!(err_lines[0].contains("cut short"), "{err}");

    for f in [&text, &dir.path("missing.mcap")] {
        let (code, _, err) = sionne_output(&["inspect", arg(f)]);
        assert_eq!(code, 1, "{err}");
        assert_eq!(
            err.lines().filter(|l| l.starts_with("sionne: ")).count(),
            1,
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, _, err) = sionne_output(&["replay", arg(&text), "--service-prefix", &prefix("cli")]);
    assert_eq!(code, 1);
    assert!(err.contains("not an MCAP file"), "{err}");
    let (code, _, err) = sionne_output(&["replay", arg(&path), "--speed", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("--speed"), "{err}");
}

#[test]
fn replay_of_a_cut_file_streams_up_to_the_cut_then_fails() {
    let dir = Scratch::new("replay-cut");
    let path = dir.path("whole.mcap");
    recording(&path);
    let bytes = std::fs::read(&path).expect("read");
    let p = prefix("replay-cut");
    let mut rng = Rng(3);
    for k in 0..6 {
        let cut_at = (bytes.len() as u64 / 3 + rng.next() % (bytes.len() as u64 / 2)) as usize;
        let cut = dir.path(&format!("cut-{k}.mcap"));
        std::fs::write(&cut, &bytes[..cut_at]).expect("write");
        let readable = read::read_bytes(&bytes[..cut_at])
            .expect("MCAP")
            .messages
            .len();
        let opts = ReplayOptions {
            speed: 1000.0,
            looped: false,
            service_prefix: p.clone(),
            linger: Duration::ZERO,
            wait_for_subscriber: false,
        };
        let e = replay(&cut, &opts)
            .expect_err("a cut file is reported")
            .to_string();
        assert!(e.contains("up to where reading stopped"), "{e}");
        assert!(!e.contains('\n'));
        // Every readable message but the skipped ones (none here) was published.
        assert!(
            e.contains(&format!("replayed {readable} messages")),
            "{e} ({readable})"
        );
    }
}

/// Issue 19, item 11: a changed digit inside a message (still valid JSON, a plausible
/// sample) is caught by the chunk's CRC and reported as damage in one line, exit code 1.
#[test]
fn a_changed_digit_is_reported_as_damage() {
    let dir = Scratch::new("digit");
    let path = dir.path("whole.mcap");
    recording(&path);
    let mut bytes = std::fs::read(&path).expect("read");
    let needle = b"\"pressure_pa\":30.0";
    let at = bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .expect("sample 30 in the file")
        + needle.len()
        - 1;
    bytes[at] = b'5'; // 30.0 → 30.5, a value no sample has

    let damaged = dir.path("digit.mcap");
    std::fs::write(&damaged, &bytes).expect("write");
    let rec = read::read_bytes(&bytes).expect("still MCAP");
    let problem = rec.problem.expect("the damage is found");
    assert!(problem.contains("damaged"), "{problem}");
    assert!(rec.messages.iter().all(|m| match &m.event {
        read::Event::Pressure(s) => s.pressure_pa[0] != 30.5,
        _ => true,
    }));
    let (code, out, err) = sionne_output(&["inspect", arg(&damaged)]);
    assert_eq!(code, 1, "{out}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("sionne: ")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("damaged"), "{err}");
    let opts = ReplayOptions {
        speed: 1000.0,
        looped: false,
        service_prefix: prefix("digit"),
        linger: Duration::ZERO,
        wait_for_subscriber: false,
    };
    let e = replay(&damaged, &opts)
        .expect_err("a damaged file is reported")
        .to_string();
    assert!(e.contains("damaged") && !e.contains('\n'), "{e}");
}

/// Issue 19, item 5: a FIFO, a device or a link to one given to `inspect` or `replay` is
/// refused in one line at once (it used to block on the FIFO, or read /dev/zero until the
/// memory ran out).
#[test]
fn a_fifo_or_a_device_is_refused_at_once() {
    let dir = Scratch::new("fifo");
    let fifo = dir.path("pipe.mcap");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("run mkfifo");
    assert!(made.success());
    let link = dir.path("zero.mcap");
    std::os::unix::fs::symlink("/dev/zero", &link).expect("symlink");
    let p = prefix("fifo");
    for f in [arg(&fifo), "/dev/zero", arg(&link), arg(&dir.0)] {
        for args in [
            vec!["inspect", f],
            vec!["replay", f, "--service-prefix", &p, "--no-wait"],
        ] {
            let mut child = crate::telemetry_common::sionne(&args)
                .spawn()
                .expect("spawn");
            let status = crate::telemetry_common::wait_guarded(&mut child, Duration::from_secs(20));
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().expect("stderr"), &mut err)
                .expect("stderr");
            assert_eq!(status.code(), Some(1), "{args:?}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
            assert!(err.contains("not a regular file"), "{args:?}: {err}");
        }
    }
}
