//! The determinism contract: same inputs, same bits — on rerun, for any thread count, and
//! against a golden hash pinned for this build's precision.

use sionne_host::run::{run, Length, RunOptions, Summary};
use sionne_host::scene;
use sionne_host::scene_file::{self, LoadedScene};

fn bed_small() -> scene::Scene {
    let LoadedScene::Plain(scene) = scene_file::load("bed-small").expect("preset") else {
        panic!("bed-small is a plain scene")
    };
    scene
}

fn run_bed(threads: usize, steps: u64) -> Summary {
    run_scene(bed_small(), threads, steps)
}

fn run_scene(scene: scene::Scene, threads: usize, steps: u64) -> Summary {
    let opts = RunOptions {
        length: Some(Length::Steps(steps)),
        threads,
        trace: None,
        trace_every: 1,
        progress: false,
        force_chains: None,
        plan_view: None,
        plan_chains: None,
    };
    let s = run(&LoadedScene::Plain(scene), &opts).expect("run");
    assert!(s.error.is_none(), "{:?}", s.error);
    s
}

#[test]
fn rerun_gives_the_same_bits() {
    assert_eq!(run_bed(1, 4000).state_hash, run_bed(1, 4000).state_hash);
}

#[test]
fn one_two_and_three_threads_give_the_same_bits() {
    let one = run_bed(1, 4000);
    assert!(
        one.contacts > 300,
        "the bed must be in contact ({})",
        one.contacts
    );
    for threads in [2, 3] {
        let many = run_bed(threads, 4000);
        assert_eq!(one.state_hash, many.state_hash, "{threads} threads");
        assert_eq!(
            one.ke_translational_j.to_bits(),
            many.ke_translational_j.to_bits()
        );
    }
}

/// The golden hash of `bed-small` after 4000 steps. It changes when the physics or the
/// iteration order changes: update it deliberately, with the reason in the commit.
#[test]
fn golden_hash() {
    let expected = if sionne_host::run::precision() == "f64" {
        "a1dfa1f4ae26f38f"
    } else {
        "ae9d7496acfc7fa6"
    };
    assert_eq!(run_bed(1, 4000).state_hash, expected);
}

#[test]
fn bonds_keep_the_same_bits_for_one_two_and_three_threads() {
    let mut scene = bed_small();
    scene.bond = Some(scene::BondSpec {
        modulus: None,
        stiffness_ratio: None,
        radius_multiplier: 1.0,
        moment_factor: 1.0,
        tensile_strength: 2e3,
        cohesion: 2e3,
        friction_angle_deg: 0.0,
        reform: scene::BondReform::AfterSeparation,
        walls: true,
    });
    let one = run_scene(scene.clone(), 1, 4000);
    assert!(one.bonds > 100, "the bed must bond ({} bonds)", one.bonds);
    assert!(one.bonds_broken > 0, "some bonds must break on impact");
    for threads in [2, 3] {
        let many = run_scene(scene.clone(), threads, 4000);
        assert_eq!(one.state_hash, many.state_hash, "{threads} threads");
        assert_eq!(
            (one.bonds, one.bonds_broken, one.bonds_formed),
            (many.bonds, many.bonds_broken, many.bonds_formed)
        );
    }
}

/// `k` chunks run on the calling thread in reverse order (any schedule must do), counting
/// the parallel phases it runs (a step on one range runs fewer: no cross pairs).
struct Reversed(usize, std::sync::atomic::AtomicU64);

impl sionne_kernel::Executor for Reversed {
    fn chunks(&self) -> usize {
        self.0
    }
    fn run<C: Send>(
        &self,
        _: sionne_kernel::Phase,
        chunks: &mut [C],
        work: &(dyn Fn(&mut C) + Sync),
    ) {
        self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        for c in chunks.iter_mut().rev() {
            work(c);
        }
    }
}

/// The storage of [`reversed_ranges_with`] besides its roomy tables.
#[derive(Clone, Copy)]
struct Room {
    /// Outputs of the pairs that cross between ranges.
    cross_pairs: usize,
    /// Whether the transpose index is held from the start.
    transpose_index: bool,
    /// The step before which the storage grows to hold the transpose index.
    index_before: Option<u32>,
}

impl Room {
    /// Room for every output and the index.
    const ALL: Room = Room {
        cross_pairs: 8 * 8 * 8 * 8,
        transpose_index: true,
        index_before: None,
    };
}

/// What [`reversed_ranges_with`] found.
struct Ranges {
    /// The bits of every position, velocity, spin and force, and the listed breakages.
    state: (Vec<u64>, Vec<sionne_kernel::BondBreak>),
    /// The outputs a cut into the executor's ranges wanted at the end.
    wanted: usize,
    /// The parallel phases run over the last 100 of the 300 steps.
    late_phases: u64,
}

/// A periodic box of jittered spheres with pseudo-random velocities (the reference Hooke
/// law, no gravity), stepped 300 times with `chunks` ranges run in reverse order: the bits
/// of every position, velocity, spin and force, and the listed bond breakages.
fn reversed_ranges(
    chunks: usize,
    bond: Option<sionne_kernel::Bond>,
) -> (Vec<u64>, Vec<sionne_kernel::BondBreak>) {
    reversed_ranges_with(chunks, bond, Room::ALL).state
}

/// [`reversed_ranges`] in the storage `room`.
fn reversed_ranges_with(chunks: usize, bond: Option<sionne_kernel::Bond>, room: Room) -> Ranges {
    use sionne_kernel::{Capacity, ContactLaw, Domain, Params, Real, Sphere, DEFAULT_DT_SAFETY};
    let n = 8 * 8 * 8;
    let mut arena = sionne_host::arena::Arena::new(Capacity {
        particles: n,
        pairs: 8 * n,
        histories: 8 * n,
        cross_pairs: room.cross_pairs,
        wall_contacts: 1,
        cells: 2 * n,
        bonds: true,
        loads: false,
        transpose_index: room.transpose_index,
    });
    let mut world = arena.world().unwrap();
    let mut seed = 12_345u32;
    let mut random = move || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as Real / (1u32 << 24) as Real - 0.5
    };
    for k in 0..n {
        let c = [k % 8, (k / 8) % 8, k / 64].map(|c| c as Real * 0.08 + 0.04);
        let mut s = Sphere::at_rest(
            [c[0] + 0.004 * random(), c[1] + 0.004 * random(), c[2]],
            0.041 + 0.004 * random(),
            500.0,
        );
        s.velocity = [random(), random(), random()];
        world.spawn(s).unwrap();
    }
    let params = Params {
        dt: 1e-4,
        gravity: [0.0; 3],
        contact: ContactLaw::Hooke {
            kn: 6283.0,
            kt: 2513.0,
            gamma_n: 20.0,
            gamma_t: 10.0,
            mu: 0.5,
        },
        domain: Domain {
            lo: [0.0; 3],
            hi: [0.64; 3],
            periodic: [true; 3],
        },
        walls: sionne_kernel::heapless::Vec::new(),
        skin: 0.004,
        dt_safety: DEFAULT_DT_SAFETY as Real,
        max_overlap_ratio: 0.5,
        overlap: sionne_kernel::OverlapPolicy::Stop,
        bond,
        forcing: None,
        ramp_time: 0.0,
    };
    let exec = Reversed(chunks, std::sync::atomic::AtomicU64::default());
    let mut breaks = Vec::new();
    let mut rebuilds = 0;
    let mut late_phases = 0;
    for step in 0..300 {
        if room.index_before == Some(step) {
            let mut parked = world.park_to_grow();
            let indexed = Capacity {
                transpose_index: true,
                ..parked.capacity()
            };
            arena.grow(&mut parked, indexed).unwrap();
            world = arena.resume(&parked).unwrap();
        }
        if step == 200 {
            late_phases = exec.1.load(std::sync::atomic::Ordering::Relaxed);
        }
        rebuilds += u32::from(world.step(&params, &exec).unwrap().rebuilt);
        breaks.extend_from_slice(world.bond_breaks());
    }
    late_phases = exec.1.load(std::sync::atomic::Ordering::Relaxed) - late_phases;
    assert!(rebuilds > 2, "the lists must be rebuilt ({rebuilds})");
    let mut bits = Vec::new();
    for id in 0..n {
        for v in [
            world.position(id),
            world.velocity(id),
            world.omega(id),
            world.force(id),
        ] {
            bits.extend(v.unwrap().map(|c| u64::from(c.to_bits())));
        }
    }
    Ranges {
        state: (bits, breaks),
        wanted: world.cross_pairs_wanted(),
        late_phases,
    }
}

/// The fused kick-drift: particles that cross-range pairs read drift in a phase of their
/// own, every other one inside the assembly; any number of ranges gives the same bits.
#[test]
fn the_fused_drift_gives_the_same_bits_for_one_to_four_ranges() {
    let one = reversed_ranges(1, None);
    for chunks in 2..=4 {
        assert!(reversed_ranges(chunks, None) == one, "{chunks} ranges");
    }
}

/// Outputs for the cross pairs of fewer than the cut needs: the world steps on fewer
/// ranges, with the same bits (and with none, on one range).
#[test]
fn too_few_cross_pair_outputs_step_on_fewer_ranges_with_the_same_bits() {
    let bond = Some(sionne_kernel::Bond::from_cohesion(20.0));
    let none = Room {
        cross_pairs: 0,
        ..Room::ALL
    };
    let one = reversed_ranges_with(1, bond, none);
    assert_eq!(one.wanted, 0, "one range has no cross pairs");
    let wanted = reversed_ranges_with(4, bond, Room::ALL).wanted;
    assert!(
        wanted > 0 && wanted < 8 * 8 * 8 * 4,
        "4 ranges of a 512-sphere box want {wanted} outputs"
    );
    for cross_pairs in [0, wanted / 3, wanted - 1, wanted] {
        let room = Room {
            cross_pairs,
            ..Room::ALL
        };
        let state = reversed_ranges_with(4, bond, room).state;
        assert!(
            state == one.state,
            "4 ranges, room for {cross_pairs} of {wanted}"
        );
    }
}

/// Without the transpose index the world steps on one range, with the bits of one range;
/// given the index mid-run, it steps on its ranges again from its next list build.
#[test]
fn without_the_transpose_index_the_world_steps_on_one_range_with_the_same_bits() {
    let bond = Some(sionne_kernel::Bond::from_cohesion(20.0));
    let one = reversed_ranges_with(1, bond, Room::ALL);
    let four = reversed_ranges_with(4, bond, Room::ALL);
    let unindexed = Room {
        transpose_index: false,
        ..Room::ALL
    };
    let without = reversed_ranges_with(4, bond, unindexed);
    let grown = Room {
        index_before: Some(100),
        ..unindexed
    };
    let given = reversed_ranges_with(4, bond, grown);
    for (run, name) in [
        (&four, "4 ranges"),
        (&without, "without"),
        (&given, "given"),
    ] {
        assert!(run.state == one.state, "{name}: the bits of one range");
    }
    assert!(
        without.late_phases < four.late_phases,
        "without the index, the single range's phases: {} against {}",
        without.late_phases,
        four.late_phases
    );
    assert_eq!(
        given.late_phases, four.late_phases,
        "given the index at step 100"
    );
    assert!(
        without.wanted > 0,
        "the outputs 4 ranges want are still found"
    );
}

/// Bond breakages are listed from per-range logs; any number of ranges lists them alike.
#[test]
fn bond_breakages_are_listed_alike_for_one_to_four_ranges() {
    let bond = Some(sionne_kernel::Bond::from_cohesion(20.0));
    let one = reversed_ranges(1, bond);
    assert!(!one.1.is_empty(), "some bonds must break");
    for chunks in 2..=4 {
        assert!(reversed_ranges(chunks, bond) == one, "{chunks} ranges");
    }
}
