//! Friction against closed forms: a sphere sliding on the floor decelerates at μg until it
//! rolls at 5/7 of its initial speed; a sphere on a moving belt ends rolling at 2/7 of the
//! belt speed (the moving-wall contact).

use sionne_kernel::{Real, Serial, Sphere, Wall};
use sionne_tests::{hooke, params, small_arena, with_wall};

const R: Real = 0.04;
const MU: f64 = 0.3;
const G: f64 = 9.81;

fn floor_params(wall: Wall) -> sionne_kernel::Params {
    let mut p = with_wall(
        params(hooke(6283.0, 2513.0, 60.0, 30.0, MU as Real), 1e-4, 10.0),
        wall,
    );
    p.domain.lo = [-5.0, -5.0, 0.0];
    p.domain.hi = [5.0, 5.0, 1.0];
    p.gravity = [0.0, 0.0, -G as Real];
    p
}

/// Settle a sphere on the floor (so the normal force is m·g), then return the world.
fn settled<'a>(
    arena: &'a mut sionne_host::arena::Arena,
    p: &sionne_kernel::Params,
) -> sionne_kernel::World<'a> {
    let mut world = arena.world().unwrap();
    world
        .spawn(Sphere::at_rest([0.0, 0.0, R - 2e-4], R, 500.0))
        .unwrap();
    for _ in 0..5000 {
        world.step(p, &Serial).unwrap();
    }
    world
}

#[test]
fn sliding_sphere_decelerates_at_mu_g_then_rolls_at_five_sevenths() {
    let p = floor_params(Wall::floor(0.0));
    let mut arena = small_arena(1);
    let mut world = settled(&mut arena, &p);
    let v0 = 1.0;
    world.set_velocity(0, [v0 as Real, 0.0, 0.0]);
    // Slip lasts t* = 2·v0/(7·μ·g); sample the deceleration in the middle of it.
    let t_star = 2.0 * v0 / (7.0 * MU * G);
    let t0 = world.time();
    let mut samples = Vec::new();
    while world.time() - t0 < 3.0 * t_star {
        world.step(&p, &Serial).unwrap();
        samples.push((world.time() - t0, f64::from(world.velocity(0).unwrap()[0])));
    }
    let at = |t: f64| samples.iter().find(|s| s.0 >= t).unwrap().1;
    let decel = (at(0.2 * t_star) - at(0.8 * t_star)) / (0.6 * t_star);
    assert!(
        ((decel - MU * G) / (MU * G)).abs() < 0.01,
        "deceleration {decel}, mu g {}",
        MU * G
    );
    let v_end = samples.last().unwrap().1;
    assert!(
        (v_end - 5.0 / 7.0 * v0).abs() / v0 < 0.01,
        "rolling speed {v_end}, 5/7 v0 = {}",
        5.0 / 7.0 * v0
    );
}

#[test]
fn sphere_on_a_moving_belt_ends_rolling_at_two_sevenths_of_the_belt() {
    let u = 0.7;
    let mut arena = small_arena(1);
    let mut world = settled(&mut arena, &floor_params(Wall::floor(0.0)));
    let belt = floor_params(Wall::floor(0.0).moving([u as Real, 0.0, 0.0]));
    let t_star = 2.0 * u / (7.0 * MU * G);
    let t0 = world.time();
    while world.time() - t0 < 3.0 * t_star {
        world.step(&belt, &Serial).unwrap();
    }
    let v = f64::from(world.velocity(0).unwrap()[0]);
    assert!(
        (v - 2.0 / 7.0 * u).abs() / u < 0.01,
        "speed {v}, 2/7 u = {}",
        2.0 / 7.0 * u
    );
    // Rolling without slip: the contact point (v − ω_y·R) moves with the belt.
    let w = f64::from(world.omega(0).unwrap()[1]);
    let contact_point = v - w * f64::from(R);
    assert!(
        (contact_point - u).abs() / u < 0.01,
        "contact point speed {contact_point}, belt {u}"
    );
}
