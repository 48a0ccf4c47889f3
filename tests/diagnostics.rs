//! Diagnostics against closed forms: the Christoffersen stress of a settled column against
//! the weight it carries (and the virial theorem), the solid fraction and bulk density of
//! known lattices, the coordination number of a compressed lattice, and the normal-force
//! profile of a uniform one.

use sionne_host::arena::Arena;
use sionne_kernel::{
    Bond, Capacity, Error, ForceSlab, Params, Real, Region, Serial, Sphere, Wall, World,
};
use sionne_tests::{hooke, with_wall, Rng};

const RHO: Real = 500.0;
const G: f64 = 9.81;

/// A settled column: spheres r 35–45 mm dropped from a lattice into a 0.6 × 0.6 m box
/// periodic in x and y onto a floor, settled with contact and background damping.
mod column {
    use super::*;

    pub const L: Real = 0.6;
    pub const TOP: Real = 2.6;

    pub fn scene() -> Params {
        // kn = 2e4 N/m: the bottom pressure ~3 kPa gives ~20 N a contact, δ ≈ 1 mm ≈ R/40.
        // γn = 400 1/s: ζ ≈ 0.35 for the mean effective mass (0.07 kg).
        let mut p = with_wall(
            sionne_tests::params(hooke(2.0e4, 8.0e3, 400.0, 200.0, 0.5), 2.0e-4, 1.0),
            Wall::floor(0.0),
        );
        p.gravity = [0.0, 0.0, -G as Real];
        p.domain.hi = [L, L, TOP];
        p.domain.periodic = [true, true, false];
        p.skin = 0.02;
        p
    }

    /// 22 layers of 6 × 6 spheres at 0.1 m spacing (792 spheres, ~1 m deep when settled).
    pub fn spawn(world: &mut World<'_>) {
        let mut rng = Rng(7);
        for k in 0..22 {
            for j in 0..6 {
                for i in 0..6 {
                    let c = |m: i32| (0.05 + 0.1 * f64::from(m)) as Real;
                    let mut s =
                        Sphere::at_rest([c(i), c(j), c(k)], rng.uniform(0.035, 0.045) as Real, RHO);
                    s.velocity = [0, 1, 2].map(|_| rng.uniform(-0.2, 0.2) as Real);
                    world.spawn(s).unwrap();
                }
            }
        }
    }
}

#[test]
fn settled_column_stress_carries_the_weight_above() {
    let p = column::scene();
    let mut arena = Arena::new(Capacity::for_particles(792, 1));
    let mut world = arena.world().unwrap();
    column::spawn(&mut world);
    let n = world.len();

    // Settle. The contact dashpots damp the slowest modes of the column weakly (a
    // dashpot's damping ratio falls with the frequency of the mode), which leaves the
    // column breathing at ~1e-3 of its weight for seconds; so once it has landed (t > 1 s)
    // a background damping takes over: every 100 steps the velocities and spins are
    // scaled by 0.7 (a mass-proportional damping rate of ~18 1/s). Settled: kinetic energy
    // below 1e-9 J against ~500 J of potential energy (reached at t ≈ 2.2 s, ~1 s of
    // test time in release).
    let mut steps = 0u32;
    let mut ke = f64::INFINITY;
    while ke >= 1e-9 {
        assert!(
            steps < 40_000,
            "not settled after {steps} steps: KE {ke:e} J"
        );
        for _ in 0..100 {
            world.step(&p, &Serial).unwrap();
        }
        steps += 100;
        let (t, r) = world.kinetic_energy();
        ke = t + r;
        if steps > 5000 {
            for i in 0..n {
                let v = world.velocity(i).unwrap().map(|c| c * 0.7);
                let w = world.omega(i).unwrap().map(|c| c * 0.7);
                world.set_velocity(i, v);
                world.set_omega(i, w);
            }
        }
    }
    println!(
        "settled after {steps} steps ({:.2} s): KE {ke:.1e} J",
        world.time()
    );
    let mass = |i: usize| f64::from(world.mass(i).unwrap());
    let z = |i: usize| f64::from(world.position(i).unwrap()[2]);
    let top = (0..n).map(z).fold(0.0, f64::max);
    assert!((0.9..1.1).contains(&top), "surface at {top} m");
    let area = f64::from(column::L) * f64::from(column::L);
    let slab = |z0: f64, z1: f64| {
        world.stress(
            &p,
            Region::Box {
                lo: [0.0, 0.0, z0 as Real],
                hi: [column::L, column::L, z1 as Real],
            },
        )
    };

    // The virial theorem: over a region holding every contact (the floor contacts' points
    // lie on z = 0), V·σzz = Σ m·g·z exactly in static equilibrium. Measured 4e-6 relative
    // (the residual motion); 1e-4 bounds it.
    let (z_lo, z_hi) = (-0.1, f64::from(column::TOP));
    let all = slab(z_lo, z_hi);
    let volume = area * (z_hi - z_lo);
    let moment: f64 = (0..n).map(|i| mass(i) * G * z(i)).sum();
    let rel = all[2][2] * volume / moment - 1.0;
    println!(
        "virial: V·σzz = {:.4} N·m, Σ m g z = {moment:.4} N·m ({rel:+.1e})",
        all[2][2] * volume
    );
    assert!(rel.abs() < 1e-4, "virial: {rel:e}");

    // Slabs 0.3 m (≈ 3.7 diameters) thick, the whole periodic cross-section, centred at
    // 0.35, 0.5 and 0.65 m: the lowest starts 0.2 m (2.5 diameters) above the floor, past
    // the layering the flat floor imposes, and the highest ends 0.2 m below the surface
    // (~1.0 m), where the load is still ~20 % of the bottom's, far from the rough top
    // layer. The Love sum credits each contact's whole branch to the slab holding its
    // contact point, where the exact stress would take the part of the branch inside: the
    // difference is a sum over the contacts cut by the two slab faces, fluctuating with
    // the packing, ~1/(slab thickness). Measured: +0.3 %, +2.0 %, +1.8 % for these 0.3 m
    // slabs (f64 build: +0.7 %, −1.0 %, +0.2 %), up to 5 % for 0.2 m ones.
    for (z0, z1) in [(0.2, 0.5), (0.35, 0.65), (0.5, 0.8)] {
        let s = slab(z0, z1);
        let mid = 0.5 * (z0 + z1);
        let above: f64 = (0..n).filter(|&i| z(i) > mid).map(|i| mass(i) * G).sum();
        let expected = above / area;
        let rel = s[2][2] / expected - 1.0;
        println!(
            "z in [{z0}, {z1}]: σzz {:.1} Pa, W(z > {mid:.2})/A {expected:.1} Pa ({rel:+.3}), \
             σxx {:.1} Pa, σyy {:.1} Pa, σxz {:.1} Pa",
            s[2][2], s[0][0], s[1][1], s[0][2]
        );
        assert!(rel.abs() < 0.05, "z in [{z0}, {z1}]: σzz off by {rel:+.3}");
        // Lateral stresses: compressive and below the vertical one (K = σxx/σzz ≈ 0.7 here).
        for (axis, lateral) in [("xx", s[0][0]), ("yy", s[1][1])] {
            assert!(
                lateral > 0.0 && lateral < s[2][2],
                "z in [{z0}, {z1}]: σ{axis} = {lateral} vs σzz = {}",
                s[2][2]
            );
        }
    }

    // The profile over the whole domain sees every contact the last step saw, once.
    let stats = world.last_stats();
    let mut slabs = [ForceSlab::ZERO; 10];
    let mut scratch: Vec<Real> = vec![0.0; 10 * n];
    let counted = world
        .normal_force_profile(
            &p,
            [0.0, 0.0, z_lo as Real],
            [column::L, column::L, column::TOP],
            2,
            &mut slabs,
            &mut scratch,
        )
        .unwrap();
    assert_eq!(counted, (stats.contacts + stats.wall_contacts) as usize);
    assert_eq!(
        slabs.iter().map(|s| s.contacts as usize).sum::<usize>(),
        counted
    );
}

/// A world of fixed-radius spheres at `sites` (m), primed so that the contact tables hold
/// the touching pairs; `size` the box edge (m), periodic on every axis if `periodic`.
fn lattice<'a>(
    arena: &'a mut Arena,
    sites: &[[f64; 3]],
    radius: Real,
    size: Real,
    periodic: bool,
) -> (World<'a>, Params) {
    let mut p = sionne_tests::params(hooke(2.0e4, 8.0e3, 0.0, 0.0, 0.5), 1e-4, size);
    p.domain.periodic = [periodic; 3];
    let mut world = arena.world().unwrap();
    for s in sites {
        world
            .spawn(Sphere::at_rest(s.map(|c| c as Real), radius, RHO))
            .unwrap();
    }
    world.prime(&p, &Serial).unwrap();
    (world, p)
}

/// `n`³ cubic cells of edge `a` (m) starting at `origin`, with `basis` sites per cell
/// (fractions of the cell).
fn cubic_sites(n: usize, a: f64, origin: f64, basis: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                for b in basis {
                    let c = [i, j, k];
                    out.push([0, 1, 2].map(|d| origin + (c[d] as f64 + b[d]) * a));
                }
            }
        }
    }
    out
}

/// Solid fraction and bulk density of control spheres of radius 5·r_p centred on a 4³ grid
/// of points covering one unit cell (edge `a`) from `base`: each single value within
/// `single` of φ, the mean within `mean` of φ, and bulk density = φ·ρ alike.
fn check_control_spheres(
    world: &World<'_>,
    p: &Params,
    r: f64,
    a: f64,
    base: f64,
    phi: f64,
    single: f64,
    mean: f64,
) {
    let (mut sum_phi, mut sum_rho, mut worst) = (0.0, 0.0, 0.0f64);
    let g = 4;
    for k in 0..g {
        for j in 0..g {
            for i in 0..g {
                let c = [i, j, k].map(|m| (base + (f64::from(m) + 0.5) / f64::from(g) * a) as Real);
                let f = world.solid_fraction(p, c, (5.0 * r) as Real);
                let b = world.bulk_density(p, c, (5.0 * r) as Real);
                assert!(
                    (b / f / f64::from(RHO) - 1.0).abs() < 1e-6,
                    "at {c:?}: bulk density {b} vs φ·ρ = {}",
                    f * f64::from(RHO)
                );
                worst = worst.max((f / phi - 1.0).abs());
                sum_phi += f;
                sum_rho += b;
            }
        }
    }
    let cells = f64::from(g * g * g);
    let (mean_phi, mean_rho) = (sum_phi / cells, sum_rho / cells);
    println!(
        "φ = {phi:.5}: mean {mean_phi:.5} ({:+.1e}), worst single {worst:.4}, bulk density {mean_rho:.2} kg/m³",
        mean_phi / phi - 1.0
    );
    assert!(worst < single, "a single control sphere off by {worst}");
    assert!((mean_phi / phi - 1.0).abs() < mean, "mean φ {mean_phi}");
    let rho = phi * f64::from(RHO);
    assert!(
        (mean_rho / rho - 1.0).abs() < mean,
        "mean bulk density {mean_rho} vs {rho}"
    );
}

/// Simple cubic packing of touching spheres, φ = π/6, and face-centred cubic (a close
/// packing, the same φ as hexagonal close packing), φ = π/(3√2).
///
/// Tolerances: a control sphere of radius 5·r_p cuts the lattice at its surface, so one
/// control sphere's fraction depends on where it is centred — by up to ±2.1 % for simple
/// cubic (largest on a lattice site, +2.09 %, and on a cell centre, −2.07 %) and ±0.8 % for
/// fcc (the exact lens sums, evaluated independently of the kernel over 200 random
/// centres). Averaged over centres covering a unit cell uniformly the fraction is exactly
/// φ; the 4³-point midpoint rule used here leaves 9e-5 (sc) and 5e-4 (fcc). So each single
/// control sphere is checked against its spread and the cell average within 0.1 %.
#[test]
fn bulk_density_of_cubic_lattices() {
    let r = 0.04;
    let pi = std::f64::consts::PI;

    // Simple cubic, 10³ spheres of spacing 2r; control spheres around the middle cell.
    let a = 2.0 * r;
    let sites = cubic_sites(10, a, 0.0, &[[0.5; 3]]);
    let mut arena = Arena::new(Capacity::for_particles(sites.len(), 0));
    let (world, p) = lattice(&mut arena, &sites, r as Real, 0.8, false);
    check_control_spheres(&world, &p, r, a, 4.5 * a, pi / 6.0, 0.022, 1e-3);
    drop(world);

    // Face-centred cubic, 7³ cells of 4 spheres, nearest neighbours at 2r.
    let a = 2.0 * std::f64::consts::SQRT_2 * r;
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let sites = cubic_sites(7, a, r, &basis);
    let mut arena = Arena::new(Capacity::for_particles(sites.len(), 0));
    let (world, p) = lattice(&mut arena, &sites, r as Real, 0.82, false);
    check_control_spheres(
        &world,
        &p,
        r,
        a,
        r + 3.0 * a,
        pi / (3.0 * 2f64.sqrt()),
        0.01,
        1e-3,
    );
}

/// The lens shared by two overlapping spheres is counted once, also across a periodic side.
#[test]
fn overlapping_pair_is_counted_once() {
    let (r, d) = (0.04f64, 0.07f64);
    let pi = std::f64::consts::PI;
    let ball = 4.0 / 3.0 * pi * r * r * r;
    // Two caps of height h = (2r − d)/2.
    let h = 0.5 * (2.0 * r - d);
    let lens = 2.0 * pi * h * h * (3.0 * r - h) / 3.0;
    let control = 0.2f64;
    let vc = 4.0 / 3.0 * pi * control.powi(3);
    let tol = if std::mem::size_of::<Real>() == 8 {
        1e-12
    } else {
        1e-5
    };

    for (periodic, centre) in [(false, 0.3), (true, 0.0)] {
        let sites = [[centre - 0.5 * d, 0.3, 0.3], [centre + 0.5 * d, 0.3, 0.3]]
            .map(|s| [s[0].rem_euclid(0.6), s[1], s[2]]);
        let mut arena = Arena::new(Capacity::for_particles(2, 0));
        let mut p = sionne_tests::params(hooke(2.0e4, 8.0e3, 0.0, 0.0, 0.5), 1e-4, 0.6);
        p.domain.periodic = [periodic, false, false];
        let mut world = arena.world().unwrap();
        for s in sites {
            world
                .spawn(Sphere::at_rest(s.map(|c| c as Real), r as Real, RHO))
                .unwrap();
        }
        let c = [centre as Real, 0.3, 0.3];
        // Before the contact tables exist the lens is counted twice.
        let twice = world.solid_fraction(&p, c, control as Real) * vc;
        assert!(
            (twice / (2.0 * ball) - 1.0).abs() < tol,
            "{periodic}: {twice}"
        );
        world.prime(&p, &Serial).unwrap();
        let once = world.solid_fraction(&p, c, control as Real) * vc;
        let rel = once / (2.0 * ball - lens) - 1.0;
        assert!(rel.abs() < tol, "periodic {periodic}: {once} m³ ({rel:e})");
        let rho = world.bulk_density(&p, c, control as Real) * vc;
        assert!((rho / (f64::from(RHO) * (2.0 * ball - lens)) - 1.0).abs() < tol);
        assert_eq!(world.coordination_number(&p), 1.0);
        // Both have one contact: no load-bearing network.
        assert_eq!(world.mechanical_coordination_number(&p), 0.0);
    }
}

/// Spacing of the compressed simple cubic lattice: 1 % below the diameter.
const SC_R: f64 = 0.04;
const SC_A: f64 = 2.0 * SC_R * 0.99;
const SC_N: usize = 6;

/// A 6³ simple cubic lattice compressed 1 % in a box periodic on every axis: every sphere
/// touches its 6 neighbours with the same overlap δ = 2r − a and no surface.
fn compressed_lattice(arena: &mut Arena) -> (World<'_>, Params) {
    let sites = cubic_sites(SC_N, SC_A, 0.0, &[[0.5; 3]]);
    lattice(
        arena,
        &sites,
        SC_R as Real,
        (SC_N as f64 * SC_A) as Real,
        true,
    )
}

/// Relative tolerance of the lattice's force and stress: the overlap δ = 0.8 mm is the
/// difference of f32 positions (~0.4 m, spacing 3e-8 m), 1e-4 relative; f64 far below.
fn lattice_tol() -> f64 {
    if std::mem::size_of::<Real>() == 8 {
        1e-9
    } else {
        1e-3
    }
}

#[test]
fn compressed_simple_cubic_has_coordination_six_and_isotropic_stress() {
    let mut arena = Arena::new(Capacity::for_particles(SC_N.pow(3), 0));
    let (mut world, p) = compressed_lattice(&mut arena);
    assert_eq!(world.last_stats().contacts as usize, 3 * world.len());
    assert_eq!(world.coordination_number(&p), 6.0);
    assert_eq!(world.mechanical_coordination_number(&p), 6.0);

    // σ = kₙδ/a² on the diagonal: per particle three contacts (one per axis) of branch a
    // and force kₙδ, in a volume a³ per particle.
    let kn = 2.0e4;
    let expected = kn * (2.0 * SC_R - SC_A) / (SC_A * SC_A);
    let l = (SC_N as f64 * SC_A) as Real;
    let s = world.stress(
        &p,
        Region::Box {
            lo: [0.0; 3],
            hi: [l; 3],
        },
    );
    for i in 0..3 {
        for j in 0..3 {
            let want = if i == j { expected } else { 0.0 };
            assert!(
                (s[i][j] - want).abs() < lattice_tol() * expected,
                "σ[{i}][{j}] = {} Pa, expected {want} Pa",
                s[i][j]
            );
        }
    }
    // A region that is not a whole period: shifted by a third of a cell, still one period
    // long, it holds every contact once.
    let shift = (SC_A / 3.0) as Real;
    let shifted = world.stress(
        &p,
        Region::Box {
            lo: [shift; 3],
            hi: [l + shift; 3],
        },
    );
    assert!((shifted[1][1] / expected - 1.0).abs() < lattice_tol());
    // A degenerate region gives zeros, not NaN.
    let none = world.stress(
        &p,
        Region::Sphere {
            center: [0.2; 3],
            radius: -1.0,
        },
    );
    assert_eq!(none, [[0.0; 3]; 3]);
}

#[test]
fn mechanical_coordination_leaves_out_rattlers_and_dangling_particles() {
    // A chain of three touching spheres and one apart: C = 2, N = 4, Z = 1; the middle
    // sphere alone has two contacts: Z_m = (2C − N₁)/(N − N₀ − N₁) = (4 − 2)/(4 − 1 − 2) = 2.
    let sites = [
        [0.1, 0.3, 0.3],
        [0.178, 0.3, 0.3],
        [0.256, 0.3, 0.3],
        [0.45, 0.3, 0.3],
    ];
    let mut arena = Arena::new(Capacity::for_particles(4, 0));
    let (mut world, p) = lattice(&mut arena, &sites, 0.04, 0.6, false);
    assert_eq!(world.coordination_number(&p), 1.0);
    assert_eq!(world.mechanical_coordination_number(&p), 2.0);
}

#[test]
fn contact_forces_of_a_compressed_lattice_span_its_bonds() {
    let mut arena = Arena::new(Capacity::for_particles(SC_N.pow(3), 0));
    let (world, p) = compressed_lattice(&mut arena);
    let force = 2.0e4 * (2.0 * SC_R - SC_A);
    let l = (SC_N as f64 * SC_A) as Real;
    // The whole period: every contact once (3 per particle), each from a centre to its
    // neighbour's image one spacing away along one axis, the contact point half-way.
    let mut seen = 0;
    world.for_each_contact_force(
        &p,
        Region::Box {
            lo: [0.0; 3],
            hi: [l; 3],
        },
        |c| {
            seen += 1;
            let d: Vec<f64> = (0..3).map(|k| c.to[k] - c.from[k]).collect();
            let length = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((length / SC_A - 1.0).abs() < lattice_tol(), "{c:?}");
            for k in 0..3 {
                let mid = 0.5 * (c.from[k] + c.to[k]);
                assert!((c.point[k] - mid).abs() < 1e-6, "{c:?}");
            }
            assert!(
                (c.normal_force / force - 1.0).abs() < lattice_tol(),
                "{c:?}"
            );
        },
    );
    assert_eq!(seen, 3 * world.len());
    // A slab one layer thick (no contact plane on its faces) holds one layer's contacts.
    let mut layer = 0;
    world.for_each_contact_force(
        &p,
        Region::Box {
            lo: [0.0, 0.0, (0.25 * SC_A) as Real],
            hi: [l, l, (1.25 * SC_A) as Real],
        },
        |_| layer += 1,
    );
    assert_eq!(layer, 3 * SC_N * SC_N);
}

#[test]
fn uniform_lattice_has_the_same_force_in_every_slab() {
    let mut arena = Arena::new(Capacity::for_particles(SC_N.pow(3), 0));
    let (world, p) = compressed_lattice(&mut arena);
    let force = 2.0e4 * (2.0 * SC_R - SC_A);
    let l = SC_N as f64 * SC_A;
    // Three slabs of two layers each, from a quarter cell up so that no contact plane
    // (layer centres at (k + ½)a, layer-to-layer contacts at k·a) is on a slab face; one
    // period long, so each contact is counted once: per slab 2 layers × 72 in-layer
    // contacts + 2 planes × 36 contacts between layers.
    let lo = (0.25 * SC_A) as Real;
    let hi = (l + 0.25 * SC_A) as Real;
    let mut slabs = [ForceSlab::ZERO; 3];
    let mut scratch: Vec<Real> = vec![0.0; 3 * world.len()];
    let total = world
        .normal_force_profile(
            &p,
            [0.0, 0.0, lo],
            [l as Real, l as Real, hi],
            2,
            &mut slabs,
            &mut scratch,
        )
        .unwrap();
    assert_eq!(total, 3 * world.len());
    for (k, s) in slabs.iter().enumerate() {
        assert_eq!(s.contacts, 216, "slab {k}: {s:?}");
        for (what, v) in [("mean", s.mean), ("median", s.median), ("max", s.max)] {
            assert!(
                (v / force - 1.0).abs() < lattice_tol(),
                "slab {k}: {what} {v} N, expected {force} N"
            );
        }
        let width = (hi - lo) / 3.0;
        assert!((s.lo - (lo + k as Real * width)).abs() < 1e-6 && s.hi > s.lo);
    }

    // Errors name what to change.
    let mut small: Vec<Real> = vec![0.0; 100];
    let e = world
        .normal_force_profile(
            &p,
            [0.0, 0.0, lo],
            [l as Real, l as Real, hi],
            2,
            &mut slabs,
            &mut small,
        )
        .unwrap_err();
    assert_eq!(
        e,
        Error::StorageMismatch {
            what: "scratch",
            len: 100,
            required: 648
        }
    );
    assert!(e.to_string().contains("scratch"), "{e}");
    let e = world
        .normal_force_profile(&p, [0.0; 3], [1.0; 3], 3, &mut slabs, &mut scratch)
        .unwrap_err();
    assert_eq!(e, Error::InvalidParameter { field: "axis" });
    let e = world
        .normal_force_profile(&p, [0.0; 3], [1.0, 0.0, 1.0], 2, &mut slabs, &mut scratch)
        .unwrap_err();
    assert_eq!(e, Error::InvalidParameter { field: "region" });
    assert_eq!(
        world.normal_force_profile(&p, [0.0; 3], [1.0; 3], 2, &mut [], &mut scratch),
        Ok(0)
    );
}

/// A dilute random gas in a periodic box: averaged over control spheres centred on a grid
/// that tiles the box, the solid fraction is the box's N·V_p/L³ (the control spheres cover
/// the periodic box uniformly; with the 4³ grid the midpoint-rule error bounds it).
#[test]
fn dilute_gas_fraction_averages_to_the_box_fraction() {
    let l = 0.6f64;
    let mut rng = Rng(11);
    let mut sites: Vec<[f64; 3]> = Vec::new();
    let r = 0.03f64;
    while sites.len() < 200 {
        let s = [0, 1, 2].map(|_| rng.uniform(0.0, l));
        let clear = sites.iter().all(|q| {
            let d = [0, 1, 2].map(|k| {
                let x = (s[k] - q[k]).abs();
                x.min(l - x)
            });
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 4.0 * r * r
        });
        if clear {
            sites.push(s);
        }
    }
    let mut arena = Arena::new(Capacity::for_particles(sites.len(), 0));
    let (world, p) = lattice(&mut arena, &sites, r as Real, l as Real, true);
    let phi = sites.len() as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / l.powi(3);
    let g = 8;
    let mut sum = 0.0;
    for k in 0..g {
        for j in 0..g {
            for i in 0..g {
                let c = [i, j, k].map(|m| ((f64::from(m) + 0.5) / f64::from(g) * l) as Real);
                sum += world.solid_fraction(&p, c, (5.0 * r) as Real);
            }
        }
    }
    let mean = sum / f64::from(g * g * g);
    println!(
        "dilute gas: φ = {phi:.5}, mean over {} control spheres {mean:.5}",
        g * g * g
    );
    assert!((mean / phi - 1.0).abs() < 0.02, "{mean} vs {phi}");
}

/// A live bond is part of the stress: a bonded pair pulled apart until its spheres no longer
/// touch carries tension, σ_xx < 0, with V·σ_xx = (x₁ − x₀)·F₁ₓ exactly (F₁ the force the
/// step reported on sphere 1, the bond's alone), and counts as one contact of the profile.
#[test]
fn bond_in_tension_gives_negative_stress() {
    let r: Real = 0.04;
    let mut arena = Arena::new(Capacity {
        bonds: true,
        ..Capacity::for_particles(2, 0)
    });
    let mut world = arena.world().unwrap();
    world
        .spawn(Sphere {
            fixed: true,
            ..Sphere::at_rest([0.5, 0.5, 0.5], r, RHO)
        })
        .unwrap();
    // A hair of overlap so that the pair bonds at the start, then it separates at 0.5 m/s.
    world
        .spawn(Sphere {
            velocity: [0.5, 0.0, 0.0],
            ..Sphere::at_rest([0.5 + 2.0 * r - 1e-7, 0.5, 0.5], r, RHO)
        })
        .unwrap();
    let mut p = sionne_tests::params(hooke(6283.0, 2513.0, 0.0, 0.0, 0.5), 1e-5, 1.0);
    p.bond = Some(Bond::from_cohesion(1e6));
    world.prime(&p, &Serial).unwrap();
    for _ in 0..60 {
        world.step(&p, &Serial).unwrap();
    }
    let s = world.last_stats();
    assert_eq!((s.contacts, s.bonds), (0, 1), "{s:?}");
    let x0 = world.position(0).unwrap();
    let x1 = world.position(1).unwrap();
    let f1 = world.force(1).unwrap();
    assert!(f1[0] < 0.0, "the bond pulls sphere 1 back: {f1:?}");
    let region = Region::Box {
        lo: [0.4; 3],
        hi: [0.7; 3],
    };
    let sigma = world.stress(&p, region);
    let expected = (f64::from(x1[0]) - f64::from(x0[0])) * f64::from(f1[0]) / region.volume();
    assert!(sigma[0][0] < 0.0, "tension: σxx = {}", sigma[0][0]);
    assert!(
        (sigma[0][0] / expected - 1.0).abs() < 1e-5,
        "σxx = {} Pa, (x1 − x0)·F1/V = {expected} Pa",
        sigma[0][0]
    );
    // Without the bond law the same state has no contact at all.
    let mut no_bond = p.clone();
    no_bond.bond = None;
    assert_eq!(world.stress(&no_bond, region), [[0.0; 3]; 3]);

    let mut slabs = [ForceSlab::ZERO; 1];
    let mut scratch: [Real; 4] = [0.0; 4];
    let n = world
        .normal_force_profile(&p, [0.4; 3], [0.7; 3], 0, &mut slabs, &mut scratch)
        .unwrap();
    assert_eq!((n, slabs[0].contacts), (1, 1));
    assert!((slabs[0].median / f64::from(-f1[0]) - 1.0).abs() < 1e-5);
    assert_eq!(world.coordination_number(&p), 0.0, "not touching");
}
