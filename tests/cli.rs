//! End to end through the command line, in process: every bad input is refused with one
//! line naming the offending key, file and line, or numbers; a run that goes unstable keeps
//! what it wrote (trace rows, the summary with `error`); a good run writes a full summary.

use clap::Parser;
use sionne_host::cli::{execute, Cli};
use sionne_tests::Scratch;
use std::path::Path;

/// A scene next to its packing in a scratch folder.
trait SceneDir {
    /// A scene (the given text) next to a CSV packing (the given text); returns the scene path.
    fn scene(&self, scene: &str, csv: &str) -> String;
}

impl SceneDir for Scratch {
    fn scene(&self, scene: &str, csv: &str) -> String {
        self.write("particles.csv", csv);
        text(&self.write("scene.toml", scene))
    }
}

fn text(p: &Path) -> String {
    p.to_str().expect("utf-8 temp path").to_owned()
}

/// A small valid scene: one sphere in a closed 1 m box, hooke law, no gravity.
const BASE: &str = r#"
[domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0, 1.0, 1.0]
periodic = [false, false, false]

[particles]
packing = "particles.csv"
density = 500.0

[contact]
law = "hooke"
kn = 6283.0
kt = 2513.0
gamma_n = 20.0
gamma_t = 10.0
mu = 0.5

[run]
dt = 1.0e-4
gravity = [0.0, 0.0, 0.0]
steps = 10
"#;

const CSV: &str = "x,y,z,r\n0.5,0.5,0.5,0.04\n";

/// `BASE` with `from` replaced by `to` (which must be there).
fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "BASE lacks {from:?}");
    BASE.replacen(from, to, 1)
}

/// `sionne run <args...>`, parsed by clap and executed.
fn run(args: &[&str]) -> Result<(), String> {
    let argv = ["sionne", "run"].into_iter().chain(args.iter().copied());
    let cli = Cli::try_parse_from(argv).unwrap_or_else(|e| panic!("clap refused {args:?}: {e}"));
    execute(cli).map_err(|e| e.to_string())
}

/// The run fails with one line containing every one of `parts`; returns the line.
fn refused(result: Result<(), String>, parts: &[&str]) -> String {
    let msg = match result {
        Ok(()) => panic!("expected an error naming {parts:?}, the run succeeded"),
        Err(m) => m,
    };
    assert!(
        !msg.contains('\n') && !msg.contains('\r'),
        "message is not one line: {msg:?}"
    );
    assert!(!msg.trim().is_empty(), "empty message");
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
    msg
}

/// The number written right after `key` in `msg` (up to the next space, trailing
/// punctuation dropped).
fn number_after(msg: &str, key: &str) -> f64 {
    let at = msg
        .find(key)
        .unwrap_or_else(|| panic!("{msg:?} lacks {key:?}"));
    let rest = &msg[at + key.len()..];
    let token = rest
        .split_whitespace()
        .next()
        .unwrap_or("")
        .trim_end_matches([',', ':', ';', ')']);
    token
        .parse()
        .unwrap_or_else(|_| panic!("{msg:?}: no number after {key:?} (found {token:?})"))
}

#[test]
fn the_base_scene_runs() {
    // The error cases below are one edit away from this scene: it must itself be good.
    let dir = Scratch::new("base");
    let scene = dir.scene(BASE, CSV);
    run(&[&scene, "--quiet"]).expect("the base scene runs");
}

#[test]
fn unknown_key_in_contact_is_named() {
    let dir = Scratch::new("unknown-key");
    let scene = dir.scene(&edit("mu = 0.5", "mu = 0.5\nstiffness = 1.0"), CSV);
    refused(
        run(&[&scene, "--quiet"]),
        &[&scene, "unknown key 'stiffness'", "[contact]"],
    );
}

#[test]
fn wrong_type_is_named_with_what_was_expected() {
    let dir = Scratch::new("wrong-type");
    let scene = dir.scene(&edit("kn = 6283.0", "kn = \"stiff\""), CSV);
    refused(
        run(&[&scene, "--quiet"]),
        &[&scene, "[contact] kn", "expected a number", "\"stiff\""],
    );
}

#[test]
fn a_key_of_the_other_law_is_named() {
    let dir = Scratch::new("other-law");
    let scene = dir.scene(&edit("mu = 0.5", "mu = 0.5\nmodulus = 1.0e5"), CSV);
    refused(
        run(&[&scene, "--quiet"]),
        &[&scene, "[contact] modulus", "\"hooke\"", "\"linear\""],
    );
}

#[test]
fn negative_radius_names_the_csv_line() {
    let dir = Scratch::new("radius");
    let scene = dir.scene(BASE, "x,y,z,r\n0.5,0.5,0.5,0.04\n0.2,0.2,0.2,-0.04\n");
    let csv = text(&dir.path("particles.csv"));
    refused(
        run(&[&scene, "--quiet"]),
        &[&csv, "line 3", "radius", "-0.04"],
    );
}

#[test]
fn particle_outside_a_non_periodic_axis_is_named() {
    let dir = Scratch::new("outside");
    let scene = dir.scene(BASE, "x,y,z,r\n0.5,0.5,0.5,0.04\n0.5,1.5,0.5,0.04\n");
    let csv = text(&dir.path("particles.csv"));
    refused(
        run(&[&scene, "--quiet"]),
        &[&csv, "line 3", "outside the domain", "y = 1.5", "[0, 1]"],
    );
}

#[test]
fn two_walls_on_one_plane_are_refused() {
    let dir = Scratch::new("walls");
    let walls = "\n[[wall]]\npoint = [0.0, 0.0, 0.0]\nnormal = [1.0, 0.0, 0.0]\n\
                 \n[[wall]]\npoint = [0.0, 0.5, 0.5]\nnormal = [2.0, 0.0, 0.0]\n";
    let scene = dir.scene(&(BASE.to_owned() + walls), CSV);
    refused(
        run(&[&scene, "--quiet"]),
        &[&scene, "overlapping walls", "[[wall]] #2", "[[wall]] #1"],
    );
}

#[test]
fn a_wall_on_the_floor_is_refused() {
    let dir = Scratch::new("floor-wall");
    let text = edit(
        "periodic = [false, false, false]",
        "periodic = [false, false, false]\nfloor = true",
    ) + "\n[[wall]]\npoint = [0.2, 0.3, 0.0]\nnormal = [0.0, 0.0, 1.0]\n";
    let scene = dir.scene(&text, CSV);
    refused(
        run(&[&scene, "--quiet"]),
        &[&scene, "overlapping walls", "[[wall]] #1", "floor"],
    );
}

#[test]
fn a_missing_packing_file_is_named_by_path() {
    let dir = Scratch::new("missing");
    let scene = dir.scene(
        &edit("packing = \"particles.csv\"", "packing = \"missing.csv\""),
        CSV,
    );
    let missing = text(&dir.path("missing.csv"));
    refused(
        run(&[&scene, "--quiet"]),
        &[&scene, "packing", "not found", &missing],
    );
}

#[test]
fn dt_above_the_bound_names_dt_and_the_bound() {
    // r = 40 mm, 500 kg/m³ (m = 0.134 kg), kn = 6283 N/m: sqrt(m/kn) = 4.6 ms, so
    // dt_safety 0.2 bounds dt near 0.9 ms; 10 ms is far above.
    let dir = Scratch::new("dt");
    let scene = dir.scene(&edit("dt = 1.0e-4", "dt = 0.01"), CSV);
    let msg = refused(run(&[&scene, "--quiet"]), &[&scene, "dt = ", "bound"]);

    // The bound, from the documented formula (stability.rs): dt_safety · min over
    // particles of sqrt(m/kn), sqrt(0.4·m/kt), times sqrt(1+ζ²) − ζ for the largest ζ.
    let (kn, kt, gamma_n, gamma_t) = (6283.0_f64, 2513.0_f64, 20.0, 10.0);
    let m = 500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.04_f64.powi(3);
    let undamped = (m / kn).sqrt().min((0.4 * m / kt).sqrt());
    let zeta = (0.5 * gamma_n * (m / kn).sqrt()).max(0.5 * gamma_t * (m / kt).sqrt());
    let bound = 0.2 * undamped * ((1.0 + zeta * zeta).sqrt() - zeta);

    let dt_shown = number_after(&msg, "dt = ");
    let bound_shown = number_after(&msg, "bound ");
    assert!(
        (dt_shown - 0.01).abs() <= 1e-6 * 0.01,
        "{msg}: dt {dt_shown}"
    );
    assert!(
        (bound_shown - bound).abs() <= 1e-4 * bound,
        "{msg}: bound {bound_shown}, expected {bound}"
    );
}

#[test]
fn zero_threads_is_refused() {
    let dir = Scratch::new("threads");
    let scene = dir.scene(BASE, CSV);
    refused(
        run(&[&scene, "--quiet", "--threads", "0"]),
        &["--threads", "at least 1"],
    );
}

#[test]
fn zero_trace_every_is_refused() {
    let dir = Scratch::new("trace-every");
    let scene = dir.scene(BASE, CSV);
    let trace = text(&dir.path("trace.csv"));
    refused(
        run(&[&scene, "--quiet", "--trace", &trace, "--trace-every", "0"]),
        &["--trace-every", "at least 1"],
    );
}

#[test]
fn a_name_that_is_neither_file_nor_preset_is_refused() {
    let name = "no-such-scene-3f9c2a";
    assert!(!Path::new(name).exists());
    refused(
        run(&[name, "--quiet"]),
        &[
            "unknown scene 'no-such-scene-3f9c2a'",
            "not a file",
            "preset",
        ],
    );
}

/// Rows of a trace CSV: the header and the `step` column.
fn read_trace(path: &Path) -> (String, Vec<u64>) {
    let body = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("trace {} not readable: {e}", path.display()));
    let mut lines = body.lines();
    let header = lines.next().expect("trace has a header").to_owned();
    let steps = lines
        .map(|l| {
            l.split(',')
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("bad trace row {l:?}"))
        })
        .collect();
    (header, steps)
}

fn read_summary(path: &Path) -> serde_json::Value {
    let body = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("summary {} not readable: {e}", path.display()));
    serde_json::from_str(&body).unwrap_or_else(|e| panic!("summary is not JSON: {e}\n{body}"))
}

const TRACE_HEADER: &str = "step,time_s,ke_translational_j,ke_rotational_j,contacts,";

#[test]
fn an_unstable_run_keeps_the_trace_and_writes_the_summary() {
    // Two spheres closing at 10 m/s: the peak overlap of the kn = 6283 N/m spring would be
    // ~33 mm, beyond 0.2·40 mm, some 330 steps in (well within half the 16 mm skin a step).
    let dir = Scratch::new("unstable");
    let scene = dir.scene(
        &edit("steps = 10", "steps = 2000\nmax_overlap_ratio = 0.2"),
        "x,y,z,r,vx,vy,vz\n0.3,0.5,0.5,0.04,5,0,0\n0.7,0.5,0.5,0.04,-5,0,0\n",
    );
    let trace = dir.path("trace.csv");
    let summary = dir.path("summary.json");
    let msg = refused(
        run(&[
            &scene,
            "--quiet",
            "--trace",
            &text(&trace),
            "--trace-every",
            "1",
            "--summary",
            &text(&summary),
        ]),
        &[&scene, "step ", "particle id ", "max_overlap_ratio"],
    );
    let step = number_after(&msg, "step ") as u64;
    let particle = number_after(&msg, "particle id ").to_string();
    assert!(
        (300..400).contains(&step),
        "{msg}: the collision is due near step 330"
    );
    assert!(
        ["0", "1"].contains(&particle.as_str()),
        "{msg}: particle {particle}"
    );

    // Every row up to the failing step is there, in order.
    let (header, rows) = read_trace(&trace);
    assert!(header.starts_with(TRACE_HEADER), "{header}");
    let last = *rows.last().expect("trace rows");
    assert!(
        last == step - 1 || last == step,
        "last traced step {last}, failed at {step}"
    );
    assert_eq!(rows, (0..=last).collect::<Vec<_>>(), "rows 0..={last}");

    // The summary is written, with the error.
    let s = read_summary(&summary);
    assert_eq!(s["error"].as_str(), Some(msg.as_str()), "{s}");
    assert_eq!(s["steps"].as_u64(), Some(step), "{s}");
    assert_eq!(s["particles"].as_u64(), Some(2), "{s}");
}

#[test]
fn a_run_times_its_parallel_phases_within_its_wall_time() {
    let dir = Scratch::new("phases");
    let summary = dir.path("summary.json");
    for threads in ["1", "2"] {
        run(&[
            "bed-small",
            "--quiet",
            "--steps",
            "3000",
            "--threads",
            threads,
            "--summary",
            &text(&summary),
        ])
        .expect("bed-small runs");
        let s = read_summary(&summary);
        let phases = s["phases"]
            .as_array()
            .unwrap_or_else(|| panic!("phases in {s}"));
        let phase = |name: &str| phases.iter().find(|p| p["phase"] == name);
        let calls = |name: &str| phase(name).map_or(0, |p| p["calls"].as_u64().unwrap());
        // Every step assembles once; every list build after the priming searches once.
        assert_eq!(calls("assembly"), 3000, "{s}");
        let rebuilds = s["rebuilds"].as_u64().unwrap();
        assert!(rebuilds > 1, "the bed settles through list builds: {s}");
        assert_eq!(calls("pair_search"), rebuilds - 1, "{s}");
        let mut inside = 0.0;
        for p in phases {
            let t = |key: &str| p[key].as_f64().unwrap_or_else(|| panic!("{key} in {p}"));
            // Each chunk runs inside its phase's call.
            assert!(t("busy_min_s") <= t("busy_mean_s"), "{p}");
            assert!(t("busy_mean_s") <= t("busy_max_s"), "{p}");
            assert!(t("busy_max_s") <= t("wall_s"), "{p}");
            assert!(
                p["calls"].as_u64().unwrap() > 0,
                "a phase that never ran is left out: {p}"
            );
            inside += t("wall_s");
        }
        // And every call inside the stepping.
        let wall = s["wall_s"].as_f64().unwrap();
        let serial = s["serial_s"].as_f64().unwrap();
        assert!(inside <= wall && serial >= 0.0, "{s}");
        assert!((wall - inside - serial).abs() <= 1e-9 * wall, "{s}");
    }
}

#[test]
fn a_good_run_writes_summary_and_trace() {
    let dir = Scratch::new("good");
    let trace = dir.path("trace.csv");
    let summary = dir.path("summary.json");
    run(&[
        "bed-small",
        "--quiet",
        "--steps",
        "200",
        "--threads",
        "2",
        "--trace",
        &text(&trace),
        "--summary",
        &text(&summary),
    ])
    .expect("bed-small runs");

    let s = read_summary(&summary);
    assert_eq!(s["particles"].as_u64(), Some(441), "{s}");
    assert_eq!(s["steps"].as_u64(), Some(200), "{s}");
    assert_eq!(s["threads"].as_u64(), Some(2), "{s}");
    let dt = s["dt_s"].as_f64().expect("dt_s");
    assert!((dt - 1e-4).abs() < 1e-10, "dt_s {dt}");
    for key in ["wall_s", "particle_steps_per_s"] {
        let x = s[key].as_f64().unwrap_or_else(|| panic!("{key} in {s}"));
        assert!(x.is_finite() && x > 0.0, "{key} = {x}");
    }
    let hash = s["state_hash"].as_str().expect("state_hash");
    assert!(
        hash.len() == 16 && hash.chars().all(|c| c.is_ascii_hexdigit()),
        "state_hash {hash:?}"
    );
    assert!(s["error"].is_null(), "{s}");

    let (header, rows) = read_trace(&trace);
    assert!(header.starts_with(TRACE_HEADER), "{header}");
    assert_eq!(rows, [0, 100, 200], "the default --trace-every is 100");
}
