//! Telemetry cost (issue 21, defect 8).
//!
//! 1. **Overhead ratios**, printed first: whole runs of a preset (default `bed`, 1 000 steps,
//!    2 threads) without telemetry, with `--publish --record` at the default rates
//!    (`--sample-every 100`, no particle frames) and with the heavy settings (`--publish
//!    --record --sample-every 10 --particles-every 100`), alternating in rounds in one
//!    process; the medians of each variant's stepping-loop time (`wall_s`) and of its whole
//!    `run_with` call (set-up, the recorder's last writes and the summary included) give
//!    the ratios against the plain run. Settings: `SIONNE_BENCH_SCENE`, `SIONNE_BENCH_STEPS`,
//!    `SIONNE_BENCH_THREADS`, `SIONNE_BENCH_ROUNDS` (default 5; 0 skips this part).
//! 2. **Where it goes** (criterion): the JSON of one pressure sample and of one particle
//!    frame of 45 000 particles (the writer thread's work), the stepping side's hand-off of
//!    each to the recorder's queue, and the publish-to-receive latency of one pressure sample
//!    through iceoryx2 shared memory.
//!
//! `cargo bench -p sionne-benches --bench telemetry`

use criterion::{BatchSize, Criterion};
use sionne_host::probe::{ProbeOptions, DEFAULT_SAMPLE_EVERY};
use sionne_host::run::{run_with, Length, RunOptions};
use sionne_host::telemetry::publish::{Publishers, Subscribers};
use sionne_host::telemetry::{schema, RunInfo, Telemetry, TelemetryOptions};
use sionne_kernel::{ParticleRecord, PressureSample};
use std::time::Instant;

fn env<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The alternating runs and their ratios.
fn overhead_ratios() {
    let rounds: usize = env("SIONNE_BENCH_ROUNDS", 5);
    if rounds == 0 {
        return;
    }
    let preset: String = env("SIONNE_BENCH_SCENE", "bed".to_owned());
    let steps: u64 = env("SIONNE_BENCH_STEPS", 1000);
    let threads: usize = env("SIONNE_BENCH_THREADS", 2);
    let scene = sionne_host::scene::load(&preset).expect("the bench scene");
    let opts = RunOptions {
        length: Some(Length::Steps(steps)),
        threads,
        trace: None,
        trace_every: 100,
        progress: false,
        force_chains: None,
    };
    let file = std::env::temp_dir().join(format!("sionne-bench-{}.mcap", std::process::id()));
    let telemetry = |particles_every| TelemetryOptions {
        publish: true,
        service_prefix: format!("sionne-bench-{}", std::process::id()),
        record: Some(file.clone()),
        particles_every,
    };
    let variants: [(&str, Option<ProbeOptions>); 3] = [
        ("plain", None),
        (
            "default (--publish --record, --sample-every 100)",
            Some(ProbeOptions {
                telemetry: telemetry(None),
                sample_every: DEFAULT_SAMPLE_EVERY,
            }),
        ),
        (
            "heavy (--publish --record --sample-every 10 --particles-every 100)",
            Some(ProbeOptions {
                telemetry: telemetry(Some(100)),
                sample_every: 10,
            }),
        ),
    ];
    let mut stepping = vec![Vec::new(); variants.len()];
    let mut whole = vec![Vec::new(); variants.len()];
    for round in 0..rounds {
        for (k, (_, probe)) in variants.iter().enumerate() {
            let start = Instant::now();
            let summary = run_with(&scene, &opts, probe.as_ref()).expect("run");
            whole[k].push(start.elapsed().as_secs_f64());
            assert_eq!(summary.error, None);
            stepping[k].push(summary.wall_s);
        }
        eprintln!("telemetry overhead: round {} of {rounds} done", round + 1);
    }
    let _ = std::fs::remove_file(&file);
    let base = (median(&mut stepping[0]), median(&mut whole[0]));
    println!(
        "telemetry overhead on {preset}, {steps} steps, {threads} thread(s), medians of {rounds} alternating rounds:"
    );
    for (k, (name, _)) in variants.iter().enumerate() {
        let (s, w) = (median(&mut stepping[k]), median(&mut whole[k]));
        println!(
            "  {name:<68} stepping {s:>8.3} s ({:.3}x)   whole run {w:>8.3} s ({:.3}x)",
            s / base.0,
            w / base.1
        );
    }
}

fn frame(n: u32) -> Vec<ParticleRecord> {
    (0..n)
        .map(|i| ParticleRecord {
            position_m: [i as f32 * 1e-3, 0.5, 1.0 / 3.0],
            radius_m: 0.04,
            velocity_mps: [4.0, -0.1, 0.25],
            id: i,
        })
        .collect()
}

fn pressure_sample() -> PressureSample {
    let mut s = PressureSample {
        time_s: 0.123_456_789,
        step: 12_345,
        count: 8,
        ..PressureSample::ZERO
    };
    for i in 0..8 {
        s.pressure_pa[i] = 1.0e4 / (i as f64 + 3.0);
        s.height_m[i] = 0.5 + i as f64;
    }
    s
}

/// The writer thread's work per message, and the stepping side's hand-off.
fn serialise(c: &mut Criterion) {
    let s = pressure_sample();
    let p = frame(45_000);
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    c.bench_function("json_of_a_pressure_sample", |b| {
        b.iter(|| {
            out.clear();
            schema::write_pressure(&mut out, &s);
            out.len()
        });
    });
    c.bench_function("json_of_a_45000_particle_frame", |b| {
        b.iter(|| {
            out.clear();
            schema::write_point_cloud(&mut out, &mut scratch, 0.5, 100, &p);
            out.len()
        });
    });
    let dir = std::env::temp_dir();
    let file = dir.join(format!("sionne-bench-handoff-{}.mcap", std::process::id()));
    let opts = TelemetryOptions {
        record: Some(file.clone()),
        ..TelemetryOptions::default()
    };
    // A fresh recorder per batch, so that the queue never fills (a full queue drops, which
    // costs less than a hand-off and would flatter the figure).
    c.bench_function("record_hand_off_100_pressure_samples", |b| {
        b.iter_batched(
            || Telemetry::open(&opts, &RunInfo::default()).expect("open"),
            |mut t| {
                for _ in 0..100 {
                    t.pressure(&s).expect("pressure");
                }
                t
            },
            BatchSize::PerIteration,
        );
    });
    c.bench_function("record_hand_off_a_45000_particle_frame", |b| {
        b.iter_batched(
            || Telemetry::open(&opts, &RunInfo::default()).expect("open"),
            |mut t| {
                t.particles(0.5, 100, &p).expect("frame");
                t
            },
            BatchSize::PerIteration,
        );
    });
    let _ = std::fs::remove_file(file);
}

fn latency(c: &mut Criterion) {
    let prefix = format!("sionne-bench-latency-{}", std::process::id());
    let subs = Subscribers::open(&prefix, false).expect("subscribe");
    let mut live = Publishers::open(&prefix).expect("publish");
    let mut s = PressureSample {
        count: 8,
        ..PressureSample::ZERO
    };
    c.bench_function("publish_to_receive_pressure", |b| {
        b.iter(|| {
            s.step += 1;
            live.pressure(&s).expect("send");
            loop {
                if let Some(got) = subs.try_pressure().expect("receive") {
                    assert_eq!(got.step, s.step);
                    break;
                }
            }
        });
    });
}

fn main() {
    overhead_ratios();
    let mut c = Criterion::default().configure_from_args();
    serialise(&mut c);
    latency(&mut c);
    c.final_summary();
}
