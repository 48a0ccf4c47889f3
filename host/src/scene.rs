//! Scene files: the TOML description of a run, resolved to plain data.
//!
//! # Format
//!
//! ```toml
//! [domain]
//! lo = [0.0, 0.0, 0.0]              # m, required
//! hi = [2.4, 2.4, 4.27]             # m, required, hi > lo on every axis
//! periodic = [true, true, false]    # default all false
//! floor = true                      # frictional plane at z = lo.z (default false)
//!
//! [particles]
//! packing = "bed_settled.data"      # LAMMPS/LIGGGHTS data file, or *.csv with x,y,z,r
//! density = 500.0                   # kg/m³ when the packing has none (default 500)
//! fixed_types = [2]                 # LAMMPS types that never move (default none)
//!
//! # instead of `packing` (exactly one of the two):
//! # [particles.generate]
//! # seed = 1                        # default 1
//! # lo = [...]  hi = [...]          # m, region, default the domain; inside the domain
//! # radius_mean = 0.040             # m, default 0.040, within [radius_min, radius_max]
//! # radius_std = 0.004              # m, default 0.004
//! # radius_min = 0.032              # m, default 0.032
//! # radius_max = 0.048              # m, default 0.048
//! # count = 1000                    # at most this many particles (default: all sites)
//!
//! [contact]
//! law = "hooke"                     # LAMMPS gran/hooke/history semantics
//! kn = 6283.0                       # N/m, > 0
//! kt = 2513.0                       # N/m, >= 0 (default 2/7·kn, as LAMMPS `NULL`)
//! gamma_n = 20.0                    # 1/s, >= 0, times the effective mass
//! gamma_t = 10.0                    # 1/s, >= 0 (default gamma_n/2, as LAMMPS `NULL`)
//! mu = 0.5                          # >= 0
//! # or law = "linear" with modulus (Pa, > 0), stiffness_ratio (default 2.5),
//! # damping_normal (default 0.1), damping_shear (default 0.1), mu.
//!
//! [run]
//! dt = 1.0e-4                       # s, > 0, required
//! gravity = [0.0, 0.0, -9.81]       # m/s², default as written
//! steps = 2000                      # optional; or duration (s), not both
//! skin_ratio = 0.4                  # > 0
//! dt_safety = 0.2                   # > 0
//! max_overlap_ratio = 0.5           # in (0, 1]
//!
//! [[wall]]                          # any number of planar walls
//! point = [0.0, 0.0, 0.0]           # m
//! normal = [1.0, 0.0, 0.0]          # into the particle side, normalised, not zero
//! velocity = [0.0, 0.0, 0.0]        # m/s, default zero
//! ```
//!
//! Integers are accepted wherever a number is expected. Every error is one line naming
//! the scene (file path or `preset:NAME`), the table and the key.

use std::fmt::Display;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

/// A fully resolved scene: every default filled in, every path absolute.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Where the scene came from (file path or `preset:NAME`), for messages.
    pub origin: String,
    /// Simulation box.
    pub domain: DomainSpec,
    /// Where the particles come from.
    pub particles: ParticleSpec,
    /// Contact law between particles and between particles and walls.
    pub contact: ContactSpec,
    /// Integration settings.
    pub run: RunSpec,
    /// Extra planar walls (the floor is `domain.floor`).
    pub walls: Vec<WallSpec>,
    /// The parallel bond (cohesion), if `sigma_coh > 0`.
    pub bond: Option<BondSpec>,
    /// The original text of the scene (for recording as an attachment later).
    pub source_text: String,
    /// The pylon scene's flow, obstacle and instruments, when the scene has `[flow]`.
    pub pylon: Option<crate::pylon::PylonScene>,
}

/// Simulation box.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainSpec {
    /// Lower corner, m.
    pub lo: [f64; 3],
    /// Upper corner, m.
    pub hi: [f64; 3],
    /// Periodic axes (default none).
    pub periodic: [bool; 3],
    /// A frictional plane at z = lo.z with the contact law (default false).
    pub floor: bool,
}

/// Where particles come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ParticleSource {
    /// A packing file (CSV `x,y,z,r` or LAMMPS data), absolute path.
    Packing(PathBuf),
    /// A seeded generator.
    Generate(GenerateSpec),
}

/// Particle settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSpec {
    /// Source of the initial particles.
    pub source: ParticleSource,
    /// Particle density used when the packing has none, kg/m³ (default 500).
    pub density: f64,
    /// LAMMPS atom types whose particles are fixed (take part in contacts, never move).
    pub fixed_types: Vec<u32>,
}

/// Seeded particle generator: a jittered lattice filling a box region.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateSpec {
    /// PRNG seed (default 1).
    pub seed: u64,
    /// Region lower corner, m (default: domain lo).
    pub lo: [f64; 3],
    /// Region upper corner, m (default: domain hi).
    pub hi: [f64; 3],
    /// Mean radius, m (default 0.040).
    pub radius_mean: f64,
    /// Standard deviation of the radius, m (default 0.004).
    pub radius_std: f64,
    /// Lower truncation of the radius, m (default 0.032).
    pub radius_min: f64,
    /// Upper truncation of the radius, m (default 0.048).
    pub radius_max: f64,
    /// Maximum number of particles (default: as many as the lattice holds).
    pub count: Option<usize>,
}

/// Contact law.
#[derive(Debug, Clone, PartialEq)]
pub enum ContactSpec {
    /// LAMMPS `gran/hooke/history` semantics.
    Hooke {
        /// Normal stiffness, N/m.
        kn: f64,
        /// Tangential stiffness, N/m (default 2/7·kn, the LAMMPS `NULL`).
        kt: f64,
        /// Normal damping per unit effective mass, 1/s.
        gamma_n: f64,
        /// Tangential damping per unit effective mass, 1/s (default `gamma_n`/2, the
        /// LAMMPS `NULL`).
        gamma_t: f64,
        /// Coulomb friction coefficient, dimensionless.
        mu: f64,
    },
    /// PFC-style linear contact from an effective modulus.
    Linear {
        /// Effective modulus E*, Pa (kn = E*·π·min(R)²/(R1+R2)).
        modulus: f64,
        /// Normal-to-shear stiffness ratio κ, dimensionless (default 2.5).
        stiffness_ratio: f64,
        /// Normal critical-damping ratio `β_n`, dimensionless (default 0.1).
        damping_normal: f64,
        /// Shear critical-damping ratio `β_s`, dimensionless (default 0.1).
        damping_shear: f64,
        /// Coulomb friction coefficient, dimensionless.
        mu: f64,
    },
}

/// When a broken bond may form again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BondReform {
    /// After the pair has separated and touched again (default).
    AfterSeparation,
    /// Never.
    Never,
}

/// The parallel bond of a cohesive scene.
#[derive(Debug, Clone, PartialEq)]
pub struct BondSpec {
    /// Bond modulus, Pa (None: from the contact law).
    pub modulus: Option<f64>,
    /// Bond normal-to-shear stiffness ratio (None: the contact's).
    pub stiffness_ratio: Option<f64>,
    /// Bond radius multiplier λ̄ (default 1).
    pub radius_multiplier: f64,
    /// Moment-contribution factor β̄ (default 1).
    pub moment_factor: f64,
    /// Tensile strength σc, Pa (default `sigma_coh`).
    pub tensile_strength: f64,
    /// Cohesion c, Pa (default `sigma_coh`).
    pub cohesion: f64,
    /// Friction angle, degrees (default 0).
    pub friction_angle_deg: f64,
    /// Re-forming rule.
    pub reform: BondReform,
    /// Whether particles bond to walls too (default false).
    pub walls: bool,
}

/// Integration settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Time step, s.
    pub dt: f64,
    /// Gravity, m/s² (default [0, 0, -9.81]).
    pub gravity: [f64; 3],
    /// Default number of steps when the command line gives neither steps nor duration.
    pub steps: Option<u64>,
    /// Default simulated duration, s.
    pub duration: Option<f64>,
    /// Neighbour-list skin as a fraction of the mean radius (default 0.4).
    pub skin_ratio: f64,
    /// dt may be at most this fraction of the critical step (default 0.2).
    pub dt_safety: f64,
    /// Largest overlap allowed, as a fraction of the smaller radius (default 0.5).
    pub max_overlap_ratio: f64,
    /// Pair-table slots per particle (default: estimated from the skin, see
    /// [`crate::build::pair_capacity`]); raise it when a run says the contact table is full.
    pub pairs_per_particle: Option<u64>,
}

/// A planar wall.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSpec {
    /// A point on the plane at t = 0, m.
    pub point: [f64; 3],
    /// Normal pointing into the particle side (normalised by the parser).
    pub normal: [f64; 3],
    /// Wall velocity, m/s.
    pub velocity: [f64; 3],
}

/// One particle of an initial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleInit {
    /// Position, m.
    pub position: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Density, kg/m³ (None: the scene's density).
    pub density: Option<f64>,
    /// Atom type (1 when the source has none).
    pub kind: u32,
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub omega: [f64; 3],
}

/// A scene error: one line naming the offending file, field or line.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError(pub String);

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SceneError {}

/// Shipped presets: name, description, embedded TOML. Presets are self-contained
/// (generated particles, no packing files), so they work from any folder.
const PRESETS: &[(&str, &str, &str)] = &[
    (
        "bed",
        "settled-bed cross-check: 2.4 x 2.4 x 4.27 m, periodic x/y, floor, hooke law, \
         ~22k generated spheres (r 32-48 mm) falling onto the floor, 2000 steps",
        include_str!("../scenes/bed.toml"),
    ),
    (
        "bed-small",
        "the bed in a 0.8 x 0.8 x 1.0 m box: 441 spheres, for quick tests",
        include_str!("../scenes/bed-small.toml"),
    ),
    (
        "vdls-plug",
        "warm wet avalanche at the VdlS pylon: plug flow, h = 4 m, U = 10 m/s, \
         sigma_coh = 15.6 kPa, 10 x 7 m, walls mode (~600k particles; long)",
        include_str!("../scenes/vdls-plug.toml"),
    ),
    (
        "vdls-shear",
        "cold fast avalanche at the VdlS pylon: shear flow, h = 2.5 m, U = 20 m/s at \
         the surface, sigma_coh = 1.25 kPa, 10 x 7 m, recirculating (~370k particles; long)",
        include_str!("../scenes/vdls-shear.toml"),
    ),
    (
        "mini-plug",
        "vdls-plug physics in a 3 x 1.8 m box, h = 1.5 m, U = 4 m/s, walls mode \
         (15 204 particles, a minute)",
        include_str!("../scenes/mini-plug.toml"),
    ),
    (
        "mini-shear",
        "vdls-shear physics in a 3 x 1.8 m box, h = 1.2 m, U = 15 m/s, recirculating \
         (~12k particles, a minute)",
        include_str!("../scenes/mini-shear.toml"),
    ),
    (
        "walls-small",
        "bed-small between two walls at x = 0 and x = 0.8 m (periodic y only), \
         linear law from E = 1e5 Pa",
        include_str!("../scenes/walls-small.toml"),
    ),
];

/// Axis names for messages.
const AXES: [&str; 3] = ["x", "y", "z"];

/// Load a scene from a TOML file or a preset name.
///
/// An existing file wins over a preset of the same name; relative paths in a file
/// resolve against the file's folder.
///
/// # Errors
///
/// A one-line [`SceneError`] when the file cannot be read, the text does not parse or
/// validate (see [`parse`]), or the name is neither a file nor a preset.
pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
    let path = Path::new(name_or_path);
    let preset = PRESETS.iter().any(|p| p.0 == name_or_path);
    if path.is_file() || (path.exists() && !preset) {
        let text = read_scene_text(path)
            .map_err(|e| SceneError(format!("{name_or_path}: {e}")))?;
        let base = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        return parse(&text, name_or_path, base);
    }
    if let Some((name, _, text)) = PRESETS.iter().find(|p| p.0 == name_or_path) {
        return parse(text, &format!("preset:{name}"), Path::new("."));
    }
    Err(SceneError(format!(
        "unknown scene '{name_or_path}': not a file and not a preset (sionne scenes lists them)"
    )))
}

/// Largest scene file read, bytes: a scene is a few kilobytes, and a file beyond this is
/// not one (reading it whole would only fill the memory).
const MAX_SCENE_BYTES: u64 = 4 << 20;

/// The text of a scene file: a regular file (a symlink to one is fine) of at most
/// [`MAX_SCENE_BYTES`]; a device (`/dev/zero`), FIFO or folder is refused without reading,
/// so that it can neither fill the memory nor block. Errors are messages without a prefix.
fn read_scene_text(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if !meta.is_file() {
        return Err(
            "not a regular file (a device, FIFO or folder): a scene is a TOML file".to_owned(),
        );
    }
    if meta.len() > MAX_SCENE_BYTES {
        return Err(format!(
            "{} bytes, more than a scene file holds (at most {MAX_SCENE_BYTES}): is this a scene?",
            meta.len()
        ));
    }
    std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))
}

/// Names and one-line descriptions of the shipped presets.
#[must_use]
pub fn presets() -> Vec<(&'static str, &'static str)> {
    PRESETS.iter().map(|&(n, d, _)| (n, d)).collect()
}

/// Parse scene TOML text; `base` is the folder relative paths resolve against.
///
/// # Errors
///
/// A one-line [`SceneError`] naming `origin`, the table and the key: TOML syntax,
/// unknown keys, wrong types, non-finite or out-of-range values, inconsistent
/// geometry (walls, floor, generator region) or a missing packing file.
pub fn parse(text: &str, origin: &str, base: &Path) -> Result<Scene, SceneError> {
    let mut root: Table = text
        .parse()
        .map_err(|e: toml::de::Error| syntax_error(origin, text, &e))?;
    if let Some(name) = root.remove("base") {
        let mut merged = base_table(&name, origin, base, 0)?;
        merge(&mut merged, root);
        root = merged;
    }
    if root.contains_key("flow") {
        return crate::pylon::parse::parse(&root, origin, text, base);
    }
    let top = Section::new(
        origin,
        String::new(),
        &root,
        &["domain", "particles", "contact", "run", "wall"],
    )?;

    let domain = parse_domain(&Section::new(
        origin,
        "[domain]".to_owned(),
        top.table_req("domain")?,
        &["lo", "hi", "periodic", "floor"],
    )?)?;
    let particles = parse_particles(
        &Section::new(
            origin,
            "[particles]".to_owned(),
            top.table_req("particles")?,
            &["packing", "generate", "density", "fixed_types"],
        )?,
        &domain,
        base,
    )?;
    let contact_keys: Vec<&str> = CONTACT_KEYS.iter().chain(BOND_KEYS).copied().collect();
    let contact_section = Section::new(
        origin,
        "[contact]".to_owned(),
        top.table_req("contact")?,
        &contact_keys,
    )?;
    let contact = parse_contact(&contact_section)?;
    let bond = parse_bond(&contact_section)?;
    let run = parse_run(&Section::new(
        origin,
        "[run]".to_owned(),
        top.table_req("run")?,
        &[
            "dt",
            "gravity",
            "steps",
            "duration",
            "skin_ratio",
            "dt_safety",
            "max_overlap_ratio",
            "pairs_per_particle",
        ],
    )?)?;
    let walls = parse_walls(&top, &domain)?;

    Ok(Scene {
        origin: origin.to_owned(),
        domain,
        particles,
        contact,
        run,
        walls,
        bond,
        source_text: text.to_owned(),
        pylon: None,
    })
}

/// How deep `base` may chain (a file whose base is a file …), to catch cycles.
const MAX_BASE_DEPTH: usize = 8;

/// The keys whose values are paths relative to the file that gives them.
const PATH_KEYS: &[(&str, &str)] = &[("particles", "packing"), ("particles", "cache")];

/// The root table that `base = value` (in the file `origin`, whose folder is `dir`)
/// starts from: a preset, or a scene file (a value ending in `.toml` or containing a `/`;
/// relative to `dir`; its own `base` resolved in turn, its relative paths made absolute
/// so that they keep pointing where that file meant).
fn base_table(value: &Value, origin: &str, dir: &Path, depth: usize) -> Result<Table, SceneError> {
    let Value::String(name) = value else {
        return Err(SceneError(format!(
            "{origin}: base: expected the name of a preset or a scene file, found {}",
            describe(value)
        )));
    };
    let is_file = Path::new(name)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
        || name.contains('/')
        || name.contains('\\');
    if !is_file {
        let Some((_, _, preset)) = PRESETS.iter().find(|p| p.0 == name) else {
            return Err(SceneError(format!(
                "{origin}: base: unknown preset '{name}' (sionne scenes lists them; a scene \
                 file ends in .toml)"
            )));
        };
        return preset
            .parse()
            .map_err(|e: toml::de::Error| syntax_error(&format!("preset:{name}"), preset, &e));
    }
    if depth >= MAX_BASE_DEPTH {
        return Err(SceneError(format!(
            "{origin}: base: more than {MAX_BASE_DEPTH} files deep (a cycle?) at '{name}'"
        )));
    }
    let path = normalize(
        &std::path::absolute(dir.join(name))
            .map_err(|e| SceneError(format!("{origin}: base: cannot resolve '{name}': {e}")))?,
    );
    let text = read_scene_text(&path)
        .map_err(|e| SceneError(format!("{origin}: base '{name}': {e}")))?;
    let file_origin = format!("{origin}: base '{name}'");
    let mut table: Table = text
        .parse()
        .map_err(|e: toml::de::Error| syntax_error(&file_origin, &text, &e))?;
    let folder = path.parent().unwrap_or(Path::new("/"));
    for (section, key) in PATH_KEYS {
        if let Some(Value::Table(t)) = table.get_mut(*section) {
            if let Some(Value::String(p)) = t.get_mut(*key) {
                if !p.trim().is_empty() {
                    *p = folder.join(&*p).display().to_string();
                }
            }
        }
    }
    if let Some(inner) = table.remove("base") {
        let mut merged = base_table(&inner, &file_origin, folder, depth + 1)?;
        merge(&mut merged, table);
        table = merged;
    }
    Ok(table)
}

/// `path` with `.` and `..` components resolved lexically (without asking the file
/// system, so the folders need not exist yet; a `..` above the root stays at the root).
#[must_use]
pub fn normalize(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.components().next_back() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    out
}

/// Overlay `over` on `base`: tables merge key by key, any other value replaces.
fn merge(base: &mut Table, over: Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// One-line message for a TOML syntax error, with line and column.
pub(crate) fn syntax_error(origin: &str, text: &str, e: &toml::de::Error) -> SceneError {
    let message = e.message().lines().collect::<Vec<_>>().join("; ");
    match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let before = text.get(..start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            SceneError(format!(
                "{origin}:{line}:{column}: TOML syntax error: {message}"
            ))
        }
        None => SceneError(format!("{origin}: TOML error: {message}")),
    }
}

/// A table being read, with its label for messages (`[contact]`, `[[wall]] #2`).
pub(crate) struct Section<'a> {
    pub(crate) origin: &'a str,
    pub(crate) label: String,
    pub(crate) table: &'a Table,
}

impl<'a> Section<'a> {
    /// Wrap a table, rejecting any key not in `known`.
    pub(crate) fn new(
        origin: &'a str,
        label: String,
        table: &'a Table,
        known: &[&str],
    ) -> Result<Self, SceneError> {
        if let Some(key) = table.keys().find(|k| !known.contains(&k.as_str())) {
            let place = if label.is_empty() {
                "at the top level".to_owned()
            } else {
                format!("in {label}")
            };
            return Err(SceneError(format!(
                "{origin}: unknown key '{key}' {place} (known: {})",
                known.join(", ")
            )));
        }
        Ok(Self {
            origin,
            label,
            table,
        })
    }

    pub(crate) fn err(&self, key: &str, msg: impl Display) -> SceneError {
        if self.label.is_empty() {
            SceneError(format!("{}: {key}: {msg}", self.origin))
        } else {
            SceneError(format!("{}: {} {key}: {msg}", self.origin, self.label))
        }
    }

    pub(crate) fn missing(&self, key: &str) -> SceneError {
        self.err(key, "missing (required)")
    }

    pub(crate) fn wrong_type(&self, key: &str, expected: &str, found: &Value) -> SceneError {
        self.err(
            key,
            format!("expected {expected}, found {}", describe(found)),
        )
    }

    pub(crate) fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    pub(crate) fn table_opt(&self, key: &str) -> Result<Option<&'a Table>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(self.wrong_type(key, "a table", v)),
        }
    }

    pub(crate) fn table_req(&self, key: &str) -> Result<&'a Table, SceneError> {
        self.table_opt(key)?
            .ok_or_else(|| SceneError(format!("{}: missing table [{key}] (required)", self.origin)))
    }

    pub(crate) fn f64_opt(&self, key: &str) -> Result<Option<f64>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(v) => {
                let x = number(v).ok_or_else(|| self.wrong_type(key, "a number", v))?;
                if !x.is_finite() {
                    Err(self.err(key, format!("must be finite, found {x}")))
                } else if !within_magnitude(x) {
                    Err(self.err(key, beyond_magnitude(x)))
                } else {
                    Ok(Some(x))
                }
            }
        }
    }

    pub(crate) fn f64_req(&self, key: &str) -> Result<f64, SceneError> {
        self.f64_opt(key)?.ok_or_else(|| self.missing(key))
    }

    pub(crate) fn vec3_opt(&self, key: &str) -> Result<Option<[f64; 3]>, SceneError> {
        const EXPECTED: &str = "an array of 3 numbers";
        let Some(v) = self.table.get(key) else {
            return Ok(None);
        };
        let Value::Array(a) = v else {
            return Err(self.wrong_type(key, EXPECTED, v));
        };
        if a.len() != 3 {
            return Err(self.err(
                key,
                format!("expected {EXPECTED}, found {} elements", a.len()),
            ));
        }
        let mut out = [0.0; 3];
        for (k, (o, e)) in out.iter_mut().zip(a).enumerate() {
            let x = number(e).ok_or_else(|| {
                self.err(
                    key,
                    format!("expected {EXPECTED}, element {} is {}", k + 1, describe(e)),
                )
            })?;
            if !x.is_finite() {
                return Err(self.err(key, format!("must be finite, element {} is {x}", k + 1)));
            }
            if !within_magnitude(x) {
                return Err(self.err(key, format!("element {}: {}", k + 1, beyond_magnitude(x))));
            }
            *o = x;
        }
        Ok(Some(out))
    }

    pub(crate) fn vec3_req(&self, key: &str) -> Result<[f64; 3], SceneError> {
        self.vec3_opt(key)?.ok_or_else(|| self.missing(key))
    }

    pub(crate) fn bool_opt(&self, key: &str) -> Result<Option<bool>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.wrong_type(key, "true or false", v)),
        }
    }

    pub(crate) fn bool3_opt(&self, key: &str) -> Result<Option<[bool; 3]>, SceneError> {
        const EXPECTED: &str = "an array of 3 booleans";
        let Some(v) = self.table.get(key) else {
            return Ok(None);
        };
        let Value::Array(a) = v else {
            return Err(self.wrong_type(key, EXPECTED, v));
        };
        if a.len() != 3 {
            return Err(self.err(
                key,
                format!("expected {EXPECTED}, found {} elements", a.len()),
            ));
        }
        let mut out = [false; 3];
        for (k, (o, e)) in out.iter_mut().zip(a).enumerate() {
            let Value::Boolean(b) = e else {
                return Err(self.err(
                    key,
                    format!("expected {EXPECTED}, element {} is {}", k + 1, describe(e)),
                ));
            };
            *o = *b;
        }
        Ok(Some(out))
    }

    pub(crate) fn str_opt(&self, key: &str) -> Result<Option<&'a str>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(self.wrong_type(key, "a string", v)),
        }
    }

    /// An integer in `min..=max`.
    pub(crate) fn int_opt(&self, key: &str, min: i64, max: u64) -> Result<Option<u64>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Integer(i)) => match u64::try_from(*i) {
                Ok(u) if *i >= min && u <= max => Ok(Some(u)),
                _ if max == u64::MAX => {
                    Err(self.err(key, format!("must be an integer >= {min}, found {i}")))
                }
                _ => Err(self.err(key, format!("must be in {min}..={max}, found {i}"))),
            },
            Some(v) => Err(self.wrong_type(key, "an integer", v)),
        }
    }

    // ---- value constraints -------------------------------------------------------

    pub(crate) fn positive(&self, key: &str, x: f64) -> Result<f64, SceneError> {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(key, format!("must be > 0, found {x}")))
        }
    }

    pub(crate) fn non_negative(&self, key: &str, x: f64) -> Result<f64, SceneError> {
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(key, format!("must be >= 0, found {x}")))
        }
    }
}

/// Largest magnitude of a scene number. The kernel computes in `f32` (at most 3.4e38,
/// smallest normal 1.2e-38), and a step multiplies two scene quantities together (a
/// stiffness and an overlap, a density and a radius cubed): a number beyond 1e30 or a
/// non-zero one below 1e-30 overflows or vanishes there, and the kernel then names
/// whatever derived parameter broke (`run.dt`, a wall's corners) instead of the key. No
/// quantity of an avalanche in SI units comes near either bound.
pub const MAX_MAGNITUDE: f64 = 1e30;

/// Whether `x` is 0 or within [1/[`MAX_MAGNITUDE`], [`MAX_MAGNITUDE`]] in size.
fn within_magnitude(x: f64) -> bool {
    x == 0.0 || (1.0 / MAX_MAGNITUDE..=MAX_MAGNITUDE).contains(&x.abs())
}

fn beyond_magnitude(x: f64) -> String {
    format!(
        "{x:?} is beyond the range the simulation computes in (0, or 1e-30 to 1e30 in size, \
         the kernel's f32 arithmetic): give it in SI units"
    )
}

/// A TOML number (integer or float) as f64 (integers beyond 2^53 round).
#[allow(clippy::cast_precision_loss)]
pub(crate) fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// "a string ("abc")" etc., for wrong-type messages.
pub(crate) fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("a string (\"{s}\")"),
        Value::Integer(i) => format!("an integer ({i})"),
        Value::Float(f) => format!("a float ({f})"),
        Value::Boolean(b) => format!("a boolean ({b})"),
        Value::Datetime(d) => format!("a datetime ({d})"),
        Value::Array(a) => format!("an array of {} elements", a.len()),
        Value::Table(_) => "a table".to_owned(),
    }
}

fn parse_domain(s: &Section) -> Result<DomainSpec, SceneError> {
    let lo = s.vec3_req("lo")?;
    let hi = s.vec3_req("hi")?;
    for k in 0..3 {
        if lo[k] >= hi[k] {
            return Err(s.err(
                "hi",
                format!(
                    "must be greater than lo on every axis ({}: lo = {}, hi = {})",
                    AXES[k], lo[k], hi[k]
                ),
            ));
        }
    }
    let periodic = s.bool3_opt("periodic")?.unwrap_or([false; 3]);
    let floor = s.bool_opt("floor")?.unwrap_or(false);
    if floor && periodic[2] {
        return Err(s.err(
            "floor",
            "a floor needs a non-periodic z axis, but periodic[2] is true",
        ));
    }
    Ok(DomainSpec {
        lo,
        hi,
        periodic,
        floor,
    })
}

fn parse_particles(
    s: &Section,
    domain: &DomainSpec,
    base: &Path,
) -> Result<ParticleSpec, SceneError> {
    let density = s.positive("density", s.f64_opt("density")?.unwrap_or(500.0))?;
    let fixed_types = match s.table.get("fixed_types") {
        None => Vec::new(),
        Some(Value::Array(a)) => {
            let mut out = Vec::with_capacity(a.len());
            for (k, e) in a.iter().enumerate() {
                let t = match e {
                    Value::Integer(i) => u32::try_from(*i).ok().filter(|&t| t >= 1),
                    _ => None,
                };
                out.push(t.ok_or_else(|| {
                    s.err(
                        "fixed_types",
                        format!(
                            "expected an array of atom types (integers >= 1), element {} is {}",
                            k + 1,
                            describe(e)
                        ),
                    )
                })?);
            }
            out
        }
        Some(v) => {
            return Err(s.wrong_type("fixed_types", "an array of atom types (integers >= 1)", v))
        }
    };

    let packing = s.str_opt("packing")?;
    let generate = s.table_opt("generate")?;
    let source = match (packing, generate) {
        (Some(_), Some(_)) => {
            return Err(s.err(
                "packing",
                "give either 'packing' or [particles.generate], not both",
            ))
        }
        (None, None) => {
            return Err(s.err(
                "packing",
                "missing: give 'packing' (a file) or a [particles.generate] table",
            ))
        }
        (Some(p), None) => ParticleSource::Packing(resolve_packing(s, p, base)?),
        (None, Some(t)) => ParticleSource::Generate(parse_generate(
            &Section::new(
                s.origin,
                "[particles.generate]".to_owned(),
                t,
                &[
                    "seed",
                    "lo",
                    "hi",
                    "radius_mean",
                    "radius_std",
                    "radius_min",
                    "radius_max",
                    "count",
                ],
            )?,
            domain,
        )?),
    };
    Ok(ParticleSpec {
        source,
        density,
        fixed_types,
    })
}

fn resolve_packing(s: &Section, p: &str, base: &Path) -> Result<PathBuf, SceneError> {
    if p.trim().is_empty() {
        return Err(s.err("packing", "must name a file, found an empty string"));
    }
    let joined = base.join(p);
    let path = std::path::absolute(&joined).map_err(|e| {
        s.err(
            "packing",
            format!("cannot resolve {}: {e}", joined.display()),
        )
    })?;
    if !path.is_file() {
        return Err(s.err("packing", format!("file not found: {}", path.display())));
    }
    Ok(path)
}

fn parse_generate(s: &Section, domain: &DomainSpec) -> Result<GenerateSpec, SceneError> {
    let seed = s.int_opt("seed", 0, u64::MAX)?.unwrap_or(1);
    let lo = s.vec3_opt("lo")?.unwrap_or(domain.lo);
    let hi = s.vec3_opt("hi")?.unwrap_or(domain.hi);
    for k in 0..3 {
        if lo[k] >= hi[k] {
            return Err(s.err(
                "hi",
                format!(
                    "must be greater than lo on every axis ({}: lo = {}, hi = {})",
                    AXES[k], lo[k], hi[k]
                ),
            ));
        }
        if lo[k] < domain.lo[k] || hi[k] > domain.hi[k] {
            let key = if lo[k] < domain.lo[k] { "lo" } else { "hi" };
            return Err(s.err(
                key,
                format!(
                    "region outside the domain on axis {} (region {} .. {}, domain {} .. {})",
                    AXES[k], lo[k], hi[k], domain.lo[k], domain.hi[k]
                ),
            ));
        }
    }
    let radius_min = s.positive("radius_min", s.f64_opt("radius_min")?.unwrap_or(0.032))?;
    let radius_max = s.positive("radius_max", s.f64_opt("radius_max")?.unwrap_or(0.048))?;
    if radius_min > radius_max {
        return Err(s.err(
            "radius_min",
            format!("radius_min > radius_max ({radius_min} > {radius_max})"),
        ));
    }
    let radius_mean = s.f64_opt("radius_mean")?.unwrap_or(0.040);
    if !(radius_min..=radius_max).contains(&radius_mean) {
        return Err(s.err(
            "radius_mean",
            format!("must lie in [radius_min, radius_max] = [{radius_min}, {radius_max}], found {radius_mean}"),
        ));
    }
    let radius_std = s.non_negative("radius_std", s.f64_opt("radius_std")?.unwrap_or(0.004))?;
    let count = match s.int_opt("count", 1, u64::MAX)? {
        Some(c) => Some(usize::try_from(c).map_err(|_| s.err("count", format!("too large: {c}")))?),
        None => None,
    };
    Ok(GenerateSpec {
        seed,
        lo,
        hi,
        radius_mean,
        radius_std,
        radius_min,
        radius_max,
        count,
    })
}

pub(crate) const CONTACT_KEYS: &[&str] = &[
    "law",
    "kn",
    "kt",
    "gamma_n",
    "gamma_t",
    "modulus",
    "stiffness_ratio",
    "damping_normal",
    "damping_shear",
    "mu",
    "sigma_coh",
];
/// The bond overrides of `[contact]` (valid only with `sigma_coh > 0`).
pub(crate) const BOND_KEYS: &[&str] = &[
    "bond_modulus",
    "bond_stiffness_ratio",
    "bond_radius_multiplier",
    "bond_moment_factor",
    "bond_tensile_strength",
    "bond_cohesion",
    "bond_friction_angle",
    "bond_reform",
    "bond_walls",
];
const HOOKE_KEYS: &[&str] = &["kn", "kt", "gamma_n", "gamma_t", "mu"];
const LINEAR_KEYS: &[&str] = &[
    "modulus",
    "stiffness_ratio",
    "damping_normal",
    "damping_shear",
    "mu",
];

pub(crate) fn parse_contact(s: &Section) -> Result<ContactSpec, SceneError> {
    let law = s
        .str_opt("law")?
        .ok_or_else(|| s.err("law", "missing (required): \"hooke\" or \"linear\""))?;
    let (own, other, other_name) = match law {
        "hooke" => (HOOKE_KEYS, LINEAR_KEYS, "linear"),
        "linear" => (LINEAR_KEYS, HOOKE_KEYS, "hooke"),
        _ => {
            return Err(s.err(
                "law",
                format!("unknown law \"{law}\" (expected \"hooke\" or \"linear\")"),
            ))
        }
    };
    if let Some(key) = other.iter().find(|k| !own.contains(k) && s.has(k)) {
        return Err(s.err(
            key,
            format!("not a key of law \"{law}\" (it belongs to law \"{other_name}\")"),
        ));
    }
    let mu = s.non_negative("mu", s.f64_req("mu")?)?;
    if law == "hooke" {
        let kn = s.positive("kn", s.f64_req("kn")?)?;
        let kt = s.non_negative("kt", s.f64_opt("kt")?.unwrap_or(kn * 2.0 / 7.0))?;
        let gamma_n = s.non_negative("gamma_n", s.f64_req("gamma_n")?)?;
        let gamma_t = s.non_negative("gamma_t", s.f64_opt("gamma_t")?.unwrap_or(0.5 * gamma_n))?;
        Ok(ContactSpec::Hooke {
            kn,
            kt,
            gamma_n,
            gamma_t,
            mu,
        })
    } else {
        let modulus = s.positive("modulus", s.f64_req("modulus")?)?;
        let stiffness_ratio = s.positive(
            "stiffness_ratio",
            s.f64_opt("stiffness_ratio")?.unwrap_or(2.5),
        )?;
        let damping_normal = s.non_negative(
            "damping_normal",
            s.f64_opt("damping_normal")?.unwrap_or(0.1),
        )?;
        let damping_shear =
            s.non_negative("damping_shear", s.f64_opt("damping_shear")?.unwrap_or(0.1))?;
        Ok(ContactSpec::Linear {
            modulus,
            stiffness_ratio,
            damping_normal,
            damping_shear,
            mu,
        })
    }
}

/// The parallel bond from `[contact]`: `sigma_coh` (Pa) switches it on and sets tensile
/// strength = cohesion = `sigma_coh`; the `bond_*` keys override each value.
pub(crate) fn parse_bond(s: &Section) -> Result<Option<BondSpec>, SceneError> {
    let sigma = s.f64_opt("sigma_coh")?.unwrap_or(0.0);
    let sigma = s.non_negative("sigma_coh", sigma)?;
    if sigma == 0.0 {
        if let Some(key) = BOND_KEYS.iter().find(|k| s.has(k)) {
            return Err(s.err(key, "needs cohesion: set sigma_coh > 0"));
        }
        return Ok(None);
    }
    let opt_positive = |key: &str| -> Result<Option<f64>, SceneError> {
        s.f64_opt(key)?.map(|x| s.positive(key, x)).transpose()
    };
    let reform = match s.str_opt("bond_reform")?.unwrap_or("after-separation") {
        "after-separation" => BondReform::AfterSeparation,
        "never" => BondReform::Never,
        other => {
            return Err(s.err(
                "bond_reform",
                format!("unknown rule \"{other}\" (expected \"after-separation\" or \"never\")"),
            ))
        }
    };
    let friction_deg = s.non_negative(
        "bond_friction_angle",
        s.f64_opt("bond_friction_angle")?.unwrap_or(0.0),
    )?;
    if friction_deg >= 90.0 {
        return Err(s.err(
            "bond_friction_angle",
            format!("must be below 90 degrees, found {friction_deg}"),
        ));
    }
    Ok(Some(BondSpec {
        modulus: opt_positive("bond_modulus")?,
        stiffness_ratio: opt_positive("bond_stiffness_ratio")?,
        radius_multiplier: opt_positive("bond_radius_multiplier")?.unwrap_or(1.0),
        moment_factor: s.non_negative(
            "bond_moment_factor",
            s.f64_opt("bond_moment_factor")?.unwrap_or(1.0),
        )?,
        tensile_strength: opt_positive("bond_tensile_strength")?.unwrap_or(sigma),
        cohesion: opt_positive("bond_cohesion")?.unwrap_or(sigma),
        friction_angle_deg: friction_deg,
        reform,
        walls: s.bool_opt("bond_walls")?.unwrap_or(false),
    }))
}

pub(crate) fn parse_run(s: &Section) -> Result<RunSpec, SceneError> {
    let dt = s.positive("dt", s.f64_req("dt")?)?;
    run_spec(
        s,
        dt,
        RunDefaults {
            skin_ratio: 0.4,
            max_overlap_ratio: 0.5,
        },
    )
}

/// The defaults of a `[run]` section that differ between kinds of scene.
pub(crate) struct RunDefaults {
    /// Neighbour skin over the mean radius.
    pub skin_ratio: f64,
    /// Overlap guard over the smaller radius.
    pub max_overlap_ratio: f64,
}

/// Every `[run]` key but the time step (`dt`, s, given by the caller).
pub(crate) fn run_spec(s: &Section, dt: f64, d: RunDefaults) -> Result<RunSpec, SceneError> {
    let gravity = s.vec3_opt("gravity")?.unwrap_or([0.0, 0.0, -9.81]);
    let steps = s.int_opt("steps", 1, u64::MAX)?;
    let duration = match s.f64_opt("duration")? {
        Some(d) => Some(s.positive("duration", d)?),
        None => None,
    };
    if steps.is_some() && duration.is_some() {
        return Err(s.err("duration", "give either steps or duration, not both"));
    }
    let skin_ratio = s.positive(
        "skin_ratio",
        s.f64_opt("skin_ratio")?.unwrap_or(d.skin_ratio),
    )?;
    if skin_ratio > crate::build::MAX_SKIN_RATIO {
        return Err(s.err(
            "skin_ratio",
            format!(
                "must be at most {} (mean radii), found {skin_ratio}: a particle may then move \
                 {} radii between list rebuilds, and a larger skin only grows the pair table \
                 (with the cube of 2 + skin_ratio)",
                crate::build::MAX_SKIN_RATIO,
                0.5 * crate::build::MAX_SKIN_RATIO
            ),
        ));
    }
    let pairs_per_particle =
        s.int_opt("pairs_per_particle", 1, crate::build::MAX_PAIRS_PER_PARTICLE)?;
    let dt_safety = s.positive(
        "dt_safety",
        s.f64_opt("dt_safety")?
            .unwrap_or(sionne_kernel::DEFAULT_DT_SAFETY),
    )?;
    let max_overlap_ratio = s
        .f64_opt("max_overlap_ratio")?
        .unwrap_or(d.max_overlap_ratio);
    if !(max_overlap_ratio > 0.0 && max_overlap_ratio <= 1.0) {
        return Err(s.err(
            "max_overlap_ratio",
            format!("must be in (0, 1], found {max_overlap_ratio}"),
        ));
    }
    Ok(RunSpec {
        dt,
        gravity,
        steps,
        duration,
        skin_ratio,
        dt_safety,
        max_overlap_ratio,
        pairs_per_particle,
    })
}

fn parse_walls(top: &Section, domain: &DomainSpec) -> Result<Vec<WallSpec>, SceneError> {
    let items = match top.table.get("wall") {
        None => return Ok(Vec::new()),
        Some(Value::Array(a)) => a,
        Some(v) => return Err(top.wrong_type("wall", "an array of tables ([[wall]])", v)),
    };
    // Tolerance for "the same plane": relative to the domain size.
    let extent = (0..3)
        .map(|k| domain.hi[k] - domain.lo[k])
        .fold(0.0, f64::max);
    let tol = 1e-9 * extent;
    let mut walls: Vec<WallSpec> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let Value::Table(t) = item else {
            return Err(top.wrong_type("wall", "an array of tables ([[wall]])", item));
        };
        let s = Section::new(
            top.origin,
            format!("[[wall]] #{}", i + 1),
            t,
            &["point", "normal", "velocity"],
        )?;
        let point = s.vec3_req("point")?;
        let raw = s.vec3_req("normal")?;
        let len = (raw[0] * raw[0] + raw[1] * raw[1] + raw[2] * raw[2]).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            return Err(s.err("normal", "must not be zero"));
        }
        let normal = raw.map(|c| c / len);
        if let Some(k) = (0..3).find(|&k| domain.periodic[k] && normal[k].abs() > 1e-12) {
            return Err(s.err(
                "normal",
                format!(
                    "has a component along periodic axis {}; a wall must be parallel to \
                     every periodic axis",
                    AXES[k]
                ),
            ));
        }
        let velocity = s.vec3_opt("velocity")?.unwrap_or([0.0; 3]);
        let wall = WallSpec {
            point,
            normal,
            velocity,
        };
        if domain.floor {
            let floor = WallSpec {
                point: domain.lo,
                normal: [0.0, 0.0, 1.0],
                velocity: [0.0; 3],
            };
            if same_plane(&wall, &floor, tol) {
                return Err(s.err(
                    "point",
                    "overlapping walls: its plane coincides with the floor (z = lo.z)",
                ));
            }
        }
        if let Some(j) = walls.iter().position(|w| same_plane(&wall, w, tol)) {
            return Err(s.err(
                "point",
                format!(
                    "overlapping walls: its plane coincides with [[wall]] #{}",
                    j + 1
                ),
            ));
        }
        walls.push(wall);
    }
    Ok(walls)
}

/// Whether two walls (unit normals) lie in the same plane, either orientation.
fn same_plane(a: &WallSpec, b: &WallSpec, tol: f64) -> bool {
    let (n, m) = (a.normal, b.normal);
    let cross = [
        n[1] * m[2] - n[2] * m[1],
        n[2] * m[0] - n[0] * m[2],
        n[0] * m[1] - n[1] * m[0],
    ];
    let parallel = cross.iter().all(|c| c.abs() < 1e-9);
    let offset: f64 = (0..3).map(|k| (a.point[k] - b.point[k]) * m[k]).sum();
    parallel && offset.abs() <= tol
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are the point of these tests
mod tests {
    use super::*;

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
        let dir =
            std::env::temp_dir().join(format!("sionne-scene-test-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        dir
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
        let shipped = include_str!("../scenes/bed-settled.toml");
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
        let s =
            parse_gen(&linear.replace("dt = 1e-4", "dt = 1e-4\nduration = 0.5")).expect("parses");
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
        assert_err(&edit("seed = 7", "lo = [0, 0, 1]\nhi = [1, 1, 1]"), &[
            "[particles.generate] hi: must be greater than lo on every axis (z: lo = 1, hi = 1)",
        ]);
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
    fn presets_all_parse_and_are_self_contained() {
        let names: Vec<_> = presets().iter().map(|p| p.0).collect();
        assert!(names.contains(&"bed"));
        assert!(names.contains(&"bed-small"));
        for (name, description) in presets() {
            assert!(!description.is_empty());
            let s = load(name).expect("preset loads");
            assert_eq!(s.origin, format!("preset:{name}"));
            assert!(
                matches!(s.particles.source, ParticleSource::Generate(_)),
                "preset {name} must generate its particles"
            );
            if let Some(ps) = &s.pylon {
                let mode = ps.flow.mode.name();
                assert!(
                    description.contains(mode),
                    "preset {name} runs {mode} mode, its description says {description:?}"
                );
            }
        }
        let bed = load("bed").expect("bed");
        assert_eq!(bed.domain.hi, [2.4, 2.4, 4.27]);
        assert_eq!(bed.domain.periodic, [true, true, false]);
        assert!(bed.domain.floor);
        assert_eq!(bed.run.steps, Some(2000));
        assert_eq!(bed.run.dt, 1e-4);
        assert_eq!(
            bed.contact,
            ContactSpec::Hooke {
                kn: 6283.0,
                kt: 2513.0,
                gamma_n: 20.0,
                gamma_t: 10.0,
                mu: 0.5
            }
        );
        let ParticleSource::Generate(g) = &bed.particles.source else {
            unreachable!()
        };
        assert_eq!(
            (
                g.seed,
                g.radius_mean,
                g.radius_std,
                g.radius_min,
                g.radius_max
            ),
            (1, 0.040, 0.004, 0.032, 0.048)
        );
        let small = load("bed-small").expect("bed-small");
        assert_eq!(small.domain.hi, [0.8, 0.8, 1.0]);
        assert_eq!((small.contact, small.run), (bed.contact, bed.run));
    }

    #[test]
    fn load_file_and_unknown() {
        let dir = temp_dir("load");
        std::fs::write(dir.join("p.csv"), "x,y,z,r\n0.5,0.5,0.5,0.04\n").expect("write");
        let text = edit("[particles.generate]\nseed = 7\n", "packing = 'p.csv'\n");
        let file = dir.join("s.toml");
        std::fs::write(&file, &text).expect("write");
        let name = file.display().to_string();
        let s = load(&name).expect("loads");
        assert_eq!(s.origin, name);
        assert_eq!(
            s.particles.source,
            ParticleSource::Packing(dir.join("p.csv"))
        );
        assert_eq!(
            load("no-such-scene").expect_err("unknown").0,
            "unknown scene 'no-such-scene': not a file and not a preset (sionne scenes lists them)"
        );
        let _ = std::fs::remove_dir_all(&dir);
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
            dir.join("sub/deeper/plug.toml"),
            "base = 'mini-plug'\n[flow]\nvelocity = 2.0\n",
        )
        .expect("write");
        let s = parse("base = 'sub/deeper/plug.toml'\n", "t.toml", &dir).expect("parses");
        assert_eq!(s.pylon.expect("pylon").flow.velocity, 2.0);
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

    #[test]
    fn shipped_file_scene_loads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/drop.toml");
        let s = load(&path.display().to_string()).expect("drop.toml loads");
        assert!(matches!(s.particles.source, ParticleSource::Packing(_)));
    }
}
