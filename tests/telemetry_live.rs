//! Live streams: a subscriber receives a run's samples in order and identical to the
//! recording of the same run; a subscriber killed mid-run does not stop the run; a replay
//! gives a subscriber the same samples as the live run; `listen` shows a run and exits
//! cleanly on Ctrl-C; a pylon run's face load is live as it is recorded and `listen --once`
//! shows it. Every test uses its own service prefix.

use crate::telemetry_common;

use sionne_host::replay::{replay, ReplayOptions};
use sionne_host::telemetry::publish::{Received, Subscribers};
use sionne_host::telemetry::read::{self, Event};
use std::io::{BufRead, BufReader};
use std::time::{Duration, Instant};
use telemetry_common::{arg, interrupt, prefix, published_run, sionne, wait_guarded, Scratch};

const GUARD: Duration = Duration::from_secs(100);

/// Drain `subs` until a status of step `last` arrived (or the hang guard fires).
fn collect_until(subs: &Subscribers, last: u64) -> Vec<Received> {
    let start = Instant::now();
    let mut out = Vec::new();
    loop {
        let batch = subs.drain().expect("receive");
        let done = batch
            .iter()
            .any(|r| matches!(r, Received::Status(s) if s.step == last));
        out.extend(batch);
        if done {
            // What was sent with the last status (a particle frame comes after it): until
            // nothing more arrives for a while.
            let mut quiet = Instant::now();
            while quiet.elapsed() < Duration::from_millis(300) {
                std::thread::sleep(Duration::from_millis(5));
                let more = subs.drain().expect("receive");
                if !more.is_empty() {
                    quiet = Instant::now();
                }
                out.extend(more);
            }
            return out;
        }
        assert!(
            start.elapsed() < GUARD,
            "no status of step {last}: got {}",
            out.len()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The pressure, velocity and status samples of a stream, each kind in arrival order.
fn split(r: &[Received]) -> (Vec<Event>, Vec<Event>, Vec<Event>) {
    let mut p = Vec::new();
    let mut u = Vec::new();
    let mut s = Vec::new();
    for x in r {
        match x {
            Received::Pressure(a) => p.push(Event::Pressure(*a)),
            Received::Velocity(a) => u.push(Event::Velocity(*a)),
            Received::Status(a) => s.push(Event::Status(*a)),
            Received::Particles(..) | Received::FaceLoad(_) => {}
        }
    }
    (p, u, s)
}

fn split_recording(rec: &read::Recording) -> (Vec<Event>, Vec<Event>, Vec<Event>) {
    let of = |f: fn(&Event) -> bool| -> Vec<Event> {
        rec.messages
            .iter()
            .map(|m| m.event.clone())
            .filter(&f)
            .collect()
    };
    (
        of(|e| matches!(e, Event::Pressure(_))),
        of(|e| matches!(e, Event::Velocity(_))),
        of(|e| matches!(e, Event::Status(_))),
    )
}

fn step_of(e: &Event) -> u64 {
    match e {
        Event::Pressure(s) => s.step,
        Event::Velocity(s) => s.step,
        Event::Status(s) => s.step,
        _ => u64::MAX,
    }
}

/// `sionne run SCENE --steps STEPS --sample-every 20 --quiet`, published under `prefix` and
/// recorded to `file`, as a child process, started.
fn published_recorded_run(
    scene: &str,
    steps: u64,
    prefix: &str,
    file: &std::path::Path,
) -> std::process::Child {
    let steps = steps.to_string();
    sionne(&[
        "run",
        scene,
        "--steps",
        &steps,
        "--sample-every",
        "20",
        "--quiet",
        "--publish",
        "--service-prefix",
        prefix,
        "--record",
        arg(file),
    ])
    .spawn()
    .expect("spawn run")
}

#[test]
fn subscriber_receives_the_run_in_order() {
    let p = prefix("in-order");
    let dir = Scratch::new("in-order");
    let file = dir.path("live.mcap");
    // The subscriber first: the run must find the services (and a late publisher is fine).
    let subs = Subscribers::open(&p, false).expect("subscribe");
    let mut run = published_recorded_run("bed-small", 400, &p, &file);
    let got = collect_until(&subs, 400);
    let status = wait_guarded(&mut run, GUARD);
    assert!(status.success());

    let (pressure, velocity, statuses) = split(&got);
    let want: Vec<u64> = (0..=20).map(|k| 20 * k).collect();
    for (name, v) in [
        ("pressure", &pressure),
        ("velocity", &velocity),
        ("status", &statuses),
    ] {
        let steps: Vec<u64> = v.iter().map(step_of).collect();
        assert_eq!(steps, want, "{name} steps");
    }
    // Live samples are the recorded samples, bit for bit.
    let rec = read::read_file(&file).expect("recording");
    let (rp, rv, rs) = split_recording(&rec);
    assert_eq!(pressure, rp);
    assert_eq!(velocity, rv);
    assert_eq!(statuses, rs);
}

#[test]
fn killed_subscriber_does_not_stop_the_run() {
    let p = prefix("killed");
    let dir = Scratch::new("killed");
    let summary = dir.path("summary.json");
    let mut listener = sionne(&["listen", "--service-prefix", &p])
        .spawn()
        .expect("spawn listen");
    let out = listener.stdout.take().expect("listener stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let subs = Subscribers::open(&p, false).expect("subscribe");
    let mut run = sionne(&[
        "run",
        "bed-small",
        "--steps",
        "20000",
        "--sample-every",
        "10",
        "--quiet",
        "--publish",
        "--service-prefix",
        &p,
        "--summary",
        arg(&summary),
    ])
    .spawn()
    .expect("spawn run");
    // Kill the listener once it has shown a sample.
    let start = Instant::now();
    loop {
        let line = rx.recv_timeout(GUARD).expect("listener output");
        if line.starts_with("pressure step=") {
            break;
        }
        assert!(start.elapsed() < GUARD);
    }
    listener.kill().expect("kill listener");
    let _ = listener.wait();
    // The run goes on to the end, and keeps publishing.
    let got = collect_until(&subs, 20_000);
    let status = wait_guarded(&mut run, GUARD);
    assert!(status.success());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).expect("summary")).expect("json");
    assert_eq!(s["steps"], 20_000);
    assert_eq!(s["error"], serde_json::Value::Null);
    assert!(got
        .iter()
        .any(|r| matches!(r, Received::Status(s) if s.step == 20_000)));
}

#[test]
fn replay_gives_the_same_samples_as_the_live_run() {
    let p_live = prefix("replay-live");
    let p_replay = prefix("replay-again");
    let dir = Scratch::new("replay");
    let file = dir.path("run.mcap");
    let live = Subscribers::open(&p_live, true).expect("subscribe live");
    let mut run = sionne(&[
        "run",
        "walls-small",
        "--steps",
        "300",
        "--sample-every",
        "25",
        "--particles-every",
        "150",
        "--quiet",
        "--publish",
        "--service-prefix",
        &p_live,
        "--record",
        arg(&file),
    ])
    .spawn()
    .expect("spawn run");
    let live_got = collect_until(&live, 300);
    assert!(wait_guarded(&mut run, GUARD).success());

    let again = Subscribers::open(&p_replay, true).expect("subscribe replay");
    let opts = ReplayOptions {
        speed: 10.0,
        looped: false,
        service_prefix: p_replay.clone(),
        linger: Duration::from_millis(200),
        wait_for_subscriber: true,
    };
    // Replay in a thread while this one receives (a subscriber takes samples as it polls).
    let file_copy = file.clone();
    let player = std::thread::spawn(move || replay(&file, &opts));
    let replay_got = collect_until(&again, 300);
    let report = player.join().expect("replay thread").expect("replay");
    assert_eq!(
        report.published,
        3 * 13 + 3,
        "13 samples of 3 streams, 3 frames"
    );
    // Same samples, same order, per stream.
    assert_eq!(split(&live_got), split(&replay_got));
    // Particle frames: a subscriber's frame queue is 2 deep with safe overflow, so a slow
    // poll may lose an older frame (by design); every frame received is the recorded one,
    // in order, and the last frame always arrives.
    let rec = read::read_file(&file_copy).expect("recording");
    let recorded: Vec<(u64, Vec<sionne_kernel::ParticleRecord>)> = rec
        .messages
        .iter()
        .filter_map(|m| match &m.event {
            Event::Particles(_, step, p) => Some((*step, p.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(
        recorded.iter().map(|f| f.0).collect::<Vec<_>>(),
        vec![0, 150, 300]
    );
    assert!(recorded.iter().all(|f| f.1.len() == 441));
    for (name, got) in [("live", &live_got), ("replay", &replay_got)] {
        let frames: Vec<(u64, Vec<sionne_kernel::ParticleRecord>)> = got
            .iter()
            .filter_map(|x| match x {
                Received::Particles(_, step, p) => Some((*step, p.clone())),
                _ => None,
            })
            .collect();
        assert_eq!(frames.last().map(|f| f.0), Some(300), "{name}: last frame");
        let mut rest = recorded.iter();
        for f in &frames {
            assert!(
                rest.any(|r| r == f),
                "{name}: frame {} not as recorded or out of order",
                f.0
            );
        }
    }
}

/// The output of a `listen --once` child, once it exited successfully: it holds one line of
/// each stream (issue 21, defect 6: it used to print every queued sample).
fn once_output(once: &mut std::process::Child) -> String {
    assert!(wait_guarded(once, GUARD).success());
    let mut text = String::new();
    std::io::Read::read_to_string(once.stdout.as_mut().expect("stdout"), &mut text).expect("out");
    for stream in ["pressure", "velocity", "status"] {
        let n = text
            .lines()
            // The child harness may print its test name first, on the same line.
            .filter(|l| l.contains(&format!("{stream} step=")))
            .count();
        assert_eq!(n, 1, "{stream}: {text}");
    }
    text
}

/// Wait until a `listen` child says on stderr that it has subscribed.
fn subscribed(listener: &mut std::process::Child) {
    let err = listener.stderr.take().expect("listener stderr");
    let mut lines = BufReader::new(err).lines();
    let first = lines.next().expect("a line").expect("stderr");
    assert!(first.contains("subscribed to"), "{first}");
    // Keep draining stderr so that the child never blocks on it.
    std::thread::spawn(move || lines.for_each(drop));
}

#[test]
fn listen_shows_a_run_and_exits_on_ctrl_c() {
    let p = prefix("listen");
    let mut once = sionne(&["listen", "--service-prefix", &p, "--once"])
        .spawn()
        .expect("spawn listen --once");
    let mut forever = sionne(&["listen", "--service-prefix", &p])
        .spawn()
        .expect("spawn listen");
    // The listeners wait for a publisher that is not there yet.
    subscribed(&mut once);
    subscribed(&mut forever);
    let mut run = published_run("bed-small", 200, 50, &p);
    assert!(wait_guarded(&mut run, GUARD).success());
    let text = once_output(&mut once);
    assert!(text.contains("pressure step=0"), "{text}");
    assert!(text.contains("height m"), "the profile view: {text}");

    // A second run after the first one went away is picked up by the same listener.
    let mut run = published_run("bed-small", 100, 50, &p);
    assert!(wait_guarded(&mut run, GUARD).success());
    interrupt(&forever);
    let status = wait_guarded(&mut forever, GUARD);
    assert!(status.success(), "listen exits cleanly on Ctrl-C");
    let mut text = String::new();
    std::io::Read::read_to_string(forever.stdout.as_mut().expect("stdout"), &mut text)
        .expect("out");
    let statuses = text
        .lines()
        .filter(|l| l.starts_with("status step="))
        .count();
    assert_eq!(statuses, 5 + 3, "both runs seen: {text}");
}

/// The pylon's face load is a live stream: one sample per pressure sample (step 0
/// included), bit for bit the recorded ones, and `listen --once` prints one line of it.
#[test]
fn a_pylon_runs_face_load_is_live_as_recorded() {
    let p = prefix("face-load");
    let dir = Scratch::new("face-load");
    let file = dir.path("pylon.mcap");
    // 60 steps are 0.01 s of flow: the window opens at the flow's start so that it holds
    // samples (the preset's opens at 0.1 s, and an empty window is refused).
    let scene = dir.path("mini-plug.toml");
    std::fs::write(&scene, "base = \"mini-plug\"\n[sensors]\nstart = 0.0\n").expect("scene");
    let subs = Subscribers::open(&p, false).expect("subscribe");
    let mut once = sionne(&["listen", "--service-prefix", &p, "--once"])
        .spawn()
        .expect("spawn listen --once");
    subscribed(&mut once);
    let mut run = published_recorded_run(arg(&scene), 60, &p, &file);
    let got = collect_until(&subs, 60);
    assert!(wait_guarded(&mut run, GUARD).success());
    let live: Vec<Event> = got
        .iter()
        .filter_map(|r| match r {
            Received::FaceLoad(s) => Some(Event::FaceLoad(s.clone())),
            _ => None,
        })
        .collect();
    let (pressure, _, _) = split(&got);
    let face_steps: Vec<u64> = live
        .iter()
        .map(|e| match e {
            Event::FaceLoad(s) => s.step,
            _ => u64::MAX,
        })
        .collect();
    let pressure_steps: Vec<u64> = pressure.iter().map(step_of).collect();
    assert!(pressure_steps.len() > 2, "{pressure_steps:?}");
    assert_eq!(face_steps, pressure_steps);
    let rec = read::read_file(&file).expect("recording");
    let recorded: Vec<Event> = rec
        .messages
        .iter()
        .filter(|m| matches!(m.event, Event::FaceLoad(_)))
        .map(|m| m.event.clone())
        .collect();
    assert_eq!(live, recorded);
    let text = once_output(&mut once);
    let lines = text
        .lines()
        .filter(|l| l.contains("face_load step=0 "))
        .count();
    assert_eq!(lines, 1, "{text}");
    assert!(text.contains("upstream face:"), "the view: {text}");
}

/// Issue 21, defect 6: a replay started before its listener used to be over (0.1 s at the
/// original speed) before the listener subscribed. It now waits for a subscriber.
#[test]
fn a_replay_started_before_listen_waits_for_it() {
    let p = prefix("replay-first");
    let dir = Scratch::new("replay-first");
    let file = dir.path("rec.mcap");
    crate::telemetry_record::record_in_process("walls-small", 300, 25, 150, &file);
    let mut player = sionne(&["replay", arg(&file), "--service-prefix", &p])
        .spawn()
        .expect("spawn replay");
    let err = player.stderr.take().expect("replay stderr");
    let mut lines = BufReader::new(err).lines();
    let first = lines.next().expect("a line").expect("stderr");
    assert!(first.contains("waiting for a subscriber"), "{first}");
    std::thread::spawn(move || lines.for_each(drop));
    // Well after the replay started: at the original speed it would be over by now.
    std::thread::sleep(Duration::from_millis(500));
    let mut once = sionne(&["listen", "--service-prefix", &p, "--once"])
        .spawn()
        .expect("spawn listen --once");
    let text = once_output(&mut once);
    assert!(wait_guarded(&mut player, GUARD).success());
    assert!(text.contains("pressure step=0 "), "from the start: {text}");
}
