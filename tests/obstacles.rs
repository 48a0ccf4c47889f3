//! The pylon scene's kernel pieces against closed forms: the prism contact (face, edge,
//! inside), wall segments, the forcing band's relaxation, the drive ramp, and the
//! pressure cells (a contact counts once, with its normal force, whichever face of the
//! wedge it is on; a static column's cell pressure equals the wall stress from the stress
//! diagnostic).

use sionne_host::arena::Arena;
use sionne_host::threads::Threads;
use sionne_kernel::{
    Capacity, ContactLaw, Forcing, PressureCell, Profile, Real, Region, Serial, Sphere, Wall, World,
};
use sionne_tests::{hooke, params, small_arena, with_wall, Rng};

const KN: Real = 1.0e4;
const DENSITY: Real = 500.0;

/// A damped hooke law (frictionless), so that loaded spheres come to rest quickly.
fn damped() -> ContactLaw {
    hooke(KN, 0.0, 200.0, 0.0, 0.0)
}

/// The wedge of a pylon: tip at (1, 1), half-angle 45°, 0.6 m wide, 0.4 m body.
fn wedge() -> Wall {
    Wall::prism(&[[1.0, 1.0], [1.3, 0.7], [1.7, 0.7], [1.7, 1.3], [1.3, 1.3]]).unwrap()
}

/// Push each sphere with a constant load until it rests; returns the world.
fn rest<'a>(
    arena: &'a mut Arena,
    p: &sionne_kernel::Params,
    spheres: &[(Sphere, [Real; 3])],
) -> World<'a> {
    let mut world = arena.world().unwrap();
    for (s, load) in spheres {
        let id = world.spawn(*s).unwrap() as usize;
        world.set_load(id, *load).expect("the storage holds loads");
    }
    world.prime(p, &Serial).unwrap();
    for _ in 0..20_000 {
        world.step(p, &Serial).unwrap();
    }
    world
}

#[test]
fn prism_face_pushes_along_its_normal_with_kn_overlap() {
    let r: Real = 0.05;
    let p = with_wall(params(damped(), 1e-4, 3.0), wedge());
    // Upper-left face from (1,1) to (1.3,1.3): outward normal (−1, 1)/√2.
    let n = [-(0.5 as Real).sqrt(), (0.5 as Real).sqrt(), 0.0];
    let foot = [1.15, 1.15, 1.0];
    let f: Real = 20.0;
    let start = [foot[0] + n[0] * r, foot[1] + n[1] * r, 1.0];
    let mut arena = small_arena(1);
    let world = rest(
        &mut arena,
        &p,
        &[(
            Sphere::at_rest(start, r, DENSITY),
            [-n[0] * f, -n[1] * f, 0.0],
        )],
    );
    let x = world.position(0).unwrap();
    let d = (x[0] - foot[0]) * n[0] + (x[1] - foot[1]) * n[1];
    let overlap = r - d;
    eprintln!("face: overlap {overlap}, expected {}", f / KN);
    assert!((overlap - f / KN).abs() < 1e-3 * f / KN);
    // It stays on the face's normal through the foot (no drift along the face).
    let along = (x[0] - foot[0]) * n[1] - (x[1] - foot[1]) * n[0];
    assert!(along.abs() < 1e-6, "drifted {along} m along the face");
}

#[test]
fn prism_edge_pushes_radially_and_once() {
    let r: Real = 0.05;
    let p = with_wall(params(damped(), 1e-4, 3.0), wedge());
    // Pressed onto the tip along +x: the contact is with the edge, normal −x.
    let f: Real = 30.0;
    let mut arena = small_arena(1);
    let world = rest(
        &mut arena,
        &p,
        &[(
            Sphere::at_rest([1.0 - r, 1.0, 1.0], r, DENSITY),
            [f, 0.0, 0.0],
        )],
    );
    let x = world.position(0).unwrap();
    let overlap = r - (1.0 - x[0]);
    eprintln!("edge: overlap {overlap}, expected {}, y {}", f / KN, x[1]);
    assert!(
        (overlap - f / KN).abs() < 1e-3 * f / KN,
        "overlap {overlap}"
    );
    assert!((x[1] - 1.0).abs() < 1e-6);
    // Its cell reads the load once: a cell on the tip.
    let area: Real = 0.008;
    let cell = PressureCell {
        wall: 0,
        center: [1.0, 1.0, 1.0],
        area,
    };
    let mut out = [0.0];
    world.cell_pressures(&p, &[cell], &mut out).unwrap();
    let expected = f64::from(f / area);
    eprintln!("edge cell: {} Pa, expected {expected} Pa", out[0]);
    assert!((out[0] - expected).abs() < 1e-3 * expected);
}

#[test]
fn a_cell_reads_the_same_whichever_face_its_footprint_is_on() {
    // One sphere pressed onto each face of the wedge at mirror positions, plus one on the
    // tip; cells centred on each contact, and one straddling the edge covering the two
    // face contacts near it.
    let r: Real = 0.02;
    let p = with_wall(params(damped(), 1e-4, 3.0), wedge());
    let h = (0.5 as Real).sqrt();
    let f: Real = 10.0;
    let s: Real = 0.03; // distance of the face contacts from the edge, along the face
    let upper_n = [-h, h, 0.0];
    let lower_n = [-h, -h, 0.0];
    let upper_foot = [1.0 + s * h, 1.0 + s * h, 1.0];
    let lower_foot = [1.0 + s * h, 1.0 - s * h, 1.0];
    let at = |foot: [Real; 3], n: [Real; 3]| [foot[0] + n[0] * r, foot[1] + n[1] * r, foot[2]];
    let push = |n: [Real; 3]| [-n[0] * f, -n[1] * f, 0.0];
    let mut arena = small_arena(2);
    let world = rest(
        &mut arena,
        &p,
        &[
            (
                Sphere::at_rest(at(upper_foot, upper_n), r, DENSITY),
                push(upper_n),
            ),
            (
                Sphere::at_rest(at(lower_foot, lower_n), r, DENSITY),
                push(lower_n),
            ),
        ],
    );
    let area: Real = 0.008; // radius 50 mm: covers both contacts from the edge
    let cells = [
        PressureCell {
            wall: 0,
            center: upper_foot,
            area: 0.001,
        },
        PressureCell {
            wall: 0,
            center: lower_foot,
            area: 0.001,
        },
        PressureCell {
            wall: 0,
            center: [1.0, 1.0, 1.0],
            area,
        },
    ];
    let mut out = [0.0; 3];
    world.cell_pressures(&p, &cells, &mut out).unwrap();
    let one = f64::from(f) / 0.001;
    eprintln!("upper {} lower {} straddling {} Pa", out[0], out[1], out[2]);
    assert!((out[0] - one).abs() < 1e-3 * one);
    // Mirror images: equal to f32 rounding of the positions.
    assert!((out[1] - out[0]).abs() < 1e-5 * one, "faces differ");
    let both = 2.0 * f64::from(f) / f64::from(area);
    assert!((out[2] - both).abs() < 1e-3 * both);
}

#[test]
fn the_upstream_face_load_is_the_streamwise_push_of_the_faces_turned_to_the_flow() {
    // Spheres at rest under known loads on each kind of face of the wedge, at heights in
    // different 1 m bands: the upper and lower wedge faces (normal (−1, ±1)/√2), the tip
    // (normal −x), the back face (+x) and a side face (+y). The face load counts the push
    // along +x of those whose normal points upstream, each in the band of its height.
    let r: Real = 0.02;
    let p = with_wall(params(damped(), 1e-4, 3.0), wedge());
    let h = (0.5 as Real).sqrt();
    let f: Real = 10.0;
    let (upper_n, lower_n) = ([-h, h, 0.0], [-h, -h, 0.0]);
    let at = |foot: [Real; 3], n: [Real; 3]| [foot[0] + n[0] * r, foot[1] + n[1] * r, foot[2]];
    let push = |n: [Real; 3], f: Real| [-n[0] * f, -n[1] * f, 0.0];
    let spheres = [
        // upper face, band 0
        (at([1.15, 1.15, 0.5], upper_n), push(upper_n, f)),
        // lower face, band 1
        (at([1.15, 0.85, 1.5], lower_n), push(lower_n, 2.0 * f)),
        // the tip, above the two bands: the whole face only
        (at([1.0, 1.0, 2.5], [-1.0, 0.0, 0.0]), [3.0 * f, 0.0, 0.0]),
        // the back face and a side face, band 0: not facing the flow
        (at([1.7, 1.0, 0.5], [1.0, 0.0, 0.0]), [-5.0 * f, 0.0, 0.0]),
        (at([1.5, 1.3, 0.5], [0.0, 1.0, 0.0]), [0.0, -6.0 * f, 0.0]),
    ];
    let spheres: Vec<(Sphere, [Real; 3])> = spheres
        .iter()
        .map(|&(x, load)| (Sphere::at_rest(x, r, DENSITY), load))
        .collect();
    // The spheres spread over 2 m of height: room for the grid over them.
    let mut capacity = Capacity::for_particles(spheres.len(), 3);
    capacity.cells = 10_000;
    let mut arena = Arena::new(capacity);
    let world = rest(&mut arena, &p, &spheres);
    let mut bands = [0.0; 2];
    let total = world
        .upstream_face_load(&p, 0, 0.0, 1.0, &mut bands)
        .unwrap();
    let f = f64::from(f);
    let h = f64::from(h);
    // A face contact pushes with the load along its normal; its x part is h of it.
    let want = [f * h, 2.0 * f * h];
    eprintln!(
        "face load {total} N, bands {bands:?} N, expected {want:?} + {} N",
        3.0 * f
    );
    for (got, want) in bands.iter().zip(want) {
        assert!((got - want).abs() < 1e-3 * want, "{bands:?} vs {want}");
    }
    let whole = want.iter().sum::<f64>() + 3.0 * f;
    assert!((total - whole).abs() < 1e-3 * whole, "{total} vs {whole}");
    // No bands: the same total; a bad band height or wall is refused.
    assert_eq!(
        world.upstream_face_load(&p, 0, 0.0, 0.0, &mut []).unwrap(),
        total
    );
    assert!(world
        .upstream_face_load(&p, 0, 0.0, 0.0, &mut bands)
        .is_err());
    assert!(world
        .upstream_face_load(&p, 1, 0.0, 1.0, &mut bands)
        .is_err());
}

#[test]
fn a_segment_acts_only_on_centres_in_its_band() {
    let r: Real = 0.05;
    let base = params(hooke(KN, 0.0, 0.0, 0.0, 0.0), 1e-4, 3.0);
    let p = with_wall(
        base,
        Wall::segment([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0]),
    );
    let mut arena = small_arena(2);
    let mut world = arena.world().unwrap();
    // Both heading for the plane x = 1 at 1 m/s; only the one in the band bounces.
    for z in [0.75, 1.25] {
        world
            .spawn(Sphere {
                velocity: [-1.0, 0.0, 0.0],
                ..Sphere::at_rest([1.2, 1.5, z], r, DENSITY)
            })
            .unwrap();
    }
    world.prime(&p, &Serial).unwrap();
    for _ in 0..4000 {
        world.step(&p, &Serial).unwrap();
    }
    let (inside, outside) = (world.velocity(0).unwrap(), world.velocity(1).unwrap());
    eprintln!("in band {inside:?}, outside {outside:?}");
    assert!(inside[0] > 0.99, "reflected elastically");
    assert!((outside[0] + 1.0).abs() < 1e-6, "passed untouched");
}

#[test]
fn a_segment_is_a_thin_plate_with_nothing_behind_it() {
    // Two segments of one end wall, the upper one 0.1 m ahead: a particle dropping from
    // the lower band into the upper one, behind the upper plate, falls freely past it.
    let r: Real = 0.03;
    let mut base = params(hooke(KN, 0.0, 0.0, 0.0, 0.0), 1e-4, 3.0);
    base.gravity = [0.0, 0.0, 9.81]; // "up" into the upper band
    let mut p = with_wall(
        base,
        Wall::segment([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0]),
    );
    p.walls
        .push(Wall::segment([1.1, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2.0]))
        .unwrap();
    let mut arena = small_arena(1);
    let mut world = arena.world().unwrap();
    world
        .spawn(Sphere::at_rest([1.05, 1.5, 0.9], r, DENSITY))
        .unwrap();
    world.prime(&p, &Serial).unwrap();
    for _ in 0..3000 {
        world.step(&p, &Serial).unwrap();
    }
    let x = world.position(0).unwrap();
    let v = world.velocity(0).unwrap();
    eprintln!("behind the upper plate: x {x:?}, v {v:?}");
    assert!(x[2] > 1.2, "it rose into the upper band");
    assert!(
        (x[0] - 1.05).abs() < 1e-6 && v[0] == 0.0,
        "untouched by the plate it is behind"
    );
}

#[test]
fn the_forcing_band_relaxes_velocities_exponentially() {
    let tau: Real = 0.05;
    let u: Real = 3.0;
    let mut p = params(hooke(KN, 0.0, 0.0, 0.0, 0.0), 1e-4, 100.0);
    p.forcing = Some(Forcing {
        x_range: [0.0, 100.0],
        profile: Profile::Shear {
            surface_velocity: u,
            height: 2.0,
        },
        relaxation_time: tau,
        vertical: false,
    });
    let mut arena = small_arena(2);
    let mut world = arena.world().unwrap();
    world
        .spawn(Sphere {
            velocity: [0.0, 1.0, 0.0],
            ..Sphere::at_rest([10.0, 10.0, 1.0], 0.05, DENSITY)
        })
        .unwrap();
    world.prime(&p, &Serial).unwrap();
    let steps = (f64::from(tau) / 1e-4).round() as usize;
    for _ in 0..steps {
        world.step(&p, &Serial).unwrap();
    }
    let v = world.velocity(0).unwrap();
    // u(z) at z = 1 (the particle hardly moves vertically): u·1/2.
    let target = 0.5 * f64::from(u);
    let decay = (-1.0f64).exp();
    let expect_x = target * (1.0 - decay);
    eprintln!("after tau: v = {v:?}, expected vx {expect_x}, vy {decay}");
    assert!((f64::from(v[0]) - expect_x).abs() < 1e-2 * expect_x);
    assert!((f64::from(v[1]) - decay).abs() < 1e-2 * decay);
    assert!(v[2] == 0.0, "vertical untouched");
}

#[test]
fn a_ramped_wall_moves_as_ut2_over_2t_then_at_u() {
    let r: Real = 0.05;
    let ramp: Real = 0.2;
    let v: Real = 2.0;
    let mut p = with_wall(
        params(hooke(KN, 0.0, 0.0, 0.0, 0.0), 1e-4, 10.0),
        Wall::plane([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]).moving([v, 0.0, 0.0]),
    );
    p.ramp_time = ramp;
    let mut arena = small_arena(1);
    let mut world = arena.world().unwrap();
    // A sphere far ahead, at rest: the wall reaches it at the predicted time.
    let x0: Real = 1.0;
    world
        .spawn(Sphere::at_rest([x0, 5.0, 5.0], r, DENSITY))
        .unwrap();
    world.prime(&p, &Serial).unwrap();
    let mut touched = None;
    for _ in 0..20_000 {
        let s = world.step(&p, &Serial).unwrap();
        if s.wall_contacts > 0 {
            touched = Some(world.time());
            break;
        }
    }
    // x(t) = v·(t − T/2) after the ramp reaches x0 − r.
    let expected = f64::from((x0 - r) / v + 0.5 * ramp);
    let t = touched.expect("the wall arrives");
    eprintln!("touched at {t} s, expected {expected} s");
    assert!((t - expected).abs() < 2e-4);
}

/// A static column of small spheres between two walls: the cell pressure at mid-height
/// equals σxx next to the wall from the stress diagnostic, within 5 %.
#[test]
fn static_column_cell_pressure_matches_the_wall_stress() {
    let r_mean = 0.010;
    let (lx, ly, lz) = (0.24, 0.6, 0.45);
    let law = ContactLaw::Linear {
        modulus: 1.0e6,
        stiffness_ratio: 2.5,
        damping_normal: 0.3,
        damping_shear: 0.3,
        mu: 0.3,
    };
    let mut p = params(law, 4e-5, 1.0);
    p.domain.lo = [0.0; 3];
    p.domain.hi = [lx as Real, ly as Real, 1.0];
    p.domain.periodic = [false, true, false];
    p.gravity = [0.0, 0.0, -9.81];
    p.skin = 0.004;
    p.dt_safety = 0.5;
    p.walls.push(Wall::floor(0.0)).unwrap();
    p.walls
        .push(Wall::plane([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]))
        .unwrap();
    p.walls
        .push(Wall::plane([lx as Real, 0.0, 0.0], [-1.0, 0.0, 0.0]))
        .unwrap();
    p.forcing = Some(Forcing {
        x_range: [Real::NEG_INFINITY, Real::INFINITY],
        profile: Profile::Plug { velocity: 0.0 },
        relaxation_time: 0.05,
        vertical: true,
    });
    // A jittered lattice at 2.2 r spacing filling the box up to lz.
    let mut rng = Rng(7);
    let pitch = 2.3 * r_mean;
    let mut spheres = Vec::new();
    let n = |len: f64| (len / pitch).floor() as usize;
    for k in 0..n(lz) {
        for j in 0..n(ly) {
            for i in 0..n(lx) {
                let c = |m: usize| (m as f64 + 0.5) * pitch;
                spheres.push(Sphere::at_rest(
                    [
                        (c(i) + rng.uniform(-0.1, 0.1) * r_mean) as Real,
                        (c(j) + rng.uniform(-0.1, 0.1) * r_mean) as Real,
                        (c(k) + rng.uniform(-0.1, 0.1) * r_mean) as Real,
                    ],
                    (r_mean * rng.uniform(0.9, 1.1)) as Real,
                    DENSITY,
                ));
            }
        }
    }
    let mut arena = Arena::new(Capacity {
        cells: 200_000,
        ..Capacity::for_particles(spheres.len(), 3)
    });
    let mut world = arena.world().unwrap();
    for s in &spheres {
        world.spawn(*s).unwrap();
    }
    let threads = Threads::new(2).unwrap();
    world.prime(&p, &threads).unwrap();
    while world.time() < 0.4 {
        world.step(&p, &threads).unwrap();
    }
    // Then without the drag, to a static state under gravity alone.
    p.forcing = None;
    while world.time() < 0.55 {
        world.step(&p, &threads).unwrap();
    }
    let top = (0..world.len())
        .map(|id| f64::from(world.position(id).unwrap()[2]))
        .fold(0.0, f64::max);
    // Cells of radius 60 mm tiling three heights on both walls; each height band's σxx
    // from wall to wall (horizontal force balance makes it the walls' normal stress; a
    // thin slab at one wall would miss the forces of the particles its boundary cuts).
    let cell_r = 0.06;
    let area = std::f64::consts::PI * cell_r * cell_r;
    let (mut cell_sum, mut stress_sum) = (0.0, 0.0);
    for frac in [0.3, 0.5, 0.7] {
        let z = frac * top;
        let mut cells = Vec::new();
        for (wall, x) in [(1u8, 0.0), (2u8, lx)] {
            for y in [0.06, 0.18, 0.30, 0.42, 0.54] {
                cells.push(PressureCell {
                    wall,
                    center: [x as Real, y as Real, z as Real],
                    area: area as Real,
                });
            }
        }
        let mut readings = vec![0.0; cells.len()];
        world.cell_pressures(&p, &cells, &mut readings).unwrap();
        let cell_mean = readings.iter().sum::<f64>() / readings.len() as f64;
        // The region reaches 0.2 mm past each wall so that the wall contacts (their
        // contact points on the walls, within f32 rounding) are inside the half-open box.
        let eps = 2e-4;
        let band = Region::Box {
            lo: [-eps as Real, 0.0, (z - cell_r) as Real],
            hi: [(lx + eps) as Real, ly as Real, (z + cell_r) as Real],
        };
        let stress = world.stress(&p, band)[0][0];
        eprintln!("z {z:.3} m: cells mean {cell_mean:.1} Pa, sigma_xx {stress:.1} Pa");
        cell_sum += cell_mean;
        stress_sum += stress;
    }
    let (cell_mean, stress) = (cell_sum / 3.0, stress_sum / 3.0);
    eprintln!("column top {top:.3} m: cells {cell_mean:.1} Pa, wall stress {stress:.1} Pa");
    assert!(stress > 0.0);
    assert!(
        (cell_mean - stress).abs() < 0.05 * stress,
        "cell {cell_mean} Pa vs wall stress {stress} Pa"
    );
}
