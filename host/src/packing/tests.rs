use super::super::scene::{self, ContactSpec, DomainSpec, RunSpec, Scene, SceneError, WallSpec};

/// A plain scene from TOML `text`, as the scene loader reads one.
fn parse(text: &str, origin: &str, base: &Path) -> Result<Scene, SceneError> {
    scene::parse_plain(&scene::root_table(text, origin, base)?, origin, text, base)
}
use super::rng::*;
use super::*;
use std::path::PathBuf;

fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("sionne-packing-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

fn spec() -> GenerateSpec {
    GenerateSpec {
        seed: 1,
        lo: [0.0; 3],
        hi: [0.8, 0.8, 1.0],
        radius_mean: 0.040,
        radius_std: 0.004,
        radius_min: 0.032,
        radius_max: 0.048,
        count: None,
    }
}

fn scene_with(source: ParticleSource, periodic: [bool; 3], walls: Vec<WallSpec>) -> Scene {
    Scene {
        origin: "t.toml".to_owned(),
        domain: DomainSpec {
            lo: [0.0; 3],
            hi: [0.8, 0.8, 1.0],
            periodic,
            floor: !periodic[2],
        },
        particles: scene::ParticleSpec {
            source,
            density: 500.0,
            fixed_types: Vec::new(),
        },
        contact: ContactSpec::Hooke {
            kn: 1.0,
            kt: 1.0,
            gamma_n: 0.0,
            gamma_t: 0.0,
            mu: 0.5,
        },
        run: RunSpec {
            dt: 1e-4,
            gravity: [0.0, 0.0, -9.81],
            steps: None,
            duration: None,
            skin_ratio: 0.4,
            dt_safety: 0.2,
            max_overlap_ratio: 0.5,
            overlap: crate::scene::OverlapSpec::Stop,
            pairs_per_particle: None,
        },
        walls,
        bond: None,
        source_text: String::new(),
        tiling: None,
    }
}

fn particle(position: [f64; 3], radius: f64) -> ParticleInit {
    ParticleInit {
        position,
        radius,
        density: None,
        kind: 1,
        velocity: [0.0; 3],
        omega: [0.0; 3],
    }
}

/// FNV-1a over every bit of the particles.
fn fingerprint(particles: &[ParticleInit]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    for p in particles {
        let words = p
            .position
            .iter()
            .chain(&p.velocity)
            .chain(&p.omega)
            .map(|x| x.to_bits())
            .chain([
                p.radius.to_bits(),
                p.density.map_or(0, f64::to_bits),
                u64::from(p.kind),
            ]);
        for w in words {
            for b in w.to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// Brute-force check that no two spheres overlap, with minimum images on periodic axes.
fn assert_no_overlap(particles: &[ParticleInit], lo: [f64; 3], hi: [f64; 3], periodic: [bool; 3]) {
    for (i, a) in particles.iter().enumerate() {
        for (j, b) in particles.iter().enumerate().skip(i + 1) {
            let mut d2 = 0.0;
            for k in 0..3 {
                let mut d = (a.position[k] - b.position[k]).abs();
                if periodic[k] {
                    d = d.min(hi[k] - lo[k] - d);
                }
                d2 += d * d;
            }
            let rr = a.radius + b.radius;
            assert!(d2 > rr * rr, "particles {} and {} overlap", i + 1, j + 1);
        }
    }
}

#[test]
fn prng_reference_vectors() {
    // SplitMix64 reference outputs for seed 1234567.
    let mut sm = 1_234_567_u64;
    let got: Vec<u64> = (0..3).map(|_| splitmix64(&mut sm)).collect();
    assert_eq!(
        got,
        [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423
        ]
    );
    // xoshiro256** from state [1, 2, 3, 4].
    let mut r = Rng { s: [1, 2, 3, 4] };
    let got: Vec<u64> = (0..4).map(|_| r.next_u64()).collect();
    assert_eq!(got, [11_520, 0, 1_509_978_240, 1_215_971_899_390_074_240]);
}

#[test]
fn portable_ln_matches_std() {
    let mut x = 1e-310_f64;
    while x < 1e300 {
        let (a, b) = (ln(x), x.ln());
        assert!(
            (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0),
            "ln({x}) = {a}, std {b}"
        );
        x *= 1.37;
    }
    for x in [
        1.0,
        0.5,
        2.0,
        std::f64::consts::SQRT_2,
        0.999_999,
        1.000_001,
        0.7,
    ] {
        assert!((ln(x) - x.ln()).abs() <= 2.0 * f64::EPSILON, "ln({x})");
    }
    assert_eq!(ln(1.0), 0.0);
}

#[test]
fn normal_has_right_moments() {
    let mut r = Rng::new(42);
    let n = 200_000;
    let (mut m1, mut m2) = (0.0, 0.0);
    for _ in 0..n {
        let z = r.normal();
        m1 += z;
        m2 += z * z;
    }
    let mean = m1 / f64::from(n);
    let var = m2 / f64::from(n) - mean * mean;
    assert!(mean.abs() < 0.01, "mean {mean}");
    assert!((var - 1.0).abs() < 0.02, "variance {var}");
}

#[test]
fn generator_is_deterministic_ordered_and_non_overlapping() {
    let s = spec();
    let a = generate(&s).expect("generates");
    let b = generate(&s).expect("generates");
    assert_eq!(fingerprint(&a), fingerprint(&b));
    // 0.8 / 0.1008 -> 7 cells in x and y, 1.0 / 0.1008 -> 9 in z.
    assert_eq!(a.len(), 7 * 7 * 9);
    // Golden value: the same bits on every platform and every build.
    assert_eq!(
        fingerprint(&a),
        GOLDEN_BED_SMALL,
        "generator output changed"
    );
    let other = generate(&GenerateSpec {
        seed: 2,
        ..s.clone()
    })
    .expect("generates");
    assert_ne!(fingerprint(&a), fingerprint(&other));

    for p in &a {
        assert!((s.radius_min..=s.radius_max).contains(&p.radius));
        for k in 0..3 {
            assert!(p.position[k] - p.radius > s.lo[k] && p.position[k] + p.radius < s.hi[k]);
        }
        assert_eq!(
            (p.kind, p.density, p.velocity, p.omega),
            (1, None, [0.0; 3], [0.0; 3])
        );
    }
    assert_no_overlap(&a, s.lo, s.hi, [true; 3]);
    // Ordered by z layer, then y, then x.
    let cell = [0.8 / 7.0, 0.8 / 7.0, 1.0 / 9.0];
    let site = |p: &ParticleInit| {
        let c = |k: usize| ((p.position[k] - s.lo[k]) / cell[k]).floor();
        (c(2), c(1), c(0))
    };
    assert!(a.windows(2).all(|w| site(&w[0]) < site(&w[1])));
    let mean = a.iter().map(|p| p.radius).sum::<f64>() / a.len() as f64;
    assert!((mean - 0.040).abs() < 0.001, "mean radius {mean}");
}

/// Fingerprint of `generate(&spec())`; update only on a deliberate format change.
const GOLDEN_BED_SMALL: u64 = 8_826_576_246_945_932_457;

#[test]
fn generator_count_takes_lowest_sites_first() {
    let s = spec();
    let all = generate(&s).expect("generates");
    let some = generate(&GenerateSpec {
        count: Some(60),
        ..s.clone()
    })
    .expect("generates");
    assert_eq!(some.len(), 60);
    assert_eq!(some[..], all[..60]);
    // A layer holds 49: the 60 lowest fill the first layer and start the second.
    assert!(some[..49].iter().all(|p| p.position[2] < 1.0 / 9.0));
    assert!(some[49..].iter().all(|p| p.position[2] > 1.0 / 9.0));
    let huge = generate(&GenerateSpec {
        count: Some(1_000_000),
        ..s
    })
    .expect("generates");
    assert_eq!(huge.len(), all.len());
}

#[test]
fn generator_edge_cases() {
    let s = spec();
    let fixed = GenerateSpec {
        radius_std: 0.0,
        radius_mean: 0.04,
        ..s.clone()
    };
    assert!(generate(&fixed)
        .expect("generates")
        .iter()
        .all(|p| p.radius == 0.04));
    let narrow = GenerateSpec {
        radius_min: 0.04,
        radius_max: 0.04,
        ..s.clone()
    };
    assert!(generate(&narrow)
        .expect("generates")
        .iter()
        .all(|p| p.radius == 0.04));
    let wide = GenerateSpec {
        radius_min: 0.01,
        radius_max: 0.06,
        radius_std: 0.02,
        ..s.clone()
    };
    let w = generate(&wide).expect("generates");
    assert_no_overlap(&w, s.lo, s.hi, [true; 3]);
    let e = generate(&GenerateSpec {
        hi: [0.8, 0.05, 1.0],
        ..s.clone()
    })
    .expect_err("too thin");
    assert!(
        matches!(e, GenerateError::RegionTooSmall { axis: "y", .. })
            && e.to_string().contains("along y holds no lattice cell"),
        "{e}"
    );
    let e = generate(&GenerateSpec {
        hi: [1e4, 1e4, 1e4],
        ..s.clone()
    })
    .expect_err("too many");
    assert!(matches!(e, GenerateError::TooMany { .. }), "{e}");
    assert!(e.to_string().contains("would generate"), "{e}");
    generate(&GenerateSpec {
        hi: [1e4, 1e4, 1e4],
        count: Some(10),
        ..s.clone()
    })
    .expect("count caps a huge region");
    let e = generate(&GenerateSpec {
        radius_min: 0.05,
        ..s
    })
    .expect_err("min > max");
    assert!(matches!(e, GenerateError::RadiusBounds { .. }), "{e}");
    assert!(e.to_string().contains("radius_min"), "{e}");
}

#[test]
fn load_particles_generates_and_validates() {
    let scene = scene_with(
        ParticleSource::Generate(spec()),
        [true, true, false],
        Vec::new(),
    );
    let p = load_particles(&scene).expect("loads");
    assert_eq!(p.len(), 441);
    // A wall through the lattice: the generated particle behind it is named.
    let wall = WallSpec {
        point: [0.0, 0.0, 0.5],
        normal: [0.0, 0.0, -1.0],
        velocity: [0.0; 3],
    };
    let scene = scene_with(
        ParticleSource::Generate(spec()),
        [true, true, false],
        vec![wall],
    );
    let e = load_particles(&scene).expect_err("behind the wall").0;
    assert!(
        e.starts_with("t.toml: [particles.generate]: particle ")
            && e.contains("penetrates [[wall]] #1 by more than its radius"),
        "{e}"
    );
}

#[test]
fn validate_particles_messages() {
    let scene = scene_with(
        ParticleSource::Generate(spec()),
        [true, true, false],
        vec![WallSpec {
            point: [0.1, 0.0, 0.0],
            normal: [1.0, 0.0, 0.0],
            velocity: [0.0; 3],
        }],
    );
    // Periodic axes must not be checked; x is periodic here but the wall is only for the test.
    let ok = particle([0.5, 1.5, 0.5], 0.04);
    validate_particles(&scene, &[ok]).expect("periodic y may be outside");
    let cases: [(ParticleInit, &str); 7] = [
        (
            particle([0.5, 0.5, 0.5], 0.0),
            "t.toml: particle 2: radius must be > 0, found 0",
        ),
        (particle([0.5, 0.5, 0.5], -1.0), "radius must be > 0"),
        (particle([0.5, 0.5, f64::NAN], 0.04), "position"),
        (
            particle([0.5, 0.5, -0.01], 0.04),
            "t.toml: particle 2: penetrates the floor by more than its radius",
        ),
        (
            particle([0.5, 0.5, 1.2], 0.04),
            "outside the domain: z = 1.2 not in [0, 1]",
        ),
        (
            particle([0.05, 0.5, 0.5], 0.04),
            "penetrates [[wall]] #1 by more than its radius",
        ),
        (
            ParticleInit {
                density: Some(0.0),
                ..ok
            },
            "density must be > 0",
        ),
    ];
    for (p, msg) in cases {
        let e = validate_particles(&scene, &[ok, p]).expect_err(msg).0;
        assert!(e.contains(msg), "{e:?} lacks {msg:?}");
        assert!(e.starts_with("t.toml: particle 2: "), "{e}");
    }
    let e = validate_particles(&scene, &[ParticleInit { kind: 0, ..ok }])
        .expect_err("type 0")
        .0;
    assert!(e.contains("atom type must be >= 1"), "{e}");
    let e = validate_particles(
        &scene,
        &[ParticleInit {
            velocity: [f64::INFINITY, 0.0, 0.0],
            ..ok
        }],
    )
    .expect_err("inf")
    .0;
    assert!(e.contains("velocity"), "{e}");
    let e = validate_particles(&scene, &[]).expect_err("empty").0;
    assert_eq!(e, "t.toml: no particles");
    // Non-periodic x: outside is an error.
    let scene = scene_with(
        ParticleSource::Generate(spec()),
        [false, true, false],
        Vec::new(),
    );
    let e = validate_particles(&scene, &[particle([-0.1, 0.5, 0.5], 0.04)])
        .expect_err("x")
        .0;
    assert!(
        e.contains("outside the domain: x = -0.1 not in [0, 0.8]"),
        "{e}"
    );
}

#[test]
fn csv_reads_columns_by_name() {
    let text = "# comment\n\nr , z,y,x,vx,vy,vz,type,density\n0.04,0.5,0.4,0.3,1,2,3,2,450\n\n# more\n0.03,0.6,0.5,0.4,0,0,-1,1,500\n";
    let (p, lines) = parse_csv(text, "p.csv", 0).expect("parses");
    assert_eq!(lines, [4, 7]);
    assert_eq!(
        p[0],
        ParticleInit {
            position: [0.3, 0.4, 0.5],
            radius: 0.04,
            density: Some(450.0),
            kind: 2,
            velocity: [1.0, 2.0, 3.0],
            omega: [0.0; 3],
        }
    );
    assert_eq!(p[1].velocity, [0.0, 0.0, -1.0]);
    let (p, _) = parse_csv("x,y,z,r,wx,wy,wz\r\n1,2,3,0.1,4,5,6\r\n", "p.csv", 0).expect("crlf");
    assert_eq!(
        (p[0].omega, p[0].density, p[0].kind),
        ([4.0, 5.0, 6.0], None, 1)
    );
}

#[test]
fn csv_errors_name_line_and_column() {
    let cases = [
        ("", "p.csv: empty file"),
        (
            "0.1,0.2,0.3,0.04\n",
            "p.csv: line 1: unknown column '0.1' (the first line must be a header",
        ),
        ("x,y,z\n", "p.csv: line 1: header lacks column 'r'"),
        ("x,y,z,r,x\n", "p.csv: line 1: duplicate column 'x'"),
        (
            "x,y,z,r,vx\n",
            "p.csv: line 1: columns vx,vy,vz must be given together",
        ),
        ("x,y,z,r,radius\n", "p.csv: line 1: unknown column 'radius'"),
        (
            "x,y,z,r\n1,2,3,0.1\n1,2,3\n",
            "p.csv: line 3: expected 4 fields, found 3",
        ),
        (
            "x,y,z,r\n# c\n1,2,abc,0.1\n",
            "p.csv: line 3: column 'z': not a number: 'abc'",
        ),
        (
            "x,y,z,r\n1,2,3,inf\n",
            "p.csv: line 2: column 'r': not finite: 'inf'",
        ),
        (
            "x,y,z,r,type\n1,2,3,0.1,0\n",
            "p.csv: line 2: column 'type': not an atom type",
        ),
        (
            "x,y,z,r,type\n1,2,3,0.1,1.5\n",
            "p.csv: line 2: column 'type'",
        ),
        (
            "x,y,z,r,density\n1,2,3,0.1,\n",
            "p.csv: line 2: column 'density': not a number: ''",
        ),
    ];
    for (text, msg) in cases {
        let e = parse_csv(text, "p.csv", 0).expect_err(msg).0;
        assert!(e.starts_with(msg), "{e:?} does not start with {msg:?}");
        assert!(!e.contains('\n'));
    }
}

const LAMMPS: &str =
    "LAMMPS data file via write_data, version 2 Aug 2023, timestep = 5000, units = si

3 atoms
2 atom types

0 2.4 xlo xhi
0 2.4 ylo yhi
0 4.27 zlo zhi

Atoms # sphere

3 1 0.08 500 1.0 1.1 0.04 0 0 0
1 2 0.09 510 0.2 0.3 0.045 1 -1 0
2 1 0.07 500 0.5 0.6 0.5 0 0 0

Velocities

2 0.1 0.2 0.3 0.4 0.5 0.6
1 -1 0 0 0 0 1e-3
3 0 0 -0.5 0 0 0
";

#[test]
fn lammps_reads_atoms_and_velocities_sorted_by_id() {
    let (p, labels) = parse_lammps_data(LAMMPS, "bed.data").expect("parses");
    assert_eq!(labels, [(1, 13), (2, 14), (3, 12)]);
    assert_eq!(
        p[0],
        ParticleInit {
            position: [0.2, 0.3, 0.045],
            radius: 0.045,
            density: Some(510.0),
            kind: 2,
            velocity: [-1.0, 0.0, 0.0],
            omega: [0.0, 0.0, 1e-3],
        }
    );
    assert_eq!(p[1].velocity, [0.1, 0.2, 0.3]);
    assert_eq!(p[1].omega, [0.4, 0.5, 0.6]);
    assert_eq!(p[2].velocity, [0.0, 0.0, -0.5]);
    // LIGGGHTS style: no image flags, granular comment, Masses/Pair Coeffs skipped.
    let liggghts =
        "title\n2 atoms\n1 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n0 0 0 xy xz yz\n\
                        Masses\n\n1 1\n\nPair Coeffs # gran\n\n1 1\n\nAtoms # granular\n\n\
                        2 1 0.1 500 0.5 0.5 0.5\n1 1 0.1 500 0.2 0.2 0.2 # comment\n";
    let (p, _) = parse_lammps_data(liggghts, "g.data").expect("parses");
    assert_eq!(p.len(), 2);
    assert_eq!(p[0].position, [0.2, 0.2, 0.2]);
    assert_eq!(p[0].velocity, [0.0; 3]);
}

#[test]
fn lammps_errors_name_lines() {
    let edit = |from: &str, to: &str| {
        assert!(LAMMPS.contains(from), "test bug: {from}");
        LAMMPS.replacen(from, to, 1)
    };
    let cases = [
            (edit("3 atoms", "4 atoms"), "bed.data: the header says 4 atoms but the Atoms section has 3"),
            (edit("3 atoms", "3.5 atoms"), "bed.data: line 3: atom count is not an integer: '3.5'"),
            (edit("0 2.4 ylo", "3 2.4 ylo"), "bed.data: line 7: box bound ylo = 3 is not below yhi = 2.4"),
            (edit("Atoms # sphere", "Atoms # atomic"), "bed.data: line 10: Atoms style 'atomic' is not supported"),
            (edit("3 1 0.08 500 1.0 1.1 0.04 0 0 0", "3 1 0.08 500 1.0 1.1"), "bed.data: line 12: expected 7 or 10 columns"),
            (edit("3 1 0.08 500 1.0 1.1 0.04", "3 1 0.08 500 1.0 1.1 z"), "bed.data: line 12: column 'z': not a number: 'z'"),
            (edit("3 1 0.08 500 1.0 1.1 0.04 0 0 0", "3 1 0.08 500 1.0 1.1 0.04 0 0.5 0"), "bed.data: line 12: column 'iy': not an image flag"),
            (edit("3 1 0.08", "3 3 0.08"), "bed.data: line 12: column 'type': type 3 exceeds the header's 2 atom types"),
            (edit("3 1 0.08", "0 1 0.08"), "bed.data: line 12: column 'id': not an atom id"),
            (edit("2 1 0.07", "1 1 0.07"), "bed.data: line 14: atom id 1 appears twice (first on line 13)"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "2 0.1 0.2 0.3"), "bed.data: line 18: expected 7 columns (id vx vy vz wx wy wz), found 4"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "2 0.1 0.2 0.3 0.4 0.5 nan"), "bed.data: line 18: column 'wz': not finite"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "7 0.1 0.2 0.3 0.4 0.5 0.6"), "bed.data: line 18: velocity for atom id 7, which is not in the Atoms section"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "1 0.1 0.2 0.3 0.4 0.5 0.6"), "bed.data: line 19: velocity of atom id 1 given twice (first on line 18)"),
            (edit("3 0 0 -0.5 0 0 0\n", ""), "bed.data: the Velocities section has 2 lines for 3 atoms"),
            (edit("Velocities", "Velocity"), "bed.data: line 16: unknown section or header line 'Velocity'"),
            (edit("Atoms # sphere", "Bonds"), "bed.data: no Atoms section"),
            (edit("2 1 0.07", "\nAtoms\n\n2 1 0.07"), "bed.data: line 15: second Atoms section"),
            ("x,y,z,r\n0.1,0.2,0.3,0.04\n".to_owned(), "bed.data: no Atoms section (is this a LAMMPS data file? CSV files need the .csv extension)"),
            ("t\n0 1 xlo xhi\n0.5 0 0 xy xz yz\n".to_owned(), "bed.data: line 3: triclinic boxes are not supported"),
        ];
    for (text, msg) in cases {
        let e = parse_lammps_data(&text, "bed.data").expect_err(msg).0;
        assert!(e.starts_with(msg), "{e:?} does not start with {msg:?}");
        assert!(!e.contains('\n'));
    }
}

#[test]
fn lammps_round_trip_is_bit_exact() {
    let mut p = generate(&GenerateSpec {
        count: Some(50),
        ..spec()
    })
    .expect("generates");
    let mut r = Rng::new(9);
    for (i, q) in p.iter_mut().enumerate() {
        q.density = Some(400.0 + 200.0 * r.uniform());
        q.kind = [1, 2, 3][i % 3];
        q.velocity = [r.normal(), r.normal(), -r.uniform()];
        q.omega = [r.normal() * 1e-7, r.normal() * 1e20, 0.0];
    }
    p[0].velocity = [-0.0, 1e-300, 5e-324];
    p[1].position = [1.234_567_890_123_456_7e-17, 0.1 + 0.2, 1.0 / 3.0];
    p[2].radius = 0.048 * (1.0 - f64::EPSILON);
    let domain = DomainSpec {
        lo: [0.0, -0.1, 0.0],
        hi: [0.8, 0.8, 1.0],
        periodic: [true; 3],
        floor: false,
    };
    let dir = temp_dir("roundtrip");
    let file = dir.join("state.data");
    write_lammps_data(&file, &domain, &p).expect("writes");
    let (back, _) = read_packing(&file, None).expect("reads back");
    assert_eq!(back.len(), p.len());
    assert_eq!(fingerprint(&back), fingerprint(&p));
    assert_eq!(back[0].velocity[0].to_bits(), (-0.0_f64).to_bits());
    let text = std::fs::read_to_string(&file).expect("read");
    assert!(text.contains("\n50 atoms\n3 atom types\n"), "{text}");
    assert!(
        text.contains("\n0 0.8 xlo xhi\n-0.1 0.8 ylo yhi\n"),
        "{text}"
    );
    assert!(text.contains("Atoms # sphere") && text.contains("\nVelocities\n"));

    // Particles without density or with type 0 cannot be written.
    let e = write_lammps_data(&file, &domain, &[particle([0.1; 3], 0.04)]).expect_err("no density");
    assert!(e.to_string().contains("particle 1: no density"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn packing_files_load_through_the_scene() {
    let dir = temp_dir("files");
    std::fs::write(dir.join("bed.data"), LAMMPS).expect("write");
    std::fs::write(dir.join("p.CSV"), "x,y,z,r\n1,1,1,0.04\n1,1,-3,0.04\n").expect("write");
    let scene_text = |packing: &str| {
        format!(
                "[domain]\nlo = [0, 0, 0]\nhi = [2.4, 2.4, 4.27]\nperiodic = [true, true, false]\nfloor = true\n\
                 [particles]\npacking = '{packing}'\n[contact]\nlaw = 'hooke'\nkn = 1\ngamma_n = 0\nmu = 0.5\n[run]\ndt = 1e-4\n"
            )
    };
    let scene = parse(&scene_text("bed.data"), "s.toml", &dir).expect("scene");
    let p = load_particles(&scene).expect("particles");
    assert_eq!(p.len(), 3);
    assert_eq!(p[2].velocity, [0.0, 0.0, -0.5]);
    let scene = parse(&scene_text("p.CSV"), "s.toml", &dir).expect("scene");
    let e = load_particles(&scene).expect_err("below the floor").0;
    let csv = dir.join("p.CSV").display().to_string();
    assert!(
        e.starts_with(&format!("{csv}: line 3: penetrates the floor")),
        "{e}"
    );
    // A LAMMPS particle is named by atom id and line.
    std::fs::write(
        dir.join("bed.data"),
        LAMMPS.replace("1 2 0.09 510 0.2 0.3 0.045", "1 2 0 510 0.2 0.3 0.045"),
    )
    .expect("write");
    let scene = parse(&scene_text("bed.data"), "s.toml", &dir).expect("scene");
    let e = load_particles(&scene).expect_err("zero diameter").0;
    let data = dir.join("bed.data").display().to_string();
    assert_eq!(
        e,
        format!("{data}: atom 1 (line 13): radius must be > 0, found 0")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
