//! MCAP recordings: every recorded message reads back (with the Rust `mcap` reader) as the
//! exact sample that was recorded; a run recorded by the command line and the same run
//! recorded in process give the same messages (the regeneration check of `recordings/`);
//! Ctrl-C during `--record` leaves a finished file with a summary.

use crate::telemetry_common;

use sionne_host::probe::ProbeOptions;
use sionne_host::run::{run_with, Length, RunOptions};
use sionne_host::telemetry::read::{self, Event, Recording};
use sionne_host::telemetry::schema;
use sionne_host::telemetry::{
    CellGeometry, FaceLoadSample, PylonGeometry, RunInfo, Telemetry, TelemetryOptions,
    MAX_FACE_BANDS,
};
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample, MAX_CELLS};
use std::path::Path;
use std::time::Duration;
use telemetry_common::{arg, interrupt, sionne, sionne_output, wait_guarded, Scratch};

/// Awkward values: thirds, subnormals, negative zero, huge and tiny magnitudes.
fn value(k: usize, i: usize) -> f64 {
    let v = [
        1.0 / 3.0,
        f64::MIN_POSITIVE / 8.0,
        -0.0,
        1.234_567_890_123_456_7e300,
        -7.5e-310,
        0.1 + 0.2,
        std::f64::consts::PI * 1e5,
        2.0f64.powi(60),
    ];
    v[(k * 3 + i) % v.len()] * (1.0 + k as f64)
}

fn pressure(k: usize) -> PressureSample {
    let mut s = PressureSample {
        time_s: k as f64 * 1.0e-3 + 1.0 / 7.0,
        step: 10 * k as u64,
        count: (k % MAX_CELLS) as u32 + 1,
        ..PressureSample::ZERO
    };
    for i in 0..s.count as usize {
        s.pressure_pa[i] = value(k, i);
        s.height_m[i] = 0.1 * i as f64 + 1e-9 * k as f64;
    }
    s
}

fn velocity(k: usize) -> VelocitySample {
    let mut s = VelocitySample {
        time_s: k as f64 * 1.0e-3 + 1.0 / 7.0,
        step: 10 * k as u64,
        count: MAX_CELLS as u32,
        ..VelocitySample::ZERO
    };
    for i in 0..MAX_CELLS {
        s.velocity_mps[i] = -value(k, i + 1);
        s.height_m[i] = 0.25 * i as f64;
    }
    s
}

fn face_load(k: usize) -> FaceLoadSample {
    let mut s = FaceLoadSample {
        time_s: k as f64 * 1.0e-3 + 1.0 / 7.0,
        step: 10 * k as u64,
        count: (k % (MAX_FACE_BANDS + 1)) as u32,
        pressure_pa: value(k, 5),
        ..FaceLoadSample::ZERO
    };
    for i in 0..s.count as usize {
        s.z_lo_m[i] = i as f64 + value(k, i) * 1e-310;
        s.z_hi_m[i] = (i + 1) as f64 / 3.0;
        s.band_pa[i] = -value(k, i + 3);
    }
    s
}

fn status(k: usize) -> RunStatus {
    RunStatus {
        step: 10 * k as u64,
        time_s: k as f64 * 1.0e-3 + 1.0 / 7.0,
        steps_per_s: 12_345.678_9 + k as f64,
        kinetic_energy_j: value(k, 2),
        contacts: 1000 + k as u32,
        bonds: u32::MAX - k as u32,
        bonds_broken: u64::MAX - k as u64,
        particles: 441,
        pad: 0,
    }
}

fn particles(k: usize) -> Vec<ParticleRecord> {
    (0..50)
        .map(|i| ParticleRecord {
            position_m: [i as f32 * 0.1, -(k as f32) / 3.0, f32::MIN_POSITIVE],
            radius_m: 0.04 + i as f32 * 1e-4,
            velocity_mps: [1.0 / 3.0, -0.0, f32::MAX],
            id: i,
        })
        .collect()
}

fn info() -> RunInfo {
    RunInfo {
        scene_origin: "test-scene.toml".into(),
        scene_text: "[domain]\nlo = [0.0, 0.0, 0.0]\n# é ünïcode\n".into(),
        metadata: vec![
            ("dt_s".into(), "1e-4".into()),
            ("law".into(), "hooke".into()),
        ],
        geometry: Some(PylonGeometry {
            footprint_xy: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.5]],
            z_range: [0.0, 4.0],
            cells: vec![
                CellGeometry {
                    center: [0.0, 0.25, 1.0],
                    normal: [-1.0, 0.0, 0.0],
                    radius: 0.05,
                },
                CellGeometry {
                    center: [0.0, 0.25, 2.0],
                    normal: [-1.0, 0.0, 0.0],
                    radius: 0.05,
                },
            ],
        }),
    }
}

/// What the direct test sends, in order.
fn expected_events(n: usize) -> Vec<Event> {
    let mut out = Vec::new();
    for k in 0..n {
        let s = pressure(k);
        out.push(Event::Pressure(s));
        out.push(Event::Velocity(velocity(k)));
        out.push(Event::FaceLoad(Box::new(face_load(k))));
        if k % 3 == 0 {
            out.push(Event::Particles(s.time_s, s.step, particles(k)));
        }
        if k % 4 == 1 {
            out.push(Event::BondBreaks(s.time_s, s.step, k as u64));
        }
        out.push(Event::Status(status(k)));
    }
    out
}

/// Drive the façade with the expected events.
fn record_direct(path: &Path, n: usize) {
    let opts = TelemetryOptions {
        record: Some(path.to_owned()),
        ..TelemetryOptions::default()
    };
    let mut t = Telemetry::open(&opts, &info()).expect("open telemetry");
    for e in expected_events(n) {
        match e {
            Event::Pressure(s) => t.pressure(&s),
            Event::Velocity(s) => t.velocity(&s),
            Event::FaceLoad(s) => t.face_load(&s),
            Event::Status(s) => t.status(&s),
            Event::Particles(time, step, p) => t.particles(time, step, &p),
            Event::BondBreaks(time, step, c) => t.bond_breaks(time, step, c),
            Event::Other(_) => unreachable!(),
        }
        .expect("record");
    }
    t.finish().expect("finish");
}

fn bits_equal(a: &Event, b: &Event) -> bool {
    // PartialEq on f64 says -0.0 == 0.0; compare the debug text too, which tells them apart.
    a == b && format!("{a:?}") == format!("{b:?}")
}

#[test]
fn recorded_samples_read_back_exactly() {
    let dir = Scratch::new("direct");
    let path = dir.path("direct.mcap");
    record_direct(&path, 40);
    let rec = read::read_file(&path).expect("read back");
    assert!(rec.finished, "summary present");
    assert_eq!(rec.problem, None);

    // Everything but the scene update, in order, bit for bit.
    let got: Vec<&Event> = rec
        .messages
        .iter()
        .filter(|m| m.topic != schema::GEOMETRY_TOPIC)
        .map(|m| &m.event)
        .collect();
    let want = expected_events(40);
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert!(bits_equal(g, w), "message {k}: {g:?} != {w:?}");
    }

    // Timestamps are simulated time on the fixed epoch.
    for m in &rec.messages {
        let t = match &m.event {
            Event::Pressure(s) => s.time_s,
            Event::Velocity(s) => s.time_s,
            Event::FaceLoad(s) => s.time_s,
            Event::Status(s) => s.time_s,
            Event::Particles(t, ..) | Event::BondBreaks(t, ..) => *t,
            Event::Other(_) => 0.0,
        };
        assert_eq!(m.log_time_ns, schema::stamp_ns(t), "{}", m.topic);
    }

    // Schemas and encodings a viewer recognises.
    let by_topic = |t: &str| {
        rec.channels
            .values()
            .find(|c| c.topic == t)
            .unwrap_or_else(|| panic!("channel {t}"))
            .clone()
    };
    for (topic, name) in [
        (schema::PRESSURE_TOPIC, schema::PRESSURE_SCHEMA),
        (schema::VELOCITY_TOPIC, schema::VELOCITY_SCHEMA),
        (schema::FACE_LOAD_TOPIC, schema::FACE_LOAD_SCHEMA),
        (schema::STATUS_TOPIC, schema::STATUS_SCHEMA),
        (schema::PARTICLES_TOPIC, "foxglove.PointCloud"),
        (schema::BONDS_TOPIC, schema::BONDS_SCHEMA),
        (schema::GEOMETRY_TOPIC, "foxglove.SceneUpdate"),
    ] {
        let c = by_topic(topic);
        assert_eq!(c.encoding, "json", "{topic}");
        assert_eq!(
            c.schema,
            (name.to_owned(), "jsonschema".to_owned()),
            "{topic}"
        );
    }

    // Attachment and metadata.
    let text = info().scene_text;
    assert_eq!(
        rec.attachments,
        vec![(
            "scene.toml".to_owned(),
            "application/toml".to_owned(),
            text.len()
        )]
    );
    let meta = |name: &str| {
        rec.metadata
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("metadata {name}"))
            .1
            .clone()
    };
    assert_eq!(meta("sionne")["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(meta("sionne")["scene"], "test-scene.toml");
    assert_eq!(meta("scene")["law"], "hooke");
}

#[test]
fn viewer_formats_are_complete() {
    let dir = Scratch::new("viewer");
    let path = dir.path("viewer.mcap");
    record_direct(&path, 4);
    let bytes = std::fs::read(&path).expect("read");
    // Straight through the mcap crate, as a viewer would.
    let summary = mcap::Summary::read(&bytes)
        .expect("summary readable")
        .expect("summary present");
    assert_eq!(summary.attachment_indexes.len(), 1);
    assert_eq!(summary.metadata_indexes.len(), 2);
    let attachment =
        mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).expect("attachment");
    assert_eq!(attachment.data.as_ref(), info().scene_text.as_bytes());
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, 1 + expected_events(4).len() as u64);

    let mut seen_scene = false;
    let mut seen_cloud = false;
    for m in mcap::MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("message");
        let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
        let schema = m.channel.schema.as_ref().expect("schema");
        let schema_json: serde_json::Value =
            serde_json::from_slice(&schema.data).expect("schema JSON");
        assert_eq!(schema_json["title"], schema.name.as_str());
        match m.channel.topic.as_str() {
            "/pylon/pressure" => {
                // The Foxglove plot path `.cells[0].pressure_pa` exists and is a number.
                assert!(v["cells"][0]["pressure_pa"].is_number(), "{v}");
                assert!(v["cells"][0]["height_m"].is_number());
            }
            "/particles" => {
                seen_cloud = true;
                assert_eq!(
                    schema_json["properties"]["data"]["contentEncoding"],
                    "base64"
                );
                assert_eq!(v["point_stride"], 32);
                assert_eq!(v["frame_id"], "world");
                assert_eq!(v["fields"].as_array().expect("fields").len(), 8);
                for key in ["timestamp", "pose", "data"] {
                    assert!(!v[key].is_null(), "PointCloud.{key}");
                }
            }
            "/pylon/geometry" => {
                seen_scene = true;
                assert_eq!(m.log_time, schema::EPOCH_NS);
                let entities = v["entities"].as_array().expect("entities");
                assert_eq!(entities.len(), 2);
                for e in entities {
                    for key in [
                        "timestamp",
                        "frame_id",
                        "id",
                        "lifetime",
                        "frame_locked",
                        "metadata",
                        "arrows",
                        "cubes",
                        "spheres",
                        "cylinders",
                        "lines",
                        "triangles",
                        "texts",
                        "models",
                    ] {
                        assert!(!e[key].is_null(), "SceneEntity.{key} missing");
                    }
                }
                // The prism: 4 sides × 2 triangles + 2 caps × 2 triangles, 3 points each.
                let points = entities[0]["triangles"][0]["points"]
                    .as_array()
                    .expect("points");
                assert_eq!(points.len(), (4 * 2 + 2 * 2) * 3);
                assert_eq!(entities[1]["cylinders"].as_array().expect("cells").len(), 2);
                assert!(v["deletions"].is_array());
            }
            _ => {}
        }
    }
    assert!(seen_scene && seen_cloud);
}

/// Messages of a recording with the wall-clock field masked (`steps_per_s` is the one
/// field that differs between reruns).
fn reproducible(rec: &Recording) -> Vec<(u64, String, Event)> {
    rec.messages
        .iter()
        .map(|m| {
            let mut e = m.event.clone();
            if let Event::Status(s) = &mut e {
                s.steps_per_s = 0.0;
            }
            (m.log_time_ns, m.topic.clone(), e)
        })
        .collect()
}

/// The steps of the messages on `topic`, in order (`u64::MAX` for a message without one).
fn topic_steps(rec: &Recording, topic: &str) -> Vec<u64> {
    rec.messages
        .iter()
        .filter(|m| m.topic == topic)
        .map(|m| match &m.event {
            Event::Pressure(s) => s.step,
            Event::Velocity(s) => s.step,
            Event::FaceLoad(s) => s.step,
            Event::Status(s) => s.step,
            Event::Particles(_, s, _) | Event::BondBreaks(_, s, _) => *s,
            Event::Other(_) => u64::MAX,
        })
        .collect()
}

/// Record `preset` for `steps` steps in process (the regeneration recipe of `recordings/`).
pub fn record_in_process(preset: &str, steps: u64, every: u64, frames: u64, path: &Path) {
    let scene = sionne_host::scene_file::load(preset).expect("preset");
    let opts = RunOptions {
        length: Some(Length::Steps(steps)),
        threads: 1,
        trace: None,
        trace_every: 100,
        progress: false,
        force_chains: None,
        plan_view: None,
        plan_chains: None,
    };
    let probe = ProbeOptions {
        telemetry: TelemetryOptions {
            record: Some(path.to_owned()),
            particles_every: Some(frames),
            ..TelemetryOptions::default()
        },
        sample_every: every,
    };
    let summary = run_with(&scene, &opts, Some(&probe)).expect("run");
    assert_eq!(summary.error, None);
}

#[test]
fn command_line_run_records_what_the_run_produced() {
    let dir = Scratch::new("run");
    let cli_path = dir.path("cli.mcap");
    let summary_path = dir.path("summary.json");
    let (code, _, err) = sionne_output(&[
        "run",
        "walls-small",
        "--steps",
        "300",
        "--sample-every",
        "50",
        "--particles-every",
        "100",
        "--quiet",
        "--record",
        arg(&cli_path),
        "--summary",
        arg(&summary_path),
    ]);
    assert_eq!(code, 0, "{err}");
    let rec = read::read_file(&cli_path).expect("read back");
    assert!(rec.finished && rec.problem.is_none());

    // The samples of every 50th step, in order, on each stream.
    let steps = |topic: &str| topic_steps(&rec, topic);
    let every_50: Vec<u64> = (0..=6).map(|k| 50 * k).collect();
    assert_eq!(steps(schema::PRESSURE_TOPIC), every_50);
    assert_eq!(steps(schema::VELOCITY_TOPIC), every_50);
    assert_eq!(steps(schema::STATUS_TOPIC), every_50);
    assert_eq!(steps(schema::PARTICLES_TOPIC), vec![0, 100, 200, 300]);

    // The last status is the run's final state, as the summary reports it.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary_path).expect("summary"))
            .expect("summary JSON");
    let last = rec
        .messages
        .iter()
        .rev()
        .find_map(|m| match m.event {
            Event::Status(s) => Some(s),
            _ => None,
        })
        .expect("a status");
    assert_eq!(last.step, 300);
    assert_eq!(
        u64::from(last.particles),
        summary["particles"].as_u64().expect("particles")
    );
    assert_eq!(
        u64::from(last.contacts),
        summary["contacts"].as_u64().expect("contacts")
    );
    let ke = summary["ke_translational_j"].as_f64().expect("ke")
        + summary["ke_rotational_j"].as_f64().expect("ke");
    assert_eq!(last.kinetic_energy_j, ke);
    // A frame holds every particle once, in id order.
    let frame = rec
        .messages
        .iter()
        .find_map(|m| match &m.event {
            Event::Particles(_, 300, p) => Some(p.clone()),
            _ => None,
        })
        .expect("frame at step 300");
    assert_eq!(
        frame.len() as u64,
        summary["particles"].as_u64().expect("n")
    );
    assert!(frame.iter().enumerate().all(|(i, p)| p.id == i as u32));
    // The stand-in pressure is an energy density: positive once the bed moves.
    assert!(rec.messages.iter().any(|m| matches!(&m.event,
        Event::Pressure(s) if s.step == 300 && s.pressure_pa[..s.count as usize].iter().any(|&p| p > 0.0))));

    // The same run in process gives the same messages (reruns are reproducible).
    let again = dir.path("again.mcap");
    record_in_process("walls-small", 300, 50, 100, &again);
    let rec2 = read::read_file(&again).expect("read back");
    assert_eq!(reproducible(&rec), reproducible(&rec2));
}

/// Start a long `--record` run and wait until `n` statuses are on disk.
// The child is handed to the caller, which waits for it (or it is killed here on timeout).
#[allow(clippy::zombie_processes)]
fn recording_child(path: &Path, n: usize) -> std::process::Child {
    let mut child = sionne(&[
        "run",
        "bed-small",
        "--steps",
        "100000000",
        "--sample-every",
        "20",
        "--quiet",
        "--record",
        arg(path),
    ])
    .spawn()
    .expect("spawn");
    let guard = std::time::Instant::now();
    loop {
        let statuses = std::fs::read(path)
            .ok()
            .and_then(|b| read::read_bytes(&b).ok())
            .map_or(0, |r| {
                r.messages
                    .iter()
                    .filter(|m| matches!(m.event, Event::Status(_)))
                    .count()
            });
        if statuses >= n {
            return child;
        }
        if guard.elapsed() > Duration::from_secs(100) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("no statuses recorded");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_hard_kill_leaves_readable_chunks() {
    let dir = Scratch::new("kill");
    let path = dir.path("killed.mcap");
    let mut child = recording_child(&path, 5);
    child.kill().expect("SIGKILL");
    let _ = child.wait();
    let rec = read::read_file(&path).expect("still MCAP");
    assert!(!rec.finished);
    assert!(rec.problem.is_some());
    let statuses: Vec<u64> = rec
        .messages
        .iter()
        .filter_map(|m| match m.event {
            Event::Status(s) => Some(s.step),
            _ => None,
        })
        .collect();
    // Every status up to the kill, in order, at least the five seen before it.
    assert!(statuses.len() >= 5, "{statuses:?}");
    assert!(
        statuses
            .iter()
            .enumerate()
            .all(|(k, &s)| s == 20 * k as u64),
        "{statuses:?}"
    );
    let (code, out, err) = sionne_output(&["inspect", arg(&path)]);
    assert_eq!(code, 1, "{err}");
    assert!(out.contains("NOT finished"), "{out}");
    assert_eq!(
        err.lines().filter(|l| l.starts_with("sionne: ")).count(),
        1,
        "{err}"
    );
}

#[test]
fn ctrl_c_finishes_the_recording() {
    let dir = Scratch::new("ctrl-c");
    let path = dir.path("interrupted.mcap");
    let mut child = recording_child(&path, 3);
    interrupt(&child);
    let status = wait_guarded(&mut child, Duration::from_secs(100));
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().expect("stderr"), &mut err)
        .expect("stderr");
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted (Ctrl-C)"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");

    let rec = read::read_file(&path).expect("read back");
    assert!(rec.finished, "the summary was written");
    assert_eq!(rec.problem, None);
    let (code, out, err) = sionne_output(&["inspect", arg(&path)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("finished (summary present)"), "{out}");
}

/// `inspect --window`: the windows of the shipped recording hold every pressure sample
/// once, so their sample-weighted means give back each cell's mean over the whole run;
/// a window that is not a positive number of seconds is one line and exit code 1.
#[test]
fn inspect_by_window_adds_up_to_the_whole_recording() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/mini-plug.mcap");
    let rec = read::read_file(&shipped).expect("the shipped recording reads");
    let whole = sionne_host::inspect::cell_stats(&rec, true);
    let windows = sionne_host::inspect::pressure_windows(&rec, 0.02);
    assert!(windows.len() >= 5, "{} windows", windows.len());
    for (i, (_, all)) in whole.iter().enumerate() {
        let n: u64 = windows.iter().map(|(_, c)| c[i].1.n).sum();
        let sum: f64 = windows
            .iter()
            .map(|(_, c)| c[i].1.mean * c[i].1.n as f64)
            .sum();
        assert_eq!(n, all.n, "cell {i}: every sample in one window");
        assert!(
            (sum / n as f64 - all.mean).abs() <= 1e-9 * all.mean.abs().max(1.0),
            "cell {i}: {} against {}",
            sum / n as f64,
            all.mean
        );
    }
    let (code, out, err) = sionne_output(&["inspect", arg(&shipped), "--window", "0.02"]);
    assert_eq!(code, 0, "{err}");
    let table: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("pressure by window"))
        .collect();
    assert_eq!(table.len(), windows.len() + 2, "{out}");
    for bad in ["0", "-0.1", "nan"] {
        let flag = format!("--window={bad}");
        let (code, out, err) = sionne_output(&["inspect", arg(&shipped), &flag]);
        assert_eq!(code, 1, "{bad}: {out}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("must be a positive number of seconds"),
            "{err}"
        );
    }
}

/// The shipped sample recording (`recordings/mini-plug.mcap`) is what its documented
/// command produces: the same messages, in order, with the same timestamps (the
/// wall-clock `steps_per_s` masked; NaN readings of an empty probe compare as NaN).
/// The recording was made by the default (f32) build; an f64 build computes other bits
/// (it checks the new recording's face load against its summary only).
#[test]
fn the_shipped_recording_regenerates() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/mini-plug.mcap");
    let dir = Scratch::new("regenerate");
    let path = dir.path("mini-plug.mcap");
    let scene = sionne_host::scene_file::load("mini-plug").expect("preset");
    let opts = RunOptions {
        length: Some(Length::Duration(0.2)),
        threads: 2,
        trace: None,
        trace_every: 100,
        progress: false,
        force_chains: None,
        plan_view: None,
        plan_chains: None,
    };
    let probe = ProbeOptions {
        telemetry: TelemetryOptions {
            record: Some(path.clone()),
            particles_every: Some(1138),
            ..TelemetryOptions::default()
        },
        sample_every: 100,
    };
    let summary = run_with(&scene, &opts, Some(&probe)).expect("run");
    assert_eq!(summary.error, None);
    let new = read::read_file(&path).expect("the new recording reads");
    assert_face_load_is_the_summarys(&new, &summary);
    if sionne_host::run::precision() != "f32" {
        eprintln!("skipped: the shipped recording is of the f32 build");
        return;
    }
    let old = read::read_file(&shipped).expect("the shipped recording reads");
    assert!(old.finished && new.finished);
    let (a, b) = (reproducible(&old), reproducible(&new));
    assert_eq!(a.len(), b.len(), "message counts differ");
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(format!("{x:?}"), format!("{y:?}"), "message {k} differs");
    }
    assert!(a.iter().any(|m| m.1 == schema::PRESSURE_TOPIC));
}

/// The recording's face-load channel: one sample per pressure sample, at the same steps,
/// and the samples in the summary's window (its last `samples` ones) average to the
/// summary's face load, whole and per band, within float rounding.
fn assert_face_load_is_the_summarys(
    rec: &Recording,
    summary: &sionne_host::output::summary::Summary,
) {
    let steps = |topic: &str| topic_steps(rec, topic);
    let pressure_steps = steps(schema::PRESSURE_TOPIC);
    assert!(pressure_steps.len() > 2, "{pressure_steps:?}");
    assert_eq!(steps(schema::FACE_LOAD_TOPIC), pressure_steps);
    let face: Vec<FaceLoadSample> = rec
        .messages
        .iter()
        .filter_map(|m| match &m.event {
            Event::FaceLoad(s) => Some(**s),
            _ => None,
        })
        .collect();
    let want = summary
        .pylon
        .as_ref()
        .and_then(|p| p.face_load.as_ref())
        .expect("a face load in the summary");
    let n = usize::try_from(want.samples).expect("samples");
    assert!(
        n >= 2 && n < face.len(),
        "{n} window samples of {}",
        face.len()
    );
    let window = &face[face.len() - n..];
    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{what}: recorded mean {got} against the summary's {want}"
        );
    };
    let mean = window.iter().map(|s| s.pressure_pa).sum::<f64>() / n as f64;
    let whole = want.pressure_mean_pa.expect("a measured mean");
    assert!(whole > 0.0, "the flow loads the face: {whole}");
    close(mean, whole, "whole face");
    assert_eq!(want.bands.len(), window[0].count as usize);
    for (k, band) in want.bands.iter().enumerate() {
        let mean = window.iter().map(|s| s.band_pa[k]).sum::<f64>() / n as f64;
        close(
            mean,
            band.pressure_mean_pa.expect("band mean"),
            &format!("band {k}"),
        );
        assert_eq!(
            [window[0].z_lo_m[k], window[0].z_hi_m[k]],
            [band.z_lo_m, band.z_hi_m]
        );
    }
}
