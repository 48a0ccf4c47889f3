//! `sionne sweep` end to end, through the real command line as a subprocess (the sweep
//! runs its cases as subprocesses of the current executable): results in case order with
//! the right params, resume (skip, rerun a removed case), job-count independence, the
//! Slurm path (the emitted script run by bash for every task, then `--collect`), refused
//! cases, bad sweep files (one line, exit 1, nothing run), builds, Ctrl-C, and the
//! shipped `ci-plug` sweep of pylon scenes.

use serde_json::Value;
use sionne_tests::{sionne_bin, Scratch};
use std::path::Path;
use std::process::{Command, Output};

/// `sionne ARGS` with extra environment variables.
fn sionne(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(sionne_bin!());
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run sionne")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
fn assert_ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The results of `results.jsonl`, without the fields that measure wall-clock time.
fn results(out: &Path) -> Vec<Value> {
    read(&out.join("results.jsonl"))
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).expect("a JSON line");
            if let Some(Value::Object(m)) = v.get_mut("summary") {
                for k in [
                    "wall_s",
                    "particle_steps_per_s",
                    "settle_wall_s",
                    "wall_s_per_simulated_s",
                    "packing_from_cache",
                    "phases",
                    "serial_s",
                ] {
                    m.remove(k);
                }
            }
            v
        })
        .collect()
}

/// The cheap sweep: bed-small for 5 steps, two friction coefficients × two seeds.
const BED: &str = r#"
name = "bed"
scene = "bed-small"
kind = "stability"
[set]
"run.steps" = 5
[grid]
"contact.mu" = [0.3, 0.5]
"particles.generate.seed" = [1, 2]
"#;

const IDS: [&str; 4] = [
    "000-mu=0.3-seed=1",
    "001-mu=0.3-seed=2",
    "002-mu=0.5-seed=1",
    "003-mu=0.5-seed=2",
];

#[test]
fn a_reader_that_went_away_stops_neither_a_sweep_nor_its_collection() {
    let dir = Scratch::new("closed-stdout");
    let sweep = dir.write("bed.toml", BED);
    let out = dir.path("out");
    // Standard output a pipe whose reader is gone before the run starts (`| head`).
    let closed = || {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        writer
    };
    for args in [
        vec!["sweep", s(&sweep), "--out", s(&out), "--quiet"],
        vec!["sweep", s(&sweep), "--out", s(&out), "--collect"],
    ] {
        std::fs::remove_file(out.join("report.md")).ok();
        let o = Command::new(sionne_bin!())
            .args(&args)
            .stdout(closed())
            .output()
            .expect("run sionne");
        // The cases, the results and the report are written; the line that says so cannot
        // be, which ends the command quietly with exit code 1 (as `inspect F | head` does).
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o), "", "{args:?}");
        assert_eq!(results(&out).len(), 4, "{args:?}");
        assert!(out.join("report.md").is_file(), "{args:?}");
    }
}

#[test]
fn a_sweep_runs_resumes_and_reruns_a_removed_case() {
    let dir = Scratch::new("resume");
    let sweep = dir.write("bed.toml", BED);
    let out = dir.path("out");
    let o = sionne(&["sweep", s(&sweep), "--out", s(&out), "--quiet"], &[]);
    assert_ok(&o);
    let table = stdout(&o);
    assert!(
        table.contains("ok             4        0      4"),
        "{table}"
    );

    // One row per case, in case order, with its own params.
    let rows = results(&out);
    assert_eq!(rows.len(), 4);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r["case"], IDS[k]);
        assert_eq!(r["index"], k);
        assert_eq!(r["status"], "ok", "{r}");
        assert_eq!(r["exit_code"], 0);
        assert_eq!(r["build"], r["summary"]["precision"]);
        assert_eq!(r["params"]["contact.mu"], [0.3, 0.3, 0.5, 0.5][k]);
        assert_eq!(r["params"]["particles.generate.seed"], [1, 2, 1, 2][k]);
        assert!(
            r["params"].get("run.steps").is_none(),
            "[set] keys are not params"
        );
        assert_eq!(r["summary"]["steps"], 5);
        assert_eq!(
            r["summary"]["scene"],
            format!("cases/{}/scene.toml", IDS[k])
        );
        let case = out.join("cases").join(IDS[k]);
        for f in ["scene.toml", "summary.json", "stderr.txt", "result.json"] {
            assert!(case.join(f).is_file(), "{}/{f}", case.display());
        }
        // result.json is the case's line of results.jsonl.
        let line = read(&out.join("results.jsonl"))
            .lines()
            .nth(k)
            .map(str::to_owned);
        assert_eq!(
            Some(read(&case.join("result.json")).trim_end().to_owned()),
            line
        );
        // The scene file names no path of this machine, and reruns the case alone.
        let scene = read(&case.join("scene.toml"));
        assert!(!scene.contains(s(&dir.0)), "{scene}");
        assert!(scene.contains("base = \"bed-small\""), "{scene}");
    }
    let same_seed: Vec<&Value> = rows.iter().map(|r| &r["summary"]["state_hash"]).collect();
    assert_ne!(same_seed[0], same_seed[1], "the seed changes the packing");
    let csv = read(&out.join("results.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    assert!(
        lines[0].starts_with(
            "case,index,label,build,status,exit_code,error,contact.mu,particles.generate.seed,"
        ),
        "{}",
        lines[0]
    );
    assert!(lines[0].contains(",state_hash,"), "{}", lines[0]);
    assert!(
        lines[3].starts_with(&format!("{},2,,", IDS[2])),
        "{}",
        lines[3]
    );
    assert!(read(&out.join("sweep.toml")) == BED);
    let cases: Value = serde_json::from_str(&read(&out.join("cases.json"))).expect("json");
    assert_eq!(cases.as_array().map(Vec::len), Some(4));
    assert_eq!(cases[3]["case"], IDS[3]);

    // Rerun alone from the output folder: the same state.
    let alone = Command::new(sionne_bin!())
        .current_dir(&out)
        .args(["run", &format!("cases/{}/scene.toml", IDS[1]), "--quiet"])
        .args(["--summary", "alone.json"])
        .output()
        .expect("run");
    assert_ok(&alone);
    let a: Value = serde_json::from_str(&read(&out.join("alone.json"))).expect("json");
    assert_eq!(a["state_hash"], rows[1]["summary"]["state_hash"]);
    std::fs::remove_file(out.join("alone.json")).expect("rm");

    // The same command again: everything skipped, the results byte for byte the same.
    let before = (read(&out.join("results.jsonl")), csv.clone());
    let o = sionne(&["sweep", s(&sweep), "--out", s(&out), "--quiet"], &[]);
    assert_ok(&o);
    assert!(
        stdout(&o).contains("ok             0        4      4"),
        "{}",
        stdout(&o)
    );
    assert_eq!(
        (
            read(&out.join("results.jsonl")),
            read(&out.join("results.csv"))
        ),
        before
    );

    // A removed case folder: only that case runs again.
    let kept = read(&out.join("cases").join(IDS[0]).join("result.json"));
    std::fs::remove_dir_all(out.join("cases").join(IDS[2])).expect("rm case");
    let o = sionne(&["sweep", s(&sweep), "--out", s(&out)], &[]);
    assert_ok(&o);
    let text = stdout(&o);
    assert!(text.contains("ok             1        3      4"), "{text}");
    assert!(text.contains(&format!("[4/4] {}: ok", IDS[2])), "{text}");
    assert_eq!(text.matches(": ok (").count(), 1, "{text}");
    assert_eq!(
        read(&out.join("cases").join(IDS[0]).join("result.json")),
        kept
    );
    assert_eq!(results(&out), rows);

    // A changed sweep does not mix results: refused before anything runs.
    let changed = dir.write(
        "bed.toml",
        &BED.replace("\"run.steps\" = 5", "\"run.steps\" = 6"),
    );
    let o = sionne(&["sweep", s(&changed), "--out", s(&out)], &[]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("holds a result for a different scene"), "{e}");
    assert_eq!(results(&out), rows);
}

#[test]
fn the_job_count_does_not_change_the_results() {
    let dir = Scratch::new("jobs");
    let sweep = dir.write("bed.toml", BED);
    let (one, two) = (dir.path("one"), dir.path("two"));
    assert_ok(&sionne(
        &[
            "sweep",
            s(&sweep),
            "--out",
            s(&one),
            "--jobs",
            "1",
            "--quiet",
        ],
        &[],
    ));
    assert_ok(&sionne(
        &[
            "sweep",
            s(&sweep),
            "--out",
            s(&two),
            "--jobs",
            "2",
            "--quiet",
        ],
        &[],
    ));
    let (a, b) = (results(&one), results(&two));
    assert_eq!(a.len(), 4);
    assert_eq!(a, b);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x["summary"]["state_hash"], y["summary"]["state_hash"]);
    }
}

#[test]
fn the_slurm_script_runs_every_task_under_bash_and_collect_gathers_them() {
    let dir = Scratch::new("slurm");
    let sweep = dir.write("bed.toml", BED);
    let (local, slurm) = (dir.path("local"), dir.path("slurm"));
    assert_ok(&sionne(
        &["sweep", s(&sweep), "--out", s(&local), "--quiet"],
        &[],
    ));
    let o = sionne(
        &["sweep", s(&sweep), "--out", s(&slurm), "--emit-slurm"],
        &[],
    );
    assert_ok(&o);
    let script = slurm.join("sweep.slurm");
    let text = read(&script);
    for line in [
        "#SBATCH --array=0-3\n",
        "#SBATCH --cpus-per-task=1\n",
        "#SBATCH --job-name=sionne-bed\n",
        &format!("#SBATCH --output={}/slurm-%A_%a.out\n", s(&slurm)),
        "--task \"$SLURM_ARRAY_TASK_ID\"",
    ] {
        assert!(text.contains(line), "{line:?} not in\n{text}");
    }
    assert!(!slurm.join("cases").exists(), "--emit-slurm runs nothing");
    // Without a task id the script refuses.
    let none = Command::new("bash")
        .arg(&script)
        .env("SIONNE", sionne_bin!())
        .output()
        .expect("bash");
    assert!(!none.status.success());
    // Task 2 first, then the others: tasks are independent.
    let mut collected = None;
    for k in [2, 0, 3, 1] {
        let o = Command::new("bash")
            .arg(&script)
            .env("SIONNE", sionne_bin!())
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .output()
            .expect("bash");
        assert_ok(&o);
        assert!(
            stdout(&o).contains(&format!("case {k} ({}): ok", IDS[k])),
            "{}",
            stdout(&o)
        );
        let jsonl = std::fs::read_to_string(slurm.join("results.jsonl")).ok();
        assert_eq!(jsonl, collected, "tasks leave results.jsonl alone");
        if k == 2 {
            // Collect with cases missing says how many.
            let c = sionne(&["sweep", s(&sweep), "--out", s(&slurm), "--collect"], &[]);
            assert_ok(&c);
            assert!(
                stdout(&c).contains("collected 1 of 4 cases"),
                "{}",
                stdout(&c)
            );
            assert!(stdout(&c).contains("3 missing: 000-"), "{}", stdout(&c));
            collected = Some(read(&slurm.join("results.jsonl")));
            assert_eq!(collected.as_deref().map(|t| t.lines().count()), Some(1));
        }
    }
    let c = sionne(&["sweep", s(&sweep), "--out", s(&slurm), "--collect"], &[]);
    assert_ok(&c);
    assert!(
        stdout(&c).contains("collected 4 of 4 cases"),
        "{}",
        stdout(&c)
    );
    assert_eq!(results(&slurm), results(&local));
    // The same case folders, file for file (but the run's own measurements).
    for id in IDS {
        for f in ["scene.toml", "stderr.txt"] {
            let p = |d: &Path| read(&d.join("cases").join(id).join(f));
            assert_eq!(p(&slurm), p(&local), "{id}/{f}");
        }
    }
    // A task again: its case has a result, so it is skipped.
    let o = Command::new("bash")
        .arg(&script)
        .env("SIONNE", sionne_bin!())
        .env("SLURM_ARRAY_TASK_ID", "1")
        .output()
        .expect("bash");
    assert_ok(&o);
    assert!(stdout(&o).contains("skipped"), "{}", stdout(&o));
    let o = sionne(
        &["sweep", s(&sweep), "--out", s(&slurm), "--task", "4"],
        &[],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--task 4: the sweep has 4 cases (0 to 3)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn refused_cases_are_recorded_and_the_sweep_still_succeeds() {
    let dir = Scratch::new("refused");
    // A time step above the stability bound (refused at the first force evaluation, with a
    // summary of 0 steps) and a pylon scene whose upstream wall would reach the pylon
    // (refused before anything is built: no summary).
    let sweep = dir.write(
        "bad.toml",
        r#"
scene = "bed-small"
[set]
"run.steps" = 5
[[case]]
label = "good"
"contact.mu" = 0.5
[[case]]
label = "big-dt"
"run.dt" = 0.5
"#,
    );
    let pylon = dir.write(
        "pylon.toml",
        "scene = 'mini-plug'\n[grid]\n'flow.velocity' = [50.0]\n",
    );
    let out = dir.path("out");
    let o = sionne(&["sweep", s(&sweep), "--out", s(&out), "--quiet"], &[]);
    assert_ok(&o);
    assert!(
        stdout(&o).contains("refused        1        0      1"),
        "{}",
        stdout(&o)
    );
    let rows = results(&out);
    assert_eq!(rows[0]["status"], "ok");
    assert_eq!(rows[0]["label"], "good");
    assert_eq!(rows[1]["status"], "refused");
    assert_eq!(rows[1]["exit_code"], 1);
    assert_eq!(rows[1]["summary"]["steps"], 0);
    let e = rows[1]["error"].as_str().expect("error");
    assert!(e.contains("exceeds the stability bound"), "{e}");

    let out = dir.path("pylon");
    let o = sionne(&["sweep", s(&pylon), "--out", s(&out), "--quiet"], &[]);
    assert_ok(&o);
    let r = &results(&out)[0];
    assert_eq!(r["case"], "000-velocity=50");
    assert_eq!(r["status"], "refused");
    assert_eq!(r["summary"], Value::Null);
    let e = r["error"].as_str().expect("error");
    assert!(
        e.starts_with("cases/000-velocity=50/scene.toml: walls mode:"),
        "{e}"
    );
    let csv = read(&out.join("results.csv"));
    assert!(
        csv.contains(",refused,1,\"cases/000-velocity=50/scene.toml: walls mode:"),
        "{csv}"
    );
}

#[test]
fn bad_sweep_files_give_one_line_and_run_nothing() {
    let dir = Scratch::new("bad");
    let out = dir.path("out");
    let cases: &[(&str, &str)] = &[
        (
            "scene = 'bed-small'\ncolour = 'red'\n[grid]\n'run.steps' = [1]\n",
            "unknown key 'colour' at the top level",
        ),
        (
            "scene = 'bed-small'\n[grid]\n'run.steps' = []\n",
            "[grid] run.steps: empty list",
        ),
        (
            "scene = 'bed-small'\n[grid]\n'run.steps' = 'many'\n",
            "[grid] run.steps: expected a list",
        ),
        (
            "scene = 'no-such-scene'\n[grid]\n'run.steps' = [1]\n",
            "scene: 'no-such-scene' is neither",
        ),
        (
            "scene = 'missing.toml'\n[grid]\n'run.steps' = [1]\n",
            "scene: 'missing.toml' is neither",
        ),
        (
            "scene = 'bed-small'\n[set]\nbuild = 'f16'\n[grid]\n'run.steps' = [1]\n",
            "case 000-steps=1: build 'f16' not found: no SIONNE_BUILD_F16 and no sionne-f16",
        ),
        (
            "scene = 'bed-small'\n[grid]\n'run.stepz' = [1]\n",
            "case 000-stepz=1: unknown key 'stepz' in [run]",
        ),
        (
            "scene = 'bed-small'\n[grid]\n'run.steps' = [1, 'x']\n",
            "case 001-steps=x: [run] steps: expected an integer",
        ),
    ];
    for (k, (text, expected)) in cases.iter().enumerate() {
        let file = dir.write(&format!("bad{k}.toml"), text);
        let o = sionne(&["sweep", s(&file), "--out", s(&out)], &[]);
        assert_eq!(o.status.code(), Some(1), "{text}");
        let e = stderr(&o);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.starts_with(&format!("sionne: {}", s(&file))), "{e}");
        assert!(e.contains(expected), "{e:?} lacks {expected:?}");
        assert!(!out.exists(), "{text}: something ran");
    }
    let o = sionne(&["sweep", "no-such-sweep", "--out", s(&out)], &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("unknown sweep 'no-such-sweep'"),
        "{}",
        stderr(&o)
    );
    let o = sionne(&["sweeps"], &[]);
    assert_ok(&o);
    for name in [
        "ci-plug",
        "mini-plug",
        "mini-shear",
        "mini-shear-stiff",
        "accuracy-plug",
        "stability-plug",
        "vdls-plug",
        "vdls-shear",
        "vdls-shear-e6",
        "vdls-stiffness",
        "vdls-compare",
        "vdls-compare-shear",
    ] {
        assert!(stdout(&o).contains(name), "{}", stdout(&o));
    }
}

#[test]
fn a_build_runs_the_executable_its_variable_names() {
    let dir = Scratch::new("build");
    let sweep = dir.write(
        "b.toml",
        "scene = 'bed-small'\n[set]\n'run.steps' = 3\n[grid]\nbuild = ['mine', 'other']\n",
    );
    let out = dir.path("out");
    let env = [
        ("SIONNE_BUILD_MINE", sionne_bin!()),
        ("SIONNE_BUILD_OTHER", sionne_bin!()),
    ];
    let o = sionne(&["sweep", s(&sweep), "--out", s(&out), "--quiet"], &env);
    assert_ok(&o);
    let rows = results(&out);
    assert_eq!(rows[0]["case"], "000-build=mine");
    assert_eq!(
        (&rows[0]["build"], &rows[1]["build"]),
        (&"mine".into(), &"other".into())
    );
    assert_eq!(rows[0]["params"], serde_json::json!({}));
    assert_eq!(
        rows[0]["summary"]["state_hash"],
        rows[1]["summary"]["state_hash"]
    );
    assert!(read(&out.join("cases/001-build=other/scene.toml")).contains("(build other)"));
}

#[test]
fn ctrl_c_stops_the_sweep_and_keeps_what_finished() {
    let dir = Scratch::new("interrupt");
    // Case 0 is quick, case 1 runs long enough to be interrupted (a million steps).
    let sweep = dir.write(
        "long.toml",
        "scene = 'bed-small'\n[grid]\n'run.steps' = [3, 1000000]\n",
    );
    let out = dir.path("out");
    let mut child = Command::new(sionne_bin!())
        .args([
            "sweep",
            s(&sweep),
            "--out",
            s(&out),
            "--jobs",
            "1",
            "--quiet",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    // Wait (by the files, not the clock) until case 1 has started.
    let started = out.join("cases/001-steps=1000000/stderr.txt");
    while !started.exists() {
        if let Some(status) = child.try_wait().expect("try_wait") {
            panic!("the sweep ended ({status}) before case 1 started");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(kill.success());
    let o = child.wait_with_output().expect("wait");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("interrupted: 1 case(s) not run"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).contains("not run        1"), "{}", stdout(&o));
    let rows = results(&out);
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["case"], "000-steps=3");
    assert!(!out.join("cases/001-steps=1000000/result.json").exists());
}

#[test]
fn the_ci_plug_sweep_runs_pylon_scenes() {
    let dir = Scratch::new("ci-plug");
    let out = dir.path("out");
    let o = sionne(&["sweep", "ci-plug", "--out", s(&out), "--quiet"], &[]);
    assert_ok(&o);
    let rows = results(&out);
    assert_eq!(rows.len(), 4);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r["status"], "ok", "{r}");
        assert_eq!(r["params"]["flow.velocity"], [2.0, 2.0, 4.0, 4.0][k]);
        assert_eq!(
            r["params"]["contact.sigma_coh"],
            [0.0, 15600.0, 0.0, 15600.0][k]
        );
        let sensors = r["summary"]["sensors"].as_array().expect("sensors");
        assert_eq!(sensors.len(), 2, "{r}");
        assert!(
            sensors.iter().all(|x| x["samples"].as_u64() > Some(0)),
            "{r}"
        );
        assert_eq!(r["summary"]["mode"], "walls");
        assert_eq!(
            r["summary"]["imposed_velocity_mps"],
            [2.0, 2.0, 4.0, 4.0][k]
        );
    }
    let csv = read(&out.join("results.csv"));
    let header = csv.lines().next().unwrap_or_default();
    for col in [
        "sensor0.pressure_mean_pa",
        "sensor1.velocity_mean_mps",
        "froude",
    ] {
        assert!(header.split(',').any(|c| c == col), "{col} not in {header}");
    }
    // The cases shared one settled packing (DIR/packings).
    assert!(out.join("packings").is_dir());
    // The sweep ended with its study report: every reference chart, from real runs.
    assert_charts(&out, sionne_tests::PLUG_REFERENCE_CHARTS);
    for r in &rows {
        let profile = r["summary"]["force_profile"].as_array().expect("profile");
        assert!(!profile.is_empty(), "{r}");
        assert!(
            profile
                .iter()
                .all(|x| x["median_force_n"].as_f64() >= Some(0.0)),
            "{r}"
        );
        assert!(out
            .join("cases")
            .join(r["case"].as_str().unwrap())
            .join("force_chains.csv")
            .is_file());
    }
}

/// Each chart as SVG and PNG (with the PNG signature) and referenced by report.md.
#[track_caller]
fn assert_charts(out: &Path, names: &[&str]) {
    let report = read(&out.join("report.md"));
    for n in names {
        let svg = read(&out.join(format!("charts/{n}.svg")));
        assert!(svg.contains("<svg"), "charts/{n}.svg");
        let png = std::fs::read(out.join(format!("charts/{n}.png"))).unwrap_or_default();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "charts/{n}.png");
        assert!(
            report.contains(&format!("charts/{n}.png")),
            "report lacks {n}"
        );
    }
}

#[test]
fn the_ci_accuracy_and_stability_sweeps_chart_their_findings() {
    let dir = Scratch::new("ci-kinds");
    let out = dir.path("accuracy");
    let o = sionne(&["sweep", "ci-accuracy", "--out", s(&out), "--quiet"], &[]);
    assert_ok(&o);
    assert!(results(&out).iter().all(|r| r["status"] == "ok"));
    assert_charts(&out, &["accuracy"]);
    let report = read(&out.join("report.md"));
    assert!(report.contains("Recommendation"), "{report}");

    let out = dir.path("stability");
    let o = sionne(&["sweep", "ci-stability", "--out", s(&out), "--quiet"], &[]);
    assert_ok(&o);
    let rows = results(&out);
    assert_eq!(rows.len(), 6);
    // The smallest step runs at both velocities (the baselines of the classification).
    for r in rows.iter().filter(|r| r["params"]["run.dt_ratio"] == 0.1) {
        assert_eq!(r["status"], "ok", "{r}");
    }
    assert_charts(&out, &["stability"]);
    let report = read(&out.join("report.md"));
    assert!(report.contains("rong but not caught"), "{report}");
}

/// A case whose run a signal killed is `failed` (not `refused`: the scene is not at
/// fault), and a resumed sweep runs it again.
#[test]
fn a_killed_case_is_failed_and_rerun_on_resume() {
    let dir = Scratch::new("killed");
    let killer = dir.write("killer.sh", "#!/bin/sh\nkill -KILL $$\n");
    let mut perms = std::fs::metadata(&killer).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o755);
    std::fs::set_permissions(&killer, perms).unwrap();
    let sweep = dir.write(
        "k.toml",
        "scene = 'bed-small'\n[set]\n'run.steps' = 3\n[grid]\nbuild = ['k']\n",
    );
    let out = dir.path("out");
    let o = sionne(
        &["sweep", s(&sweep), "--out", s(&out), "--quiet"],
        &[("SIONNE_BUILD_K", s(&killer))],
    );
    assert_ok(&o);
    assert!(stdout(&o).contains("failed         1"), "{}", stdout(&o));
    let rows = results(&out);
    assert_eq!(rows[0]["status"], "failed");
    let e = rows[0]["error"].as_str().expect("error");
    assert!(e.contains("killed by SIGKILL"), "{e}");
    // Resume with a binary that runs: the failed case runs again and is ok.
    let o = sionne(
        &["sweep", s(&sweep), "--out", s(&out), "--quiet"],
        &[("SIONNE_BUILD_K", sionne_bin!())],
    );
    assert_ok(&o);
    let rows = results(&out);
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["status"], "ok", "{:?}", rows[0]);
}
