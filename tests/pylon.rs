//! The pylon scene end to end through the command line: the mini presets run inside
//! their limits and give a plug-flow pressure profile that increases with depth; scenes
//! pushed past the limits stop with a message naming the limit and the fix; bad pylon
//! scenes are refused with one line; results are the same for any thread count and
//! from the packing cache.
//!
//! The runs share one packing cache (in the target's temp folder) and take turns (each
//! uses both cores), so the settling is done once per geometry.

use clap::Parser;
use serde_json::Value;
use sionne_host::cli::{execute, Cli};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One run at a time: each already uses both cores.
static TURN: Mutex<()> = Mutex::new(());

fn scratch() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pylon-tests");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scene file: `base = PRESET`, the shared cache, then `extra` TOML.
fn scene(name: &str, preset: &str, extra: &str) -> PathBuf {
    let dir = scratch();
    let cache = dir.join("cache");
    let text = format!(
        "base = \"{preset}\"\n{extra}\n[particles]\ncache = \"{}\"\n",
        cache.display()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Run `sionne run SCENE ARGS --summary …`; the command's result and the summary.
fn run(name: &str, scene: &Path, args: &[&str]) -> (Result<(), String>, Option<Value>) {
    let _turn = TURN
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let summary = scratch().join(format!("{name}.json"));
    let _ = std::fs::remove_file(&summary);
    let mut argv = vec![
        "sionne".to_owned(),
        "run".to_owned(),
        scene.display().to_string(),
        "--quiet".to_owned(),
        "--summary".to_owned(),
        summary.display().to_string(),
    ];
    if !args.contains(&"--threads") {
        argv.extend(["--threads".to_owned(), "2".to_owned()]);
    }
    argv.extend(args.iter().map(|a| (*a).to_owned()));
    let result = execute(Cli::parse_from(argv)).map_err(|e| e.to_string());
    let json = std::fs::read_to_string(&summary)
        .ok()
        .map(|t| serde_json::from_str(&t).unwrap());
    (result, json)
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// The contact of the tests that check something other than the material: E = 1e6 Pa,
/// inside the overlap guard (the presets' study modulus 1e5 Pa stops on it until the
/// overlap policy that measures is in).
const STIFF: &str = "[contact]\nmodulus = 1.0e6\n";

/// The cells' mean pressures, bottom up, Pa.
fn pressures(s: &Value) -> Vec<f64> {
    s["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| f(c, "pressure_mean_pa"))
        .collect()
}

#[test]
fn cohesionless_plug_flow_pressure_rises_with_depth() {
    let path = scene(
        "plug-dry",
        "mini-plug",
        "[contact]\nsigma_coh = 0.0\nmodulus = 1.0e6\n",
    );
    let (result, summary) = run("plug-dry", &path, &[]);
    assert!(result.is_ok(), "{result:?}");
    let s = summary.unwrap();
    let p = pressures(&s);
    eprintln!("mini-plug without cohesion: cells {p:?} Pa");
    assert_eq!(p.len(), 3);
    assert!(p.iter().all(|&x| x > 0.0), "every cell is loaded: {p:?}");
    // The cells do not resolve the profile in the 0.2 s window walls mode allows here
    // (about 20 independent samples each): the f32 build reads 7.3 ± 3.1, 33.1 ± 8.2 and
    // 18.5 ± 3.6 kPa bottom up, the f64 build 31.7 ± 6.9, 21.4 ± 5.8 and 20.7 ± 5.9 kPa.
    // The face load's 1 m bands do: the lower band against the upper one taken per metre
    // of the flow it faces (1 m to the flow height), with both SEs. Measured: 19.9 ± 1.8
    // against 13.0 ± 1.4 kPa (f32, 3.1 SE), 18.1 ± 1.3 against 13.5 ± 1.2 kPa (f64, 2.6 SE).
    let bands = s["face_load"]["bands"].as_array().unwrap();
    let band = |k: usize| {
        (
            f(&bands[k], "pressure_mean_pa"),
            f(&bands[k], "pressure_se_pa"),
        )
    };
    let h = f(&s, "flow_height_m");
    assert!(
        f(&bands[1], "z_lo_m") == 1.0 && h > 1.0 && h < 2.0,
        "{bands:?}, h = {h}"
    );
    let ((low, low_se), (high, high_se)) = (band(0), band(1));
    let (high, high_se) = (high / (h - 1.0), high_se / (h - 1.0));
    eprintln!(
        "face load: {low} ± {low_se} Pa below 1 m, {high} ± {high_se} Pa per m of flow above"
    );
    assert!(
        low - high > 2.0 * (low_se * low_se + high_se * high_se).sqrt(),
        "the face load must rise with depth: {low} ± {low_se} against {high} ± {high_se} Pa"
    );
    assert!(s["bonds"].as_u64() == Some(0) && s["bond_number"].as_f64() == Some(0.0));
}

#[test]
fn mini_plug_runs_inside_its_limits() {
    let path = scene("mini-plug", "mini-plug", STIFF);
    let chains = scratch().join("mini-plug-chains.csv");
    let _ = std::fs::remove_file(&chains);
    let (result, summary) = run(
        "mini-plug",
        &path,
        &["--force-chains", chains.to_str().unwrap()],
    );
    let s = summary.expect("summary written");
    assert!(result.is_ok(), "{result:?}");
    assert!(s["error"].is_null());
    // The contact-force field in front of the pylon: slabs up to the leading edge, the
    // jammed zone at the nose loaded above the control volume's median.
    let median = f(&s, "contact_force_median_n");
    let peak = f(&s, "contact_force_peak_n");
    let profile = s["force_profile"].as_array().unwrap();
    assert!(profile.len() >= 3, "{profile:?}");
    assert!(
        median > 0.0 && peak > median,
        "median {median}, peak {peak}"
    );
    let nose = profile.last().unwrap();
    assert!(f(nose, "x_m") < 0.0 && f(nose, "x_m") > -0.1, "{nose}");
    assert!(f(nose, "contacts") > 0.0);
    assert!(
        f(nose, "mean_force_n") > median,
        "{nose} vs median {median}"
    );
    // The force-chain section: one row per contact, positive forces, segments of about
    // a particle diameter (or a radius to a wall) along the pylon's centre plane.
    let text = std::fs::read_to_string(&chains).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 50, "{} force-chain rows", rows.len());
    for r in &rows {
        let length = ((r[3] - r[0]).powi(2) + (r[4] - r[1]).powi(2) + (r[5] - r[2]).powi(2)).sqrt();
        assert!(length > 0.0 && length < 0.1, "{r:?}");
        assert!(r[6] >= 0.0 && r[6].is_finite(), "{r:?}");
        assert!(
            (r[1] - 0.9).abs() < 0.1,
            "section at the centre plane y = 0.9 m: {r:?}"
        );
    }
    let sensors = s["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), 3, "cells at 0.25, 0.75, 1.25 m");
    let p = pressures(&s);
    eprintln!("mini-plug: pressures {p:?} Pa; {s}");
    assert!(p.iter().all(|&x| x > 0.0));
    for c in sensors {
        assert!(f(c, "samples") > 100.0);
        assert!(f(c, "pressure_std_pa") > 0.0);
        assert!(f(c, "velocity_mean_mps").is_finite());
        // The approach flow beside the pylon carries most of the wall's 4 m/s (the mini-plug
        // sweep measured 0.68-0.92 U), never more than the wall drives it, and more than
        // the probe just in front of the leading edge, where the jammed zone slows it.
        let approach = f(c, "approach_velocity_mps");
        assert!(approach > 2.0 && approach < 4.4, "{c}");
        assert!(approach > f(c, "velocity_mean_mps"), "{c}");
        // The window's halves in time partition its samples, about evenly, and pool back
        // to the whole window's mean and variance.
        let (a, b) = (&c["first_half"], &c["second_half"]);
        let (na, nb, n) = (f(a, "samples"), f(b, "samples"), f(c, "samples"));
        assert_eq!(na + nb, n, "{c}");
        assert!((na - nb).abs() <= 2.0, "{c}");
        let (ma, mb, m) = (
            f(a, "pressure_mean_pa"),
            f(b, "pressure_mean_pa"),
            f(c, "pressure_mean_pa"),
        );
        assert!(
            (na * ma + nb * mb - n * m).abs() <= 1e-9 * n * m.abs(),
            "{c}"
        );
        let pooled = na * (f(a, "pressure_std_pa").powi(2) + (ma - m).powi(2))
            + nb * (f(b, "pressure_std_pa").powi(2) + (mb - m).powi(2));
        let whole = n * f(c, "pressure_std_pa").powi(2);
        assert!((pooled - whole).abs() <= 1e-9 * whole, "{c}");
    }
    // Inside the limits, with room to spare.
    assert!(f(&s, "max_overlap_ratio_seen") < 0.8);
    // The reported numbers are the scene's and consistent with each other.
    assert_eq!(s["mode"], "walls");
    assert_eq!(f(&s, "imposed_velocity_mps"), 4.0);
    assert_eq!(f(&s, "flow_height_m"), 1.5);
    assert_eq!(f(&s, "sigma_coh_pa"), 15600.0);
    assert!((f(&s, "froude") - 4.0 / (9.81f64 * 1.5).sqrt()).abs() < 1e-9);
    let rho = f(&s, "bulk_density_kg_m3");
    assert!(rho > 200.0 && rho < 400.0, "bulk density {rho}");
    let szz = f(&s, "sigma_zz_pa");
    // σzz at mid-depth carries at least the overburden ρ_b·g·h/2 (at rest it is 0.9 of
    // it; the walls' push raises it in the flow, to about twice on this preset).
    let overburden = rho * 9.81 * 0.75;
    eprintln!("sigma_zz {szz} Pa, overburden {overburden} Pa");
    assert!(szz > 0.5 * overburden, "sigma_zz {szz}");
    assert!((f(&s, "bond_number") - 15600.0 / szz).abs() < 1e-9 * f(&s, "bond_number"));
    face_load_and_reference_are_consistent(&s);
}

/// The summary's new fields of a mini-plug run (h = 1.5 m, U = 4 m/s, cells at 0.25,
/// 0.75, 1.25 m, pylon 0.6 m wide): the velocities, the seed, the study's values at
/// h/2 (a cell's height here), and the upstream face's load: its bands partition the
/// whole face's force, its halves its samples, its SE is below its spread, and it is
/// resolved better than any single cell.
fn face_load_and_reference_are_consistent(s: &Value) {
    assert_eq!(f(s, "velocity_mean_mps"), 4.0);
    assert_eq!(f(s, "velocity_surface_mps"), 4.0);
    assert_eq!(s["seed"].as_u64(), Some(1));
    let r = &s["reference"];
    eprintln!("reference {r}");
    assert!((f(r, "froude") - 4.0 / (9.81f64 * 0.75).sqrt()).abs() < 1e-9);
    let sensors = s["sensors"].as_array().unwrap();
    assert_eq!(f(r, "pressure_mid_pa"), f(&sensors[1], "pressure_mean_pa"));
    assert_eq!(
        f(r, "velocity_mid_mps"),
        f(&sensors[1], "velocity_mean_mps")
    );
    assert_eq!(f(r, "imposed_velocity_mid_mps"), 4.0);
    assert_eq!(f(r, "sigma_zz_mid_pa"), f(s, "sigma_zz_pa"));
    let slab_peak = s["force_profile"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| f(x, "mean_force_n"))
        .fold(0.0, f64::max);
    let ratio = slab_peak / f(s, "contact_force_median_n");
    assert!((f(r, "contact_force_peak_to_median") - ratio).abs() < 1e-12 * ratio);
    let face = &s["face_load"];
    eprintln!("face load {face}");
    assert!((f(face, "projected_area_m2") - 0.6 * 1.5).abs() < 1e-12);
    let (p, se, n) = (
        f(face, "pressure_mean_pa"),
        f(face, "pressure_se_pa"),
        f(face, "samples"),
    );
    assert_eq!(n, f(&sensors[0], "samples"), "sampled with the cells");
    assert!(p > 0.0 && se > 0.0 && se < f(face, "pressure_std_pa"));
    let bands = face["bands"].as_array().unwrap();
    // 0-1, 1-2 and 2-3 m: to the first metre above h = 1.5 m, and one more.
    assert_eq!(bands.len(), 3);
    // Σ band force = the face's force when nothing leans on it above 3 m.
    let band_force: f64 = bands.iter().map(|b| f(b, "pressure_mean_pa") * 0.6).sum();
    assert!(
        (band_force - p * 0.9).abs() < 1e-9 * p,
        "{band_force} vs {}",
        p * 0.9
    );
    assert!(f(&bands[0], "pressure_mean_pa") > f(&bands[1], "pressure_mean_pa"));
    let (a, b) = (&face["first_half"], &face["second_half"]);
    assert_eq!(f(a, "samples") + f(b, "samples"), n);
    let pooled =
        f(a, "samples") * f(a, "pressure_mean_pa") + f(b, "samples") * f(b, "pressure_mean_pa");
    assert!((pooled - n * p).abs() < 1e-9 * n * p);
    // The whole face resolves its mean better than each cell does.
    for c in sensors {
        let cell_rel = f(c, "pressure_se_pa") / f(c, "pressure_mean_pa");
        assert!(se / p < cell_rel, "face {se}/{p} vs cell {c}");
    }
}

#[test]
fn mini_shear_runs_inside_its_limits() {
    let path = scene("mini-shear", "mini-shear", STIFF);
    let (result, summary) = run("mini-shear", &path, &[]);
    let s = summary.expect("summary written");
    assert!(result.is_ok(), "{result:?}");
    eprintln!("mini-shear: {s}");
    assert_eq!(s["mode"], "recirculating");
    assert_eq!(s["profile"], "shear");
    assert!(f(&s, "max_overlap_ratio_seen") < 0.8);
    let sensors = s["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), 2);
    for c in sensors {
        assert!(f(c, "pressure_mean_pa") > 0.0);
        assert!(f(c, "samples") > 100.0);
        // The approach flow follows the imposed shear u(z) = 2 v z / h (v = 7.5 m/s
        // depth-averaged, 15 m/s at h = 1.2 m) from below: the forcing band drives it, the
        // bed and the pylon hold it back.
        let u_z = 15.0 * f(c, "height_m") / 1.2;
        let approach = f(c, "approach_velocity_mps");
        assert!(approach > 0.5 * u_z && approach < 1.1 * u_z, "{c}");
    }
    assert!(
        f(&sensors[1], "approach_velocity_mps") > f(&sensors[0], "approach_velocity_mps"),
        "the approach flow is sheared: {sensors:?}"
    );
    // The scene's velocity is the depth average: 7.5 m/s, 15 m/s at the surface, and the
    // study's imposed velocity at h/2 is the average.
    assert_eq!(f(&s, "imposed_velocity_mps"), 7.5);
    assert_eq!(f(&s, "velocity_mean_mps"), 7.5);
    assert_eq!(f(&s, "velocity_surface_mps"), 15.0);
    let r = &s["reference"];
    assert_eq!(f(r, "imposed_velocity_mid_mps"), 7.5);
    assert!(
        (f(r, "froude") - 7.5 / (9.81f64 * 0.6).sqrt()).abs() < 1e-9,
        "{r}"
    );
    // h/2 = 0.6 m between the cells at 0.25 and 0.75 m: 0.3 of the way from the upper.
    let (lo, hi) = (
        f(&sensors[0], "pressure_mean_pa"),
        f(&sensors[1], "pressure_mean_pa"),
    );
    let mid = lo + 0.7 * (hi - lo);
    assert!(
        (f(r, "pressure_mid_pa") - mid).abs() <= 1e-9 * mid.abs(),
        "{r}"
    );
}

#[test]
fn the_reference_modulus_at_speed_stops_on_the_overlap_limit() {
    // E = 1e5 Pa at 12 m/s: the impact overlap alone is about a radius. Under the "stop"
    // policy (pylon scenes measure by default) the guard still stops it.
    let path = scene(
        "soft",
        "mini-plug",
        "[flow]\nvelocity = 12.0\nlength = 4.0\n[pylon]\nx = 3.0\n[contact]\nmodulus = 1.0e5\n\
         [run]\noverlap = \"stop\"\n",
    );
    let (result, summary) = run("soft", &path, &["--duration", "0.15"]);
    let err = result.expect_err("must stop");
    eprintln!("{err}");
    assert!(err.contains("limit crossed"), "{err}");
    assert!(
        err.contains("max_overlap_ratio") || err.contains("through the pylon"),
        "{err}"
    );
    assert!(
        err.contains("stiffer contact") && err.contains("slower flow"),
        "{err}"
    );
    assert!(!err.contains('\n'));
    let s = summary.expect("summary kept");
    assert_eq!(s["error"].as_str(), Some(err.as_str()));
    assert!(f(&s, "impact_overlap_ratio") > 0.9);
}

#[test]
fn the_soft_reference_material_is_measured_not_stopped() {
    // The study's E = 1e5 Pa with 20 kPa of cohesion under the pylon scenes' default
    // overlap = "measure": the run ends, and the summary reports the overlaps.
    let path = scene(
        "soft-measure",
        "mini-plug",
        "[contact]\nmodulus = 1.0e5\nsigma_coh = 20000.0\n[sensors]\nstart = 0.01\n",
    );
    let (result, summary) = run("soft-measure", &path, &["--duration", "0.04"]);
    result.expect("runs to its end");
    let s = summary.unwrap();
    assert!(s["error"].is_null(), "{}", s["error"]);
    let o = &s["overlap"];
    assert_eq!(o["policy"].as_str(), Some("measure"), "{o}");
    assert!(o["contacts_sampled"].as_u64().unwrap() > 1000, "{o}");
    assert!(o["window_steps"].as_u64().unwrap() > 0, "{o}");
    let (p99, max) = (f(o, "p99_ratio"), f(o, "max_ratio"));
    // Soft grains overlap: the 99th percentile is well above the stiff presets' few %,
    // and below the largest overlap of every step.
    assert!(p99 > 0.05 && p99 <= max, "p99 {p99}, max {max}");
    let beyond_half = f(o, "fraction_beyond_half_radius");
    assert!((0.0..=1.0).contains(&beyond_half), "{o}");
    assert!(f(o, "fraction_beyond_radius") <= beyond_half, "{o}");
    assert!(o["pylon"]["contacts_sampled"].as_u64().unwrap() > 0, "{o}");
    assert!(o["jam"]["contacts_sampled"].as_u64().unwrap() > 0, "{o}");
    assert!(o["before_window_max_ratio"].as_f64().is_some(), "{o}");
}

#[test]
fn a_step_too_long_for_the_skin_stops_with_the_fix() {
    let path = scene(
        "fast",
        "mini-shear",
        "[run]\nskin_ratio = 0.05\ndt_ratio = 0.19\n[sensors]\nstart = 0.0\n[contact]\nmodulus = 1.0e6\n",
    );
    let (result, _) = run("fast", &path, &["--duration", "0.02"]);
    let err = result.expect_err("must stop");
    eprintln!("{err}");
    assert!(err.contains("half the neighbour skin"), "{err}");
    assert!(
        err.contains("smaller time step") && err.contains("skin_ratio"),
        "{err}"
    );
}

#[test]
fn walls_mode_refuses_a_run_that_would_reach_the_pylon() {
    let path = scene("long", "mini-plug", "");
    let (result, summary) = run("long", &path, &["--duration", "2.0"]);
    let err = result.expect_err("refused");
    eprintln!("{err}");
    assert!(
        err.contains("walls mode") && err.contains("run at most 0.375 s"),
        "{err}"
    );
    assert!(summary.is_none(), "refused before running");
}

#[test]
fn bad_pylon_scenes_are_refused_with_one_line() {
    for (extra, needle) in [
        ("[flow]\nspeed = 3.0\n", "unknown key 'speed' in [flow]"),
        ("[flow]\nmode = \"pipe\"\n", "unknown mode \"pipe\""),
        ("[pylon]\nwidth = 2.0\n", "must be narrower than the flow"),
        ("[sensors]\nlowest = 3.0\n", "below the flow height"),
        ("[pylon]\nwedge_half_angle = 2.0\n", "wedge_half_angle"),
        (
            "[run]\ndt = 1e-4\ndt_ratio = 0.1\n",
            "either dt or dt_ratio",
        ),
        (
            "[run]\ngravity = [0.0, 0.0, 9.81]\n",
            "[run] gravity: the snow settles and flows on the floor z = 0: gravity must point down",
        ),
        (
            "[run]\ngravity = [9.81, 0.0, 0.0]\n",
            "gravity must point down",
        ),
    ] {
        let path = scene("bad", "mini-plug", extra);
        let (result, _) = run("bad", &path, &["--duration", "0.01"]);
        let err = result.expect_err(extra);
        assert!(err.contains(needle), "{extra}: {err}");
        assert!(!err.contains('\n'));
    }
    let path = scratch().join("nobase.toml");
    std::fs::write(&path, "base = \"vdls-nothing\"\n").unwrap();
    let (result, _) = run("nobase", &path, &[]);
    assert!(result
        .unwrap_err()
        .contains("unknown preset 'vdls-nothing'"));
}

#[test]
fn same_bits_for_any_thread_count_and_from_the_cache() {
    // The window starts with the flow: a 0.03 s run of the preset's 0.1 s start would
    // have no samples (refused), and the sensors compared below are measured ones.
    let path = scene(
        "det",
        "mini-plug",
        "[contact]\nsigma_coh = 2000.0\nmodulus = 1.0e6\n[sensors]\nstart = 0.0\n",
    );
    let hash = |threads: &str| {
        let (result, summary) = run("det", &path, &["--duration", "0.03", "--threads", threads]);
        result.unwrap();
        let s = summary.unwrap();
        (
            s["state_hash"].as_str().unwrap().to_owned(),
            s["packing_from_cache"].as_bool().unwrap(),
            (
                s["sensors"].clone(),
                s["face_load"].clone(),
                s["overlap"].clone(),
            ),
        )
    };
    let first = hash("2");
    let (one, cached, sensors) = hash("1");
    assert!(
        cached,
        "the second run reads the settled packing from the cache"
    );
    assert_eq!(first.0, one, "1 and 2 threads differ");
    // The overlap walk runs on the threads too: its counts come out the same.
    assert!(
        sensors.2["contacts_sampled"].as_u64().unwrap() > 0,
        "{}",
        sensors.2
    );
    assert_eq!(first.2, sensors);
}
