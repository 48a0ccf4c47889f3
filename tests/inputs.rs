//! Inputs at their limits (issue 19): every scene a user can write is refused in one line
//! naming the file and the key to change, or runs — never a panic, never an allocation
//! the machine cannot hold, never a window of no samples reported as zero.

use clap::Parser;
use sionne_host::cli::{execute, Cli};
use sionne_tests::Scratch;
use std::fmt::Write as _;
use std::path::Path;

/// `sionne run <args...> --quiet`, parsed by clap and executed.
fn run(args: &[&str]) -> Result<(), String> {
    let argv = ["sionne", "run"]
        .into_iter()
        .chain(args.iter().copied())
        .chain(["--quiet"]);
    let cli = Cli::try_parse_from(argv).unwrap_or_else(|e| panic!("clap refused {args:?}: {e}"));
    execute(cli).map_err(|e| e.to_string())
}

/// The run is refused with one line that contains every one of `parts` and none of
/// `never`; returns the line.
fn refused(result: Result<(), String>, parts: &[&str], never: &[&str]) -> String {
    let msg = match result {
        Ok(()) => panic!("expected an error naming {parts:?}, the run succeeded"),
        Err(m) => m,
    };
    assert!(!msg.contains('\n'), "message is not one line: {msg:?}");
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
    for n in never {
        assert!(!msg.contains(n), "message {msg:?} has {n:?}");
    }
    msg
}

fn text(p: &Path) -> String {
    p.to_str().expect("utf-8 temp path").to_owned()
}

/// A plain scene: a 1 m box, a CSV packing `p.csv` beside it, the hooke law.
const PLAIN: &str = "[domain]\nlo = [0, 0, 0]\nhi = [1, 1, 1]\n[particles]\npacking = 'p.csv'\n\
                     [contact]\nlaw = 'hooke'\nkn = 1e3\ngamma_n = 0\nmu = 0.5\n[run]\ndt = 1e-4\n";

/// A scene file based on the preset `base` with the extra TOML `tables`.
fn based_on(dir: &Scratch, base: &str, tables: &str) -> String {
    text(&dir.write("scene.toml", &format!("base = \"{base}\"\n{tables}")))
}

// ---- 3: skin_ratio bounded --------------------------------------------------------

#[test]
fn a_huge_skin_ratio_is_refused_with_its_limit() {
    let dir = Scratch::new("skin");
    for skin in ["1e6", "1000", "8.5"] {
        for base in ["bed-small", "mini-plug"] {
            let scene = based_on(&dir, base, &format!("[run]\nskin_ratio = {skin}\n"));
            refused(
                run(&[&scene, "--steps", "1"]),
                &[&scene, "[run] skin_ratio", "at most 8"],
                &[],
            );
        }
    }
    // Within the limit, a skin too wide for the 0.8 m periodic box says which keys to
    // change; a narrower one runs.
    let scene = based_on(&dir, "bed-small", "[run]\nskin_ratio = 8\n");
    refused(
        run(&[&scene, "--steps", "2"]),
        &[
            &scene,
            "periodic axis x",
            "[domain] lo..hi",
            "[run] skin_ratio",
        ],
        &[],
    );
    let scene = based_on(&dir, "bed-small", "[run]\nskin_ratio = 2\n");
    run(&[&scene, "--steps", "2"]).expect("skin_ratio = 2 runs");
}

// ---- 5: base must be a regular file -------------------------------------------------

#[test]
fn a_base_that_is_a_device_a_symlink_to_one_or_a_fifo_is_refused_without_reading() {
    let dir = Scratch::new("base-special");
    let link = dir.path("zero.toml");
    std::os::unix::fs::symlink("/dev/zero", &link).expect("symlink");
    let fifo = dir.path("fifo.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo");
    assert!(made.success());
    for base in ["/dev/zero", "/dev/urandom", "zero.toml", "fifo.toml"] {
        let scene = based_on(&dir, base, "");
        refused(
            run(&[&scene]),
            &[&scene, "base", base, "not a regular file"],
            &[],
        );
    }
    // A regular file far larger than any scene is not read whole either.
    let big = dir.path("big.toml");
    std::fs::File::create(&big)
        .and_then(|f| f.set_len(5 << 20))
        .expect("a 5 MiB file");
    let scene = based_on(&dir, "big.toml", "");
    refused(
        run(&[&scene]),
        &[&scene, "base 'big.toml'", "more than a scene file holds"],
        &[],
    );
    // Nor a packing.
    let scene = text(&dir.write(
        "packing.toml",
        &PLAIN.replace("packing = 'p.csv'", "packing = 'zero.toml'"),
    ));
    refused(
        run(&[&scene, "--steps", "1"]),
        &[&scene, "[particles] packing", "not a regular file"],
        &["not found"],
    );
    // The scene itself may not be one either.
    refused(
        run(&[&text(&fifo)]),
        &["fifo.toml", "not a regular file"],
        &[],
    );
}

// ---- 6: memory estimated before allocating -------------------------------------------

#[test]
fn a_scene_larger_than_the_memory_is_refused_before_generating() {
    // 19 M particles (under the generator's 20 M limit) at the largest skin: 320 pair
    // slots a particle, terabytes. Refused before a particle is generated.
    let dir = Scratch::new("memory");
    let scene = based_on(
        &dir,
        "bed-small",
        "[domain]\nhi = [30.0, 30.0, 26.0]\n\
         [particles.generate]\ncount = 19000000\n\
         [run]\nskin_ratio = 8.0\n",
    );
    let msg = refused(
        run(&[&scene, "--steps", "1"]),
        &[
            &scene,
            "19000000 particles need about",
            "GB of memory",
            "available",
            "[particles.generate] count",
            "[run] skin_ratio",
        ],
        &[],
    );
    assert!(
        msg.contains("MemAvailable") || msg.contains("64 bits"),
        "{msg}"
    );
}

#[test]
fn a_pylon_scene_larger_than_the_memory_names_the_flow_size() {
    let dir = Scratch::new("memory-pylon");
    let scene = based_on(
        &dir,
        "mini-plug",
        "[flow]\nlength = 4000.0\nwidth = 4000.0\n[pylon]\nx = 2000.0\n",
    );
    refused(
        run(&[&scene, "--steps", "1"]),
        &[&scene, "GB of memory", "[flow] length, width or height"],
        &[],
    );
}

#[test]
fn a_packing_larger_than_the_memory_is_refused_before_parsing() {
    use sionne_host::build::{capacity, check_memory};
    // The estimate grows with the rows: a scene of this folder refuses a count of rows
    // that no machine holds, and takes a few.
    let dir = Scratch::new("memory-packing");
    dir.write("p.csv", "x,y,z,r\n0.5,0.5,0.5,0.04\n");
    let loaded = sionne_host::scene_file::parse(PLAIN, "s.toml", &dir.0).expect("parses");
    let scene = loaded.scene();
    let many = 1usize << 40;
    let e = check_memory(scene, capacity(scene, many, 0, 0.0, 0.0), many, 0, "x")
        .expect_err("a trillion particles do not fit");
    assert_eq!(e.particles, many);
    assert!(e.to_string().contains("[particles] packing"), "{e}");
    check_memory(scene, capacity(scene, 10, 0, 0.0, 0.0), 10, 0, "x").expect("ten fit");
}

// ---- 1: an empty measurement window is refused ---------------------------------------

#[test]
fn a_window_without_samples_is_refused_before_settling() {
    let dir = Scratch::new("window");
    // Starts after the 0.3 s flow ends.
    let scene = based_on(&dir, "mini-plug", "[sensors]\nstart = 1.0\n");
    refused(
        run(&[&scene]),
        &[
            &scene,
            "measurement window is empty",
            "[sensors] start = 1 s",
        ],
        &[],
    );
    // A rate too low to give a sample in the window.
    let scene = based_on(&dir, "mini-plug", "[sensors]\nrate = 1e-3\n");
    refused(
        run(&[&scene]),
        &[&scene, "measurement window is empty", "[sensors] rate"],
        &[],
    );
    // A --duration shorter than the start, before the settling.
    let scene = based_on(&dir, "mini-plug", "");
    refused(
        run(&[&scene, "--duration", "0.05"]),
        &[&scene, "measurement window is empty", "0.05 s flow"],
        &[],
    );
    // The same for a plain time step given in the scene, counted exactly.
    let scene = based_on(
        &dir,
        "mini-plug",
        "[sensors]\nstart = 0.0\nrate = 2.0\n[run]\ndt_ratio = 0.1\nduration = 0.4\n",
    );
    refused(run(&[&scene]), &[&scene, "[sensors] rate = 2 Hz"], &[]);
}

// ---- 2: at most MAX_CELLS cells -------------------------------------------------------

#[test]
fn more_cells_than_the_recording_carries_are_refused() {
    let dir = Scratch::new("cells");
    let scene = based_on(&dir, "mini-plug", "[sensors]\ncount = 17\n");
    refused(
        run(&[&scene]),
        &[&scene, "[sensors] count", "at most 16", "17"],
        &[],
    );
    // The default count (every height below the surface) too.
    let scene = based_on(&dir, "mini-plug", "[sensors]\nspacing = 0.05\n");
    refused(
        run(&[&scene]),
        &[&scene, "[sensors] spacing", "at most 16"],
        &[],
    );
}

// ---- 7: messages name the key the user wrote ---------------------------------------

#[test]
fn a_value_beyond_the_kernels_arithmetic_names_its_key() {
    let dir = Scratch::new("magnitude");
    for (tables, key) in [
        ("[contact]\nmodulus = 1e308\n", "[contact] modulus"),
        ("[pylon]\nwidth = 1e-308\n", "[pylon] width"),
    ] {
        let scene = based_on(&dir, "mini-plug", tables);
        refused(
            run(&[&scene]),
            &[&scene, key, "1e-30 to 1e30"],
            &["run.dt", "wall.prism"],
        );
    }
    // Within range but too narrow for the kernel's f32 corners: named at parse time (an
    // f64 build holds such corners, so there the scene is valid).
    if sionne_kernel::math::PRECISION != "f32" {
        return;
    }
    let scene = based_on(&dir, "mini-plug", "[pylon]\nwidth = 1e-9\n");
    refused(
        run(&[&scene]),
        &[&scene, "[pylon] width", "convex"],
        &["wall.prism"],
    );
}

#[test]
fn a_settle_drag_shorter_than_a_step_names_settle_drag_time() {
    let dir = Scratch::new("drag");
    let scene = based_on(&dir, "mini-plug", "[flow]\nsettle_drag_time = 1e-9\n");
    refused(
        run(&[&scene]),
        &[&scene, "[flow] settle_drag_time", "time step"],
        &["forcing_time"],
    );
}

#[test]
fn a_csv_radius_beyond_the_kernel_names_the_line_once() {
    // A 1e30 m grain's mass overflows f32, not f64: the f64 build runs it.
    if sionne_kernel::math::PRECISION != "f32" {
        eprintln!("skipped: a 1e30 m radius is within the f64 kernel's range");
        return;
    }
    let dir = Scratch::new("radius");
    dir.write("p.csv", "x,y,z,r\n0.5,0.5,0.5,1e30\n");
    let scene = text(&dir.write("s.toml", PLAIN));
    let msg = refused(
        run(&[&scene, "--steps", "1"]),
        &["p.csv: line 2", "radius 1e30 m"],
        &["particle id 0: particle id 0", "`density`"],
    );
    assert_eq!(msg.matches("line 2").count(), 1, "{msg}");
}

// ---- 8: advice a user can follow -------------------------------------------------------

#[test]
fn coincident_particles_say_they_coincide_and_which() {
    let dir = Scratch::new("coincide");
    dir.write(
        "p.csv",
        "x,y,z,r\n0.2,0.2,0.2,0.04\n0.5,0.5,0.5,0.04\n0.7,0.7,0.7,0.04\n0.5,0.5,0.5,0.03\n",
    );
    let scene = text(&dir.write("s.toml", PLAIN));
    refused(
        run(&[&scene, "--steps", "1"]),
        &[
            "p.csv: line 5",
            "same centre as line 3",
            "ids 1 and 3",
            "coincide",
        ],
        &["non-finite", "lower `dt`"],
    );
}

#[test]
fn a_contact_table_too_small_for_the_packing_grows_and_the_run_goes_on() {
    // 60 spheres packed within a few millimetres: 1 770 pairs in reach, 30 a particle,
    // over the first guess's 4 a particle at the skin of 0.4 radius.
    let dir = Scratch::new("pairs");
    let mut csv = String::from("x,y,z,r\n");
    for k in 0..60 {
        let d = f64::from(k) * 1e-4;
        writeln!(csv, "{},{},{},0.04", 0.5 + d, 0.5 - d, 0.5 + 0.5 * d).expect("write");
    }
    dir.write("p.csv", &csv);
    let scene = text(&dir.write(
        "s.toml",
        &PLAIN.replace(
            "dt = 1e-4",
            "dt = 1e-4\nmax_overlap_ratio = 1.0\noverlap = 'measure'",
        ),
    ));
    let summary = dir.path("summary.json");
    let outcome = run(&[&scene, "--steps", "3", "--summary", &text(&summary)]);
    if let Err(e) = &outcome {
        assert!(!e.contains("contact table"), "the table did not grow: {e}");
    }
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).expect("summary")).expect("json");
    assert_eq!(written["listed_pairs"], 1770, "{written}");
    assert!(written["storage_growths"].as_u64() >= Some(1), "{written}");
    let per = written["storage_bytes_per_particle"]
        .as_f64()
        .expect("bytes");
    // The grown table holds the 1 770 pairs: at least a pair record each.
    let record = std::mem::size_of::<sionne_kernel::PairSlot>() as f64;
    assert!(per > 1770.0 * record / 60.0, "{per} B a particle");
}

#[test]
fn a_pylon_within_the_wall_clearance_is_refused_with_positive_numbers() {
    let dir = Scratch::new("clearance");
    let scene = based_on(&dir, "mini-plug", "[flow]\nwall_clearance = 2.5\n");
    refused(
        run(&[&scene]),
        &[&scene, "[flow] wall_clearance", "below 2"],
        &["run at most -"],
    );
}

// ---- 9: every message names the scene file -------------------------------------------

#[test]
fn segment_and_cache_messages_name_the_scene_file() {
    let dir = Scratch::new("file-names");
    let scene = based_on(
        &dir,
        "mini-shear",
        "[flow]\nmode = 'walls'\nsegment_height = 2e-6\n",
    );
    refused(
        run(&[&scene]),
        &[&scene, "[flow] segment_height", "wall segments", "raise"],
        &[],
    );
    // A cache "folder" that is a file: refused before the settling, not after.
    dir.write("not-a-folder", "x");
    let scene = based_on(&dir, "mini-plug", "[particles]\ncache = 'not-a-folder'\n");
    refused(
        run(&[&scene]),
        &[&scene, "[particles] cache", "not a folder"],
        &[],
    );
    // A fill below 1 would generate fewer particles than fill the flow height.
    let scene = based_on(&dir, "mini-plug", "[particles]\nfill = 0.9\n");
    refused(
        run(&[&scene]),
        &[&scene, "[particles] fill", "must lie in [1, 2]", "0.9"],
        &[],
    );
}

// ---- the property: any value at any key of any shipped scene --------------------------

mod any_value_at_any_key {
    use proptest::prelude::*;
    use sionne_host::{build, packing, run, scene_file};
    use std::path::{Path, PathBuf};

    /// The shipped scene files (every preset and the file scenes beside them).
    fn shipped() -> Vec<(String, String)> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../host/scenes");
        let mut out: Vec<(String, String)> = std::fs::read_dir(&dir)
            .expect("host/scenes")
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .map(|p| {
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read_to_string(&p).expect("read scene"))
            })
            .collect();
        out.sort();
        out
    }

    /// The `key = value` lines of a scene (by line number), plus the top of the file,
    /// where a `base` key can go.
    fn key_lines(text: &str) -> Vec<usize> {
        text.lines()
            .enumerate()
            .filter(|(_, l)| {
                let l = l.trim_start();
                !l.starts_with('#') && !l.starts_with('[') && l.contains('=')
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// `text` with the value of the key on line `line` replaced by `value` (or, for
    /// `None`, a `base = value` line put first).
    fn mutate(text: &str, line: Option<usize>, value: &str) -> String {
        let Some(line) = line else {
            return format!("base = {value}\n{text}");
        };
        text.lines()
            .enumerate()
            .map(|(i, l)| {
                if i == line {
                    let key = l.split('=').next().unwrap_or("").trim();
                    format!("{key} = {value}")
                } else {
                    l.to_owned()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// Any TOML value: numbers at and beyond every limit, strings that name devices,
    /// presets and modes, booleans, arrays, tables.
    fn value() -> impl Strategy<Value = String> {
        let float = prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1e308),
            Just(-1e308),
            Just(1e-308),
            Just(5e-324),
            Just(1e30),
            Just(1e-30),
            Just(1e6),
            Just(1e-9),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            -1e3f64..1e3,
            -2.0f64..2.0,
        ]
        .prop_map(|x| {
            if x.is_nan() {
                "nan".to_owned()
            } else if x.is_infinite() {
                if x > 0.0 { "inf" } else { "-inf" }.to_owned()
            } else {
                format!("{x:?}")
            }
        });
        let int = prop_oneof![
            Just(i64::MAX),
            Just(i64::MIN),
            Just(0i64),
            Just(-1),
            Just(16),
            Just(17),
            Just(20_000_000),
            -100i64..100,
        ]
        .prop_map(|i| i.to_string());
        let string = prop_oneof![
            Just(""),
            Just("/dev/zero"),
            Just("/dev/urandom"),
            Just("/etc/hostname"),
            Just("bed-small"),
            Just("mini-plug"),
            Just("walls"),
            Just("recirculating"),
            Just("shear"),
            Just("plug"),
            Just("hooke"),
            Just("linear"),
            Just("never"),
            Just("x.toml"),
            Just("drop.csv"),
        ]
        .prop_map(|s| format!("\"{s}\""));
        let scalar = prop_oneof![
            float,
            int,
            string,
            Just("true".to_owned()),
            Just("false".to_owned()),
            Just("1979-05-27".to_owned()),
        ];
        prop_oneof![
            4 => scalar.clone(),
            1 => prop::collection::vec(scalar, 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
            1 => Just("{}".to_owned()),
            1 => Just("{ x = 1 }".to_owned()),
        ]
    }

    /// One mutated scene, taken as far as the run goes before stepping — parsed, its
    /// particles loaded or generated, its storage sized and checked against the memory
    /// (a pylon scene's settling steps are left out: minutes each) — and, for a plain
    /// scene that passes, two steps run.
    fn take(text: &str, dir: &Path) -> Result<(), String> {
        let loaded = scene_file::parse(text, "case.toml", dir).map_err(|e| e.0)?;
        let scene = loaded.scene();
        let particles = packing::load_particles(scene).map_err(|e| e.0)?;
        let built = build::build(scene, &particles).map_err(|e| e.to_string())?;
        if let Some(available) = build::available_memory() {
            assert!(
                built.capacity.storage_bytes() <= available,
                "sized storage beyond the memory"
            );
        }
        if loaded.pylon().is_some() {
            return Ok(());
        }
        let opts = run::RunOptions {
            length: Some(run::Length::Steps(2)),
            threads: 1,
            trace: None,
            trace_every: 1,
            progress: false,
            force_chains: None,
            plan_view: None,
            plan_chains: None,
        };
        match run::run(&loaded, &opts)?.error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn scenes_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../host/scenes")
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 192, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn is_refused_in_one_line_or_taken(
            pick in any::<prop::sample::Index>(),
            key in any::<prop::sample::Index>(),
            at_top in prop::bool::weighted(0.05),
            value in value(),
        ) {
            let scenes = shipped();
            let (name, text) = &scenes[pick.index(scenes.len())];
            let lines = key_lines(text);
            let line = (!at_top).then(|| lines[key.index(lines.len())]);
            let mutated = mutate(text, line, &value);
            let outcome = std::panic::catch_unwind(|| take(&mutated, &scenes_dir()));
            match outcome {
                Err(_) => prop_assert!(false, "panicked on {name} with {:?} = {value}", line),
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    prop_assert!(!e.contains('\n'), "{name}: two lines: {e:?}");
                    prop_assert!(!e.trim().is_empty(), "{name}: empty message");
                    prop_assert!(
                        e.contains("case.toml") || e.contains("/host/scenes/") || e.starts_with("/dev/"),
                        "{name}: message names no file: {e}"
                    );
                }
            }
        }
    }
}
