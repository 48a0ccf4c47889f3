//! Telemetry cost (issue 21, defect 8).
//!
//! 1. **Overhead ratios**, printed first: whole runs of a preset (default `bed`, 1 000 steps,
//!    2 threads) without telemetry, with `--publish --record` at the default rates
//!    (`--sample-every 100`, no particle frames) and with the heavy settings (`--publish
//!    --record --sample-every 10 --particles-every 100`), in rounds in one process, the
//!    order rotating from round to round; the medians (and the fastest) of each variant's
//!    stepping-loop time (`wall_s`) and of its whole `run_with` call (set-up, the
//!    recorder's last writes and the summary included) give the ratios against the plain
//!    run; so does the median CPU time each run consumed (every thread, the writer's
//!    included), which a shared machine disturbs far less than wall time. Settings: `SIONNE_BENCH_SCENE`, `SIONNE_BENCH_STEPS`,
//!    `SIONNE_BENCH_THREADS`, `SIONNE_BENCH_ROUNDS` (default 5; 0 skips this part).
//! 2. **Where it goes** (criterion): the JSON of one pressure sample and of one particle
//!    frame of 45 000 particles (the writer thread's work), the stepping side's hand-off of
//!    each to the recorder's queue, the fixed cost of opening and closing a run's telemetry,
//!    and the publish-to-receive latency of one pressure sample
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

/// CPU time of this process so far (every thread, user and system), s, from
/// `/proc/self/stat` (clock ticks of 10 ms); NaN where there is no such file. On a shared
/// machine the CPU a run consumes varies far less than its wall time.
fn cpu_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|x| x.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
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
    let scene = sionne_host::scene_file::load(&preset).expect("the bench scene");
    let opts = RunOptions {
        length: Some(Length::Steps(steps)),
        threads,
        trace: None,
        trace_every: 100,
        progress: false,
        force_chains: None,
        plan_view: None,
        plan_chains: None,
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
    let mut cpu = vec![Vec::new(); variants.len()];
    for round in 0..rounds {
        // The order rotates from round to round, so that no variant always runs first.
        for j in 0..variants.len() {
            let k = (j + round) % variants.len();
            let probe = &variants[k].1;
            let (start, cpu0) = (Instant::now(), cpu_s());
            let summary = run_with(&scene, &opts, probe.as_ref()).expect("run");
            whole[k].push(start.elapsed().as_secs_f64());
            cpu[k].push(cpu_s() - cpu0);
            assert_eq!(summary.error, None);
            stepping[k].push(summary.wall_s);
        }
        eprintln!("telemetry overhead: round {} of {rounds} done", round + 1);
    }
    let _ = std::fs::remove_file(&file);
    let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let base = (median(&mut stepping[0]), median(&mut whole[0]));
    let base_min = (fastest(&stepping[0]), fastest(&whole[0]));
    let base_cpu = median(&mut cpu[0]);
    println!(
        "telemetry overhead on {preset}, {steps} steps, {threads} thread(s), {rounds} rounds in rotating order; median (and fastest) against plain:"
    );
    for (k, (name, _)) in variants.iter().enumerate() {
        let (s, w) = (median(&mut stepping[k]), median(&mut whole[k]));
        let (s_min, w_min) = (fastest(&stepping[k]), fastest(&whole[k]));
        let c = median(&mut cpu[k]);
        println!(
            "  {name:<68} stepping {s:>7.3} s {:.3}x ({:.3}x)   whole run {w:>7.3} s {:.3}x ({:.3}x)   CPU {c:>7.2} s {:.3}x",
            s / base.0,
            s_min / base_min.0,
            w / base.1,
            w_min / base_min.1,
            c / base_cpu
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
    // The fixed cost of a run's telemetry: the iceoryx2 node and services (their shared
    // memory), the file and the writer thread, and closing them (no subscriber: no linger).
    let both = TelemetryOptions {
        publish: true,
        service_prefix: format!("sionne-bench-open-{}", std::process::id()),
        ..opts.clone()
    };
    let publish_only = TelemetryOptions {
        record: None,
        ..both.clone()
    };
    for (name, o) in [
        ("telemetry_open_and_finish_publish_record", &both),
        ("telemetry_open_and_finish_publish", &publish_only),
        ("telemetry_open_and_finish_record", &opts),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let t = Telemetry::open(o, &RunInfo::default()).expect("open");
                t.finish().expect("finish");
            });
        });
    }
    // Publishing's fixed cost, open and close apart.
    let prefix = format!("sionne-bench-services-{}", std::process::id());
    c.bench_function("iceoryx2_open_the_four_services", |b| {
        b.iter_batched(
            || (),
            |()| Publishers::open(&prefix).expect("open"),
            BatchSize::PerIteration,
        );
    });
    c.bench_function("iceoryx2_close_the_four_services", |b| {
        b.iter_batched(
            || Publishers::open(&prefix).expect("open"),
            drop,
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
