//! The sweep file: parsing, strict checking and expansion into cases.
//!
//! ```toml
//! name = "mini-plug"          # a label for the report (default: the file's stem)
//! scene = "mini-plug"         # a preset name, or a scene file relative to this file
//! kind = "reference"          # "reference" (default) | "accuracy" | "stability"
//! threads = 1                 # threads per run (default 1)
//! [set]                       # overrides applied to every case (dotted scene keys)
//! "run.duration" = 0.3
//! [grid]                      # cartesian product, the first key varies slowest
//! "flow.velocity" = [2.0, 4.0, 6.0, 8.0]
//! "contact.sigma_coh" = [0.0, 5000.0, 10000.0, 20000.0]
//! [[case]]                    # explicit cases, after the grid cases ([set] + its keys)
//! label = "fine"
//! "run.dt_ratio" = 0.025
//! ```
//!
//! A dotted key `section.key` (or `section.sub.key`) overrides that key of the scene; its
//! value is a number, a string or a boolean (a key written as nested tables, `[set.run]`
//! `duration = 0.3`, is the same key). The key `build` names the build of the binary
//! that runs a case (see [`super::binary`]). Every error is one line naming the sweep
//! file and the key or case.

use crate::scene::{self, describe};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Shipped sweeps: name, description, embedded TOML. They name presets only, so they
/// work from any folder.
const SHIPPED: &[(&str, &str, &str)] = &[
    (
        "ci-plug",
        "mini-plug shrunk to ~1000 particles, velocity 2, 4 x sigma_coh 0, 15.6 kPa (CI, seconds)",
        include_str!("../../sweeps/ci-plug.toml"),
    ),
    (
        "ci-accuracy",
        "speed against accuracy at the ci-plug size: 3 time steps and a wider box (CI, seconds)",
        include_str!("../../sweeps/ci-accuracy.toml"),
    ),
    (
        "ci-stability",
        "stability map at the ci-plug size, recirculating: 2 velocities x 3 time steps (CI, seconds)",
        include_str!("../../sweeps/ci-stability.toml"),
    ),
    (
        "accuracy-plug",
        "speed against accuracy of mini-plug's cell pressures: dt, radius, box, mode, f32/f64/approx (13 runs)",
        include_str!("../../sweeps/accuracy-plug.toml"),
    ),
    (
        "stability-plug",
        "stability map: dt/dt_crit 0.05-2.5 x velocity 2-16 m/s x sigma_coh 0, 15.6 kPa (80 small runs)",
        include_str!("../../sweeps/stability-plug.toml"),
    ),
    (
        "mini-plug",
        "mini-plug: velocity 2-8 m/s x sigma_coh 0-20 kPa, E = 1e5 Pa, 3 replicas (48 runs of about a minute)",
        include_str!("../../sweeps/mini-plug.toml"),
    ),
    (
        "mini-plug-e6",
        "mini-plug at E = 1e6 Pa (16 runs)",
        include_str!("../../sweeps/mini-plug-e6.toml"),
    ),
    (
        "mini-plug-e7",
        "mini-plug at E = 1e7 Pa (16 runs)",
        include_str!("../../sweeps/mini-plug-e7.toml"),
    ),
    (
        "mini-shear",
        "mini-shear: velocity 15-40 m/s depth-averaged x sigma_coh 0-20 kPa, E = 1e5 Pa, 3 replicas (48 runs of about a minute)",
        include_str!("../../sweeps/mini-shear.toml"),
    ),
    (
        "mini-shear-e6",
        "mini-shear at E = 1e6 Pa (16 runs)",
        include_str!("../../sweeps/mini-shear-e6.toml"),
    ),
    (
        "mini-shear-stiff",
        "mini-shear at E = 1e7 Pa: velocity 15-40 m/s depth-averaged x sigma_coh 0-20 kPa (16 runs)",
        include_str!("../../sweeps/mini-shear-stiff.toml"),
    ),
    (
        "vdls-plug",
        "the study's plug sweep at full size: 2-8 m/s x 0-20 kPa, E = 1e5 Pa, 3 replicas (75 runs of tens of minutes to hours; a cluster)",
        include_str!("../../sweeps/vdls-plug.toml"),
    ),
    (
        "vdls-shear",
        "the study's shear sweep at full size: 15-40 m/s depth-averaged x 0-20 kPa, E = 1e5 Pa, 3 replicas (60 runs; a cluster)",
        include_str!("../../sweeps/vdls-shear.toml"),
    ),
    (
        "vdls-shear-e6",
        "vdls-shear at E = 1e6 Pa (20 runs; a cluster)",
        include_str!("../../sweeps/vdls-shear-e6.toml"),
    ),
    (
        "vdls-shear-e7",
        "vdls-shear at E = 1e7 Pa (20 runs; a cluster)",
        include_str!("../../sweeps/vdls-shear-e7.toml"),
    ),
    (
        "vdls-stiffness",
        "full-size plug, 4 m/s, sigma_coh 0 and 20 kPa, at E = 1e5, 1e6, 1e7 Pa (6 runs; a cluster)",
        include_str!("../../sweeps/vdls-stiffness.toml"),
    ),
    (
        "vdls-stiffness-shear",
        "full-size shear, 30 m/s depth-averaged, sigma_coh 0 and 20 kPa, at E = 1e5, 1e6, 1e7 Pa (6 runs; a cluster)",
        include_str!("../../sweeps/vdls-stiffness-shear.toml"),
    ),
    (
        "vdls-compare",
        "the VdlS comparison case: vdls-plug as it is (10 m/s, 15.6 kPa, E = 1e5 Pa), 3 replicas",
        include_str!("../../sweeps/vdls-compare.toml"),
    ),
    (
        "vdls-compare-shear",
        "the VdlS comparison case in shear: vdls-shear as it is (0-20 m/s, 1.25 kPa, E = 1e5 Pa), 3 replicas",
        include_str!("../../sweeps/vdls-compare-shear.toml"),
    ),
];

/// The keys of a sweep file's top level.
const TOP_KEYS: &[&str] = &[
    "name", "scene", "kind", "threads", "replicas", "set", "grid", "case",
];

/// Most replicas of a case (`replicas`).
pub const MAX_REPLICAS: usize = 1000;

/// The key that selects the build of the binary (not a scene key).
pub const BUILD_KEY: &str = "build";

/// What the report of a sweep draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The study's charts (pressure against velocity, Bo, Fr, …).
    Reference,
    /// Accuracy against cost (time step, precision, build).
    Accuracy,
    /// Where runs stop (the limits of the method).
    Stability,
}

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 3] = [Kind::Reference, Kind::Accuracy, Kind::Stability];

    /// The sweep-file spelling.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Kind::Reference => "reference",
            Kind::Accuracy => "accuracy",
            Kind::Stability => "stability",
        }
    }

    /// The kind spelled `name` in a sweep file (None: no such kind).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Where the cases' scene comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SceneRef {
    /// A preset, by name.
    Preset(String),
    /// A scene file: its absolute, lexically normalised path.
    File(PathBuf),
}

/// An explicit `[[case]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Explicit {
    /// Its `label`, if any.
    pub label: Option<String>,
    /// Its `build`, if any.
    pub build: Option<String>,
    /// Its scene overrides (dotted key, value), in file order.
    pub params: Vec<(String, Value)>,
}

/// A parsed and checked sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// Where it came from (the path as given, or `sweep:NAME` for a shipped sweep).
    pub origin: String,
    /// How it was named on the command line (path or shipped name), for the Slurm script.
    pub argument: String,
    /// Its text (copied to `DIR/sweep.toml`).
    pub text: String,
    /// `name`.
    pub name: String,
    /// `scene`.
    pub scene: SceneRef,
    /// `kind`.
    pub kind: Kind,
    /// `threads` per run (default 1).
    pub threads: usize,
    /// `replicas`: packings each case runs on (default 1); see [`Spec::expand`].
    pub replicas: usize,
    /// `[set]` scene overrides, in file order (`build` excluded).
    pub set: Vec<(String, Value)>,
    /// `build` of `[set]`, if any.
    pub build: Option<String>,
    /// `[grid]`: dotted key and its values, the first varying slowest.
    pub grid: Vec<(String, Vec<Value>)>,
    /// `[[case]]`s.
    pub cases: Vec<Explicit>,
}

/// One case of the expanded sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseSpec {
    /// Its index, from 0: grid cases first (first grid key slowest), then `[[case]]`s.
    pub index: usize,
    /// The `[[case]]`'s label.
    pub label: Option<String>,
    /// The build that runs it (`[set]` or the case's own `build`; None: the current one).
    pub build: Option<String>,
    /// Whether `build` is the case's own value (a grid or `[[case]]` key), not `[set]`'s.
    pub own_build: bool,
    /// The case's own values (grid or `[[case]]` keys, `build` excluded), in order.
    pub params: Vec<(String, Value)>,
    /// Which replica of its case this is, from 0 (None: the sweep has no `replicas`).
    pub replica: Option<usize>,
    /// Every scene override of the case: `[set]`, then its own values (which win).
    pub overrides: Vec<(String, Value)>,
}

/// Names and one-line descriptions of the shipped sweeps.
#[must_use]
pub fn shipped() -> Vec<(&'static str, &'static str)> {
    SHIPPED.iter().map(|&(n, d, _)| (n, d)).collect()
}

/// A refused sweep file: one line naming the file (or the shipped sweep), the table and the
/// key, and what to write instead.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError(pub String);

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SpecError {}

/// Load a sweep file, or a shipped sweep by name (an existing file wins).
///
/// # Errors
///
/// One line: the file cannot be read, does not parse or check (see [`parse`]), or the name
/// is neither a file nor a shipped sweep.
pub fn load(name_or_path: &str) -> Result<Spec, SpecError> {
    let path = Path::new(name_or_path);
    if path.is_file() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SpecError(format!("{name_or_path}: cannot read: {e}")))?;
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let stem = path
            .file_stem()
            .map_or_else(|| "sweep".to_owned(), |s| s.to_string_lossy().into_owned());
        let spec = parse(&text, name_or_path, dir, &stem)?;
        return Ok(Spec {
            argument: name_or_path.to_owned(),
            ..spec
        });
    }
    if let Some((name, _, text)) = SHIPPED.iter().find(|s| s.0 == name_or_path) {
        let spec = parse(text, &format!("sweep:{name}"), Path::new("."), name)?;
        return Ok(Spec {
            argument: (*name).to_owned(),
            ..spec
        });
    }
    Err(SpecError(format!(
        "unknown sweep '{name_or_path}': not a file and not a shipped sweep (sionne sweeps lists them)"
    )))
}

/// Parse and check sweep TOML text from `origin`; `dir` is the folder a scene file
/// path resolves against, `default_name` the `name` when the file gives none.
///
/// # Errors
///
/// One line naming `origin` and the key: TOML syntax, unknown top-level keys, wrong
/// types, an empty grid list, a key that is not dotted, a key both in `[set]` and
/// `[grid]`, no cases at all, or a scene that is neither a file nor a preset.
pub fn parse(text: &str, origin: &str, dir: &Path, default_name: &str) -> Result<Spec, SpecError> {
    let root: Table = text
        .parse()
        .map_err(|e: toml::de::Error| SpecError(scene::syntax_error(origin, text, &e).0))?;
    let order = Order::of(text);
    if let Some(key) = root.keys().find(|k| !TOP_KEYS.contains(&k.as_str())) {
        return Err(SpecError(format!(
            "{origin}: unknown key '{key}' at the top level (known: {})",
            TOP_KEYS.join(", ")
        )));
    }
    let string = |key: &str| -> Result<Option<&str>, SpecError> {
        match root.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(SpecError(format!(
                "{origin}: {key}: expected a string, found {}",
                describe(v)
            ))),
        }
    };
    let name = string("name")?.unwrap_or(default_name).to_owned();
    if name.trim().is_empty() {
        return Err(SpecError(format!("{origin}: name: must not be empty")));
    }
    let scene_name = string("scene")?.ok_or_else(|| {
        SpecError(format!(
            "{origin}: scene: missing (required): a preset name or a scene file"
        ))
    })?;
    let scene = resolve_scene(scene_name, origin, dir)?;
    let kind_name = string("kind")?.unwrap_or("reference");
    let kind = Kind::from_name(kind_name).ok_or_else(|| {
        SpecError(format!(
            "{origin}: kind: unknown kind \"{kind_name}\" (expected \"reference\", \"accuracy\" or \"stability\")"
        ))
    })?;
    let threads = match root.get("threads") {
        None => 1,
        Some(Value::Integer(t)) if (1..=crate::threads::MAX_THREADS as i64).contains(t) => {
            *t as usize
        }
        Some(Value::Integer(t)) => {
            return Err(SpecError(format!(
                "{origin}: threads: must be in 1..={}, found {t}",
                crate::threads::MAX_THREADS
            )))
        }
        Some(v) => {
            return Err(SpecError(format!(
                "{origin}: threads: expected an integer, found {}",
                describe(v)
            )))
        }
    };

    let replicas = match root.get("replicas") {
        None => 1,
        Some(Value::Integer(n)) if (1..=MAX_REPLICAS as i64).contains(n) => *n as usize,
        Some(v) => {
            return Err(SpecError(format!(
                "{origin}: replicas: expected an integer in 1..={MAX_REPLICAS} (packings per \
                 case), found {}",
                describe(v)
            )))
        }
    };

    let table = |key: &str| -> Result<Option<&Table>, SpecError> {
        match root.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(SpecError(format!(
                "{origin}: {key}: expected a table ([{key}]), found {}",
                describe(v)
            ))),
        }
    };
    let mut set = Vec::new();
    let mut build = None;
    if let Some(t) = table("set")? {
        for (key, value) in order.flatten(t, &["set".to_owned()]) {
            let place = format!("[set] {key}");
            check_key(&key, origin, &place)?;
            check_scalar(value, origin, &place)?;
            if key == BUILD_KEY {
                build = Some(build_name(value, origin, &place)?);
            } else {
                set.push((key, value.clone()));
            }
        }
    }
    let mut grid = Vec::new();
    if let Some(t) = table("grid")? {
        for (key, value) in order.flatten(t, &["grid".to_owned()]) {
            let place = format!("[grid] {key}");
            check_key(&key, origin, &place)?;
            let Value::Array(values) = value else {
                return Err(SpecError(format!(
                    "{origin}: {place}: expected a list of values, found {}",
                    describe(value)
                )));
            };
            if values.is_empty() {
                return Err(SpecError(format!(
                    "{origin}: {place}: empty list (give at least one value)"
                )));
            }
            for v in values {
                check_scalar(v, origin, &place)?;
                if key == BUILD_KEY {
                    build_name(v, origin, &place)?;
                }
            }
            if key == BUILD_KEY && build.is_some() || set.iter().any(|(k, _)| *k == key) {
                return Err(SpecError(format!(
                    "{origin}: {place}: also in [set] (a key is either fixed or swept)"
                )));
            }
            grid.push((key, values.clone()));
        }
    }
    let cases = parse_cases(&root, &order, origin)?;
    if grid.is_empty() && cases.is_empty() {
        return Err(SpecError(format!(
            "{origin}: nothing to run: give a [grid] or at least one [[case]]"
        )));
    }
    Ok(Spec {
        origin: origin.to_owned(),
        argument: origin.to_owned(),
        text: text.to_owned(),
        name,
        scene,
        kind,
        threads,
        replicas,
        set,
        build,
        grid,
        cases,
    })
}

fn parse_cases(root: &Table, order: &Order, origin: &str) -> Result<Vec<Explicit>, SpecError> {
    let items = match root.get("case") {
        None => return Ok(Vec::new()),
        Some(Value::Array(a)) => a,
        Some(v) => {
            return Err(SpecError(format!(
                "{origin}: case: expected an array of tables ([[case]]), found {}",
                describe(v)
            )))
        }
    };
    let mut cases = Vec::with_capacity(items.len());
    for (k, item) in items.iter().enumerate() {
        let Value::Table(t) = item else {
            return Err(SpecError(format!(
                "{origin}: case: expected an array of tables ([[case]]), element {} is {}",
                k + 1,
                describe(item)
            )));
        };
        let mut case = Explicit {
            label: None,
            build: None,
            params: Vec::new(),
        };
        for (key, value) in order.flatten(t, &["case".to_owned(), k.to_string()]) {
            let place = format!("[[case]] #{} {key}", k + 1);
            match key.as_str() {
                "label" => match value {
                    Value::String(s) if !s.trim().is_empty() => case.label = Some(s.clone()),
                    _ => {
                        return Err(SpecError(format!(
                            "{origin}: {place}: expected a non-empty string, found {}",
                            describe(value)
                        )))
                    }
                },
                BUILD_KEY => {
                    check_scalar(value, origin, &place)?;
                    case.build = Some(build_name(value, origin, &place)?);
                }
                _ => {
                    check_key(&key, origin, &place)?;
                    check_scalar(value, origin, &place)?;
                    case.params.push((key, value.clone()));
                }
            }
        }
        if case.params.is_empty() && case.build.is_none() {
            return Err(SpecError(format!(
                "{origin}: [[case]] #{}: no scene key and no build (a case must change something)",
                k + 1
            )));
        }
        cases.push(case);
    }
    Ok(cases)
}

/// The scene of `scene = name`: a file relative to `dir` (it wins), else a preset.
fn resolve_scene(name: &str, origin: &str, dir: &Path) -> Result<SceneRef, SpecError> {
    let joined = dir.join(name);
    if !name.trim().is_empty() && joined.is_file() {
        let abs = std::path::absolute(&joined)
            .map_err(|e| SpecError(format!("{origin}: scene: cannot resolve '{name}': {e}")))?;
        return Ok(SceneRef::File(scene::normalize(&abs)));
    }
    if scene::presets().iter().any(|(p, _)| *p == name) {
        return Ok(SceneRef::Preset(name.to_owned()));
    }
    Err(SpecError(format!(
        "{origin}: scene: '{name}' is neither a scene file (relative to the sweep file) nor a \
         preset (sionne scenes lists them)"
    )))
}

/// A scene override key must be dotted: `section.key`.
fn check_key(key: &str, origin: &str, place: &str) -> Result<(), SpecError> {
    if key == BUILD_KEY {
        return Ok(());
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.len() < 2 || parts.iter().any(|p| p.trim().is_empty()) {
        return Err(SpecError(format!(
            "{origin}: {place}: not a scene key: expected 'section.key' (e.g. \"flow.velocity\") or 'build'"
        )));
    }
    if parts[0] == "base" {
        return Err(SpecError(format!(
            "{origin}: {place}: the base of a case is the sweep's scene"
        )));
    }
    Ok(())
}

fn check_scalar(v: &Value, origin: &str, place: &str) -> Result<(), SpecError> {
    match v {
        Value::Integer(_) | Value::Float(_) | Value::String(_) | Value::Boolean(_) => Ok(()),
        _ => Err(SpecError(format!(
            "{origin}: {place}: expected a number, a string or a boolean, found {}",
            describe(v)
        ))),
    }
}

/// A build name: a non-empty string of lowercase letters, digits and `-`.
fn build_name(v: &Value, origin: &str, place: &str) -> Result<String, SpecError> {
    match v {
        Value::String(s)
            if !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-') =>
        {
            Ok(s.clone())
        }
        _ => Err(SpecError(format!(
            "{origin}: {place}: expected a build name such as \"f32\", \"f64\" or \"f32-approx\" \
             (lowercase letters, digits, -), found {}",
            describe(v)
        ))),
    }
}

impl Spec {
    /// The cases: the grid's cartesian product (the first key varying slowest), then the
    /// `[[case]]`s; with `replicas = N` each of them N times in a row, replica 0 to N − 1
    /// (the seed of each replica is set by [`super::case::prepare`]).
    #[must_use]
    pub fn expand(&self) -> Vec<CaseSpec> {
        let mut out = Vec::new();
        if !self.grid.is_empty() {
            let total: usize = self.grid.iter().map(|(_, v)| v.len()).product();
            for n in 0..total {
                let mut rest = n;
                let mut picks = vec![0; self.grid.len()];
                for (k, (_, values)) in self.grid.iter().enumerate().rev() {
                    picks[k] = rest % values.len();
                    rest /= values.len();
                }
                let mut params = Vec::new();
                let mut build = None;
                for ((key, values), &p) in self.grid.iter().zip(&picks) {
                    if key == BUILD_KEY {
                        if let Value::String(s) = &values[p] {
                            build = Some(s.clone());
                        }
                    } else {
                        params.push((key.clone(), values[p].clone()));
                    }
                }
                self.case(&mut out, None, build, params);
            }
        }
        for c in &self.cases {
            self.case(&mut out, c.label.clone(), c.build.clone(), c.params.clone());
        }
        out
    }

    fn case(
        &self,
        out: &mut Vec<CaseSpec>,
        label: Option<String>,
        own_build: Option<String>,
        params: Vec<(String, Value)>,
    ) {
        let mut overrides: Vec<(String, Value)> = self
            .set
            .iter()
            .filter(|(k, _)| !params.iter().any(|(p, _)| p == k))
            .cloned()
            .collect();
        overrides.extend(params.iter().cloned());
        for r in 0..self.replicas {
            out.push(CaseSpec {
                index: out.len(),
                label: label.clone(),
                own_build: own_build.is_some(),
                build: own_build.clone().or_else(|| self.build.clone()),
                params: params.clone(),
                replica: (self.replicas > 1).then_some(r),
                overrides: overrides.clone(),
            });
        }
    }
}

/// Where each key stands in the text, to keep the file's order (a parsed [`Table`] is
/// sorted by key).
struct Order(HashMap<Vec<String>, usize>);

impl Order {
    fn of(text: &str) -> Order {
        let mut map = HashMap::new();
        if let Ok(root) = toml::de::DeTable::parse(text) {
            Self::walk(root.get_ref(), &mut Vec::new(), &mut map);
        }
        Order(map)
    }

    fn walk(
        t: &toml::de::DeTable<'_>,
        path: &mut Vec<String>,
        map: &mut HashMap<Vec<String>, usize>,
    ) {
        for (key, value) in t {
            path.push(key.get_ref().to_string());
            map.insert(path.clone(), key.span().start);
            match value.get_ref() {
                toml::de::DeValue::Table(inner) => Self::walk(inner, path, map),
                toml::de::DeValue::Array(items) => {
                    for (k, item) in items.iter().enumerate() {
                        if let toml::de::DeValue::Table(inner) = item.get_ref() {
                            path.push(k.to_string());
                            Self::walk(inner, path, map);
                            path.pop();
                        }
                    }
                }
                _ => {}
            }
            path.pop();
        }
    }

    /// The leaves of `table` (at `path` in the document) as dotted keys, in file order;
    /// nested tables are flattened into their dotted keys.
    fn flatten<'t>(&self, table: &'t Table, path: &[String]) -> Vec<(String, &'t Value)> {
        let mut out = Vec::new();
        self.flatten_into(table, path, "", &mut out);
        out
    }

    fn flatten_into<'t>(
        &self,
        table: &'t Table,
        path: &[String],
        prefix: &str,
        out: &mut Vec<(String, &'t Value)>,
    ) {
        let mut entries: Vec<(usize, &String, &Value)> = table
            .iter()
            .map(|(k, v)| {
                let mut p = path.to_vec();
                p.push(k.clone());
                (self.0.get(&p).copied().unwrap_or(usize::MAX), k, v)
            })
            .collect();
        entries.sort_by_key(|&(pos, _, _)| pos);
        for (_, k, v) in entries {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if let Value::Table(inner) = v {
                let mut p = path.to_vec();
                p.push(k.clone());
                self.flatten_into(inner, &p, &key, out);
            } else {
                out.push((key, v));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<Spec, SpecError> {
        parse(text, "s.toml", Path::new("."), "s")
    }

    fn err(text: &str) -> String {
        let e = spec(text).expect_err("expected an error").0;
        assert!(!e.contains('\n'), "multi-line: {e}");
        assert!(e.starts_with("s.toml"), "does not name the file: {e}");
        e
    }

    const EXAMPLE: &str = r#"
name = "mini-plug"
scene = "mini-plug"
kind = "reference"
threads = 1
[set]
"run.duration" = 0.3
[grid]
"flow.velocity" = [2.0, 4.0, 6.0, 8.0]
"contact.sigma_coh" = [0.0, 5000.0, 10000.0, 20000.0]
[[case]]
label = "fine"
"run.dt_ratio" = 0.025
"#;

    #[test]
    fn example_expands_first_key_slowest_then_cases() {
        let s = spec(EXAMPLE).expect("parses");
        assert_eq!(s.name, "mini-plug");
        assert_eq!(s.scene, SceneRef::Preset("mini-plug".into()));
        assert_eq!(s.kind, Kind::Reference);
        // File order, not alphabetical (contact < flow).
        assert_eq!(s.grid[0].0, "flow.velocity");
        let cases = s.expand();
        assert_eq!(cases.len(), 17);
        assert_eq!(
            cases[1].params,
            vec![
                ("flow.velocity".into(), Value::Float(2.0)),
                ("contact.sigma_coh".into(), Value::Float(5000.0))
            ]
        );
        assert_eq!(cases[4].params[0].1, Value::Float(4.0));
        let fine = &cases[16];
        assert_eq!((fine.index, fine.label.as_deref()), (16, Some("fine")));
        assert_eq!(
            fine.params,
            vec![("run.dt_ratio".into(), Value::Float(0.025))]
        );
        assert_eq!(fine.overrides.len(), 2);
        assert_eq!(fine.overrides[0].0, "run.duration");
    }

    #[test]
    fn nested_tables_are_dotted_keys_and_builds_are_not_params() {
        let s = spec(
            "scene = 'bed-small'\n[set.run]\nsteps = 5\n[grid]\nbuild = ['f32', 'f64']\n[grid.run]\ndt = [1e-4, 2e-4]\n",
        )
        .expect("parses");
        assert_eq!(s.set, vec![("run.steps".into(), Value::Integer(5))]);
        let cases = s.expand();
        assert_eq!(cases.len(), 4);
        assert_eq!(cases[2].build.as_deref(), Some("f64"));
        assert!(cases[2].own_build);
        assert_eq!(cases[2].params, vec![("run.dt".into(), Value::Float(1e-4))]);
    }

    #[test]
    fn errors_are_one_line_and_name_the_key() {
        let base = "scene = 'bed-small'\n";
        let e = err(&format!("{base}colour = 1\n[grid]\n'run.dt' = [1e-4]\n"));
        assert!(e.contains("unknown key 'colour' at the top level"), "{e}");
        let e = err(&format!("{base}[grid]\n'run.dt' = []\n"));
        assert!(e.contains("[grid] run.dt: empty list"), "{e}");
        let e = err(&format!("{base}[grid]\n'run.dt' = 1e-4\n"));
        assert!(e.contains("[grid] run.dt: expected a list"), "{e}");
        let e = err(&format!("{base}[grid]\n'run.dt' = [[1]]\n"));
        assert!(
            e.contains("expected a number, a string or a boolean"),
            "{e}"
        );
        let e = err(&format!("{base}[grid]\nsteps = [1]\n"));
        assert!(e.contains("[grid] steps: not a scene key"), "{e}");
        let e = err(&format!(
            "{base}[set]\n'run.steps' = 1\n[grid]\n'run.steps' = [1]\n"
        ));
        assert!(e.contains("also in [set]"), "{e}");
        let e = err(&format!(
            "{base}[set]\nbuild = 'F 64'\n[grid]\n'run.steps' = [1]\n"
        ));
        assert!(e.contains("[set] build: expected a build name"), "{e}");
        let e = err(base);
        assert!(e.contains("nothing to run"), "{e}");
        let e = err("scene = 'no-such-scene'\n[grid]\n'run.steps' = [1]\n");
        assert!(e.contains("scene: 'no-such-scene' is neither"), "{e}");
        let e = err("[grid]\n'run.steps' = [1]\n");
        assert!(e.contains("scene: missing"), "{e}");
        let e = err(&format!(
            "{base}kind = 'pretty'\n[grid]\n'run.steps' = [1]\n"
        ));
        assert!(e.contains("kind: unknown kind"), "{e}");
        let e = err(&format!("{base}threads = 0\n[grid]\n'run.steps' = [1]\n"));
        assert!(e.contains("threads: must be in 1..=1024"), "{e}");
        let e = err(&format!("{base}[[case]]\nlabel = 'x'\n"));
        assert!(e.contains("[[case]] #1: no scene key"), "{e}");
        let e = err(&format!("{base}[grid]\n'run.steps' = [1\n"));
        assert!(e.starts_with("s.toml:3:"), "{e}");
    }

    #[test]
    fn shipped_sweeps_load_every_case_inside_the_walls_mode_travel_limit() {
        for (name, _) in shipped() {
            let s = load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(s.origin, format!("sweep:{name}"));
            let cases = super::super::case::prepare(&s, Path::new("/nowhere/out"))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!cases.is_empty(), "{name}");
            for c in &cases {
                let ps = c.scene.pylon().expect("pylon scenes");
                if ps.flow.mode == crate::pylon::Mode::Walls {
                    let duration = c.scene.scene().run.duration.expect("a duration");
                    let travel =
                        ps.flow.velocity * crate::pylon::geometry::drive_travel(ps, duration);
                    let room = ps.pylon.x - ps.flow.wall_clearance;
                    assert!(travel <= room, "{name} {}: {travel} m > {room} m", c.id);
                }
            }
        }
    }
}
