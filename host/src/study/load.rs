//! Reading a sweep folder: `sweep.toml` (the spec), `results.jsonl` (one line per case)
//! and, per case, `cases/<id>/force_chains.csv`, into typed records.
//!
//! The summary of a case is read with the run's own types ([`RunSummary`]): a value
//! that was not measured is `null` there (`None` here), fields that older summaries lack
//! are optional, unknown fields are ignored, and a summary of an older schema version is
//! brought to this version's meaning ([`RunSummary::upgrade`]: versions 1–2 gave a shear
//! flow's surface velocity as `imposed_velocity_mps`; here it is the depth average, and
//! the study's `reference` values are derived). Everything else is strict too: a missing
//! file, a line that is not the expected JSON, or an unknown `kind` is an error of one
//! line naming the file and line.

use super::error::{StudyError, TableFault, TableProblem};
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a sweep was run for; decides which analyses and charts the report has.
pub use crate::sweep::spec::Kind;

/// The sweep's spec (`DIR/sweep.toml`), as far as the report needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The sweep's name (default: the folder's name).
    pub name: String,
    /// The scene every case starts from: a preset name or a scene file path, as written.
    pub scene: String,
    /// What the sweep is for.
    pub kind: Kind,
    /// Settings common to every case (`[set]`), dotted scene keys (e.g. `flow.velocity`)
    /// to values in the scene file's units.
    pub set: BTreeMap<String, Value>,
}

/// How a case ended (`status` of its results line).
pub use crate::sweep::results::Status;

/// The summary of a case: the very types `sionne run --summary` writes
/// ([`crate::output::summary`]), so the study reads what the run wrote and nothing else.
pub use crate::output::summary::{
    FaceBand, FaceLoad, HalfWindow, PylonReport, SensorReport as Sensor, Slab, StudyReference,
    Summary as RunSummary,
};

/// One line of `results.jsonl`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct CaseRecord {
    /// Case id, also its folder under `cases/`.
    pub case: String,
    /// Position in the sweep, from 0.
    pub index: usize,
    /// The case's label in the spec, if it has one.
    #[serde(default)]
    pub label: Option<String>,
    /// Kernel build ("f32", "f64", "f32-approx").
    #[serde(default)]
    pub build: Option<String>,
    /// What this case sets: dotted scene keys to values.
    #[serde(default)]
    pub params: BTreeMap<String, Value>,
    /// Which replica of its case this is, from 0 (sweeps with `replicas` only).
    #[serde(default)]
    pub replica: Option<usize>,
    /// The replica's packing seed (sweeps with `replicas` only).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Exit code of the run (0 for ok).
    #[serde(default)]
    pub exit_code: Option<i64>,
    /// How the case ended.
    pub status: Status,
    /// One-line error, if any.
    #[serde(default)]
    pub error: Option<String>,
    /// The run's summary (none when refused).
    #[serde(default)]
    pub summary: Option<RunSummary>,
}

impl CaseRecord {
    /// The pylon part of the case's summary, if it has one.
    #[must_use]
    pub fn pylon(&self) -> Option<&PylonReport> {
        self.summary.as_ref().and_then(|s| s.pylon.as_ref())
    }

    /// A numeric parameter of the case (`params[key]`), if set and a number.
    #[must_use]
    pub fn param(&self, key: &str) -> Option<f64> {
        self.params.get(key).and_then(Value::as_f64)
    }
}

/// One contact of a force-chain section (`force_chains.csv` row).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain {
    /// Start (particle centre), m: x, y, z.
    pub from: [f64; 3],
    /// End (partner centre, or the foot point on a wall), m: x, y, z.
    pub to: [f64; 3],
    /// Normal contact force magnitude, N.
    pub force_n: f64,
}

/// Everything read from a sweep folder.
#[derive(Clone, Debug)]
pub struct Study {
    /// The folder.
    pub dir: PathBuf,
    /// The spec.
    pub sweep: Sweep,
    /// The cases in file order.
    pub cases: Vec<CaseRecord>,
    /// The id of every case the sweep has (`DIR/cases.json`), finished or not, in sweep
    /// order; empty when the folder has no `cases.json`.
    pub planned: Vec<String>,
}

impl Study {
    /// The planned cases without a result, in sweep order.
    #[must_use]
    pub fn not_run(&self) -> Vec<&str> {
        self.planned
            .iter()
            .filter(|id| !self.cases.iter().any(|c| &c.case == *id))
            .map(String::as_str)
            .collect()
    }
}

/// Read `DIR/sweep.toml`, `DIR/results.jsonl` and, if present, `DIR/cases.json`.
///
/// # Errors
///
/// One line naming the file (and line) when a file is missing or unreadable, a line is
/// not a case record, or the spec's `kind` is missing or unknown.
pub fn study(dir: &Path) -> Result<Study, StudyError> {
    if !dir.is_dir() {
        return Err(StudyError::NotFolder(dir.to_owned()));
    }
    let sweep = sweep(dir)?;
    let cases = results(&dir.join("results.jsonl"))?;
    let planned = planned(&dir.join("cases.json"))?;
    Ok(Study {
        dir: dir.to_path_buf(),
        sweep,
        cases,
        planned,
    })
}

/// The case ids of `cases.json` (an array of objects with a `case` string); none when
/// the file does not exist.
fn planned(path: &Path) -> Result<Vec<String>, StudyError> {
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let text = read(path)?;
    let bad = || TableFault::file(TableProblem::NotCaseList).of(path);
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|_| bad())?;
    value
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(|c| {
            c.get("case")
                .and_then(|id| id.as_str())
                .map(str::to_owned)
                .ok_or_else(bad)
        })
        .collect()
}

fn read(path: &Path) -> Result<String, StudyError> {
    std::fs::read_to_string(path).map_err(|source| {
        if source.kind() == std::io::ErrorKind::NotFound {
            StudyError::NotFound(path.to_owned())
        } else {
            StudyError::File {
                path: path.to_owned(),
                doing: "cannot read",
                source,
            }
        }
    })
}

/// Parse `DIR/sweep.toml`: `name`, `scene`, `kind`, `[set]` (other keys are the sweep's
/// and are not needed here).
fn sweep(dir: &Path) -> Result<Sweep, StudyError> {
    let path = dir.join("sweep.toml");
    let text = read(&path)?;
    let fault = |why| TableFault::file(why).of(&path);
    let root: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| fault(TableProblem::Parse(one_line(e.message()))))?;
    let string = |key: &str| -> Result<Option<String>, StudyError> {
        match root.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(fault(TableProblem::NotString {
                key: key.to_owned(),
                found: v.type_str(),
            })),
        }
    };
    let name = string("name")?.unwrap_or_else(|| {
        dir.file_name()
            .map_or_else(|| "sweep".to_owned(), |n| n.to_string_lossy().into_owned())
    });
    let scene = string("scene")?.unwrap_or_default();
    // The sweep's default kind is reference.
    let kind_name = string("kind")?.unwrap_or_else(|| Kind::Reference.name().to_owned());
    let kind = Kind::from_name(&kind_name)
        .ok_or_else(|| fault(TableProblem::UnknownKind(kind_name.clone())))?;
    let mut set = BTreeMap::new();
    match root.get("set") {
        None => {}
        Some(toml::Value::Table(t)) => flatten("", t, &mut set),
        Some(v) => return Err(fault(TableProblem::SetNotTable(v.type_str()))),
    }
    Ok(Sweep {
        name,
        scene,
        kind,
        set,
    })
}

/// `{flow = {velocity = 6}}` and `{"flow.velocity" = 6}` both become `flow.velocity`.
fn flatten(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, Value>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => flatten(&key, sub, out),
            v => {
                if let Ok(j) = serde_json::to_value(v) {
                    out.insert(key, j);
                }
            }
        }
    }
}

/// Parse `results.jsonl`: one case record per non-blank line.
fn results(path: &Path) -> Result<Vec<CaseRecord>, StudyError> {
    let text = read(path)?;
    let mut cases = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let mut case: CaseRecord = serde_json::from_str(line).map_err(|e| {
            TableFault::line(k + 1, TableProblem::Parse(one_line(&e.to_string()))).of(path)
        })?;
        // An older summary in this version's meaning (a shear summary's velocities).
        if let Some(summary) = case.summary.as_mut() {
            summary.upgrade();
        }
        cases.push(case);
    }
    if cases.is_empty() {
        return Err(TableFault::file(TableProblem::NoCases).of(path));
    }
    Ok(cases)
}

/// Read a case's `force_chains.csv` (`x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n`,
/// columns found by name). `Ok(None)` when the file is not there.
///
/// # Errors
///
/// One line naming the file and line when it is there but not such a table.
pub fn chains(dir: &Path, case: &str) -> Result<Option<Vec<Chain>>, StudyError> {
    chains_in(dir, case, "force_chains.csv")
}

/// Read a case's force-chain table `file` (`force_chains.csv`, `plan_chains.csv`) as
/// [`chains`] does.
///
/// # Errors
///
/// As [`chains`].
pub fn chains_in(dir: &Path, case: &str, file: &str) -> Result<Option<Vec<Chain>>, StudyError> {
    let path = dir.join("cases").join(case).join(file);
    if !path.is_file() {
        return Ok(None);
    }
    let text = read(&path)?;
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').map(str::trim).collect(),
        None => return Err(TableFault::file(TableProblem::NoHeader).of(&path)),
    };
    let names = [
        "x0_m",
        "y0_m",
        "z0_m",
        "x1_m",
        "y1_m",
        "z1_m",
        "normal_force_n",
    ];
    let mut col = [0usize; 7];
    for (c, name) in col.iter_mut().zip(names) {
        *c = header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| TableFault::file(TableProblem::NoColumn(name)).of(&path))?;
    }
    let mut out = Vec::new();
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut v = [0.0f64; 7];
        for (x, &c) in v.iter_mut().zip(&col) {
            *x = fields.get(c).and_then(|f| f.parse().ok()).ok_or_else(|| {
                TableFault::line(k + 1, TableProblem::ExpectedNumbers(header.len())).of(&path)
            })?;
        }
        out.push(Chain {
            from: [v[0], v[1], v[2]],
            to: [v[3], v[4], v[5]],
            force_n: v[6],
        });
    }
    Ok(Some(out))
}

/// The first line of a message, trimmed (parsers' messages may span lines).
fn one_line(s: &str) -> String {
    s.lines().next().unwrap_or("").trim().to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sionne-load-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn reads_a_case_with_an_old_summary_and_flattens_set() {
        let d = scratch("partial");
        std::fs::write(
            d.join("sweep.toml"),
            "name = \"s\"\nscene = \"mini-plug\"\nkind = \"reference\"\n[set]\nflow.height = 1.5\n\"run.dt_ratio\" = 0.1\n",
        )
        .unwrap();
        // A summary of schema version 1 (no `schema_version`, `stop`, halves), with a field
        // this build does not know, a null Bo and a null approach velocity.
        let mut summary: Value = serde_json::from_str(include_str!(
            "../../../recordings/study/accuracy-plug/cases/001-preset-dt_ratio=0.1/summary.json"
        ))
        .unwrap();
        summary["unknown"] = Value::from(3);
        summary["bond_number"] = Value::Null;
        summary["sensors"][0]["approach_velocity_mps"] = Value::Null;
        for s in summary["sensors"].as_array_mut().unwrap() {
            let s = s.as_object_mut().unwrap();
            s.remove("first_half");
            s.remove("second_half");
        }
        let line = format!(
            "{{\"case\":\"000\",\"index\":0,\"label\":null,\"build\":\"f32\",\"params\":{{\"flow.velocity\":4}},\
             \"exit_code\":0,\"status\":\"ok\",\"error\":null,\"summary\":{summary}}}\n\n"
        );
        std::fs::write(d.join("results.jsonl"), line).unwrap();
        let s = study(&d).unwrap();
        assert_eq!(s.sweep.kind, Kind::Reference);
        assert_eq!(s.sweep.set["flow.height"].as_f64(), Some(1.5));
        assert_eq!(s.sweep.set["run.dt_ratio"].as_f64(), Some(0.1));
        let c = &s.cases[0];
        assert_eq!(c.param("flow.velocity"), Some(4.0));
        let run = c.summary.as_ref().unwrap();
        assert_eq!(run.schema_version, 1);
        assert_eq!(run.stop, None);
        let sum = c.pylon().unwrap();
        assert_eq!(Some(sum.froude), summary["froude"].as_f64());
        assert_eq!(sum.bond_number, None);
        assert_eq!(sum.sensors[0].approach_velocity_mps, None);
        assert!(sum.sensors[0].first_half.is_none());
        assert!(!sum.force_profile.is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn bad_input_is_one_line_naming_the_file() {
        let d = scratch("bad");
        let e = study(&d).unwrap_err().to_string();
        assert!(e.contains("sweep.toml: not found"), "{e}");
        std::fs::write(d.join("sweep.toml"), "kind = \"fast\"\n").unwrap();
        let e = study(&d).unwrap_err().to_string();
        assert!(e.contains("unknown kind \"fast\""), "{e}");
        std::fs::write(d.join("sweep.toml"), "kind = \"stability\"\n").unwrap();
        let e = study(&d).unwrap_err().to_string();
        assert!(e.contains("results.jsonl: not found"), "{e}");
        std::fs::write(d.join("results.jsonl"), "{\"case\": 1}\n").unwrap();
        let e = study(&d).unwrap_err().to_string();
        assert!(e.contains("results.jsonl:1:") && !e.contains('\n'), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn force_chains_by_column_name() {
        let d = scratch("chains");
        assert_eq!(chains(&d, "a").unwrap(), None);
        std::fs::create_dir_all(d.join("cases/a")).unwrap();
        std::fs::write(
            d.join("cases/a/force_chains.csv"),
            "x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n\n1,2,3,4,5,6,7.5\n",
        )
        .unwrap();
        let c = chains(&d, "a").unwrap().unwrap();
        assert_eq!(c[0].to, [4.0, 5.0, 6.0]);
        assert_eq!(c[0].force_n, 7.5);
        std::fs::write(d.join("cases/a/force_chains.csv"), "x0_m\n1\n").unwrap();
        assert!(chains(&d, "a")
            .unwrap_err()
            .to_string()
            .contains("no column `y0_m`"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
