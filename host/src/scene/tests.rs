use super::*;
use std::path::PathBuf;

/// The example of the brief, verbatim.
const EXAMPLE: &str = r#"
[domain]
lo = [0.0, 0.0, 0.0]
hi = [2.4, 2.4, 4.27]
periodic = [true, true, false]
floor = true                      # frictional plane at z = lo.z, same contact law

[particles]
packing = "bed_settled.data"      # LAMMPS/LIGGGHTS data file, or CSV x,y,z,r  (path relative to the scene file)
density = 500.0                   # kg/m3, used when the packing has none

[contact]
law = "hooke"                     # LAMMPS gran/hooke/history semantics
kn = 6283.0                       # N/m
kt = 2513.0                       # N/m
gamma_n = 20.0                    # 1/s, times the effective mass
gamma_t = 10.0                    # 1/s
mu = 0.5

[run]
dt = 1.0e-4
gravity = [0.0, 0.0, -9.81]
"#;

/// A generated-packing scene to derive error cases from.
const GEN: &str = r"
[domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0, 1.0, 2.0]
periodic = [true, true, false]
floor = true

[particles]
density = 500

[particles.generate]
seed = 7

[contact]
law = 'hooke'
kn = 6283
kt = 2513
gamma_n = 20
gamma_t = 10
mu = 0.5

[run]
dt = 1e-4
";

/// A fresh temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sionne-scene-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// A plain scene from TOML `text` (its `base` merged), as the scene loader reads one.
fn parse(text: &str, origin: &str, base: &Path) -> Result<Scene, SceneError> {
    parse_plain(&root_table(text, origin, base)?, origin, text, base)
}

fn parse_gen(text: &str) -> Result<Scene, SceneError> {
    parse(text, "t.toml", Path::new("."))
}

/// `GEN` with `from` replaced by `to`; panics if `from` is not there.
fn edit(from: &str, to: &str) -> String {
    assert!(GEN.contains(from), "test bug: {from:?} not in GEN");
    GEN.replacen(from, to, 1)
}

/// Parse `text` and return the error message, asserting it is one line.
fn error_of(text: &str) -> String {
    let e = parse_gen(text).expect_err("expected an error").0;
    assert!(!e.contains('\n'), "multi-line error: {e}");
    assert!(e.starts_with("t.toml"), "error does not name the file: {e}");
    e
}

fn assert_err(text: &str, parts: &[&str]) {
    let e = error_of(text);
    for p in parts {
        assert!(e.contains(p), "error {e:?} lacks {p:?}");
    }
}

#[test]
fn example_parses() {
    let dir = temp_dir("example");
    std::fs::write(dir.join("bed_settled.data"), "dummy\n").expect("write");
    let s = parse(EXAMPLE, "ex.toml", &dir).expect("example parses");
    assert_eq!(s.domain.lo, [0.0, 0.0, 0.0]);
    assert_eq!(s.domain.hi, [2.4, 2.4, 4.27]);
    assert_eq!(s.domain.periodic, [true, true, false]);
    assert!(s.domain.floor);
    let ParticleSource::Packing(p) = &s.particles.source else {
        panic!("expected a packing");
    };
    assert!(p.is_absolute());
    assert!(p.ends_with("bed_settled.data"));
    assert_eq!(s.particles.density, 500.0);
    assert!(s.particles.fixed_types.is_empty());
    assert_eq!(
        s.contact,
        ContactSpec::Hooke {
            kn: 6283.0,
            kt: 2513.0,
            gamma_n: 20.0,
            gamma_t: 10.0,
            mu: 0.5
        }
    );
    assert_eq!(s.run.dt, 1.0e-4);
    assert_eq!(s.run.gravity, [0.0, 0.0, -9.81]);
    assert_eq!(s.run.steps, None);
    assert_eq!(s.run.duration, None);
    assert_eq!(s.run.skin_ratio, 0.4);
    assert_eq!(s.run.dt_safety, 0.2);
    assert_eq!(s.run.max_overlap_ratio, 0.5);
    assert!(s.walls.is_empty());
    assert_eq!(s.source_text, EXAMPLE);
    assert_eq!(s.origin, "ex.toml");

    // The shipped copy of the example parses the same way.
    let shipped = include_str!("../../scenes/bed-settled.toml");
    let t = parse(shipped, "ex.toml", &dir).expect("shipped example parses");
    assert_eq!((t.domain, t.contact, t.run), (s.domain, s.contact, s.run));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn example_missing_packing_names_path() {
    let dir = temp_dir("missing");
    let e = parse(EXAMPLE, "ex.toml", &dir).expect_err("no file").0;
    assert!(
        e.starts_with("ex.toml: [particles] packing: file not found: "),
        "{e}"
    );
    assert!(
        e.contains(&dir.join("bed_settled.data").display().to_string()),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn defaults_and_integers() {
    let s = parse_gen(GEN).expect("parses");
    let ParticleSource::Generate(g) = &s.particles.source else {
        panic!("expected a generator");
    };
    assert_eq!(
        *g,
        GenerateSpec {
            seed: 7,
            lo: [0.0; 3],
            hi: [1.0, 1.0, 2.0],
            radius_mean: 0.040,
            radius_std: 0.004,
            radius_min: 0.032,
            radius_max: 0.048,
            count: None,
        }
    );
    assert_eq!(s.particles.density, 500.0);
    assert_eq!(
        s.contact,
        ContactSpec::Hooke {
            kn: 6283.0,
            kt: 2513.0,
            gamma_n: 20.0,
            gamma_t: 10.0,
            mu: 0.5
        }
    );
    // LAMMPS NULL defaults for kt and gamma_t.
    let s = parse_gen(&edit(
        "kt = 2513\ngamma_n = 20\ngamma_t = 10\n",
        "gamma_n = 20\n",
    ))
    .expect("parses");
    assert_eq!(
        s.contact,
        ContactSpec::Hooke {
            kn: 6283.0,
            kt: 6283.0 * 2.0 / 7.0,
            gamma_n: 20.0,
            gamma_t: 10.0,
            mu: 0.5
        }
    );
}

#[test]
fn extensions_parse() {
    let text = edit("seed = 7", "seed = 3\nlo = [0, 0, 0.5]\nhi = [1, 1, 1.5]\nradius_mean = 0.05\nradius_std = 0\nradius_min = 0.05\nradius_max = 0.05\ncount = 10")
            .replace("density = 500", "density = 400\nfixed_types = [2, 3]")
            .replace("dt = 1e-4", "dt = 1e-4\nsteps = 10\nskin_ratio = 0.3\ndt_safety = 0.1\nmax_overlap_ratio = 1")
            + "\n[[wall]]\npoint = [0, 0, 2]\nnormal = [0, 0, -2]\nvelocity = [1, 0, 0]\n";
    let s = parse_gen(&text).expect("parses");
    assert_eq!(s.particles.density, 400.0);
    assert_eq!(s.particles.fixed_types, vec![2, 3]);
    let ParticleSource::Generate(g) = &s.particles.source else {
        panic!("expected a generator");
    };
    assert_eq!(g.seed, 3);
    assert_eq!(g.lo, [0.0, 0.0, 0.5]);
    assert_eq!(g.count, Some(10));
    assert_eq!(g.radius_std, 0.0);
    assert_eq!(s.run.steps, Some(10));
    assert_eq!(s.run.skin_ratio, 0.3);
    assert_eq!(s.run.dt_safety, 0.1);
    assert_eq!(s.run.max_overlap_ratio, 1.0);
    assert_eq!(
        s.walls,
        vec![WallSpec {
            point: [0.0, 0.0, 2.0],
            normal: [0.0, 0.0, -1.0],
            velocity: [1.0, 0.0, 0.0],
        }]
    );

    let linear = edit(
        "law = 'hooke'\nkn = 6283\nkt = 2513\ngamma_n = 20\ngamma_t = 10\n",
        "law = \"linear\"\nmodulus = 1e5\n",
    );
    let s = parse_gen(&linear).expect("parses");
    assert_eq!(
        s.contact,
        ContactSpec::Linear {
            modulus: 1e5,
            stiffness_ratio: 2.5,
            damping_normal: 0.1,
            damping_shear: 0.1,
            mu: 0.5
        }
    );
    let s = parse_gen(&linear.replace("dt = 1e-4", "dt = 1e-4\nduration = 0.5")).expect("parses");
    assert_eq!(s.run.duration, Some(0.5));
}

#[test]
fn unknown_keys_name_key_and_table() {
    assert_err(
        &format!("{GEN}\n[extra]\n"),
        &["unknown key 'extra' at the top level"],
    );
    assert_err(
        &edit("floor = true", "floor = true\nflor = 1"),
        &["unknown key 'flor' in [domain]"],
    );
    assert_err(
        &edit("density = 500", "density = 500\nrho = 1"),
        &["unknown key 'rho' in [particles]"],
    );
    assert_err(
        &edit("seed = 7", "seed = 7\nsed = 1"),
        &["unknown key 'sed' in [particles.generate]"],
    );
    assert_err(
        &edit("mu = 0.5", "mu = 0.5\nkN = 1"),
        &["unknown key 'kN' in [contact]"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\ndtt = 1"),
        &["unknown key 'dtt' in [run]"],
    );
    assert_err(&format!("{GEN}\n[[wall]]\npoint = [0,0,1]\nnormal = [0,0,1]\n[[wall]]\npoint = [0,0,1.5]\nnormal = [0,0,1]\nspeed = 1\n"), &[
            "unknown key 'speed' in [[wall]] #2",
        ]);
}

#[test]
fn other_law_keys_are_named() {
    assert_err(
        &edit("mu = 0.5", "mu = 0.5\nmodulus = 1e5"),
        &["[contact] modulus: not a key of law \"hooke\" (it belongs to law \"linear\")"],
    );
    let linear = edit(
        "law = 'hooke'\nkn = 6283\nkt = 2513\ngamma_n = 20\ngamma_t = 10\n",
        "law = 'linear'\nmodulus = 1e5\ngamma_t = 1\n",
    );
    assert_err(&linear, &["[contact] gamma_t: not a key of law \"linear\""]);
    assert_err(
        &edit("law = 'hooke'", "law = 'hertz'"),
        &["[contact] law: unknown law \"hertz\""],
    );
    assert_err(&edit("law = 'hooke'\n", ""), &["[contact] law: missing"]);
}

#[test]
fn wrong_types_say_what_was_expected() {
    assert_err(
        &edit("density = 500", "density = \"heavy\""),
        &["[particles] density: expected a number, found a string (\"heavy\")"],
    );
    assert_err(
        &edit("floor = true", "floor = 1"),
        &["[domain] floor: expected true or false, found an integer (1)"],
    );
    assert_err(
        &edit("hi = [1.0, 1.0, 2.0]", "hi = [1.0, 1.0]"),
        &["[domain] hi: expected an array of 3 numbers, found 2 elements"],
    );
    assert_err(
        &edit("hi = [1.0, 1.0, 2.0]", "hi = [1.0, '1', 2.0]"),
        &["[domain] hi: expected an array of 3 numbers, element 2 is a string"],
    );
    assert_err(
        &edit("periodic = [true, true, false]", "periodic = [1, 1, 0]"),
        &["[domain] periodic: expected an array of 3 booleans"],
    );
    assert_err(
        &edit("seed = 7", "seed = 7.5"),
        &["[particles.generate] seed: expected an integer, found a float (7.5)"],
    );
    assert_err(
        &edit("seed = 7", "seed = -1"),
        &["[particles.generate] seed: must be an integer >= 0, found -1"],
    );
    assert_err(
        &edit("seed = 7", "count = 0"),
        &["[particles.generate] count: must be an integer >= 1, found 0"],
    );
    assert_err(
        &edit("density = 500", "density = 500\nfixed_types = [0]"),
        &["[particles] fixed_types: expected an array of atom types"],
    );
    assert_err(&edit("density = 500", "density = 500\nfixed_types = 2"), &[
            "[particles] fixed_types: expected an array of atom types (integers >= 1), found an integer",
        ]);
    assert_err(
        &edit("law = 'hooke'", "law = 1"),
        &["[contact] law: expected a string"],
    );
    assert_err(
        &format!("run = 3\n{}", edit("[run]\ndt = 1e-4\n", "")),
        &["t.toml: run: expected a table, found an integer (3)"],
    );
    assert_err(
        &format!("wall = 1\n{GEN}"),
        &["t.toml: wall: expected an array of tables ([[wall]]), found an integer (1)"],
    );
    assert_err(
        &format!("wall = [1]\n{GEN}"),
        &["t.toml: wall: expected an array of tables ([[wall]]), found an integer (1)"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\nsteps = 1.5"),
        &["[run] steps: expected an integer"],
    );
}

#[test]
fn missing_required() {
    assert_err(&edit("[run]\ndt = 1e-4\n", ""), &["missing table [run]"]);
    assert_err(&edit("dt = 1e-4\n", ""), &["[run] dt: missing"]);
    assert_err(
        &edit("lo = [0.0, 0.0, 0.0]\n", ""),
        &["[domain] lo: missing"],
    );
    assert_err(&edit("kn = 6283\n", ""), &["[contact] kn: missing"]);
    assert_err(&edit("mu = 0.5\n", ""), &["[contact] mu: missing"]);
    assert_err(
        &edit("[particles.generate]\nseed = 7\n", ""),
        &["[particles] packing: missing"],
    );
    assert_err(
        &edit("density = 500", "density = 500\npacking = 'x.csv'"),
        &["[particles] packing: give either 'packing' or [particles.generate], not both"],
    );
    assert_err(
        &edit("density = 500", "density = 500\npacking = ''\n[other]"),
        &["unknown key 'other'"],
    );
}

#[test]
fn value_checks() {
    assert_err(
        &edit("dt = 1e-4", "dt = 0"),
        &["[run] dt: must be > 0, found 0"],
    );
    assert_err(&edit("dt = 1e-4", "dt = -1e-4"), &["[run] dt: must be > 0"]);
    assert_err(
        &edit("dt = 1e-4", "dt = nan"),
        &["[run] dt: must be finite, found NaN"],
    );
    assert_err(
        &edit("gamma_n = 20", "gamma_n = inf"),
        &["[contact] gamma_n: must be finite"],
    );
    assert_err(
        &edit("hi = [1.0, 1.0, 2.0]", "hi = [1.0, -inf, 2.0]"),
        &["[domain] hi: must be finite, element 2 is -inf"],
    );
    assert_err(
        &edit("density = 500", "density = 0"),
        &["[particles] density: must be > 0"],
    );
    assert_err(&edit("kn = 6283", "kn = 0"), &["[contact] kn: must be > 0"]);
    assert_err(
        &edit("kt = 2513", "kt = -1"),
        &["[contact] kt: must be >= 0"],
    );
    parse_gen(&edit("kt = 2513", "kt = 0")).expect("kt = 0 is fine");
    assert_err(
        &edit("mu = 0.5", "mu = -0.1"),
        &["[contact] mu: must be >= 0"],
    );
    assert_err(
        &edit("gamma_n = 20", "gamma_n = -1"),
        &["[contact] gamma_n: must be >= 0"],
    );
    assert_err(
        &edit("gamma_t = 10", "gamma_t = -1"),
        &["[contact] gamma_t: must be >= 0"],
    );
    let linear = edit(
        "law = 'hooke'\nkn = 6283\nkt = 2513\ngamma_n = 20\ngamma_t = 10\n",
        "law = 'linear'\nmodulus = 1e5\n",
    );
    assert_err(
        &linear.replace("modulus = 1e5", "modulus = 0"),
        &["[contact] modulus: must be > 0"],
    );
    assert_err(
        &linear.replace("modulus = 1e5", "modulus = 1e5\nstiffness_ratio = 0"),
        &["[contact] stiffness_ratio: must be > 0"],
    );
    assert_err(
        &linear.replace("modulus = 1e5", "modulus = 1e5\ndamping_shear = -0.1"),
        &["[contact] damping_shear: must be >= 0"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\nskin_ratio = 0"),
        &["[run] skin_ratio: must be > 0"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\ndt_safety = -0.2"),
        &["[run] dt_safety: must be > 0"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\nmax_overlap_ratio = 0"),
        &["[run] max_overlap_ratio: must be in (0, 1], found 0"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\nmax_overlap_ratio = 1.5"),
        &["[run] max_overlap_ratio: must be in (0, 1]"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\nsteps = 0"),
        &["[run] steps: must be an integer >= 1, found 0"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\nduration = 0"),
        &["[run] duration: must be > 0"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\nsteps = 5\nduration = 1"),
        &["[run] duration: give either steps or duration, not both"],
    );
    assert_err(
        &edit("dt = 1e-4", "dt = 1e-4\ngravity = [0, 0, nan]"),
        &["[run] gravity: must be finite"],
    );
}

#[test]
fn domain_checks() {
    assert_err(
        &edit("hi = [1.0, 1.0, 2.0]", "hi = [1.0, 0.0, 2.0]"),
        &["[domain] hi: must be greater than lo on every axis (y: lo = 0, hi = 0)"],
    );
    assert_err(
        &edit(
            "periodic = [true, true, false]",
            "periodic = [true, true, true]",
        ),
        &["[domain] floor: a floor needs a non-periodic z axis"],
    );
    parse_gen(
        &edit(
            "periodic = [true, true, false]",
            "periodic = [true, true, true]",
        )
        .replace("floor = true", "floor = false"),
    )
    .expect("fully periodic without floor is fine");
}

#[test]
fn generator_checks() {
    assert_err(
        &edit(
            "seed = 7",
            "radius_min = 0.05\nradius_max = 0.04\nradius_mean = 0.045",
        ),
        &["[particles.generate] radius_min: radius_min > radius_max (0.05 > 0.04)"],
    );
    assert_err(
        &edit("seed = 7", "radius_min = 0"),
        &["[particles.generate] radius_min: must be > 0"],
    );
    assert_err(
        &edit("seed = 7", "radius_mean = 0.06"),
        &["[particles.generate] radius_mean: must lie in [radius_min, radius_max]"],
    );
    assert_err(
        &edit("seed = 7", "radius_std = -1"),
        &["[particles.generate] radius_std: must be >= 0"],
    );
    assert_err(
        &edit("seed = 7", "hi = [1, 1, 3]"),
        &["[particles.generate] hi: region outside the domain on axis z"],
    );
    assert_err(
        &edit("seed = 7", "lo = [-0.1, 0, 0]"),
        &["[particles.generate] lo: region outside the domain on axis x"],
    );
    assert_err(
        &edit("seed = 7", "lo = [0, 0, 1]\nhi = [1, 1, 1]"),
        &["[particles.generate] hi: must be greater than lo on every axis (z: lo = 1, hi = 1)"],
    );
}

#[test]
fn wall_checks() {
    let wall = |body: &str| format!("{GEN}\n[[wall]]\n{body}\n");
    assert_err(
        &wall("point = [0, 0, 1]\nnormal = [0, 0, 0]"),
        &["[[wall]] #1 normal: must not be zero"],
    );
    assert_err(
        &wall("point = [0, 0, 1]\nnormal = [1, 0, 0]"),
        &["[[wall]] #1 normal: has a component along periodic axis x"],
    );
    assert_err(
        &wall("point = [0, 0, 1]\nnormal = [0, 0.1, 1]"),
        &["[[wall]] #1 normal: has a component along periodic axis y"],
    );
    assert_err(
        &wall("point = [0.3, 0.2, 0]\nnormal = [0, 0, 5]"),
        &["[[wall]] #1 point: overlapping walls: its plane coincides with the floor"],
    );
    assert_err(
        &wall("point = [0.3, 0.2, 0]\nnormal = [0, 0, -1]"),
        &["overlapping walls: its plane coincides with the floor"],
    );
    assert_err(
        &format!(
            "{GEN}\n[[wall]]\npoint = [0, 0, 1.5]\nnormal = [0, 0, -1]\n\
                 [[wall]]\npoint = [0.5, 0.5, 1]\nnormal = [0, 0, 1]\n\
                 [[wall]]\npoint = [0.5, 0.5, 1.5]\nnormal = [0, 0, 2]\n"
        ),
        &["[[wall]] #3 point: overlapping walls: its plane coincides with [[wall]] #1"],
    );
    assert_err(&wall("point = [0, 0, 1]"), &["[[wall]] #1 normal: missing"]);
    assert_err(&wall("normal = [0, 0, 1]"), &["[[wall]] #1 point: missing"]);
    // Floor off: a wall at z = 0 is fine; tilted walls in a non-periodic x are fine.
    let text = edit("periodic = [true, true, false]\nfloor = true", "periodic = [false, true, false]")
            + "\n[[wall]]\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n[[wall]]\npoint = [0, 0, 0]\nnormal = [1, 0, 1]\n";
    let s = parse_gen(&text).expect("parses");
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!((s.walls[1].normal[0] - h).abs() < 1e-15);
    assert!((s.walls[1].normal[2] - h).abs() < 1e-15);
}

#[test]
fn syntax_errors_are_one_line_with_position() {
    let e = error_of("[domain]\nlo = [0, 0,\n");
    assert!(e.starts_with("t.toml:"), "{e}");
    assert!(e.contains("TOML syntax error"), "{e}");
    let e = error_of("[domain]\nlo = 1\nlo = 2\n");
    assert!(e.starts_with("t.toml:3:"), "{e}");
}

#[test]
fn normalize_is_lexical() {
    let n = |p: &str| normalize(Path::new(p)).display().to_string();
    assert_eq!(n("/a/b/../c/./d"), "/a/c/d");
    assert_eq!(n("/a/../../b"), "/b");
    assert_eq!(n("../../x/y/.."), "../../x");
    assert_eq!(n("a/../../b"), "../b");
}

#[test]
fn base_may_be_a_scene_file_with_its_own_base_and_paths() {
    let dir = temp_dir("base-file");
    std::fs::create_dir_all(dir.join("sub/deeper")).expect("mkdir");
    std::fs::write(dir.join("sub/p.csv"), "x,y,z,r\n0.5,0.5,0.5,0.04\n").expect("write");
    let middle = edit("[particles.generate]\nseed = 7\n", "packing = 'p.csv'\n");
    std::fs::write(dir.join("sub/middle.toml"), &middle).expect("write");
    // A file based on a file: the packing stays relative to the file that named it,
    // and the case folder need not exist (the path is resolved lexically).
    let top = "base = \"../sub/middle.toml\"\n[run]\nsteps = 3\n";
    let s = parse(top, "top.toml", &dir.join("not-yet")).expect("parses");
    assert_eq!(s.run.steps, Some(3));
    assert_eq!(
        s.particles.source,
        ParticleSource::Packing(dir.join("sub/p.csv"))
    );
    // A preset as the base of the base.
    std::fs::write(
        dir.join("sub/deeper/small.toml"),
        "base = 'bed-small'\n[run]\nsteps = 5\n",
    )
    .expect("write");
    let s = parse("base = 'sub/deeper/small.toml'\n", "t.toml", &dir).expect("parses");
    assert_eq!((s.run.steps, s.domain.hi), (Some(5), [0.8, 0.8, 1.0]));
    // Errors name the file and the base.
    let e = parse("base = 'nope.toml'\n", "t.toml", &dir).expect_err("missing");
    assert!(
        e.0.starts_with("t.toml: base 'nope.toml': cannot read"),
        "{e}"
    );
    std::fs::write(dir.join("loop.toml"), "base = 'loop.toml'\n").expect("write");
    let e = parse("base = 'loop.toml'\n", "t.toml", &dir).expect_err("cycle");
    assert!(e.0.contains("deep (a cycle?)"), "{e}");
    let e = parse("base = 'no-such'\n", "t.toml", &dir).expect_err("preset");
    assert!(e.0.contains("unknown preset 'no-such'"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
