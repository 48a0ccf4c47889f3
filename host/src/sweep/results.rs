//! Results: a case's `result.json`, the sweep's `results.jsonl` and `results.csv`, the
//! index files (`sweep.toml`, `cases.json`) and `--collect`.
//!
//! `result.json` is one line, the same object as the case's line of `results.jsonl`:
//! `{"case", "index", "label", "build", "params", ["replica", "seed",] "exit_code",
//! "status", "error", "summary"}` (`replica` and `seed` in sweeps with `replicas`) with `status` `"ok"` (the run finished), `"stopped"` (it stepped, then the
//! kernel stopped it: the summary has `error`), `"refused"` (it never stepped: the scene
//! or its time step was refused; `error` is the run's stderr line and `summary` null — or,
//! when the run wrote one (a time step refused at the first force evaluation), that
//! summary, with 0 steps, and its `error`) or `"failed"` (a signal killed or stopped the
//! run, or an output could not be written: nothing about the scene; a resumed sweep runs
//! it again).

use super::case::{self, Case, Stored};
use super::error::SweepError;
use super::spec::Spec;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use serde_json::Value as Json;
use std::fmt::Write as _;
use std::path::Path;

/// The sweep's results, one JSON object a line, in case order.
pub const RESULTS_JSONL: &str = "results.jsonl";
/// The same as a table.
pub const RESULTS_CSV: &str = "results.csv";
/// A copy of the sweep file.
pub const SWEEP_COPY: &str = "sweep.toml";
/// The expanded case list.
pub const CASES_JSON: &str = "cases.json";

/// How a run ended (`status` of its results line).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// It ran to the end.
    Ok,
    /// It stepped, then the kernel stopped it (the summary says why).
    Stopped,
    /// It never stepped: the scene or its time step was refused.
    Refused,
    /// A signal killed or stopped it, or an output could not be written (`error` says
    /// which): rerun on resume.
    Failed,
}

impl Status {
    /// The spelling in results.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Stopped => "stopped",
            Status::Refused => "refused",
            Status::Failed => "failed",
        }
    }

    /// Every status, in table order.
    pub const ALL: [Status; 4] = [Status::Ok, Status::Stopped, Status::Refused, Status::Failed];

    /// The status of a stored result line.
    #[must_use]
    pub fn of_line(line: &str) -> Option<Status> {
        let v: Json = serde_json::from_str(line).ok()?;
        Status::ALL
            .into_iter()
            .find(|s| v.get("status").and_then(Json::as_str) == Some(s.name()))
    }
}

/// A map serialised in the given order (serde_json's own map sorts its keys).
struct Ordered<'a>(&'a [(String, Json)]);

impl Serialize for Ordered<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// A TOML scalar as JSON (a non-finite float becomes `null`).
fn json_of(v: &toml::Value) -> Json {
    match v {
        toml::Value::Integer(i) => Json::from(*i),
        toml::Value::Float(f) => serde_json::Number::from_f64(*f).map_or(Json::Null, Json::Number),
        toml::Value::String(s) => Json::from(s.as_str()),
        toml::Value::Boolean(b) => Json::from(*b),
        other => Json::from(other.to_string()),
    }
}

fn params_of(case: &Case) -> Vec<(String, Json)> {
    case.spec
        .params
        .iter()
        .map(|(k, v)| (k.clone(), json_of(v)))
        .collect()
}

/// What a case is: the first fields of its result and of its `cases.json` entry.
#[derive(Serialize)]
struct Head<'a> {
    case: &'a str,
    index: usize,
    label: Option<&'a str>,
    build: &'a str,
    params: Ordered<'a>,
    /// The replica (sweeps with `replicas` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    replica: Option<usize>,
    /// Its packing seed (sweeps with `replicas` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    seed: Option<u64>,
}

impl<'a> Head<'a> {
    fn of(case: &'a Case, params: &'a [(String, Json)]) -> Head<'a> {
        Head {
            case: &case.id,
            index: case.spec.index,
            label: case.spec.label.as_deref(),
            build: &case.build,
            params: Ordered(params),
            replica: case.spec.replica,
            seed: case.seed,
        }
    }
}

#[derive(Serialize)]
struct ResultLine<'a> {
    #[serde(flatten)]
    head: Head<'a>,
    exit_code: i32,
    status: &'static str,
    error: Option<&'a str>,
    summary: Option<&'a Json>,
}

/// The result line of `case` whose run exited with `exit_code`, wrote `summary` (None:
/// none) and printed `stderr`; `died` is how it died when a signal ended it.
#[must_use]
pub fn result_line(
    case: &Case,
    exit_code: i32,
    summary: Option<&Json>,
    stderr: &str,
    died: Option<&str>,
) -> (Status, String) {
    // What stopped the run (a summary's `stop`): a signal or an output is no fault of
    // the scene.
    let stop = summary
        .and_then(|s| s.get("stop"))
        .and_then(|s| serde_json::from_value::<crate::driver::Stop>(s.clone()).ok());
    let (status, error) = match summary {
        _ if died.is_some() => (Status::Failed, died.map(str::to_owned)),
        Some(s)
            if matches!(
                stop,
                Some(crate::driver::Stop::Signal | crate::driver::Stop::Output)
            ) =>
        {
            (
                Status::Failed,
                s.get("error").and_then(Json::as_str).map(str::to_owned),
            )
        }
        Some(s) => match s.get("error").and_then(Json::as_str) {
            // Stopped before its first step: the time step (or the start) was refused.
            Some(e) if s.get("steps").and_then(Json::as_u64) == Some(0) => {
                (Status::Refused, Some(e.to_owned()))
            }
            Some(e) => (Status::Stopped, Some(e.to_owned())),
            None => (Status::Ok, None),
        },
        None => (Status::Refused, Some(stderr_line(stderr, exit_code))),
    };
    let params = params_of(case);
    let line = ResultLine {
        head: Head::of(case, &params),
        exit_code,
        status: status.name(),
        error: error.as_deref(),
        summary,
    };
    // Serialising plain data to a string cannot fail.
    let text = serde_json::to_string(&line).unwrap_or_default();
    (status, text)
}

/// The line of a run's stderr that says why it failed: its last `sionne: …` line
/// (without the prefix), else its first non-empty line.
fn stderr_line(stderr: &str, exit_code: i32) -> String {
    let lines: Vec<&str> = stderr
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    lines
        .iter()
        .rev()
        .find_map(|l| l.strip_prefix("sionne: "))
        .or(lines.first().copied())
        .map_or_else(
            || format!("exit code {exit_code}, no summary and nothing on stderr"),
            str::to_owned,
        )
}

/// Write `results.jsonl` and `results.csv` in `out` from the results so far (`lines[k]`
/// is case k's stored result line), in case order, each file whole.
///
/// # Errors
///
/// One line naming the file that could not be written.
pub fn write_all(out: &Path, cases: &[Case], lines: &[Option<String>]) -> Result<(), SweepError> {
    let mut jsonl = String::new();
    for line in lines.iter().flatten() {
        jsonl.push_str(line);
        jsonl.push('\n');
    }
    case::write_atomic(&out.join(RESULTS_JSONL), &jsonl)?;
    case::write_atomic(&out.join(RESULTS_CSV), &csv(cases, lines))
}

/// The CSV of the results: `case, index, label, build, status, exit_code, error`, one
/// column per param (dotted key), then the summary's scalar fields (`error` excepted:
/// it is the `error` column), nested objects as `a.b`, the `sensors` array as
/// `sensor<i>.<field>`, other arrays left out. Columns appear in case order.
#[must_use]
pub fn csv(cases: &[Case], lines: &[Option<String>]) -> String {
    let fixed = [
        "case",
        "index",
        "label",
        "build",
        "status",
        "exit_code",
        "error",
    ];
    let mut params: Vec<String> = Vec::new();
    for c in cases {
        for (k, _) in &c.spec.params {
            if !params.contains(k) {
                params.push(k.clone());
            }
        }
    }
    let rows: Vec<Json> = lines
        .iter()
        .flatten()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let mut summary_cols: Vec<String> = Vec::new();
    let flat: Vec<Vec<(String, String)>> = rows
        .iter()
        .map(|r| {
            let mut f = Vec::new();
            if let Some(s) = r.get("summary") {
                flatten("", s, &mut f);
            }
            f.retain(|(k, _)| k != "error");
            for (k, _) in &f {
                if !summary_cols.contains(k) {
                    summary_cols.push(k.clone());
                }
            }
            f
        })
        .collect();
    let mut text = String::new();
    let header: Vec<String> = fixed
        .iter()
        .map(|s| (*s).to_owned())
        .chain(params.iter().cloned())
        .chain(summary_cols.iter().cloned())
        .collect();
    push_row(&mut text, header.iter().map(String::as_str));
    for (r, f) in rows.iter().zip(&flat) {
        let mut cells: Vec<String> = fixed.iter().map(|k| cell(r.get(*k))).collect();
        let p = r.get("params");
        cells.extend(params.iter().map(|k| cell(p.and_then(|p| p.get(k)))));
        cells.extend(summary_cols.iter().map(|k| {
            f.iter()
                .find(|(c, _)| c == k)
                .map(|(_, v)| v.clone())
                .unwrap_or_default()
        }));
        push_row(&mut text, cells.iter().map(String::as_str));
    }
    text
}

/// The scalar leaves of `v` under `prefix`: objects as `a.b`, `sensors` as
/// `sensor<i>.<field>`, other arrays skipped.
fn flatten(prefix: &str, v: &Json, out: &mut Vec<(String, String)>) {
    match v {
        Json::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match x {
                    Json::Array(items) if k == "sensors" && prefix.is_empty() => {
                        for (i, s) in items.iter().enumerate() {
                            flatten(&format!("sensor{i}"), s, out);
                        }
                    }
                    Json::Array(_) => {}
                    _ => flatten(&key, x, out),
                }
            }
        }
        Json::Array(_) => {}
        scalar => out.push((prefix.to_owned(), cell(Some(scalar)))),
    }
}

/// A CSV cell: strings raw, null empty, numbers and booleans as JSON writes them.
fn cell(v: Option<&Json>) -> String {
    match v {
        None | Some(Json::Null) => String::new(),
        Some(Json::String(s)) => s.clone(),
        Some(x) => x.to_string(),
    }
}

/// One CSV row, quoted where a cell holds a comma, a quote or a line break (RFC 4180).
fn push_row<'a>(text: &mut String, cells: impl Iterator<Item = &'a str>) {
    for (k, c) in cells.enumerate() {
        if k > 0 {
            text.push(',');
        }
        if c.contains([',', '"', '\n', '\r']) {
            let _ = write!(text, "\"{}\"", c.replace('"', "\"\""));
        } else {
            text.push_str(c);
        }
    }
    text.push('\n');
}

/// Write `sweep.toml` (the sweep file's text) and `cases.json` (the expanded cases: id,
/// index, label, build, params, folder) in `out`.
///
/// # Errors
///
/// One line naming the file that could not be written.
pub fn write_index(out: &Path, spec: &Spec, cases: &[Case]) -> Result<(), SweepError> {
    #[derive(Serialize)]
    struct Entry<'a> {
        #[serde(flatten)]
        head: Head<'a>,
        folder: String,
    }
    case::write_atomic(&out.join(SWEEP_COPY), &spec.text)?;
    let params: Vec<Vec<(String, Json)>> = cases.iter().map(params_of).collect();
    let entries: Vec<Entry> = cases
        .iter()
        .zip(&params)
        .map(|(c, p)| Entry {
            head: Head::of(c, p),
            folder: c.folder().display().to_string(),
        })
        .collect();
    let text = serde_json::to_string_pretty(&entries).unwrap_or_default();
    case::write_atomic(&out.join(CASES_JSON), &(text + "\n"))
}

/// `--collect`: rebuild `results.jsonl` and `results.csv` from every case folder; returns
/// the ids of the cases without a result.
///
/// # Errors
///
/// A case folder with a result of another scene (see [`case::stored`]), or a write error.
pub fn collect(out: &Path, spec: &Spec, cases: &[Case]) -> Result<Vec<String>, SweepError> {
    let mut lines = Vec::with_capacity(cases.len());
    let mut missing = Vec::new();
    for c in cases {
        match case::stored(out, c)? {
            Stored::Done(line) => lines.push(Some(line)),
            Stored::Pending => {
                missing.push(c.id.clone());
                lines.push(None);
            }
        }
    }
    std::fs::create_dir_all(out).map_err(|e| SweepError::file(out, "", e))?;
    write_index(out, spec, cases)?;
    write_all(out, cases, &lines)?;
    Ok(missing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flatten_and_quote() {
        let s: Json = serde_json::from_str(
            r#"{"a": 1, "b": {"c": "x,y"}, "sensors": [{"h": 0.5}, {"h": 1.5}], "list": [1, 2], "error": null}"#,
        )
        .expect("json");
        let mut f = Vec::new();
        flatten("", &s, &mut f);
        let keys: Vec<&str> = f.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["a", "b.c", "error", "sensor0.h", "sensor1.h"]);
        let mut row = String::new();
        push_row(&mut row, ["a", "x,y", "say \"hi\""].into_iter());
        assert_eq!(row, "a,\"x,y\",\"say \"\"hi\"\"\"\n");
    }

    #[test]
    fn the_stderr_line_is_the_last_sionne_line() {
        assert_eq!(stderr_line("warn\nsionne: bad dt\n", 1), "bad dt");
        assert_eq!(
            stderr_line("\nthread 'main' panicked\nnote: x\n", 101),
            "thread 'main' panicked"
        );
        assert_eq!(
            stderr_line("", 3),
            "exit code 3, no summary and nothing on stderr"
        );
    }
}
