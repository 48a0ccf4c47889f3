//! The linear contact against closed forms: restitution and contact duration of a head-on
//! collision, a resting sphere's overlap, Coulomb sliding, the moving wall.

use sionne_kernel::{Real, Serial, Sphere, Wall};
use sionne_tests::{hooke, params, small_arena, with_wall};

const R: Real = 0.04;
const RHO: Real = 500.0;

fn mass(r: Real) -> f64 {
    f64::from(RHO) * 4.0 / 3.0 * std::f64::consts::PI * f64::from(r).powi(3)
}

/// Two equal spheres approaching head on at ±v: measured restitution and contact time.
fn head_on(kn: Real, gamma_n: Real, steps_per_tc: f64) -> (f64, f64, f64, f64) {
    let m = mass(R);
    let meff = m / 2.0;
    let w0 = (f64::from(kn) / meff).sqrt();
    let zeta = f64::from(gamma_n) / (2.0 * w0);
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let tc = std::f64::consts::PI / wd;
    let e = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    let dt = (tc / steps_per_tc) as Real;

    let mut arena = small_arena(2);
    let mut world = arena.world().unwrap();
    let v = 0.1;
    let gap = 1e-4;
    world
        .spawn(Sphere {
            velocity: [v, 0.0, 0.0],
            ..Sphere::at_rest([0.5 - R - gap, 0.5, 0.5], R, RHO)
        })
        .unwrap();
    world
        .spawn(Sphere {
            velocity: [-v, 0.0, 0.0],
            ..Sphere::at_rest([0.5 + R + gap, 0.5, 0.5], R, RHO)
        })
        .unwrap();
    let p = params(hooke(kn, 0.0, gamma_n, 0.0, 0.5), dt, 1.0);

    let mut t_start = None;
    let mut t_end = None;
    for _ in 0..(20.0 * steps_per_tc) as usize {
        let s = world.step(&p, &Serial).unwrap();
        let t = world.time();
        if s.contacts > 0 && t_start.is_none() {
            t_start = Some(t);
        }
        if s.contacts == 0 && t_start.is_some() && t_end.is_none() {
            t_end = Some(t);
        }
    }
    let v_after = f64::from(world.velocity(1).unwrap()[0]);
    let measured_tc = t_end.unwrap() - t_start.unwrap();
    (v_after / f64::from(v), e, measured_tc, tc)
}

/// Damping γₙ (1/s) giving critical-damping ratio ζ for two equal spheres of stiffness kn.
fn gamma_for(kn: Real, zeta: f64) -> Real {
    let w0 = (f64::from(kn) / (mass(R) / 2.0)).sqrt();
    (2.0 * zeta * w0) as Real
}

#[test]
fn head_on_restitution_and_duration_match_the_spring_dashpot() {
    // ζ = 0, 0.033 (the bed's γn = 20 1/s) and 0.1 (the scenes' default β).
    for zeta in [0.0, 0.033, 0.1] {
        let (e_meas, e, tc_meas, tc) = head_on(6283.0, gamma_for(6283.0, zeta), 50.0);
        let de = (e_meas - e).abs() / e;
        let dtc = (tc_meas - tc).abs() / tc;
        assert!(
            de <= 0.005,
            "zeta {zeta}: e = {e_meas}, closed form {e} ({de:e})"
        );
        assert!(
            dtc <= 0.005,
            "zeta {zeta}: tc = {tc_meas}, closed form {tc} ({dtc:e})"
        );
    }
}

#[test]
fn restitution_error_is_first_order_in_dt() {
    // Velocity Verlet (as LAMMPS fix nve/sphere) evaluates the dashpot with the half-step
    // velocity: the dissipation lags by dt/2, an O(ζ·ω·dt) error. At ζ = 0.16 and tc/50
    // it is 0.8 %; halving dt must halve it.
    let g = gamma_for(6283.0, 0.163);
    let (e50, e, _, _) = head_on(6283.0, g, 50.0);
    let (e100, _, _, _) = head_on(6283.0, g, 100.0);
    let (err50, err100) = ((e50 - e).abs() / e, (e100 - e).abs() / e);
    assert!(
        err100 < 0.6 * err50,
        "error {err50:e} at tc/50, {err100:e} at tc/100"
    );
    assert!(err100 < 0.005, "error {err100:e} at tc/100");
}

#[test]
fn resting_sphere_overlap_is_mg_over_k() {
    let kn: Real = 6283.0;
    let mut arena = small_arena(1);
    let mut world = arena.world().unwrap();
    world.spawn(Sphere::at_rest([0.5, 0.5, R], R, RHO)).unwrap();
    let mut p = with_wall(
        params(hooke(kn, 2513.0, 200.0, 0.0, 0.5), 1e-4, 1.0),
        Wall::floor(0.0),
    );
    p.gravity = [0.0, 0.0, -9.81];
    for _ in 0..20_000 {
        world.step(&p, &Serial).unwrap();
    }
    let overlap = f64::from(R) - f64::from(world.position(0).unwrap()[2]);
    let expected = mass(R) * 9.81 / f64::from(kn);
    assert!(
        ((overlap - expected) / expected).abs() < 1e-3,
        "overlap {overlap}, mg/k {expected}"
    );
}

#[test]
fn linear_law_resting_overlap_uses_the_wall_stiffness_from_the_modulus() {
    // PFC-style: a wall contact has kn = E*·π·R²/R = E*·π·R.
    let modulus: Real = 1e5;
    let law = sionne_kernel::ContactLaw::Linear {
        modulus,
        stiffness_ratio: 2.5,
        damping_normal: 0.3,
        damping_shear: 0.3,
        mu: 0.5,
    };
    let mut arena = small_arena(1);
    let mut world = arena.world().unwrap();
    world.spawn(Sphere::at_rest([0.5, 0.5, R], R, RHO)).unwrap();
    let mut p = with_wall(params(law, 1e-4, 1.0), Wall::floor(0.0));
    p.gravity = [0.0, 0.0, -9.81];
    for _ in 0..20_000 {
        world.step(&p, &Serial).unwrap();
    }
    let overlap = f64::from(R) - f64::from(world.position(0).unwrap()[2]);
    let kn = f64::from(modulus) * std::f64::consts::PI * f64::from(R);
    let expected = mass(R) * 9.81 / kn;
    assert!(
        ((overlap - expected) / expected).abs() < 1e-3,
        "overlap {overlap}, mg/k {expected}"
    );
}

#[test]
fn fixed_particles_take_part_in_contacts_but_never_move() {
    let mut arena = small_arena(2);
    let mut world = arena.world().unwrap();
    let anchor = Sphere {
        fixed: true,
        velocity: [5.0, 0.0, 0.0],
        ..Sphere::at_rest([0.5, 0.5, 0.5], R, RHO)
    };
    world.spawn(anchor).unwrap();
    world
        .spawn(Sphere {
            velocity: [-0.2, 0.0, 0.0],
            ..Sphere::at_rest([0.5 + 2.0 * R + 1e-3, 0.5, 0.5], R, RHO)
        })
        .unwrap();
    let mut p = params(hooke(6283.0, 2513.0, 0.0, 0.0, 0.5), 1e-5, 1.0);
    p.gravity = [0.0, 0.0, -9.81];
    for _ in 0..20_000 {
        world.step(&p, &Serial).unwrap();
    }
    assert_eq!(
        world.position(0).unwrap(),
        [0.5, 0.5, 0.5],
        "the fixed sphere moved"
    );
    assert_eq!(
        world.velocity(0).unwrap(),
        [0.0; 3],
        "a fixed sphere has no velocity"
    );
    // The moving sphere bounced off elastically (no damping): +0.2 m/s in x.
    let v = world.velocity(1).unwrap()[0];
    assert!((v - 0.2).abs() < 2e-3, "rebound {v}");
}
