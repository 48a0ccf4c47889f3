//! Properties over random inputs: no NaN after any valid step, spawn fails exactly when
//! full, equal and opposite contact forces.

use proptest::prelude::*;
use sionne_host::arena::Arena;
use sionne_kernel::{Capacity, Error, Real, Serial, Sphere, Wall};
use sionne_tests::{hooke, params, with_wall};

fn sphere_strategy() -> impl Strategy<Value = Sphere> {
    (
        prop::array::uniform3(0.2f64..0.8),
        prop::array::uniform3(-2.0f64..2.0),
        prop::array::uniform3(-20.0f64..20.0),
        0.02f64..0.06,
    )
        .prop_map(|(x, v, w, r)| Sphere {
            velocity: v.map(|c| c as Real),
            omega: w.map(|c| c as Real),
            ..Sphere::at_rest(x.map(|c| c as Real), r as Real, 500.0)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn no_nan_after_any_valid_step(spheres in prop::collection::vec(sphere_strategy(), 1..40)) {
        let mut p = params(hooke(6283.0, 2513.0, 20.0, 10.0, 0.5), 1e-4, 1.0);
        // Random placements may start deeply overlapped: let the guard judge, not the set-up.
        p.max_overlap_ratio = 1.0;
        let mut arena = Arena::new(Capacity::for_particles(spheres.len(), 0));
        let mut world = arena.world().unwrap();
        for s in &spheres {
            world.spawn(*s).unwrap();
        }
        for _ in 0..200 {
            match world.step(&p, &Serial) {
                Ok(_) => {
                    for i in 0..world.len() {
                        let ok = world.position(i).unwrap().iter()
                            .chain(&world.velocity(i).unwrap())
                            .chain(&world.omega(i).unwrap())
                            .all(|c| c.is_finite());
                        prop_assert!(ok, "particle {} not finite after an Ok step", i);
                    }
                }
                // Stopping is allowed; producing garbage silently is not.
                Err(Error::Unstable { .. } | Error::LeftDomain { .. }) => break,
                Err(e) => prop_assert!(false, "unexpected error {}", e),
            }
        }
    }

    #[test]
    fn spawn_fails_exactly_when_full(capacity in 0usize..20, extra in 0usize..5) {
        let mut arena = Arena::new(Capacity { particles: capacity, ..Capacity::for_particles(capacity, 0) });
        let mut world = arena.world().unwrap();
        for k in 0..capacity + extra {
            let r = world.spawn(Sphere::at_rest([0.5, 0.5, 0.5], 0.01, 500.0));
            if k < capacity {
                prop_assert_eq!(r, Ok(k as u32));
            } else {
                prop_assert_eq!(r, Err(Error::PoolFull { capacity }));
                prop_assert_eq!(world.len(), capacity);
            }
        }
    }

    #[test]
    fn contact_forces_are_equal_and_opposite(
        a in sphere_strategy(),
        offset in prop::array::uniform3(-0.07f64..0.07),
        b_v in prop::array::uniform3(-2.0f64..2.0),
    ) {
        let b = Sphere {
            position: [a.position[0] + offset[0] as Real, a.position[1] + offset[1] as Real, a.position[2] + offset[2] as Real],
            velocity: b_v.map(|c| c as Real),
            ..a
        };
        let p = params(hooke(6283.0, 2513.0, 20.0, 10.0, 0.5), 1e-4, 1.0);
        let mut arena = Arena::new(Capacity::for_particles(2, 0));
        let mut world = arena.world().unwrap();
        world.spawn(a).unwrap();
        world.spawn(b).unwrap();
        world.prime(&p, &Serial).unwrap();
        for _ in 0..5 {
            if world.step(&p, &Serial).is_err() {
                break;
            }
            let (fa, fb) = (world.force(0).unwrap(), world.force(1).unwrap());
            for k in 0..3 {
                prop_assert_eq!(fa[k], -fb[k]);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The cell grid and Verlet list find exactly the touching pairs a brute-force search
    /// over all pairs (minimum image in the periodic box) finds.
    #[test]
    fn neighbour_list_finds_every_contact(
        pts in prop::collection::vec((prop::array::uniform3(0.0f64..0.6), 0.02f64..0.05), 2..120),
        periodic in prop::array::uniform3(any::<bool>()),
    ) {
        let size = 0.6f64;
        let mut p = params(hooke(6283.0, 2513.0, 0.0, 0.0, 0.5), 1e-5, size as Real);
        p.domain.periodic = periodic;
        p.max_overlap_ratio = 1.0;
        let mut arena = Arena::new(Capacity::for_particles(pts.len(), 0));
        let mut world = arena.world().unwrap();
        for (x, r) in &pts {
            world.spawn(Sphere::at_rest(x.map(|c| c as Real), *r as Real, 500.0)).unwrap();
        }
        let stats = world.prime(&p, &Serial).unwrap();
        let mut expected = 0u32;
        for a in 0..pts.len() {
            for b in a + 1..pts.len() {
                let (xa, ra) = pts[a];
                let (xb, rb) = pts[b];
                let mut d2 = 0.0;
                for k in 0..3 {
                    let mut d = f64::from(xa[k] as Real) - f64::from(xb[k] as Real);
                    if periodic[k] {
                        d -= size * (d / size).round();
                    }
                    d2 += d * d;
                }
                let cut = f64::from(ra as Real) + f64::from(rb as Real);
                // Skip pairs within rounding of touching: f32 and f64 may disagree there.
                if (d2.sqrt() - cut).abs() < 1e-5 {
                    return Ok(());
                }
                if d2 < cut * cut {
                    expected += 1;
                }
            }
        }
        prop_assert_eq!(stats.contacts, expected);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// In a sheared flow past a wall that moves into it, the lists, rebuilt only when the
    /// rebuild test says, miss no contact: after every step the touching pairs and the
    /// touching particle–wall pairs are those a brute-force search of the positions finds.
    #[test]
    fn lists_miss_no_contact_in_a_sheared_flow(
        pts in prop::collection::vec(
            (prop::array::uniform3(-0.01f64..0.01), prop::array::uniform3(-0.3f64..0.3), 0.02f64..0.04),
            2..108,
        ),
        shear in 2.0f64..8.0,
    ) {
        let size = 0.6f64;
        // The floor rises into the lowest layer of spheres (bottoms at 0.10–0.14 m).
        let (floor, rise) = (0.095, 1.5);
        let mut p = params(hooke(6283.0, 2513.0, 0.0, 0.0, 0.5), 1e-4, size as Real);
        p.domain.periodic = [true, true, false];
        p.skin = 0.002;
        p = with_wall(p, Wall::floor(floor as Real).moving([0.0, 0.0, rise as Real]));
        let mut arena = Arena::new(Capacity::for_particles(pts.len(), 0));
        let mut world = arena.world().unwrap();
        for (k, (jitter, dv, r)) in pts.iter().enumerate() {
            // One sphere per cell of a 6 × 6 × 3 lattice of 0.1 m, so that none overlap.
            let cell = [k % 6, k / 6 % 6, k / 36].map(|c| c as f64 * 0.1 + 0.05);
            let x = [cell[0] + jitter[0], cell[1] + jitter[1], 0.1 + cell[2] + jitter[2]];
            // Along x at 1 m/s, sheared with the height by ±shear·0.15 m/s.
            let v = [1.0 + shear * (x[2] - 0.3) + dv[0], dv[1], dv[2]];
            world
                .spawn(Sphere {
                    velocity: v.map(|c| c as Real),
                    ..Sphere::at_rest(x.map(|c| c as Real), *r as Real, 500.0)
                })
                .unwrap();
        }
        let (mut rebuilds, mut wall_contacts, mut compared) = (0, 0, 0);
        for _ in 0..400 {
            let stats = world.step(&p, &Serial).unwrap();
            rebuilds += u32::from(stats.rebuilt);
            let floor_now = floor + rise * world.time();
            let at = |i: usize| world.position(i).unwrap().map(f64::from);
            let radius = |i: usize| f64::from(world.radius(i).unwrap());
            // A step with a pair within rounding of touching is not compared: f32 and f64
            // may disagree there.
            let (mut pairs, mut walls, mut close) = (0u32, 0u32, false);
            for a in 0..world.len() {
                let gap = at(a)[2] - floor_now - radius(a);
                close |= gap.abs() < 1e-5;
                walls += u32::from(gap < 0.0);
                for b in a + 1..world.len() {
                    let mut d2 = 0.0;
                    for k in 0..3 {
                        let mut d = at(a)[k] - at(b)[k];
                        if k < 2 {
                            d -= size * (d / size).round();
                        }
                        d2 += d * d;
                    }
                    let gap = d2.sqrt() - radius(a) - radius(b);
                    close |= gap.abs() < 1e-5;
                    pairs += u32::from(gap < 0.0);
                }
            }
            if close {
                continue;
            }
            compared += 1;
            prop_assert_eq!(stats.contacts, pairs, "step {}", world.step_count());
            prop_assert_eq!(stats.wall_contacts, walls, "step {}", world.step_count());
            wall_contacts += walls;
        }
        prop_assert!(rebuilds >= 10, "{} list builds", rebuilds);
        prop_assert!(wall_contacts > 0, "the floor reached no sphere");
        prop_assert!(compared >= 360, "{} of 400 steps compared", compared);
    }
}
