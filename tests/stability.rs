//! Where the scheme fails: a dt above the safety bound is refused with both numbers; with
//! the bound lifted, runs at growing dt either stay finite or stop with a named cause —
//! never NaN after an `Ok` step; a centre out of the domain behind the floor went through it.

use sionne_host::arena::Arena;
use sionne_kernel::{Capacity, Cause, Error, Real, Serial, Sphere, Wall};
use sionne_tests::{hooke, params, with_wall};

/// Three layers of spheres (r 35–40 mm) just above the floor of a periodic 0.6 m box.
fn column(world: &mut sionne_kernel::World<'_>) {
    for s in sionne_tests::lattice_gas([0.0; 3], [0.6, 0.6, 0.3], 0.1, (0.035, 0.04), 0.1, 5) {
        world.spawn(s).unwrap();
    }
}

fn drop_params(dt: Real) -> sionne_kernel::Params {
    let mut p = with_wall(
        params(hooke(6283.0, 2513.0, 20.0, 10.0, 0.5), dt, 1.0),
        Wall::floor(0.0),
    );
    p.gravity = [0.0, 0.0, -9.81];
    p.domain.hi = [0.6, 0.6, 1.0];
    p.domain.periodic = [true, true, false];
    // A generous skin, so that the integrator fails before the skin guard does.
    p.skin = 0.04;
    p
}

#[test]
fn dt_above_the_bound_is_refused_naming_both_numbers() {
    let mut arena = Arena::new(Capacity::for_particles(108, 1));
    let mut world = arena.world().unwrap();
    column(&mut world);
    let mut p = drop_params(1e-4);
    p.dt_safety = 0.2;
    let dt_crit = world.critical_step(&p);
    p.dt = (0.25 * dt_crit) as Real;
    match world.step(&p, &Serial) {
        Err(e @ Error::TimeStepTooLarge { dt, max_dt, .. }) => {
            assert!(dt > max_dt);
            let msg = e.to_string();
            assert!(msg.contains("dt =") && msg.contains("bound"), "{msg}");
        }
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
    assert_eq!(world.step_count(), 0, "a refused step changes nothing");
}

#[test]
fn growing_dt_stays_finite_or_stops_cleanly() {
    let mut outcomes = Vec::new();
    for fraction in [0.05, 0.1, 0.2, 0.4, 0.8, 1.2, 1.6, 2.4, 4.0] {
        let mut arena = Arena::new(Capacity::for_particles(108, 1));
        let mut world = arena.world().unwrap();
        column(&mut world);
        let mut p = drop_params(1e-4);
        p.dt_safety = 100.0;
        p.dt = (fraction * world.critical_step(&p)) as Real;
        let steps = (0.8 / f64::from(p.dt)) as usize;
        let mut outcome = "ran";
        for _ in 0..steps {
            match world.step(&p, &Serial) {
                Ok(_) => {
                    for i in 0..world.len() {
                        assert!(world.position(i).unwrap().iter().all(|c| c.is_finite()));
                        assert!(world.velocity(i).unwrap().iter().all(|c| c.is_finite()));
                    }
                }
                Err(Error::Unstable { cause, .. }) => {
                    outcome = match cause {
                        Cause::Overlap => "overlap",
                        Cause::TooFast => "too fast",
                        Cause::NonFinite => "non-finite",
                        Cause::Coincident
                        | Cause::ThroughWall { .. }
                        | Cause::ThroughPrism { .. } => "broken (measure policy)",
                    };
                    break;
                }
                Err(Error::LeftDomain { .. }) => {
                    outcome = "left domain";
                    break;
                }
                Err(e) => panic!("dt = {fraction} dt_crit: unexpected {e}"),
            }
        }
        outcomes.push((fraction, outcome));
    }
    // Well inside the bound the column settles; far outside it the guards stop it.
    assert!(
        outcomes.iter().take(3).all(|o| o.1 == "ran"),
        "{outcomes:?}"
    );
    assert!(outcomes.last().unwrap().1 != "ran", "{outcomes:?}");
    println!("{outcomes:?}");
}

#[test]
fn a_centre_below_the_floor_on_the_domains_bottom_went_through_the_floor() {
    // The floor is the domain's bottom (z = 0): a centre pushed below it leaves the domain
    // before it is a radius behind the floor, where the wall contact would see it cross.
    let below = Sphere::at_rest([0.3, 0.3, -0.01], 0.04, 500.0);
    let above = Sphere::at_rest([0.3, 0.3, 1.02], 0.04, 500.0);
    for (sphere, floor) in [(below, true), (above, false)] {
        let mut arena = Arena::new(Capacity::for_particles(4, 1));
        let mut world = arena.world().unwrap();
        world.spawn(sphere).unwrap();
        let p = drop_params(1e-4);
        match world.step(&p, &Serial) {
            Err(Error::Unstable {
                cause: Cause::ThroughWall { wall: 0 },
                particle: 0,
                ..
            }) if floor => {}
            // The top of the domain has no wall: that is leaving the domain.
            Err(Error::LeftDomain { particle: 0, .. }) if !floor => {}
            other => panic!("floor {floor}: {other:?}"),
        }
    }
}
