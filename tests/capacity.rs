//! Capacities: a million particles in heap storage (no stack copy anywhere, debug or
//! release), and full tables reported as errors with the state left usable.

use sionne_host::arena::Arena;
use sionne_kernel::{Capacity, Error, Real, Serial, Sphere};
use sionne_tests::{hooke, params};

#[test]
fn a_million_particles_fit_in_heap_storage() {
    let side = 100usize;
    let spacing: Real = 0.0079;
    let mut arena = Arena::new(Capacity::for_particles(side * side * side, 0));
    let mut world = arena.world().unwrap();
    for k in 0..side {
        for j in 0..side {
            for i in 0..side {
                let x = [i, j, k].map(|c| (c as Real + 0.5) * spacing);
                world.spawn(Sphere::at_rest(x, 0.004, 500.0)).unwrap();
            }
        }
    }
    assert_eq!(world.len(), 1_000_000);
    let mut p = params(
        hooke(100.0, 40.0, 0.0, 0.0, 0.5),
        1e-5,
        side as Real * spacing,
    );
    p.skin = 0.0005;
    // Spacing 7.9 mm, diameter 8 mm: every lattice neighbour touches.
    let stats = world.prime(&p, &Serial).unwrap();
    assert_eq!(stats.contacts as usize, 3 * side * side * (side - 1));
}

/// A 3 × 3 × 3 lattice of spheres of radius 40 mm, 79 mm apart: every lattice neighbour
/// touches (54 pairs).
fn lattice(world: &mut sionne_kernel::World<'_>) {
    for k in 0..27usize {
        let x = [k % 3, (k / 3) % 3, k / 9].map(|c| 0.3 + c as Real * 0.079);
        world.spawn(Sphere::at_rest(x, 0.04, 500.0)).unwrap();
    }
}

#[test]
fn a_full_pair_table_is_an_error_and_changes_no_particle() {
    let mut arena = Arena::new(Capacity {
        pairs: 4,
        ..Capacity::for_particles(27, 0)
    });
    let mut world = arena.world().unwrap();
    lattice(&mut world);
    let before: Vec<_> = (0..27).map(|i| world.position(i).unwrap()).collect();
    let p = params(hooke(6283.0, 2513.0, 0.0, 0.0, 0.5), 1e-4, 1.0);
    match world.step(&p, &Serial) {
        Err(
            e @ Error::PairTableFull {
                needed,
                capacity: 4,
            },
        ) => {
            assert_eq!(needed, 54, "3·3·2·3 lattice neighbours");
            assert!(e.to_string().contains("raise the pair capacity"), "{e}");
        }
        other => panic!("expected PairTableFull, got {other:?}"),
    }
    assert_eq!(world.step_count(), 0);
    let after: Vec<_> = (0..27).map(|i| world.position(i).unwrap()).collect();
    assert_eq!(before, after, "a refused step moves nothing");
}

/// A bonded bed of 400 spheres falling onto a floor, periodic across 0.6 m × 0.6 m, bonds
/// to the floor too: every table of the storage is in use.
fn falling_bed(world: &mut sionne_kernel::World<'_>) -> sionne_kernel::Params {
    let mut rng = sionne_tests::Rng(7);
    for k in 0..400usize {
        let x = [k % 8, (k / 8) % 8, k / 64].map(|c| 0.04 + c as Real * 0.075);
        let jitter = [0, 1, 2].map(|_| (rng.next_u64() % 1000) as Real * 1e-5);
        let r = 0.03 + (rng.next_u64() % 1000) as Real * 5e-6;
        let at = [x[0] + jitter[0], x[1] + jitter[1], x[2] + jitter[2]];
        world.spawn(Sphere::at_rest(at, r, 500.0)).unwrap();
    }
    let mut p = sionne_tests::with_wall(
        params(hooke(6283.0, 2513.0, 0.02, 0.02, 0.5), 2e-4, 0.6),
        sionne_kernel::Wall::plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
    );
    p.domain.hi[2] = 1.0;
    p.domain.periodic = [true, true, false];
    p.gravity = [0.0, 0.0, -9.81];
    p.overlap = sionne_kernel::OverlapPolicy::Measure;
    p.bond = Some(sionne_kernel::Bond {
        walls: true,
        ..sionne_kernel::Bond::from_cohesion(2e3)
    });
    p
}

fn bonded(capacity: Capacity) -> Capacity {
    Capacity {
        bonds: true,
        ..capacity
    }
}

/// Step `steps` steps; a full table grows the storage to the needed count plus 10 and
/// the step is taken again; with `regrow_every`, also park to grow and resume at the same
/// capacities every so many steps (the rebuild's target halves and the scratch are then
/// left behind). The state hash, and how many times it grew.
fn run_growing(start: Capacity, steps: u64, regrow_every: Option<u64>) -> (u64, u32) {
    let mut arena = Arena::new(start);
    let mut world = arena.world().unwrap();
    let p = falling_bed(&mut world);
    let mut parked = world.park();
    let mut growths = 0;
    let mut done = 0;
    while done < steps {
        let mut world = arena.resume(&parked).unwrap();
        let result = world.step(&p, &Serial);
        let mut capacity = world.capacity();
        match result {
            Ok(_) => {
                done += 1;
                parked = if regrow_every.is_some_and(|k| done % k == 0) {
                    let mut grown = world.park_to_grow();
                    arena.grow(&mut grown, capacity).unwrap();
                    grown
                } else {
                    world.park()
                };
                continue;
            }
            Err(Error::PairTableFull { needed, .. }) => capacity.pairs = needed + 10,
            Err(Error::HistoryFull { needed, .. }) => capacity.histories = needed + 10,
            Err(Error::WallTableFull { needed, .. }) => capacity.wall_contacts = needed + 10,
            Err(Error::GridFull { needed, .. }) => capacity.cells = needed + 10,
            Err(e) => panic!("step {done}: {e}"),
        }
        assert_eq!(world.step_count(), done, "a refused step is not taken");
        parked = world.park_to_grow();
        arena.grow(&mut parked, capacity).unwrap();
        growths += 1;
    }
    let world = arena.resume(&parked).unwrap();
    assert_eq!(world.step_count(), steps);
    let last = world.last_stats();
    assert!(
        last.bonds > 200 && last.wall_contacts > 20,
        "a bonded bed on the floor: {last:?}"
    );
    (world.state_hash(), growths)
}

#[test]
fn a_world_grown_on_full_tables_steps_on_with_the_same_bits() {
    let roomy = bonded(Capacity::for_particles(400, 1));
    let tight = bonded(Capacity {
        pairs: 16,
        histories: 8,
        wall_contacts: 4,
        cells: 8,
        ..Capacity::for_particles(400, 1)
    });
    let (reference, none) = run_growing(roomy, 1500, None);
    assert_eq!(none, 0, "the roomy storage never fills");
    let (grown, growths) = run_growing(tight, 1500, None);
    assert!(
        growths >= 4,
        "pairs, histories, walls and cells grew: {growths}"
    );
    assert_eq!(grown, reference, "grown {growths} times");
    let (regrown, _) = run_growing(roomy, 1500, Some(97));
    assert_eq!(
        regrown, reference,
        "parked to grow and resumed every 97 steps"
    );
}

#[test]
fn a_world_resumes_only_in_storage_of_its_capacities() {
    let mut arena = Arena::new(Capacity::for_particles(8, 1));
    let parked = arena.world().unwrap().park();
    let mut other = Arena::new(Capacity::for_particles(9, 1));
    match other.resume(&parked) {
        Err(e @ Error::StorageMismatch { what: "bodies", .. }) => {
            assert!(e.to_string().contains("bodies"), "{e}");
        }
        Err(e) => panic!("expected a storage mismatch on `bodies`, got {e}"),
        Ok(_) => panic!("resumed in storage of another capacity"),
    }
    // A lattice whose pair table is too small: the refused list build leaves the sorted
    // old wall table in its second half, which only parking to grow moves to the front.
    let mut arena = Arena::new(Capacity {
        pairs: 4,
        ..Capacity::for_particles(27, 0)
    });
    let mut world = arena.world().unwrap();
    lattice(&mut world);
    let p = params(hooke(6283.0, 2513.0, 0.0, 0.0, 0.5), 1e-4, 1.0);
    let Err(Error::PairTableFull { needed, .. }) = world.step(&p, &Serial) else {
        panic!("expected a full pair table")
    };
    let capacity = world.capacity();
    let grown = Capacity {
        pairs: needed,
        ..capacity
    };
    let mut parked = world.park();
    match arena.grow(&mut parked, grown) {
        Err(Error::StorageMismatch {
            what: "walls (parked to grow)",
            ..
        }) => {}
        other => panic!("grew a world not parked to grow: {other:?}"),
    }
    let world = arena.resume(&parked).unwrap();
    let mut parked = world.park_to_grow();
    let fewer = Capacity {
        particles: 26,
        ..grown
    };
    match arena.grow(&mut parked, fewer) {
        Err(Error::StorageMismatch {
            what: "bodies",
            len: 26,
            required: 27,
        }) => {}
        other => panic!("expected a storage mismatch on `bodies`, got {other:?}"),
    }
    let world = arena.resume(&parked).unwrap();
    assert_eq!(
        world.capacity(),
        capacity,
        "a refused growth changes nothing"
    );
    let mut parked = world.park_to_grow();
    arena.grow(&mut parked, grown).unwrap();
    let mut world = arena.resume(&parked).unwrap();
    let stats = world.step(&p, &Serial).unwrap();
    assert_eq!(
        stats.contacts, 54,
        "every lattice neighbour touches: {stats:?}"
    );
    assert_eq!(world.listed().0, needed);
}

#[test]
fn loads_follow_their_particles_through_the_renumbering_and_need_storage() {
    // Eight free spheres spawned against the cell order (the first list build reverses
    // them), each pushed along z by its own load: with the loads renumbered with the
    // records, each gains exactly its own F/m·t.
    let n = 8usize;
    let (radius, rho): (Real, Real) = (0.01, 500.0);
    let load = |k: usize| 0.01 * (k + 1) as Real;
    let mut p = params(hooke(6283.0, 0.0, 0.0, 0.0, 0.5), 1e-4, 1.0);
    p.skin = 0.004;
    let mut arena = Arena::new(Capacity::for_particles(n, 0));
    let mut world = arena.world().unwrap();
    for k in 0..n {
        let x = [0.9 - 0.1 * k as Real, 0.5, 0.3];
        world.spawn(Sphere::at_rest(x, radius, rho)).unwrap();
        world.set_load(k, [0.0, 0.0, load(k)]).unwrap();
    }
    let steps = 500;
    world.prime(&p, &Serial).unwrap();
    let mut rebuilds = 0;
    for _ in 0..steps {
        rebuilds += u32::from(world.step(&p, &Serial).unwrap().rebuilt);
    }
    assert!(
        rebuilds >= 3,
        "the spheres moved past the skin: {rebuilds} list builds"
    );
    let mass = rho * 4.0 / 3.0 * core::f64::consts::PI as Real * radius * radius * radius;
    let t = steps as Real * p.dt;
    for k in 0..n {
        let v = world.velocity(k).unwrap()[2];
        let expected = load(k) / mass * t;
        assert!(
            (v - expected).abs() <= 1e-4 * expected,
            "sphere {k}: v_z {v} m/s, F/m·t {expected} m/s"
        );
    }

    // Without load storage the load is refused by name, and the world steps on.
    let mut arena = Arena::new(Capacity {
        loads: false,
        ..Capacity::for_particles(n, 0)
    });
    let mut world = arena.world().unwrap();
    world.spawn(Sphere::at_rest([0.5; 3], radius, rho)).unwrap();
    match world.set_load(0, [0.0, 0.0, 1.0]) {
        Err(Error::StorageMismatch { what: "loads", .. }) => {}
        other => panic!("expected the loads refused, got {other:?}"),
    }
    world.step(&p, &Serial).unwrap();
    assert_eq!(world.velocity(0), Some([0.0; 3]));
}
