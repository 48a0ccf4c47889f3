//! Conservation laws: energy without damping or friction (symplectic: bounded, no drift),
//! momentum always (equal and opposite pair forces, gathered exactly).

use sionne_host::arena::Arena;
use sionne_kernel::{Capacity, Domain, Params, Real, Serial};
use sionne_tests::{hooke, lattice_gas, params};

const KN: Real = 6283.0;

fn gas_params(kt: Real, gamma_n: Real, gamma_t: Real, mu: Real, dt: Real) -> Params {
    let mut p = params(hooke(KN, kt, gamma_n, gamma_t, mu), dt, 1.0);
    p.domain = Domain {
        lo: [0.0; 3],
        hi: [1.0; 3],
        periodic: [true; 3],
    };
    p.skin = 0.016;
    p
}

/// A dense-ish periodic gas of 512 spheres with random velocities.
fn gas(arena: &mut Arena, seed: u64) -> sionne_kernel::World<'_> {
    let mut world = arena.world().unwrap();
    for s in lattice_gas([0.0; 3], [1.0; 3], 0.125, (0.045, 0.06), 0.5, seed) {
        world.spawn(s).unwrap();
    }
    world
}

/// Contact time of the lightest pair, for dt = tc/50.
fn dt_50() -> Real {
    let m = 500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.045f64.powi(3);
    let tc = std::f64::consts::PI / (f64::from(KN) / (m / 2.0)).sqrt();
    (tc / 50.0) as Real
}

#[test]
fn energy_is_conserved_without_damping_or_friction() {
    let p = gas_params(0.0, 0.0, 0.0, 0.0, dt_50());
    let mut arena = Arena::new(Capacity::for_particles(512, 0));
    let mut world = gas(&mut arena, 7);
    world.prime(&p, &Serial).unwrap();
    let energy = |w: &sionne_kernel::World<'_>| {
        let (t, r) = w.kinetic_energy();
        t + r + w.elastic_energy(&p)
    };
    let e0 = energy(&world);
    let mut worst: f64 = 0.0;
    let mut collisions = 0u64;
    for _ in 0..5000 {
        let s = world.step(&p, &Serial).unwrap();
        collisions += u64::from(s.contacts);
        worst = worst.max((energy(&world) - e0).abs() / e0);
    }
    assert!(
        collisions > 10_000,
        "the gas must collide ({collisions} contact-steps)"
    );
    // Velocity Verlet keeps the energy error bounded at O((ω·dt)²) ≈ 4e-3 of the energy in
    // contact; with a fraction of the particles in contact the total stays within 1e-3.
    assert!(worst < 1e-3, "energy error {worst:e}");
}

#[test]
fn a_rocking_sphere_on_the_floor_conserves_energy_through_its_tangential_spring() {
    // A persistent contact: a sphere resting on the floor, pushed sideways without slipping
    // (μ large), rocks on its normal and tangential springs. With no damping, kinetic +
    // gravitational + elastic energy is conserved. (A contact that opens discards its shear
    // spring's energy — the incremental model is not conservative across separations, which
    // is why a colliding gas with tangential springs loses energy even without slip.)
    let r: Real = 0.04;
    let mut p = sionne_tests::with_wall(
        params(hooke(KN, 2513.0, 0.0, 0.0, 1e6), 1e-4, 1.0),
        sionne_kernel::Wall::floor(0.0),
    );
    p.gravity = [0.0, 0.0, -9.81];
    let mut arena = Arena::new(Capacity::for_particles(1, 1));
    let mut world = arena.world().unwrap();
    let m = 500.0 * 4.0 / 3.0 * std::f64::consts::PI * f64::from(r).powi(3);
    let rest = f64::from(r) - m * 9.81 / f64::from(KN);
    world
        .spawn(sionne_kernel::Sphere {
            velocity: [0.02, 0.0, 0.0],
            ..sionne_kernel::Sphere::at_rest([0.5, 0.5, rest as Real], r, 500.0)
        })
        .unwrap();
    world.prime(&p, &Serial).unwrap();
    let g = [0.0, 0.0, -9.81];
    let energy = |w: &sionne_kernel::World<'_>| {
        let (t, rot) = w.kinetic_energy();
        t + rot + w.elastic_energy(&p) + w.potential_energy(g)
    };
    let e0 = energy(&world);
    let ke0 = world.kinetic_energy().0;
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        let s = world.step(&p, &Serial).unwrap();
        assert_eq!(s.wall_contacts, 1, "the contact must persist");
        worst = worst.max((energy(&world) - e0).abs());
    }
    // Relative to the kinetic energy put in; f32 rounding of the potential energy (m·g·z
    // at z ≈ R) is about 1e-7 of m·g·R ≈ 5e-3 J, i.e. a few 1e-10 J.
    assert!(
        worst < 2e-3 * ke0,
        "energy error {worst:e} J of {ke0:e} J put in"
    );
}

#[test]
fn momentum_is_conserved_with_damping_and_friction() {
    let p = gas_params(2513.0, 50.0, 25.0, 0.5, dt_50());
    let mut arena = Arena::new(Capacity::for_particles(512, 0));
    let mut world = gas(&mut arena, 11);
    let p0 = world.momentum();
    let (e_start, _) = world.kinetic_energy();
    for _ in 0..5000 {
        world.step(&p, &Serial).unwrap();
    }
    let p1 = world.momentum();
    let (e_end, _) = world.kinetic_energy();
    assert!(
        e_end < 0.9 * e_start,
        "the damped gas must lose energy ({e_start} -> {e_end})"
    );
    // Scale: the momentum of one particle at the initial speed.
    let scale = 500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.06f64.powi(3) * 0.5;
    let tol = if std::mem::size_of::<Real>() == 4 {
        1e-4
    } else {
        1e-11
    };
    for a in 0..3 {
        assert!(
            (p1[a] - p0[a]).abs() < tol * scale * 512.0,
            "axis {a}: {} -> {}",
            p0[a],
            p1[a]
        );
    }
}
