//! The parallel bond against closed forms: failure in tension at F = σc·A, in bending at
//! M = σc·I/(β̄·R̄), in twisting at M = c·J/(β̄·R̄); the axial vibration frequency
//! √(k̄ₙA/m_c); sintering (bond on touch, break, re-bond after separation); the bond reach
//! lists the bonded pairs only.

use sionne_host::arena::Arena;
use sionne_kernel::{Bond, Capacity, Params, Real, Serial, Sphere, World};
use sionne_tests::{hooke, params};
use std::f64::consts::PI;

const R: Real = 0.04;
const RHO: Real = 500.0;

fn mass() -> f64 {
    f64::from(RHO) * 4.0 / 3.0 * PI * f64::from(R).powi(3)
}

fn bonded_arena(particles: usize) -> Arena {
    Arena::new(Capacity {
        bonds: true,
        ..Capacity::for_particles(particles, 0)
    })
}

/// Two spheres touching along x (sphere 0 fixed unless `free`), sphere 1 moving.
fn pair(arena: &mut Arena, free: bool, v1: [Real; 3], w1: [Real; 3]) -> World<'_> {
    let mut world = arena.world().unwrap();
    world
        .spawn(Sphere {
            fixed: !free,
            ..Sphere::at_rest([0.5, 0.5, 0.5], R, RHO)
        })
        .unwrap();
    // A hair of overlap so that the pair touches (and bonds) at the start.
    world
        .spawn(Sphere {
            velocity: v1,
            omega: w1,
            ..Sphere::at_rest([0.5 + 2.0 * R - 1e-7, 0.5, 0.5], R, RHO)
        })
        .unwrap();
    world
}

fn bond_params(bond: Bond, dt: Real) -> Params {
    let mut p = params(hooke(6283.0, 2513.0, 0.0, 0.0, 0.5), dt, 1.0);
    p.bond = Some(bond);
    p
}

/// k̄ₙ·A for equal spheres with the default modulus: the contact kₙ.
const KN: f64 = 6283.0;

#[test]
fn tension_breaks_at_sigma_c_times_area() {
    let sigma_c: Real = 1e3;
    let p = bond_params(Bond::from_cohesion(sigma_c), 2e-6);
    let mut arena = bonded_arena(2);
    let mut world = pair(&mut arena, false, [0.5, 0.0, 0.0], [0.0; 3]);
    let s = world.prime(&p, &Serial).unwrap();
    assert_eq!(s.bonds_formed, 1, "the touching pair bonds at the start");
    let mut f_max: f64 = 0.0;
    loop {
        let s = world.step(&p, &Serial).unwrap();
        if s.bonds == 0 {
            assert_eq!(s.bonds_broken, 1);
            // The breakage is reported with its step, the pair and the bond's centre.
            let breaks = world.bond_breaks();
            assert_eq!(breaks.len(), 1);
            assert_eq!(breaks[0].particles, [0, 1]);
            assert_eq!(breaks[0].step, world.step_count());
            let centre = 0.5 * (world.position(0).unwrap()[0] + world.position(1).unwrap()[0]);
            assert!(
                (breaks[0].position[0] - centre).abs() < 1e-6,
                "{:?}",
                breaks[0]
            );
            break;
        }
        assert!(world.bond_breaks().is_empty());
        f_max = f_max.max(f64::from(-world.force(1).unwrap()[0]));
        assert!(world.step_count() < 100_000, "the bond never broke");
    }
    let area = PI * f64::from(R).powi(2);
    let expected = f64::from(sigma_c) * area;
    // The force grows by k̄ₙA·v·dt = 0.006 N per step, 0.13 % of the strength.
    eprintln!("tension: broke at {f_max} N, σc·A = {expected} N");
    assert!(
        (f_max - expected).abs() / expected < 0.005,
        "broke at {f_max} N, σc·A = {expected} N"
    );
}

/// Relative rotation of sphere 1 (spinning about `axis`) accumulated until its bond breaks.
fn rotation_to_failure(bond: Bond, axis: usize) -> f64 {
    let mut w = [0.0; 3];
    // Enough spin energy to reach the failure rotation (k̄·θ²/2 < I·ω²/2).
    w[axis] = 20.0;
    let dt = 2e-6;
    let p = bond_params(bond, dt);
    let mut arena = bonded_arena(2);
    let mut world = pair(&mut arena, false, [0.0; 3], w);
    world.prime(&p, &Serial).unwrap();
    let mut theta = 0.0;
    loop {
        let before = f64::from(world.omega(1).unwrap()[axis]);
        let s = world.step(&p, &Serial).unwrap();
        if s.bonds == 0 {
            return theta;
        }
        theta += 0.5 * (before + f64::from(world.omega(1).unwrap()[axis])) * f64::from(dt);
        assert!(world.step_count() < 200_000, "the bond never broke");
    }
}

#[test]
fn bending_breaks_at_sigma_c_i_over_beta_r() {
    // Shear strength high so that the edge tension from bending decides.
    let sigma_c = 1e3;
    let bond = Bond {
        cohesion: 1e6,
        ..Bond::from_cohesion(sigma_c)
    };
    let theta = rotation_to_failure(bond, 1);
    // M = k̄ₙ·I·θ reaches σc·I/(β̄·R̄): θ = σc/(β̄·R̄·k̄ₙ), k̄ₙ = kₙ/(πR²).
    let kbar = KN / (PI * f64::from(R).powi(2));
    let expected = f64::from(sigma_c) / (f64::from(R) * kbar);
    eprintln!("bending: broke at θ = {theta}, closed form {expected}");
    assert!(
        (theta - expected).abs() / expected < 0.01,
        "broke at θ = {theta}, closed form {expected}"
    );
}

#[test]
fn twisting_breaks_at_c_j_over_beta_r() {
    let c = 1e3;
    let bond = Bond {
        tensile_strength: 1e6,
        ..Bond::from_cohesion(c)
    };
    let theta = rotation_to_failure(bond, 0);
    // M_t = k̄ₛ·J·θ reaches c·J/(β̄·R̄): θ = c/(β̄·R̄·k̄ₛ), k̄ₛ = k̄ₙ/κ̄, κ̄ = kₙ/k_t = 2.5.
    let kbar_s = KN / (PI * f64::from(R).powi(2)) / 2.5;
    let expected = f64::from(c) / (f64::from(R) * kbar_s);
    eprintln!("twisting: broke at θ = {theta}, closed form {expected}");
    assert!(
        (theta - expected).abs() / expected < 0.01,
        "broke at θ = {theta}, closed form {expected}"
    );
}

#[test]
fn axial_vibration_frequency_is_sqrt_kbar_a_over_mc() {
    // A nearly rigid-free contact (kₙ tiny) and an explicit bond modulus: in tension only
    // the bond acts. Both spheres free: m_c = m/2.
    let modulus: Real = 1e5;
    let bond = Bond {
        modulus: Some(modulus),
        stiffness_ratio: Some(2.5),
        ..Bond::from_cohesion(1e6)
    };
    let mut p = params(hooke(1e-3, 0.0, 0.0, 0.0, 0.5), 1e-5, 1.0);
    p.bond = Some(bond);
    let mut arena = bonded_arena(2);
    let mut world = pair(&mut arena, true, [0.01, 0.0, 0.0], [0.0; 3]);
    world.prime(&p, &Serial).unwrap();
    // Track the stretch velocity's sign changes over a few cycles (tension half-cycles
    // only: the initial push separates the pair, the bond pulls it back to touching).
    let mut crossings = Vec::new();
    let mut last = f64::from(world.velocity(1).unwrap()[0] - world.velocity(0).unwrap()[0]);
    for _ in 0..200_000 {
        world.step(&p, &Serial).unwrap();
        let v = f64::from(world.velocity(1).unwrap()[0] - world.velocity(0).unwrap()[0]);
        if last > 0.0 && v <= 0.0 {
            crossings.push(world.time());
        }
        last = v;
        if crossings.len() == 1 {
            break;
        }
    }
    // Separating at v0 from zero stretch, the bond stops the pair a quarter period later.
    let kbar_a = f64::from(modulus) / (2.0 * f64::from(R)) * PI * f64::from(R).powi(2);
    let omega = (kbar_a / (mass() / 2.0)).sqrt();
    let quarter = 0.25 * 2.0 * PI / omega;
    let measured = crossings[0];
    eprintln!("vibration: quarter period {measured} s, closed form {quarter} s");
    assert!(
        (measured - quarter).abs() / quarter < 0.01,
        "quarter period {measured} s, closed form {quarter} s"
    );
}

#[test]
fn sintering_bonds_on_touch_breaks_and_rebonds_after_separation() {
    let p = bond_params(Bond::from_cohesion(1e3), 1e-5);
    let mut arena = bonded_arena(2);
    let mut world = arena.world().unwrap();
    world
        .spawn(Sphere {
            fixed: true,
            ..Sphere::at_rest([0.5, 0.5, 0.5], R, RHO)
        })
        .unwrap();
    world
        .spawn(Sphere {
            velocity: [-0.05, 0.0, 0.0],
            ..Sphere::at_rest([0.5 + 2.0 * R + 1e-3, 0.5, 0.5], R, RHO)
        })
        .unwrap();
    let run = |world: &mut World<'_>, steps: usize| {
        for _ in 0..steps {
            world.step(&p, &Serial).unwrap();
        }
        world.last_stats().bonds
    };
    assert_eq!(
        run(&mut world, 3000),
        1,
        "approaching spheres bond on touch"
    );
    assert_eq!(world.bond_totals(), (0, 1));
    // Pull hard: the bond breaks, the spheres fly apart.
    world.set_velocity(1, [2.0, 0.0, 0.0]);
    assert_eq!(
        run(&mut world, 3000),
        0,
        "pulled beyond its strength the bond breaks"
    );
    assert_eq!(world.bond_totals(), (1, 1));
    // Bring them back together: a new bond forms.
    world.set_velocity(1, [-0.05, 0.0, 0.0]);
    let x = world.position(1).unwrap()[0];
    let steps = ((f64::from(x) - 0.5 - 2.0 * f64::from(R)) / 0.05 / 1e-5) as usize + 500;
    assert_eq!(
        run(&mut world, steps),
        1,
        "after separating, touching again re-bonds"
    );
    assert_eq!(world.bond_totals(), (1, 2));
}

#[test]
fn a_bonded_chain_bends_like_the_discrete_beam_and_like_yade() {
    // Ten spheres in a row along x, sphere 0 clamped (fixed: no translation, no rotation),
    // a 2 mN force along +y on sphere 9. Bonds: Ē = 1e5 Pa, κ̄ = 2.5 (k̄ₙA = 6283 N/m,
    // k̄ₛA = 2513 N/m, k̄ₙI = 2.513 N·m/rad); the contact has no tangential spring, so the
    // bond alone carries shear and bending. Exact static solution of the discrete chain
    // (N = 9 bonds, each with moment F·(2N−2k+1)·R and shear F):
    //   δ = N·F/(k̄ₛA) + F·R²·N·(4N²−1)/(3·k̄ₙI) = 1.240931e-3 m,
    // the number YADE gives for the same stiffnesses (benches/peers/yade, pfc_cantilever:
    // 1.240927e-3 m). Euler–Bernoulli with EI = k̄ₙI·2R alone: 1.2376e-3 m (shear
    // compliance is the 0.3 % difference).
    let n_spheres = 10usize;
    let force: Real = 2e-3;
    let bond = Bond {
        modulus: Some(1e5),
        stiffness_ratio: Some(2.5),
        ..Bond::from_cohesion(1e6)
    };
    let mut p = params(hooke(6283.0, 0.0, 30.0, 30.0, 0.5), 5e-4, 1.0);
    p.bond = Some(bond);
    let mut arena = Arena::new(Capacity {
        bonds: true,
        ..Capacity::for_particles(n_spheres, 0)
    });
    let mut world = arena.world().unwrap();
    for k in 0..n_spheres {
        let x = 0.1 + (2.0 * R - 1e-7) * k as Real;
        world
            .spawn(Sphere {
                fixed: k == 0,
                ..Sphere::at_rest([x, 0.5, 0.5], R, RHO)
            })
            .unwrap();
    }
    let s = world.prime(&p, &Serial).unwrap();
    assert_eq!(s.bonds_formed as usize, n_spheres - 1);
    world
        .set_load(n_spheres - 1, [0.0, force, 0.0])
        .expect("the storage holds loads");
    // Kinetic damping (dynamic relaxation): whenever the kinetic energy passes a peak, all
    // velocities are zeroed; the chain creeps into its static shape.
    let y0 = f64::from(world.position(n_spheres - 1).unwrap()[1]);
    let mut last_ke = 0.0;
    let mut peaks = 0;
    for _ in 0..400_000 {
        world.step(&p, &Serial).unwrap();
        let (kt, kr) = world.kinetic_energy();
        let ke = kt + kr;
        if ke < last_ke {
            for id in 1..n_spheres {
                world.set_velocity(id, [0.0; 3]);
                world.set_omega(id, [0.0; 3]);
            }
            peaks += 1;
            last_ke = 0.0;
        } else {
            last_ke = ke;
        }
    }
    assert!(peaks > 10, "relaxation never engaged");
    let (kt, kr) = world.kinetic_energy();
    assert!(kt + kr < 1e-12, "not at rest: {} J", kt + kr);
    let tip = f64::from(world.position(n_spheres - 1).unwrap()[1]) - y0;
    let nb = (n_spheres - 1) as f64;
    let (f, r) = (f64::from(force), f64::from(R));
    let ks_a = 1e5 / (2.0 * r) * PI * r * r / 2.5;
    let kn_i = 1e5 / (2.0 * r) * 0.25 * PI * r.powi(4);
    let exact = nb * f / ks_a + f * r * r * nb * (4.0 * nb * nb - 1.0) / (3.0 * kn_i);
    assert!((exact - 1.240_931e-3).abs() < 1e-8, "closed form {exact}");
    // f64 meets the discrete beam to 3e-6 (as YADE does); in f32 the bond's shear stretch
    // is F/(k̄ₛA) = 8e-7 m, about 13 ulps of a position near x = 0.5 m, and the measured
    // deflection is 0.7 % off: 1 % is the f32 tolerance.
    let tolerance = if std::mem::size_of::<Real>() == 8 {
        1e-4
    } else {
        1e-2
    };
    eprintln!("cantilever: tip {tip} m, discrete beam {exact} m");
    assert!(
        (tip - exact).abs() / exact < tolerance,
        "tip deflection {tip} m, discrete beam {exact} m"
    );
}

#[test]
fn an_undamped_bonded_cluster_conserves_energy() {
    // A 3 x 3 x 3 block of touching spheres, all bonded at the start, no damping, set
    // spinning and shaking: kinetic + contact + bond energy stays constant (velocity
    // Verlet: bounded error, no drift). The contact has no tangential spring here: its
    // neighbours touch by 1e-6 m and open and close as the block vibrates, and an opening
    // contact discards its shear spring's energy (the incremental model's known loss —
    // with k_t = 2513 N/m the block loses 25 % in 0.04 s), which is not the bond's doing.
    let bond = Bond {
        modulus: Some(1e5),
        stiffness_ratio: Some(2.5),
        ..Bond::from_cohesion(1e7)
    };
    let mut p = params(hooke(6283.0, 0.0, 0.0, 0.0, 0.5), 1e-5, 1.0);
    p.bond = Some(bond);
    // Strong bonds stay listed up to their breaking stretch σc·L/Ē: here every pair.
    let mut arena = Arena::new(Capacity {
        bonds: true,
        pairs: 27 * 26 / 2,
        ..Capacity::for_particles(27, 0)
    });
    let mut world = arena.world().unwrap();
    let mut rng = sionne_tests::Rng(3);
    for k in 0..27usize {
        let x = [k % 3, (k / 3) % 3, k / 9].map(|c| 0.4 + (2.0 * R - 1e-6) * c as Real);
        let mut v = [0.0 as Real; 3];
        let mut w = [0.0 as Real; 3];
        for c in 0..3 {
            v[c] = rng.uniform(-0.02, 0.02) as Real;
            w[c] = rng.uniform(-0.5, 0.5) as Real;
        }
        world
            .spawn(Sphere {
                velocity: v,
                omega: w,
                ..Sphere::at_rest(x, R, RHO)
            })
            .unwrap();
    }
    let s = world.prime(&p, &Serial).unwrap();
    assert_eq!(s.bonds_formed, 54, "3·3·2·3 lattice neighbours bond");
    let energy = |w: &World<'_>| {
        let (t, r) = w.kinetic_energy();
        t + r + w.elastic_energy(&p)
    };
    let e0 = energy(&world);
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        let s = world.step(&p, &Serial).unwrap();
        assert_eq!(s.bonds, 54, "no bond may break");
        worst = worst.max((energy(&world) - e0).abs() / e0);
    }
    // The stiffest mode of the block is a few times √((kₙ+k̄ₙA)/m): ω·dt ≈ 0.005, and the
    // Verlet energy error is O((ω·dt)²); f32 rounding of the spring states adds ~1e-6.
    eprintln!("bonded cluster: energy error {worst:e}");
    assert!(worst < 1e-3, "energy error {worst:e}");
}

/// Height of a column of spheres after it collapses on a frictional floor.
fn collapsed_height(bond: Option<Bond>) -> (f64, f64) {
    let mut p = sionne_tests::with_wall(
        params(hooke(6283.0, 2513.0, 40.0, 20.0, 0.5), 1e-4, 1.0),
        sionne_kernel::Wall::floor(0.0),
    );
    p.gravity = [0.0, 0.0, -9.81];
    p.domain.lo = [-1.0, -1.0, 0.0];
    p.domain.hi = [1.3, 1.3, 2.0];
    // A 1.5 m square box around the column keeps the rolling spheres.
    for (point, normal) in [
        ([-0.6, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.9, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ([0.0, -0.6, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.9, 0.0], [0.0, -1.0, 0.0]),
    ] {
        p.walls
            .push(sionne_kernel::Wall::plane(point, normal))
            .unwrap();
    }
    p.bond = bond;
    let mut arena = Arena::new(Capacity {
        bonds: bond.is_some(),
        cells: 40_000,
        ..Capacity::for_particles(500, 5)
    });
    let mut world = arena.world().unwrap();
    let mut rng = sionne_tests::Rng(11);
    // A 4 x 4 x 20 column of touching spheres on the floor.
    for k in 0..320usize {
        let c = [k % 4, (k / 4) % 4, k / 16];
        let mut x = [0.0 as Real; 3];
        for a in 0..3 {
            x[a] = (f64::from(R)
                + f64::from(2.0 * R - 1e-5) * c[a] as f64
                + rng.uniform(-1e-4, 1e-4)) as Real;
        }
        world.spawn(Sphere::at_rest(x, R, RHO)).unwrap();
    }
    for _ in 0..20_000 {
        world.step(&p, &sionne_kernel::Serial).unwrap();
    }
    let top = (0..world.len())
        .map(|i| f64::from(world.position(i).unwrap()[2]))
        .fold(0.0, f64::max);
    // Mean horizontal distance from the column's axis.
    let spread = (0..world.len())
        .map(|i| {
            let x = world.position(i).unwrap();
            f64::from(x[0] - 0.16).hypot(f64::from(x[1] - 0.16))
        })
        .sum::<f64>()
        / world.len() as f64;
    (top, spread)
}

#[test]
fn a_cohesive_column_stands_steeper_than_a_cohesionless_one() {
    let (h0, r0) = collapsed_height(None);
    let (h1, r1) = collapsed_height(Some(Bond::from_cohesion(5e3)));
    eprintln!("cohesionless: top {h0:.3} m, mean radius {r0:.3} m; cohesive: top {h1:.3} m, mean radius {r1:.3} m");
    // The cohesionless column slumps into a low heap; the sintered one stands taller and
    // spreads less.
    assert!(
        h1 > 1.5 * h0,
        "heights: cohesive {h1} m, cohesionless {h0} m"
    );
    assert!(r1 < r0, "spread: cohesive {r1} m, cohesionless {r0} m");
}

#[test]
fn the_critical_step_accounts_for_the_bond_stiffness() {
    let mut arena = bonded_arena(2);
    let world = pair(&mut arena, true, [0.0; 3], [0.0; 3]);
    let plain = bond_params(Bond::from_cohesion(1e3), 1e-5);
    let mut cohesionless = plain.clone();
    cohesionless.bond = None;
    let (with, without) = (
        world.critical_step(&plain),
        world.critical_step(&cohesionless),
    );
    // Without the bond: √(m/kₙ) (rotation √(0.4m/k_t) is the same here). The default bond
    // adds k̄ₙA = kₙ for translation, √(m/2kₙ), and k̄ₛA·R² + k̄ₙI for rotation, which
    // then decides: √(0.4·m·R²/((k_t + k̄ₛA)·R² + k̄ₙI)), with k̄ₛA = k_t, k̄ₙI = kₙR²/4.
    let (m, r, kt) = (mass(), f64::from(R), 2513.0);
    assert!(
        (without - (m / KN).sqrt()).abs() / without < 1e-6,
        "{without}"
    );
    let rotation = (0.4 * m * r * r / (2.0 * kt * r * r + KN * r * r / 4.0)).sqrt();
    assert!(rotation < (m / (2.0 * KN)).sqrt());
    assert!(
        (with - rotation).abs() / with < 1e-5,
        "{with} vs {rotation}"
    );
}

#[test]
fn a_wall_bond_breaks_at_sigma_c_times_area_and_only_when_asked_for() {
    let sigma_c: Real = 1e3;
    for walls in [false, true] {
        let bond = Bond {
            walls,
            ..Bond::from_cohesion(sigma_c)
        };
        let mut p =
            sionne_tests::with_wall(bond_params(bond, 2e-6), sionne_kernel::Wall::floor(0.0));
        p.domain.hi = [1.0, 1.0, 1.0];
        let mut arena = Arena::new(Capacity {
            bonds: true,
            ..Capacity::for_particles(1, 1)
        });
        let mut world = arena.world().unwrap();
        world
            .spawn(Sphere {
                velocity: [0.0, 0.0, 0.5],
                ..Sphere::at_rest([0.5, 0.5, R - 1e-7], R, RHO)
            })
            .unwrap();
        let s = world.prime(&p, &Serial).unwrap();
        assert_eq!(s.bonds_formed, u32::from(walls), "walls = {walls}");
        if !walls {
            continue;
        }
        let mut f_max: f64 = 0.0;
        loop {
            let s = world.step(&p, &Serial).unwrap();
            if s.bonds == 0 {
                let b = world.bond_breaks();
                assert_eq!((b.len(), b[0].wall), (1, Some(0)));
                break;
            }
            f_max = f_max.max(f64::from(-world.force(0).unwrap()[2]));
            assert!(world.step_count() < 100_000, "the wall bond never broke");
        }
        // Wall bond: A = πR², and the same strength as between particles.
        let expected = f64::from(sigma_c) * PI * f64::from(R).powi(2);
        eprintln!("wall bond: broke at {f_max} N, σc·A = {expected} N");
        assert!(
            (f_max - expected).abs() / expected < 0.005,
            "broke at {f_max} N, σc·A = {expected} N"
        );
    }
}

#[test]
fn the_bond_reach_lists_bonded_pairs_only() {
    // With the default bond modulus of this contact (E = 10⁵ Pa, k̄ₙ = E/2R) a bond of
    // σc = 100 kPa holds up to a stretch of σc·2R/E = 2R, far beyond the skin (0.01 m).
    let p = bond_params(Bond::from_cohesion(1e5), 1e-5);
    let reach = 2.0 * R;
    // 0 fixed; 1 touching it (it bonds at the start); 2 on the other side, beyond the
    // contact reach 2R + skin but within the bond reach: never touching, never bonded.
    let mut arena = bonded_arena(3);
    let mut world = pair(&mut arena, false, [0.0; 3], [0.0; 3]);
    let apart = 2.0 * R + p.skin + 0.25 * reach;
    world
        .spawn(Sphere::at_rest([0.5 - apart, 0.5, 0.5], R, RHO))
        .unwrap();
    world.step(&p, &Serial).unwrap();
    assert_eq!(world.last_stats().bonds, 1);
    assert_eq!(world.listed().0, 1, "only the bonded pair is listed");

    // Throw 1 away from 0: the bond (k̄ₙA = kₙ) stops it after a quarter period at a
    // stretch of v/ω ≈ 1.5R, past the contact reach; the lists are rebuilt on the way,
    // and the bond stays listed and live.
    let omega = (KN / mass()).sqrt();
    world.set_velocity(1, [(1.5 * f64::from(R) * omega) as Real, 0.0, 0.0]);
    let (mut rebuilds, mut widest) = (0, 0.0f64);
    for _ in 0..(0.5 * PI / omega / 1e-5) as usize {
        let stats = world.step(&p, &Serial).unwrap();
        rebuilds += u32::from(stats.rebuilt);
        assert_eq!(stats.bonds, 1, "the bond holds");
        assert_eq!(world.listed().0, 1, "the bonded pair alone is listed");
        widest = widest.max(f64::from(world.position(1).unwrap()[0]) - 0.5);
    }
    let contact_reach = f64::from(2.0 * R + p.skin);
    assert!(widest > contact_reach + f64::from(R), "{widest} m apart");
    assert!(rebuilds >= 4, "{rebuilds} list builds");
}
