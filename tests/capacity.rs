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

#[test]
fn a_full_pair_table_is_an_error_and_changes_no_particle() {
    let mut arena = Arena::new(Capacity {
        pairs: 4,
        ..Capacity::for_particles(27, 0)
    });
    let mut world = arena.world().unwrap();
    for k in 0..27usize {
        let x = [k % 3, (k / 3) % 3, k / 9].map(|c| 0.3 + c as Real * 0.079);
        world.spawn(Sphere::at_rest(x, 0.04, 500.0)).unwrap();
    }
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
