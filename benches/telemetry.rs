//! Telemetry cost: a whole run of the `bed-small` preset without telemetry and with
//! `--publish --record` at the default sampling rate (the ratio of the two is the
//! overhead; each run is timed by its stepping-loop clock), and the publish-to-receive latency of one pressure sample through iceoryx2
//! shared memory (publisher and subscriber in this process, the subscriber polling).

use criterion::{criterion_group, criterion_main, Criterion};
use sionne_host::probe::{ProbeOptions, DEFAULT_SAMPLE_EVERY};
use sionne_host::run::{run_with, Length, RunOptions};
use sionne_host::telemetry::publish::{Publishers, Subscribers};
use sionne_host::telemetry::TelemetryOptions;
use sionne_kernel::PressureSample;
use std::time::Duration;

const STEPS: u64 = 5000;

fn overhead(c: &mut Criterion) {
    let scene = sionne_host::scene::load("bed-small").unwrap();
    let opts = RunOptions {
        length: Some(Length::Steps(STEPS)),
        threads: 1,
        trace: None,
        trace_every: 100,
        progress: false,
        force_chains: None,
    };
    let file = std::env::temp_dir().join(format!("sionne-bench-{}.mcap", std::process::id()));
    let probe = ProbeOptions {
        telemetry: TelemetryOptions {
            publish: true,
            service_prefix: format!("sionne-bench-{}", std::process::id()),
            record: Some(file.clone()),
            particles_every: None,
        },
        sample_every: DEFAULT_SAMPLE_EVERY,
    };
    let mut group = c.benchmark_group("telemetry_overhead_bed_small_5000_steps");
    group.sample_size(10);
    // Timed by the run's own stepping-loop clock (`wall_s`): set-up and the services'
    // linger after the last sample are not stepping.
    let stepping = |probe: Option<&ProbeOptions>, iters: u64| {
        let mut total = Duration::ZERO;
        for _ in 0..iters {
            total += Duration::from_secs_f64(run_with(&scene, &opts, probe).unwrap().wall_s);
        }
        total
    };
    group.bench_function("plain", |b| b.iter_custom(|n| stepping(None, n)));
    group.bench_function("publish_record", |b| {
        b.iter_custom(|n| stepping(Some(&probe), n));
    });
    group.finish();
    let _ = std::fs::remove_file(file);
}

fn latency(c: &mut Criterion) {
    let prefix = format!("sionne-bench-latency-{}", std::process::id());
    let subs = Subscribers::open(&prefix, false).unwrap();
    let mut live = Publishers::open(&prefix).unwrap();
    let mut s = PressureSample {
        count: 8,
        ..PressureSample::ZERO
    };
    c.bench_function("publish_to_receive_pressure", |b| {
        b.iter(|| {
            s.step += 1;
            live.pressure(&s).unwrap();
            loop {
                if let Some(got) = subs.try_pressure().unwrap() {
                    assert_eq!(got.step, s.step);
                    break;
                }
            }
        });
    });
}

criterion_group!(benches, overhead, latency);
criterion_main!(benches);
