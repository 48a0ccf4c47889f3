//! The study's report on synthetic sweep folders with known answers: the decomposition,
//! the standoff per threshold, the log–log slope, the Pareto front and the stability
//! classes; `sionne report` writes every chart (SVG and PNG) and a report that references
//! each; bad input is refused with one line.
//!
//! The fixtures are made here (no simulation runs): a reference sweep over velocity ×
//! cohesion of the `mini-plug` scene with p = ρU²/2 + friction(z) + cohesion(σ, U), an
//! accuracy sweep and a stability sweep. The reference folder is kept under the target's
//! temp folder (`study-tests/reference`) to look at.

use clap::Parser;
use serde_json::{json, Value};
use sionne_host::cli::{execute, Cli};
use sionne_host::study::{self, load::Kind, stability::Class, ReportOptions};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const G: f64 = 9.81;
/// Bulk density of the synthetic flows, kg/m³.
const RHO: f64 = 300.0;
/// Flow height of `mini-plug`, m.
const H: f64 = 1.5;
/// Cell heights of `mini-plug`, m.
const CELLS: [f64; 3] = [0.25, 0.75, 1.25];
/// Median contact force of the synthetic control volume, N.
const MEDIAN: f64 = 20.0;

fn folder(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("study-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Frictional part of the synthetic pressure at height z, Pa.
fn friction(z: f64) -> f64 {
    500.0 + 2000.0 * (H - z) / H
}

/// Cohesive part of the synthetic pressure, Pa.
fn cohesion(sigma: f64, u: f64) -> f64 {
    0.3 * sigma * 2.0 / u
}

/// Decay length of the synthetic force profile, m.
fn decay(u: f64, sigma: f64) -> f64 {
    0.05 * u + sigma * 1e-5
}

/// The synthetic force profile: slabs of 0.08 m from −2 m to the leading edge, mean
/// force = median · (0.5 + 3·e^{x/L}).
fn force_profile(u: f64, sigma: f64) -> Value {
    let l = decay(u, sigma);
    let slabs: Vec<Value> = (0..25)
        .rev()
        .map(|k| {
            let x = -0.04 - 0.08 * f64::from(k);
            // the slab's median is what the standoff compares; the mean is above it
            let f = MEDIAN * (0.5 + 3.0 * (x / l).exp());
            json!({"x_m": x, "mean_force_n": 1.5 * f, "median_force_n": f, "contacts": 12.0})
        })
        .collect();
    Value::Array(slabs)
}

/// A pylon summary with the given cell pressures.
fn summary(u: f64, sigma: f64, pressures: &[f64], extra: &[(&str, Value)]) -> Value {
    let sigma_zz = RHO * G * H / 2.0;
    let sensors: Vec<Value> = CELLS
        .iter()
        .zip(pressures)
        .map(|(z, p)| {
            let half = json!({"pressure_mean_pa": p, "pressure_std_pa": 0.3 * p, "samples": 100});
            json!({"height_m": z, "pressure_mean_pa": p, "pressure_std_pa": 0.3 * p,
                   "velocity_mean_mps": 0.9 * u, "velocity_std_mps": 0.2, "samples": 200,
                   "empty_probe_samples": 0, "first_half": half, "second_half": half})
        })
        .collect();
    let mut s = json!({
        "scene": "mini-plug", "particles": 15204, "steps": 5399, "dt_s": 5e-5, "dt_crit_s": 5e-4,
        "wall_s": 60.0, "precision": "f32", "error": null, "mode": "walls", "profile": "plug",
        "imposed_velocity_mps": u, "flow_height_m": H, "sigma_coh_pa": sigma,
        "froude": u / (G * H).sqrt(), "bond_number": sigma / sigma_zz,
        "bulk_density_kg_m3": RHO, "sigma_zz_pa": sigma_zz, "sensors": sensors,
        "flow_time_s": 0.3, "dt_ratio": 0.1, "max_overlap_ratio_seen": 0.4,
        "impact_overlap_ratio": 0.3, "wall_s_per_simulated_s": 200.0,
        "contact_force_median_n": MEDIAN, "contact_force_peak_n": 6.0 * MEDIAN,
        "force_profile": force_profile(u, sigma),
    });
    // The rest of a summary (the run's fields the study does not read).
    let rest = json!({
        "time_s": 0.27, "threads": 2, "particle_steps_per_s": 1.4e6, "rebuilds": 100,
        "ke_translational_j": 1.0e3, "ke_rotational_j": 10.0, "contacts": 40000,
        "max_overlap_ratio": 0.1, "bonds": 0, "bonds_broken": 0, "bonds_formed": 0,
        "state_hash": "0123456789abcdef", "sample_every_steps": 18, "particles_generated": 16000,
        "packing_from_cache": true, "settle_wall_s": 0.0, "settle_mean_speed_mps": 0.0,
    });
    for (k, v) in rest.as_object().unwrap() {
        s[k.as_str()] = v.clone();
    }
    for (k, v) in extra {
        s[*k] = v.clone();
    }
    s
}

/// `summary` with a load that climbs through the window: each cell reads `1 − d` of its
/// mean over the first half and `1 + d` over the second.
fn drifting(mut summary: Value, d: f64) -> Value {
    for c in summary["sensors"].as_array_mut().unwrap() {
        let p = c["pressure_mean_pa"].as_f64().unwrap();
        c["first_half"]["pressure_mean_pa"] = json!((1.0 - d) * p);
        c["second_half"]["pressure_mean_pa"] = json!((1.0 + d) * p);
    }
    summary
}

/// The synthetic cell pressures at (U, σ).
fn pressures(u: f64, sigma: f64) -> Vec<f64> {
    CELLS
        .iter()
        .map(|&z| 0.5 * RHO * u * u + friction(z) + cohesion(sigma, u))
        .collect()
}

fn line(
    index: usize,
    id: &str,
    label: Option<&str>,
    params: Value,
    status: &str,
    error: Option<&str>,
    summary: Option<Value>,
) -> String {
    let exit = i32::from(status != "ok");
    let v = json!({"case": id, "index": index, "label": label, "build": "f32", "params": params,
                   "exit_code": exit, "status": status, "error": error, "summary": summary});
    v.to_string()
}

/// A section of force chains in front of the `mini-plug` pylon (leading edge x = 2 m).
fn chains() -> String {
    let mut s = "x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n\n".to_owned();
    for i in 0..22 {
        for j in 0..18 {
            let x = 2.0 - 0.04 - 0.08 * f64::from(i);
            let z = 0.04 + 0.08 * f64::from(j);
            let f = MEDIAN
                * (1.0 + 3.0 * ((x - 2.0) / 0.3).exp())
                * (1.0 + 0.5 * (f64::from(i * 7 + j * 3)).sin());
            let _ = writeln!(s, "{x},0.9,{z},{},0.9,{z},{f}", x + 0.08);
            let _ = writeln!(s, "{x},0.9,{z},{x},0.9,{},{}", z + 0.08, 0.6 * f);
        }
    }
    s
}

/// The reference fixture: plug flow, U = 2, 4, 6, 8 m/s × σ = 0, 5, 15.6 kPa; one
/// stopped case, one refused case, one older run without the contact-force fields.
fn reference_fixture(name: &str) -> PathBuf {
    let d = folder(name);
    std::fs::write(
        d.join("sweep.toml"),
        "name = \"plug-study\"\nscene = \"mini-plug\"\nkind = \"reference\"\nthreads = 2\n\
         [grid]\n\"flow.velocity\" = [2.0, 4.0, 6.0, 8.0]\n\"contact.sigma_coh\" = [0.0, 5000.0, 15600.0]\n",
    )
    .unwrap();
    let mut lines = Vec::new();
    let mut k = 0;
    for u in [2.0, 4.0, 6.0, 8.0] {
        for sigma in [0.0, 5000.0, 15600.0] {
            let id = format!("{k:03}-velocity={u}-sigma_coh={sigma}");
            let params = json!({"flow.velocity": u, "contact.sigma_coh": sigma});
            lines.push(line(
                k,
                &id,
                None,
                params,
                "ok",
                None,
                Some({
                    let s = summary(u, sigma, &pressures(u, sigma), &[]);
                    // the fastest cohesive case's load climbs through its window
                    if u == 8.0 && sigma == 15600.0 {
                        drifting(s, 0.2)
                    } else {
                        s
                    }
                }),
            ));
            if u == 4.0 {
                let dir = d.join("cases").join(&id);
                std::fs::create_dir_all(&dir).unwrap();
                std::fs::write(dir.join("force_chains.csv"), chains()).unwrap();
            }
            k += 1;
        }
    }
    // an older run at 10 m/s: no contact-force readings, an empty profile, no window
    // halves
    let mut old = summary(10.0, 0.0, &pressures(10.0, 0.0), &[]);
    for c in old["sensors"].as_array_mut().unwrap() {
        let c = c.as_object_mut().unwrap();
        c.remove("first_half");
        c.remove("second_half");
    }
    for f in ["contact_force_median_n", "contact_force_peak_n"] {
        old.as_object_mut().unwrap().remove(f);
    }
    old["force_profile"] = json!([]);
    lines.push(line(
        k,
        "012-velocity=10-sigma_coh=0",
        None,
        json!({"flow.velocity": 10.0, "contact.sigma_coh": 0.0}),
        "ok",
        None,
        Some(old),
    ));
    let stopped = summary(
        12.0,
        5000.0,
        &[],
        &[(
            "error",
            json!("/somewhere/scene.toml: overlap 1.1 R at the pylon"),
        )],
    );
    lines.push(line(
        k + 1,
        "013-velocity=12-sigma_coh=5000",
        None,
        json!({"flow.velocity": 12.0, "contact.sigma_coh": 5000.0}),
        "stopped",
        Some("/somewhere/scene.toml: overlap 1.1 R at the pylon"),
        Some(stopped),
    ));
    lines.push(line(
        k + 2,
        "014-velocity=30-sigma_coh=0",
        None,
        json!({"flow.velocity": 30.0, "contact.sigma_coh": 0.0}),
        "refused",
        Some("walls mode: the upstream wall would reach the pylon"),
        None,
    ));
    with_results(d, &lines)
}

/// Write `lines` as the folder's `results.jsonl`; returns the folder.
fn with_results(d: PathBuf, lines: &[String]) -> PathBuf {
    std::fs::write(d.join("results.jsonl"), lines.join("\n") + "\n").unwrap();
    d
}

/// `sionne report DIR` succeeds with `charts` all there (see `check_outputs`); the
/// report's text and the numbers behind it.
fn reported(dir: &Path, charts: &[&str]) -> (String, study::Findings) {
    report(dir, &[]).unwrap();
    let text = check_outputs(dir, charts);
    let f = study::analyse(study::load::study(dir).unwrap(), ReportOptions::default());
    (text, f)
}

fn report(dir: &Path, extra: &[&str]) -> Result<(), String> {
    let mut args = vec!["sionne", "report", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    execute(Cli::try_parse_from(args).map_err(|e| e.to_string())?).map_err(|e| e.to_string())
}

/// Every chart of `names` is there as SVG and PNG, non-empty, with a PNG signature, and
/// the report references each PNG relatively and has no absolute path.
fn check_outputs(dir: &Path, names: &[&str]) -> String {
    let text = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for n in names {
        let svg = std::fs::read(dir.join(format!("charts/{n}.svg"))).unwrap_or_default();
        assert!(
            svg.len() > 500 && svg.starts_with(b"<svg"),
            "charts/{n}.svg"
        );
        let png = std::fs::read(dir.join(format!("charts/{n}.png"))).unwrap_or_default();
        assert!(png.len() > 1000, "charts/{n}.png");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "charts/{n}.png signature");
        assert!(
            text.contains(&format!("](charts/{n}.png)")),
            "report.md lacks charts/{n}.png"
        );
    }
    let root = dir.to_str().unwrap();
    assert!(
        !text.contains(root) && !text.contains("/somewhere"),
        "absolute path in report.md"
    );
    text
}

/// A folder where some planned cases have no result yet (a sweep still running, or Slurm
/// tasks not collected): the report says so at the top and lists them as not run.
#[test]
fn an_incomplete_sweep_is_reported_as_such() {
    let d = reference_fixture("incomplete");
    let text = std::fs::read_to_string(d.join("results.jsonl")).unwrap();
    let mut planned: Vec<Value> = text
        .lines()
        .map(|l| json!({"case": serde_json::from_str::<Value>(l).unwrap()["case"]}))
        .collect();
    let finished = planned.len();
    let write = |p: &[Value]| {
        std::fs::write(d.join("cases.json"), serde_json::to_string(p).unwrap()).unwrap();
    };
    write(&planned);
    let (text, f) = reported(&d, sionne_tests::PLUG_REFERENCE_CHARTS);
    assert!(
        !text.contains("Incomplete"),
        "every planned case has a result"
    );
    assert!(f.study.not_run().is_empty());

    planned.insert(1, json!({"case": "099-velocity=50-sigma_coh=0"}));
    write(&planned);
    let (text, f) = reported(&d, sionne_tests::PLUG_REFERENCE_CHARTS);
    let head = format!(
        "**Incomplete: {finished} of {} cases have a result; not run yet: 099-velocity=50-sigma_coh=0.**",
        finished + 1
    );
    assert!(text.contains(&head), "{}", &text[..text.len().min(600)]);
    assert!(text.contains("| 099-velocity=50-sigma_coh=0 |  |  | not run |  |"));
    assert_eq!(f.study.not_run(), vec!["099-velocity=50-sigma_coh=0"]);

    std::fs::write(d.join("cases.json"), "{\"case\": 1}").unwrap();
    let e = report(&d, &[]).expect_err("a malformed cases.json");
    assert!(e.contains("cases.json: not a list of cases"), "{e}");
}

#[test]
fn reference_sweep_numbers_charts_and_report() {
    let (text, f) = reported(
        &reference_fixture("reference"),
        sionne_tests::PLUG_REFERENCE_CHARTS,
    );
    for section in [
        "## Steadiness over the window",
        "## Pressure decomposition",
        "## Slope of log",
        "## Mobilized domain",
        "## Bulk density",
        "## Definitions",
        "## Notes",
    ] {
        assert!(text.contains(section), "{section}");
    }
    assert!(
        text.contains("no `contact_force_median_n`"),
        "the missing field is said"
    );
    assert!(
        text.contains("scene.toml: overlap 1.1 R"),
        "the stopped case's error, without its folder"
    );

    // The numbers, through the library.
    assert_eq!(f.study.sweep.kind, Kind::Reference);
    let at = |u: f64, s: f64| {
        f.decomposition
            .iter()
            .find(|x| x.velocity_mps == u && x.sigma_coh_pa == s)
            .unwrap()
    };
    let mean_friction = CELLS.iter().map(|z| friction(*z)).sum::<f64>() / 3.0;
    let d6 = at(6.0, 15600.0);
    assert!((d6.inertial_pa - 0.5 * RHO * 36.0).abs() < 1e-6);
    assert!((d6.frictional_pa - mean_friction).abs() < 1e-6);
    assert!((d6.cohesive_pa - cohesion(15600.0, 6.0)).abs() < 1e-6);
    let p0 = 0.5 * RHO * 36.0 + mean_friction;
    assert!((d6.amplification - (p0 + cohesion(15600.0, 6.0)) / p0).abs() < 1e-12);
    // The standoff: 0.5 + 3·e^{x/L} > t ⇔ x > L·ln((t − 0.5)/3); the furthest slab's upstream face.
    let r = f
        .runs
        .iter()
        .position(|r| r.id.starts_with("004-"))
        .unwrap();
    let l = decay(4.0, 5000.0);
    for s in &f.standoffs[r] {
        let x = l * ((s.threshold - 0.5) / 3.0).ln();
        // slab faces are multiples of 0.08 m: the furthest slab whose centre is above x
        let expected = ((-x - 0.04) / 0.08).floor() * 0.08 + 0.08;
        assert!(!s.whole_profile);
        assert!(
            (s.distance_m - expected).abs() < 1e-9,
            "t = {}: {} vs {expected}",
            s.threshold,
            s.distance_m
        );
    }
    // Older run: no standoff, and it still has its pressures.
    let old = f
        .runs
        .iter()
        .position(|r| r.id.starts_with("012-"))
        .unwrap();
    assert!(f.standoffs[old].is_empty());
    assert!(f.runs[old].pressure_pa.is_some());
    // Steadiness: the one case whose load climbs by ±20 % about its mean drifts; the
    // steady ones do not; the older run has no halves and is said to lack them.
    assert!(
        text.contains("**1 of 12 run(s) drift** (|z| > 2): 011-velocity=8-sigma_coh=15600; 1 usable run(s) have no halves"),
        "{}",
        text.lines().filter(|l| l.contains("drift")).collect::<Vec<_>>().join("\n")
    );
    assert!(f.steadiness[old].is_none());
    for (r, st) in f.runs.iter().zip(&f.steadiness) {
        let Some(st) = st else { continue };
        let p = r.pressure_pa.unwrap();
        if r.id.starts_with("011-") {
            assert!((st.pressure_pa[0] - 0.8 * p).abs() < 1e-9 * p);
            assert!((st.change() - 0.5).abs() < 1e-12 && st.drifts(), "{st:?}");
        } else {
            assert_eq!(st.pressure_pa, [p, p], "{}", r.id);
            assert!(!st.drifts(), "{}", r.id);
        }
    }
    // The slope over the top three velocities of the cohesionless runs is that of
    // ρU²/2 + const: below 2 and rising with U.
    let s0 = f.slopes.iter().find(|s| s.sigma_coh_pa == 0.0).unwrap();
    assert_eq!(s0.velocities_mps, vec![6.0, 8.0, 10.0]);
    assert!(s0.slope > 1.0 && s0.slope < 2.0, "{}", s0.slope);
}

#[test]
fn thresholds_and_density_options() {
    let d = reference_fixture("options");
    report(&d, &["--thresholds", "1.5,2.5", "--density", "400"]).unwrap();
    let text = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert!(text.contains("standoff at 2.5 × median (m)"));
    assert!(text.contains("ρ = 400 kg/m³ (given with --density)"));
    refused(&d, &["--thresholds", "1,-2"], "--thresholds");
    refused(&d, &["--density", "0"], "--density");
}

/// An accuracy sweep: the reference labelled, cases at larger dt and in f32 with known
/// errors and wall times.
fn accuracy_fixture() -> PathBuf {
    let d = folder("accuracy");
    std::fs::write(
        d.join("sweep.toml"),
        "name = \"speed\"\nscene = \"mini-plug\"\nkind = \"accuracy\"\n",
    )
    .unwrap();
    let base = pressures(4.0, 0.0);
    // (id, label, dt ratio, build, relative error, wall s)
    let cases = [
        ("000-ref", Some("reference"), 0.02, "f64", 0.0, 400.0),
        ("001-dt=0.05", None, 0.05, "f32", 0.005, 150.0),
        ("002-dt=0.1", None, 0.1, "f32", 0.03, 80.0),
        ("003-dt=0.1-f64", None, 0.1, "f64", 0.03, 120.0),
        ("004-dt=0.2", None, 0.2, "f32", 0.12, 40.0),
    ];
    let mut lines = Vec::new();
    for (k, (id, label, dt, build, e, wall)) in cases.iter().enumerate() {
        let p: Vec<f64> = base.iter().map(|p| p * (1.0 + e)).collect();
        let s = summary(
            4.0,
            0.0,
            &p,
            &[
                ("wall_s", json!(wall)),
                ("dt_ratio", json!(dt)),
                ("precision", json!(build)),
            ],
        );
        let mut v: Value = serde_json::from_str(&line(
            k,
            id,
            *label,
            json!({"run.dt_ratio": dt}),
            "ok",
            None,
            Some(s),
        ))
        .unwrap();
        v["build"] = json!(build);
        lines.push(v.to_string());
    }
    lines.push(line(
        5,
        "005-dt=0.5",
        None,
        json!({"run.dt_ratio": 0.5}),
        "refused",
        Some("dt above the bound"),
        None,
    ));
    with_results(d, &lines)
}

#[test]
fn accuracy_sweep_front_and_recommendation() {
    let (text, f) = reported(&accuracy_fixture(), &["accuracy"]);
    assert!(text.contains("### Recommendation"));
    let a = f.accuracy.as_ref().unwrap();
    assert_eq!(a.reference, "000-ref");
    let front: Vec<&str> = a
        .points
        .iter()
        .filter(|p| p.on_front)
        .map(|p| p.id.as_str())
        .collect();
    // 003 (same error as 002, dearer) is dominated
    assert_eq!(front, vec!["001-dt=0.05", "002-dt=0.1", "004-dt=0.2"]);
    let e2 = a
        .points
        .iter()
        .find(|p| p.id == "002-dt=0.1")
        .unwrap()
        .error;
    assert!((e2 - 0.03).abs() < 1e-12);
    // noise of the reference: SE_k = 0.3·p_k/√n_eff, n_eff = T/τ = 0.2 s/(2·0.04 m/3.6 m/s) = 9
    // (the probe reads 0.9 U = 3.6 m/s)
    assert!((a.noise.unwrap() - 0.1).abs() < 1e-9, "{:?}", a.noise);
    assert!(a.excluded.iter().any(|(id, _)| id == "005-dt=0.5"));
}

/// A synthetic run: its cell pressures and other summary fields.
type Run = (Vec<f64>, Vec<(&'static str, Value)>);

/// A stability sweep: dt × velocity × cohesion with each class represented.
fn stability_fixture() -> PathBuf {
    let d = folder("stability");
    std::fs::write(
        d.join("sweep.toml"),
        "name = \"dt\"\nscene = \"mini-plug\"\nkind = \"stability\"\n",
    )
    .unwrap();
    let mut lines = Vec::new();
    let mut k = 0;
    for sigma in [0.0, 5000.0] {
        for u in [2.0, 4.0, 8.0] {
            for dt in [0.05, 0.1, 0.2, 0.4] {
                let id = format!("{k:03}-u={u}-s={sigma}-dt={dt}");
                let params =
                    json!({"flow.velocity": u, "contact.sigma_coh": sigma, "run.dt_ratio": dt});
                let ok = pressures(u, sigma);
                let dt_ratio = ("dt_ratio", json!(dt));
                // (status, error, cell pressures, other summary fields); None: no summary
                let (status, error, run): (&str, Option<&str>, Option<Run>) =
                    if dt == 0.4 && u == 8.0 {
                        (
                            "refused",
                            Some("run.dt 2e-4 s above the bound 1.9e-4 s"),
                            None,
                        )
                    } else if dt == 0.4 && u == 4.0 {
                        let e = ("error", json!("overlap 1.02 R"));
                        (
                            "stopped",
                            Some("overlap 1.02 R"),
                            Some((vec![], vec![e, dt_ratio])),
                        )
                    } else if dt == 0.2 && u == 8.0 && sigma > 0.0 {
                        // 60 % off the smallest-dt run: wrong, nobody stopped it
                        let p = ok.iter().map(|x| 1.6 * x).collect();
                        ("ok", None, Some((p, vec![dt_ratio])))
                    } else if dt == 0.4 && u == 2.0 && sigma == 0.0 {
                        let dense = ("bulk_density_kg_m3", json!(620.0));
                        ("ok", None, Some((ok, vec![dt_ratio, dense])))
                    } else {
                        let p = ok.iter().map(|x| x * (1.0 + dt * 0.2)).collect();
                        ("ok", None, Some((p, vec![dt_ratio])))
                    };
                let summary = run.map(|(p, extra)| summary(u, sigma, &p, &extra));
                let l = line(k, &id, None, params, status, error, summary);
                lines.push(l);
                k += 1;
            }
        }
    }
    // Two replicas of the first point (u = 2, σ = 0, dt = 0.05), the velocity 0.1 % off:
    // they join it, and stay out of the velocity table.
    for u in [2.002, 1.998] {
        let id = format!("{k:03}-replica-u={u}");
        let params = json!({"flow.velocity": u, "contact.sigma_coh": 0.0, "run.dt_ratio": 0.05});
        let p: Vec<f64> = pressures(2.0, 0.0).iter().map(|x| x * 1.01).collect();
        let s = summary(u, 0.0, &p, &[("dt_ratio", json!(0.05))]);
        lines.push(line(k, &id, Some("replica"), params, "ok", None, Some(s)));
        k += 1;
    }
    with_results(d, &lines)
}

#[test]
fn stability_sweep_classes_and_the_plain_warning() {
    let (text, f) = reported(&stability_fixture(), &["stability"]);
    assert!(
        text.contains("**Wrong but not caught: 2 point(s)"),
        "{text}"
    );
    let p = f.stability.as_ref().unwrap();
    let class = |id: &str| p.iter().find(|x| x.id.starts_with(id)).unwrap().class;
    assert_eq!(class("000-"), Class::Stable); // u=2, σ=0, dt=0.05: the baseline
    let base = p.iter().find(|x| x.id.starts_with("000-")).unwrap();
    assert_eq!(base.runs, 3, "the baseline and its two replicas");
    assert_eq!(p.len(), 24, "one point per case that is not a replica");
    assert_eq!(class("002-"), Class::Stable); // 3 % off the baseline
    assert_eq!(class("003-"), Class::WrongNotCaught); // bulk density above ρp
    assert_eq!(class("007-"), Class::StoppedByGuard);
    assert_eq!(class("011-"), Class::Refused);
    assert_eq!(class("022-"), Class::WrongNotCaught); // σ=5 kPa, u=8, dt=0.2: 60 % off
                                                      // What each velocity tests: the runs that ended (the fixture's have no approach flow
                                                      // and a largest overlap of 0.40 R).
    for row in [
        "| 2 | 8 | – | 0.40 |",
        "| 4 | 6 | – | 0.40 |",
        "| 8 | 6 | – | 0.40 |",
    ] {
        assert!(text.contains(row), "{row}");
    }
    // (the per-run tables list the replicas; the velocity table would give each a row)
    for row in ["| 2.002 | 1 | – | 0.40 |", "| 1.998 | 1 | – | 0.40 |"] {
        assert!(!text.contains(row), "a replica has a row of its own: {row}");
    }
    assert_eq!(
        p.iter()
            .filter(|x| x.class == Class::WrongNotCaught)
            .count(),
        2
    );
}

/// `sionne report DIR` fails with one line that contains `needle`.
fn refused(dir: &Path, extra: &[&str], needle: &str) {
    let e = report(dir, extra).unwrap_err();
    assert!(e.contains(needle) && !e.contains('\n'), "{e}");
}

#[test]
fn bad_input_is_one_line() {
    let d = folder("bad");
    refused(&d, &[], "sweep.toml: not found");
    std::fs::write(
        d.join("sweep.toml"),
        "scene = \"mini-plug\"\nkind = \"speed\"\n",
    )
    .unwrap();
    refused(&d, &[], "unknown kind \"speed\"");
    std::fs::write(
        d.join("sweep.toml"),
        "scene = \"mini-plug\"\nkind = \"reference\"\n",
    )
    .unwrap();
    refused(&d, &[], "results.jsonl: not found");
    let summary = summary(4.0, 0.0, &pressures(4.0, 0.0), &[]);
    let good = line(0, "000", None, json!({}), "ok", None, Some(summary));
    let bad = "{\"case\": \"001\", \"index\": 1, \"status\": \"done\"}";
    std::fs::write(d.join("results.jsonl"), format!("{good}\n{bad}\n")).unwrap();
    refused(&d, &[], "results.jsonl:2:");
    std::fs::write(d.join("results.jsonl"), "not json\n").unwrap();
    refused(&d, &[], "results.jsonl:1:");
    refused(&d.join("nothing-here"), &[], "not a folder");
    assert!(!d.join("report.md").exists());
}

/// A sweep of three replicas (the packing seed varies) at each of two cohesions: the
/// groups, their means, the run-to-run SE (std/√N), the within-run SE (√(Σ SE²)/N) and
/// their ratio, and the decomposition over the group means.
#[test]
fn replicas_are_grouped_with_both_errors() {
    let d = folder("replicas");
    std::fs::write(
        d.join("sweep.toml"),
        "name = \"replicas\"\nscene = \"mini-plug\"\nkind = \"reference\"\n\
         [grid]\n\"contact.sigma_coh\" = [0.0, 5000.0]\n\"particles.generate.seed\" = [1, 2, 3]\n",
    )
    .unwrap();
    // p̄ of each replica: the synthetic profile scaled by 0.9, 1.0, 1.2
    let scales = [0.9, 1.0, 1.2];
    let mut lines = Vec::new();
    let mut k = 0;
    for sigma in [0.0, 5000.0] {
        for (seed, scale) in [1, 2, 3].iter().zip(scales) {
            let p: Vec<f64> = pressures(4.0, sigma).iter().map(|p| p * scale).collect();
            let mut s = summary(4.0, sigma, &p, &[]);
            // the face load, with a batch-means SE
            let face = 1.1 * scale * p.iter().sum::<f64>() / p.len() as f64;
            s["face_load"] = json!({"projected_area_m2": 0.9, "pressure_mean_pa": face,
                "pressure_std_pa": 0.1 * face, "pressure_se_pa": 0.01 * face, "samples": 200,
                "first_half": {"pressure_mean_pa": face, "pressure_std_pa": 1.0, "samples": 100},
                "second_half": {"pressure_mean_pa": face, "pressure_std_pa": 1.0, "samples": 100},
                "bands": []});
            let id = format!("{k:03}-sigma_coh={sigma}-seed={seed}");
            let params = json!({"contact.sigma_coh": sigma, "particles.generate.seed": seed});
            lines.push(line(k, &id, None, params, "ok", None, Some(s)));
            k += 1;
        }
    }
    let dir = with_results(d, &lines);
    let (text, f) = reported(&dir, &["loglog_pressure_velocity"]);
    assert_eq!(f.groups.len(), 2, "two groups of three");
    assert_eq!(f.merged.len(), 2);
    for (g, sigma) in f.groups.iter().zip([0.0, 5000.0]) {
        assert_eq!(g.ids.len(), 3);
        assert_eq!(g.usable, 3);
        let p0: f64 = pressures(4.0, sigma).iter().sum::<f64>() / 3.0;
        let values: Vec<f64> = scales.iter().map(|s| s * p0).collect();
        let mean = values.iter().sum::<f64>() / 3.0;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 2.0;
        let q = g.pressure.unwrap();
        assert!((q.mean - mean).abs() < 1e-6 * mean, "{} vs {mean}", q.mean);
        let r2r = (var / 3.0).sqrt();
        assert!((q.run_to_run_se.unwrap() - r2r).abs() < 1e-6 * r2r);
        // the within-run SE: each run's own SE(p̄), combined over the mean
        let runs: Vec<&study::analysis::Run> =
            f.runs.iter().filter(|r| g.ids.contains(&r.id)).collect();
        let within = runs
            .iter()
            .map(|r| r.pressure_se_pa.unwrap().powi(2))
            .sum::<f64>()
            .sqrt()
            / 3.0;
        assert!((q.within_se.unwrap() - within).abs() < 1e-9 * within);
        assert!((q.ratio().unwrap() - r2r / within).abs() < 1e-9);
        // the face load: its batch-means SE, 1 % of each run's
        let face = g.face.unwrap();
        // each run's face load is 1.1 × its scale × its own p̄ (itself scaled)
        let fs: Vec<f64> = values
            .iter()
            .zip(scales)
            .map(|(v, s)| 1.1 * s * v)
            .collect();
        let fw = fs.iter().map(|x| (0.01 * x).powi(2)).sum::<f64>().sqrt() / 3.0;
        assert!((face.within_se.unwrap() - fw).abs() < 1e-9 * fw);
        // the group's run carries the mean, with the run-to-run SE (3 runs)
        assert!((g.run.pressure_pa.unwrap() - mean).abs() < 1e-6 * mean);
        assert!(
            g.run.label.contains("mean of 3 replicas"),
            "{}",
            g.run.label
        );
        assert!(!g.run.params.contains_key("particles.generate.seed"));
    }
    // one decomposition per cohesion, not one per replica
    assert_eq!(f.decomposition.len(), 2);
    let b = f
        .decomposition
        .iter()
        .find(|x| x.sigma_coh_pa > 0.0)
        .unwrap();
    let ratio = f.groups[1].pressure.unwrap().mean / f.groups[0].pressure.unwrap().mean;
    assert!(
        (b.amplification - ratio).abs() < 1e-9,
        "{}",
        b.amplification
    );
    assert!(text.contains("## Replicas"));
    assert!(text.contains("## Face load (the low-noise load)"));
    assert!(text.contains("against 1"));
    // a single case is its own group
    assert!(!study::replicas::any(&study::replicas::groups(
        &f.runs[..1]
    )));
    assert!(study::replicas::is_replica_key("particles.generate.seed"));
    assert!(!study::replicas::is_replica_key("flow.velocity"));
}

/// The plan view of a case at mid-height (`mini-plug`: leading edge x = 2 m, centre
/// line y = 0.9 m): a velocity field slowing towards the pylon and a ring of strong
/// contacts at its nose; the chart is drawn, the mobilized domain in plan reaches the
/// strong ring and no further, and the log–log chart is drawn beside it.
#[test]
fn plan_view_and_log_log_charts_from_a_constructed_case() {
    let d = reference_fixture("plan");
    // a case at U*, the velocity with the most runs (ties: the highest)
    let id = "010-velocity=8-sigma_coh=5000";
    let case = d.join("cases").join(id);
    std::fs::create_dir_all(&case).unwrap();
    let mut field = "x_m,y_m,u_mps,v_mps,samples\n".to_owned();
    for i in 0..30 {
        for j in 0..22 {
            let (x, y) = (0.04 + 0.08 * f64::from(i), 0.04 + 0.08 * f64::from(j));
            if (2.0..2.9).contains(&x) && (y - 0.9).abs() < 0.3 {
                let _ = writeln!(field, "{x},{y},,,0");
            } else {
                let u = 4.0 * (1.0 - (-(2.0 - x).abs() / 0.5).exp()).max(0.1);
                let _ = writeln!(field, "{x},{y},{u},{},12", 0.3 * (y - 0.9));
            }
        }
    }
    std::fs::write(case.join("plan_view.csv"), field).unwrap();
    // strong contacts (10 × median) within 0.3 m of the nose on the centre line, weak elsewhere
    let mut chains = "x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n\n".to_owned();
    for i in 0..25 {
        for j in 0..22 {
            let (x, y) = (0.02 + 0.08 * f64::from(i), 0.04 + 0.08 * f64::from(j));
            let f = if x > 1.7 && (y - 0.9).abs() < 0.3 {
                10.0 * MEDIAN
            } else {
                0.2 * MEDIAN
            };
            let _ = writeln!(chains, "{x},{y},0.75,{},{y},0.75,{f}", x + 0.04);
        }
    }
    std::fs::write(case.join("plan_chains.csv"), chains).unwrap();
    let stem = format!("plan_view_{id}");
    let (text, f) = reported(&d, &[&stem, "loglog_pressure_velocity"]);
    assert!(text.contains("Plan view at mid-height"), "the caption");
    // the mobilized domain in plan at 1 × median, from these contacts
    let r = f.runs.iter().find(|r| r.id == id).unwrap();
    let outline = r.facts.outline.expect("mini-plug's pylon");
    let chains = study::load::chains_in(&d, id, "plan_chains.csv")
        .unwrap()
        .unwrap();
    let dom = study::plan::mobilized(&chains, MEDIAN, 1.0, &outline, 0.16).unwrap();
    assert!(
        dom.standoff_m > 0.15 && dom.standoff_m <= 0.33,
        "standoff in plan {}",
        dom.standoff_m
    );
    assert!(!dom.outline().is_empty());
    // the chart's data: arrows in the open flow only, the pylon drawn
    let field = study::plan::velocity_field(&d, id).unwrap().unwrap();
    let c = study::charts::plan::chart(r, &field, &chains, Some(&dom)).unwrap();
    assert!(!c.arrows.is_empty() && c.pylon.len() == 5);
    assert!(
        c.max_speed > 3.0 && c.max_speed <= 4.0 + 1.0,
        "{}",
        c.max_speed
    );
    let svg = std::fs::read_to_string(d.join(format!("charts/{stem}.svg"))).unwrap();
    assert!(svg.contains("mobilized"), "the legend names the outline");
    // the log–log chart's points are p at mid-depth: cells 0.25, 0.75, 1.25 → h/2 = 0.75
    let (series, lines) = study::charts::loglog::series_of(&f.merged, None, "");
    let zero = &series[0].1;
    let at4 = zero.iter().find(|p| (p.0 - 4.0).abs() < 1e-9).unwrap();
    assert!(
        (at4.1 - pressures(4.0, 0.0)[1] * 1e-3).abs() < 1e-9,
        "{at4:?}"
    );
    assert_eq!(lines.len(), 1);
    assert!(
        (lines[0].1 - RHO).abs() < 1e-9,
        "ρ the cohesionless runs' bulk density"
    );
}

/// `sionne run --plan-view --plan-chains` on a tiny plug flow (the `ci-plug` box, a few ms
/// of flow from the start): the velocity grid of 2 r̄ cells over the whole width, filled
/// only outside the pylon, moving downstream; the plan contacts in the mid-height slab.
#[test]
fn plan_view_output_of_a_short_pylon_run() {
    let d = folder("plan-run");
    let scene = d.join("tiny.toml");
    std::fs::write(
        &scene,
        format!(
            "base = \"mini-plug\"\n[flow]\nlength = 1.6\nwidth = 0.8\nheight = 0.6\n\
             [pylon]\nx = 1.1\nlength = 0.3\n[sensors]\nlowest = 0.15\nspacing = 0.3\nstart = 0.0\n\
             [run]\nduration = 0.005\n[particles]\ncache = \"{}\"\n",
            d.parent().unwrap().join("plan-run-cache").display()
        ),
    )
    .unwrap();
    let (velocity, chains) = (d.join("plan_view.csv"), d.join("plan_chains.csv"));
    execute(Cli::parse_from([
        "sionne",
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--threads",
        "1",
        "--plan-view",
        velocity.to_str().unwrap(),
        "--plan-chains",
        chains.to_str().unwrap(),
    ]))
    .unwrap();
    let cells = study::plan::parse_velocity(&std::fs::read_to_string(&velocity).unwrap()).unwrap();
    // x from the domain's start (−0.5 m, walls mode) to 1 m behind the pylon's back, y over
    // the width, cells of 0.08 m
    let xs: std::collections::BTreeSet<i64> =
        cells.iter().map(|c| (c.x_m * 1e4).round() as i64).collect();
    let ys: std::collections::BTreeSet<i64> =
        cells.iter().map(|c| (c.y_m * 1e4).round() as i64).collect();
    assert_eq!(ys.len(), 10, "0.8 m / 0.08 m");
    assert_eq!(xs.len() * ys.len(), cells.len(), "a whole grid");
    assert!(
        (cells[0].x_m - (-0.5 + 0.04)).abs() < 1e-9,
        "{}",
        cells[0].x_m
    );
    let filled: Vec<_> = cells.iter().filter(|c| c.samples > 0).collect();
    assert!(filled.len() > 20, "{} cells seen", filled.len());
    let wedge = 0.5 * 0.6 / 45f64.to_radians().tan();
    for c in &filled {
        let inside = c.x_m > 1.1 + wedge + 0.06
            && c.x_m < 1.1 + wedge + 0.3 - 0.06
            && (c.y_m - 0.4).abs() < 0.3 - 0.06;
        assert!(!inside, "a particle inside the pylon's body: {c:?}");
        assert!(c.u_mps.unwrap().is_finite() && c.v_mps.unwrap().is_finite());
    }
    let upstream: Vec<f64> = filled
        .iter()
        .filter(|c| c.x_m < 0.8)
        .map(|c| c.u_mps.unwrap())
        .collect();
    let mean = upstream.iter().sum::<f64>() / upstream.len() as f64;
    assert!(mean > 0.5, "the flow moves downstream: {mean} m/s");
    let text = std::fs::read_to_string(&chains).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 10, "{} plan contacts", rows.len());
    for r in &rows {
        // the contact point lies in the slab 0.3 ± 0.04 m; the centres within a diameter of it
        let zmid = 0.5 * (r[2] + r[5]);
        assert!((zmid - 0.3).abs() < 0.04 + 0.1, "{r:?}");
        assert!(r[6] >= 0.0 && r[6].is_finite());
    }
}

/// Every committed report regenerates byte for byte from its folder with the current
/// `sionne report` (the folder copied without its report and charts).
#[test]
fn committed_reports_regenerate_byte_identically() {
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/study");
    let mut n = 0;
    for sweep in std::fs::read_dir(&study).unwrap() {
        let sweep = sweep.unwrap().path();
        if !(sweep.join("report.md").is_file() && sweep.join("results.jsonl").is_file()) {
            continue;
        }
        let name = sweep.file_name().unwrap().to_str().unwrap().to_owned();
        let copy = folder(&format!("committed-{name}"));
        copy_sweep(&sweep, &copy);
        report(&copy, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let want = std::fs::read_to_string(sweep.join("report.md")).unwrap();
        let got = std::fs::read_to_string(copy.join("report.md")).unwrap();
        assert!(
            want == got,
            "{name}: report.md differs from a regenerated one; rerun `sionne report recordings/study/{name}`"
        );
        n += 1;
    }
    assert!(n >= 7, "{n} reports");
}

/// Copy a sweep folder's inputs (no report, no charts, no packings).
fn copy_sweep(from: &Path, to: &Path) {
    for f in ["sweep.toml", "results.jsonl", "cases.json"] {
        if from.join(f).is_file() {
            std::fs::copy(from.join(f), to.join(f)).unwrap();
        }
    }
    let Ok(cases) = std::fs::read_dir(from.join("cases")) else {
        return;
    };
    for c in cases {
        let c = c.unwrap().path();
        let dst = to.join("cases").join(c.file_name().unwrap());
        std::fs::create_dir_all(&dst).unwrap();
        for f in std::fs::read_dir(&c).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "csv") {
                std::fs::copy(&f, dst.join(f.file_name().unwrap())).unwrap();
            }
        }
    }
}
