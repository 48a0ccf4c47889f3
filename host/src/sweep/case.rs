//! Cases on disk: stable ids, the folder `DIR/cases/<id>/`, the case's scene file, and
//! what a folder already holds (resume).
//!
//! A case's `scene.toml` is a scene file `base = "<preset or relative path>"` plus its
//! overrides, so that `sionne run DIR/cases/<id>/scene.toml` reruns it alone; it holds
//! no absolute path (a scene file base is named relative to the case folder).

use super::error::{OverrideConflict, ReplicaProblem, SweepError};
use super::spec::{CaseSpec, SceneRef, Spec};
use crate::scene;
use crate::scene_file::{self, LoadedScene};
use std::path::{Component, Path, PathBuf};
use toml::{Table, Value};

/// The folder of the cases inside the output folder.
pub const CASES: &str = "cases";
/// The case's scene file.
pub const SCENE_FILE: &str = "scene.toml";
/// The run's `--summary`.
pub const SUMMARY_FILE: &str = "summary.json";
/// The run's standard error.
pub const STDERR_FILE: &str = "stderr.txt";
/// The case's result (one line of `results.jsonl`).
pub const RESULT_FILE: &str = "result.json";

/// The scene key of the packing seed that replicas vary.
const SEED_KEY: &str = "particles.seed";

/// The seed a scene's packing is generated from (None: it is read from a file).
fn packing_seed(scene: &LoadedScene) -> Option<u64> {
    match scene {
        LoadedScene::Pylon(_, ps) => Some(ps.grains.seed),
        LoadedScene::Plain(s) => match &s.particles.source {
            scene::ParticleSource::Generate(g) => Some(g.seed),
            scene::ParticleSource::Packing(_) => None,
        },
    }
}

/// Longest params digest in an id, characters.
const MAX_DIGEST: usize = 96;

/// A case ready to run: its spec, id, scene text and the scene it loads to.
#[derive(Clone, Debug)]
pub struct Case {
    /// The expanded case.
    pub spec: CaseSpec,
    /// Its id: zero-padded index, then a filename-safe digest of its label and params.
    pub id: String,
    /// The build that runs it.
    pub build: String,
    /// The text of its `scene.toml`.
    pub scene_text: String,
    /// The scene it loads to (checked before anything runs).
    pub scene: LoadedScene,
    /// The packing seed of a replica (None: the sweep has no `replicas`).
    pub seed: Option<u64>,
}

impl Case {
    /// Its folder relative to the output folder: `cases/<id>`.
    #[must_use]
    pub fn folder(&self) -> PathBuf {
        Path::new(CASES).join(&self.id)
    }
}

/// What a case folder holds already.
#[derive(Clone, Debug, PartialEq)]
pub enum Stored {
    /// No result: the case is to run.
    Pending,
    /// A result whose scene is this case's: the stored `result.json` line.
    Done(String),
}

/// The cases of `spec` for output folder `out` (absolute): ids, scene texts, and every
/// scene loaded with [`scene_file::parse`]. Replica r of a case runs on the packing of seed
/// s + r, s the seed its replica 0 has (the scene's `[particles] seed`, or the case's own
/// `particles.seed`): replica 0 is the case as it would be without `replicas`.
///
/// # Errors
///
/// One line naming the sweep file and the case: conflicting keys, or the scene refused.
pub fn prepare(spec: &Spec, out: &Path) -> Result<Vec<Case>, SweepError> {
    let cases = spec.expand();
    let width = (cases.len().saturating_sub(1)).to_string().len().max(3);
    let keys: Vec<&str> = cases
        .iter()
        .flat_map(|c| c.params.iter().map(|(k, _)| k.as_str()))
        .collect();
    let mut out_cases = Vec::with_capacity(cases.len());
    // The seed of the current case's replica 0.
    let mut first_seed = None;
    for c in &cases {
        let mut c = c.clone();
        let seed = match (c.replica, first_seed) {
            (Some(r), Some(s0)) if r > 0 => {
                let seed: u64 = s0 + r as u64;
                c.overrides.retain(|(k, _)| k != SEED_KEY);
                c.overrides
                    .push((SEED_KEY.to_owned(), Value::Integer(seed as i64)));
                Some(seed)
            }
            _ => None,
        };
        let id = case_id(&c, width, &keys);
        let build = c
            .build
            .clone()
            .unwrap_or_else(|| super::binary::current_name().to_owned());
        let dir = out.join(CASES).join(&id);
        let origin = format!("{}: case {id}", spec.origin);
        let scene_text =
            scene_text(spec, &c, &id, &build, &dir).map_err(|why| SweepError::Overrides {
                origin: origin.clone(),
                why,
            })?;
        let scene = scene_file::parse(&scene_text, &origin, &dir)?;
        let seed = match c.replica {
            Some(0) => {
                let s0 = packing_seed(&scene).ok_or_else(|| SweepError::Replicas {
                    origin: origin.clone(),
                    why: ReplicaProblem::PackingFromFile,
                })?;
                // Room for every replica's seed.
                if s0 > (i64::MAX as u64) - spec.replicas as u64 {
                    return Err(SweepError::Replicas {
                        origin,
                        why: ReplicaProblem::SeedOverflow {
                            seed: s0,
                            replicas: spec.replicas,
                        },
                    });
                }
                first_seed = Some(s0);
                Some(s0)
            }
            _ => seed,
        };
        out_cases.push(Case {
            spec: c,
            id,
            build,
            scene_text,
            scene,
            seed,
        });
    }
    Ok(out_cases)
}

/// The id of case `c`: its index padded to `width`, then its label, its own build and its
/// params as `key=value` joined by `-` (the key's last component unless another of
/// `keys` ends the same), filename-safe.
#[must_use]
pub fn case_id(c: &CaseSpec, width: usize, keys: &[&str]) -> String {
    let mut parts = Vec::new();
    if let Some(l) = &c.label {
        parts.push(l.clone());
    }
    if c.own_build {
        if let Some(b) = &c.build {
            parts.push(format!("build={b}"));
        }
    }
    for (key, value) in &c.params {
        let last = key.rsplit('.').next().unwrap_or(key);
        let ambiguous = keys
            .iter()
            .any(|k| *k != key && k.rsplit('.').next() == Some(last));
        let name = if ambiguous { key.as_str() } else { last };
        parts.push(format!("{name}={}", short_value(value)));
    }
    if let Some(r) = c.replica {
        parts.push(format!("replica={r}"));
    }
    let digest: String = parts
        .join("-")
        .chars()
        .map(|ch| {
            if ch.is_ascii_alphanumeric() || "._+=-".contains(ch) {
                ch
            } else {
                '_'
            }
        })
        .take(MAX_DIGEST)
        .collect();
    if digest.is_empty() {
        format!("{:0width$}", c.index)
    } else {
        format!("{:0width$}-{digest}", c.index)
    }
}

/// A value as it reads in an id: `6` for 6.0, `0.025`, `true`, the string itself.
fn short_value(v: &Value) -> String {
    match v {
        Value::Integer(i) => i.to_string(),
        Value::Float(f) if f.fract() == 0.0 && f.abs() < 1e15 => format!("{}", *f as i64),
        Value::Float(f) => format!("{f}"),
        Value::String(s) => s.clone(),
        Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// The text of case `c`'s scene file in folder `dir` (absolute).
fn scene_text(
    spec: &Spec,
    c: &CaseSpec,
    id: &str,
    build: &str,
    dir: &Path,
) -> Result<String, OverrideConflict> {
    let base = match &spec.scene {
        SceneRef::Preset(name) => name.clone(),
        SceneRef::File(path) => relative_path(&scene::normalize(dir), path)
            .display()
            .to_string(),
    };
    let mut table = Table::new();
    for (key, value) in &c.overrides {
        insert_dotted(&mut table, key, value.clone())?;
    }
    let body = toml::to_string(&table).map_err(|e| OverrideConflict::Write(e.to_string()))?;
    Ok(format!(
        "# Sweep case {id} (build {build}); rerun it alone, from the sweep's output\n\
         # folder, with: sionne run {CASES}/{id}/{SCENE_FILE}\n\
         base = {}\n\n{body}",
        Value::String(base)
    ))
}

/// Set `a.b.c = value` in `table`, creating the tables on the way.
fn insert_dotted(table: &mut Table, key: &str, value: Value) -> Result<(), OverrideConflict> {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().ok_or(OverrideConflict::Empty)?;
    let mut t = table;
    for (k, p) in path.iter().enumerate() {
        let entry = t
            .entry((*p).to_owned())
            .or_insert_with(|| Value::Table(Table::new()));
        let Value::Table(inner) = entry else {
            return Err(OverrideConflict::BelowValue {
                key: key.to_owned(),
                at: parts[..=k].join("."),
            });
        };
        t = inner;
    }
    if matches!(t.get(*last), Some(Value::Table(_))) {
        return Err(OverrideConflict::AboveKeys {
            key: key.to_owned(),
        });
    }
    t.insert((*last).to_owned(), value);
    Ok(())
}

/// The path from folder `from` to `to`, both absolute and normalised: `../..` up to their
/// common ancestor, then down.
#[must_use]
pub fn relative_path(from: &Path, to: &Path) -> PathBuf {
    let a: Vec<Component> = from.components().collect();
    let b: Vec<Component> = to.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..a.len() {
        out.push("..");
    }
    for c in &b[common..] {
        out.push(c);
    }
    out
}

/// What `out/cases/<id>` holds for `case`.
///
/// # Errors
///
/// One line when the folder has a result whose scene is not this case's (the sweep
/// changed: results must not mix), or an unreadable result.
pub fn stored(out: &Path, case: &Case) -> Result<Stored, SweepError> {
    let dir = out.join(case.folder());
    let result = dir.join(RESULT_FILE);
    if !result.is_file() {
        return Ok(Stored::Pending);
    }
    let shown = Path::new(CASES).join(&case.id);
    let scene = std::fs::read_to_string(dir.join(SCENE_FILE)).unwrap_or_default();
    if scene != case.scene_text {
        return Err(SweepError::OtherScene {
            folder: shown,
            case: case.id.clone(),
        });
    }
    let line = std::fs::read_to_string(&result)
        .map_err(|e| SweepError::file(shown.join(RESULT_FILE), "cannot read", e))?;
    let line = line.trim_end().to_owned();
    if serde_json::from_str::<serde_json::Value>(&line).is_err() || line.contains('\n') {
        return Err(SweepError::BadResult {
            file: shown.join(RESULT_FILE),
        });
    }
    // A run that a signal or an output failure ended is run again.
    if super::results::Status::of_line(&line) == Some(super::results::Status::Failed) {
        return Ok(Stored::Pending);
    }
    Ok(Stored::Done(line))
}

/// Make `out/cases/<id>` ready for a run: the folder, its `scene.toml`, and no stale
/// summary or result from an interrupted attempt.
///
/// # Errors
///
/// One line naming the file that could not be written.
pub fn lay_out(out: &Path, case: &Case) -> Result<(), SweepError> {
    let dir = out.join(case.folder());
    std::fs::create_dir_all(&dir).map_err(|e| SweepError::file(&dir, "", e))?;
    for stale in [SUMMARY_FILE, RESULT_FILE] {
        let p = dir.join(stale);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| SweepError::file(&p, "", e))?;
        }
    }
    write_atomic(&dir.join(SCENE_FILE), &case.scene_text)
}

/// Write `text` to `path` through a temporary file and a rename, so that a reader (or an
/// interrupted run) never sees half a file.
///
/// # Errors
///
/// One line naming the file.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), SweepError> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| SweepError::file(path, "cannot write", e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::spec;

    #[test]
    fn ids_are_padded_readable_and_filename_safe() {
        let s = spec::parse(
            "scene = 'mini-plug'\n[grid]\n'flow.velocity' = [2.0, 6]\n'contact.sigma_coh' = [0.0, 5000.0]\n\
             [[case]]\nlabel = 'fine dt'\n'run.dt_ratio' = 0.025\n[[case]]\n'sensors.start' = 0.05\n'run.start' = 1\n",
            "s.toml",
            Path::new("."),
            "s",
        )
        .expect("parses");
        let cases = s.expand();
        let keys: Vec<&str> = cases
            .iter()
            .flat_map(|c| c.params.iter().map(|(k, _)| k.as_str()))
            .collect();
        let ids: Vec<String> = cases.iter().map(|c| case_id(c, 3, &keys)).collect();
        assert_eq!(ids[0], "000-velocity=2-sigma_coh=0");
        assert_eq!(ids[3], "003-velocity=6-sigma_coh=5000");
        assert_eq!(ids[4], "004-fine_dt-dt_ratio=0.025");
        assert_eq!(ids[5], "005-sensors.start=0.05-run.start=1");
    }

    #[test]
    fn scene_text_reruns_alone_with_a_relative_base() {
        let root = std::env::temp_dir().join(format!("sionne-case-{}", std::process::id()));
        let scenes = root.join("scenes");
        std::fs::create_dir_all(&scenes).expect("mkdir");
        std::fs::write(scenes.join("plug.toml"), "base = 'mini-plug'\n").expect("write");
        std::fs::write(
            scenes.join("sweep.toml"),
            "scene = 'plug.toml'\n[set]\n'run.duration' = 0.1\n[grid]\n'flow.velocity' = [2]\n'particles.seed' = [3]\n",
        )
        .expect("write");
        let s = spec::load(&scenes.join("sweep.toml").display().to_string()).expect("loads");
        let out = root.join("out/deep");
        let cases = prepare(&s, &out).expect("prepares");
        let c = &cases[0];
        assert_eq!(c.id, "000-velocity=2-seed=3");
        assert!(
            c.scene_text
                .contains("base = \"../../../../scenes/plug.toml\"\n"),
            "{}",
            c.scene_text
        );
        assert!(!c.scene_text.contains(&root.display().to_string()));
        assert!(
            c.scene_text.contains("[flow]\nvelocity = 2\n"),
            "{}",
            c.scene_text
        );
        assert_eq!(c.scene.pylon().expect("pylon").grains.seed, 3);
        assert_eq!(c.scene.scene().run.duration, Some(0.1));
        // Written out, it loads on its own.
        lay_out(&out, c).expect("lays out");
        let again = scene_file::load(&out.join(c.folder()).join(SCENE_FILE).display().to_string())
            .expect("reloads");
        assert_eq!(again.pylon(), c.scene.pylon());
        assert_eq!(stored(&out, c).ok(), Some(Stored::Pending));
        std::fs::write(out.join(c.folder()).join(RESULT_FILE), "{\"case\":1}\n").expect("write");
        assert_eq!(
            stored(&out, c).ok(),
            Some(Stored::Done("{\"case\":1}".into()))
        );
        std::fs::write(
            out.join(c.folder()).join(SCENE_FILE),
            "base = 'mini-shear'\n",
        )
        .expect("write");
        let e = stored(&out, c).expect_err("conflict").to_string();
        assert!(e.contains("different scene"), "{e}");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn replicas_run_each_case_on_consecutive_seeds() {
        let out = std::env::temp_dir().join(format!("sionne-replicas-{}", std::process::id()));
        let parse = |text: &str| spec::parse(text, "s.toml", Path::new("."), "s");
        let s = parse(
            "scene = 'mini-plug'\nreplicas = 3\n[grid]\n'flow.velocity' = [2.0, 4.0]\n\
             [[case]]\nlabel = 'seeded'\n'particles.seed' = 10\n",
        )
        .expect("parses");
        let cases = prepare(&s, &out).expect("prepares");
        let ids: Vec<&str> = cases.iter().map(|c| c.id.as_str()).collect();
        assert_eq!(
            ids,
            [
                "000-velocity=2-replica=0",
                "001-velocity=2-replica=1",
                "002-velocity=2-replica=2",
                "003-velocity=4-replica=0",
                "004-velocity=4-replica=1",
                "005-velocity=4-replica=2",
                "006-seeded-seed=10-replica=0",
                "007-seeded-seed=10-replica=1",
                "008-seeded-seed=10-replica=2",
            ]
        );
        let seed = |c: &Case| c.scene.pylon().expect("pylon").grains.seed;
        // mini-plug's seed is 1: replicas 1, 2, 3; a case's own seed 10: 10, 11, 12.
        for (c, want) in cases.iter().zip([1, 2, 3, 1, 2, 3, 10, 11, 12]) {
            assert_eq!((seed(c), c.seed), (want, Some(want)), "{}", c.id);
            assert_eq!(c.spec.replica, Some(c.spec.index % 3));
        }
        // Replica 0 is the case without replicas: the same scene.
        let single = prepare(
            &parse("scene = 'mini-plug'\n[grid]\n'flow.velocity' = [2.0]\n").expect("parses"),
            &out,
        )
        .expect("prepares");
        let (a, b) = (&single[0].scene, &cases[0].scene);
        assert_eq!(
            (a.pylon(), &a.scene().particles, &a.scene().contact),
            (b.pylon(), &b.scene().particles, &b.scene().contact)
        );
        assert_eq!((single[0].seed, single[0].spec.replica), (None, None));
        for bad in ["replicas = 0", "replicas = 2.5", "replicas = 1001"] {
            let e = parse(&format!(
                "scene = 'mini-plug'\n{bad}\n[grid]\n'flow.velocity' = [2.0]\n"
            ))
            .expect_err(bad)
            .to_string();
            assert!(
                e.starts_with("s.toml: replicas: expected an integer in 1..=1000"),
                "{e}"
            );
        }
        // A packing read from a file has no seed to vary.
        let drop = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
        let e = prepare(
            &spec::parse(
                "scene = 'drop.toml'\nreplicas = 2\n[grid]\n'run.duration' = [0.1]\n",
                "s.toml",
                Path::new(drop),
                "s",
            )
            .expect("parses"),
            &out,
        )
        .expect_err("no seed")
        .to_string();
        assert!(
            e.contains("replicas: the scene's particles come from a file"),
            "{e}"
        );
    }

    #[test]
    fn conflicting_keys_and_refused_scenes_name_the_case() {
        let s = spec::parse(
            "scene = 'bed-small'\n[grid]\n'run.steps' = [1]\n'run.steps.x' = [2]\n",
            "s.toml",
            Path::new("."),
            "s",
        )
        .expect("parses");
        let e = prepare(&s, Path::new("/tmp/x"))
            .expect_err("conflict")
            .to_string();
        assert!(e.starts_with("s.toml: case 000-"), "{e}");
        assert!(e.contains("conflicts"), "{e}");
        let s = spec::parse(
            "scene = 'bed-small'\n[grid]\n'run.steps' = [1, -1]\n",
            "s.toml",
            Path::new("."),
            "s",
        )
        .expect("parses");
        let e = prepare(&s, Path::new("/tmp/x"))
            .expect_err("refused")
            .to_string();
        assert!(
            e.starts_with("s.toml: case 001-steps=-1: [run] steps:"),
            "{e}"
        );
    }
}
