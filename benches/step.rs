//! Whole-step throughput and per-phase cost at three sizes, one and two threads.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sionne_benches::dense_bed;
use sionne_host::arena::Arena;
use sionne_host::threads::Threads;
use sionne_kernel::{Executor, Params, Phase, Sphere, World};

const SIZES: [usize; 3] = [4_000, 22_000, 100_000];

/// The spheres spawned into the arena's world and stepped 200 times, so that the bed is in
/// contact and the lists have settled.
fn settled<'a>(
    arena: &'a mut Arena,
    spheres: &[Sphere],
    params: &Params,
    exec: &Threads,
) -> World<'a> {
    let mut world = arena.world().unwrap();
    for s in spheres {
        world.spawn(*s).unwrap();
    }
    for _ in 0..200 {
        world.step(params, exec).unwrap();
    }
    world
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(10);
    for n in SIZES {
        let (spheres, params, cap) = dense_bed(n);
        for threads in [1usize, 2] {
            let exec = Threads::new(threads).unwrap();
            let mut arena = Arena::new(cap);
            let mut world = settled(&mut arena, &spheres, &params, &exec);
            group.throughput(Throughput::Elements(spheres.len() as u64));
            group.bench_with_input(
                BenchmarkId::new(format!("{threads}t"), spheres.len()),
                &(),
                |b, ()| {
                    b.iter(|| world.step(&params, &exec).unwrap());
                },
            );
        }
    }
    group.finish();
}

fn phases(c: &mut Criterion) {
    let mut group = c.benchmark_group("phase");
    group.sample_size(10);
    for n in SIZES {
        let (spheres, params, cap) = dense_bed(n);
        let exec = Threads::new(1).unwrap();
        let mut arena = Arena::new(cap);
        let mut world = settled(&mut arena, &spheres, &params, &exec);
        group.throughput(Throughput::Elements(spheres.len() as u64));
        group.bench_with_input(
            BenchmarkId::new("neighbour_rebuild", spheres.len()),
            &(),
            |b, ()| {
                b.iter(|| world.rebuild_neighbours(&params, &exec).unwrap());
            },
        );
        group.bench_with_input(
            BenchmarkId::new("forces_and_assembly", spheres.len()),
            &(),
            |b, ()| {
                b.iter(|| world.compute_forces(&params, &exec).unwrap());
            },
        );
        // Last: the drift alone moves the bed without forces.
        group.bench_with_input(
            BenchmarkId::new("kick_drift", spheres.len()),
            &(),
            |b, ()| {
                b.iter(|| world.kick_drift(&params, &exec));
            },
        );
    }
    group.finish();
}

/// What the executor adds to every parallel phase: a step has three (the cross pairs' drift,
/// the cross pairs, the assembly), each cut into one chunk per thread. The chunks here do
/// about a microsecond of work each, so the time is the fork and the join.
fn fork_join(c: &mut Criterion) {
    let mut group = c.benchmark_group("fork_join");
    for threads in [1, 2] {
        let exec = Threads::new(threads).unwrap();
        let mut chunks = vec![0u64; threads];
        group.bench_with_input(BenchmarkId::new("three_phases", threads), &(), |b, ()| {
            b.iter(|| {
                for phase in [Phase::PreDrift, Phase::CrossPairs, Phase::Assembly] {
                    exec.run(phase, &mut chunks, &|acc: &mut u64| {
                        for k in 0..1000u64 {
                            *acc = std::hint::black_box(acc.wrapping_add(k));
                        }
                    });
                }
            });
        });
    }
    group.finish();
}

criterion_group!(benches, step, phases, fork_join);
criterion_main!(benches);
