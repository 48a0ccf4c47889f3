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

mod base;
mod presets;
mod reader;
mod schema;
mod tables;

pub use base::normalize;
pub(crate) use base::{base_table, merge, read_scene_text};
pub use presets::presets;
pub(crate) use presets::PRESETS;
pub use reader::MAX_MAGNITUDE;
pub(crate) use reader::{describe, syntax_error, Section};
pub use schema::*;
pub(crate) use tables::{
    parse_bond, parse_contact, parse_domain, parse_particles, parse_run, parse_walls, run_spec,
    RunDefaults, BOND_KEYS, CONTACT_KEYS,
};

use std::path::Path;
use toml::Table;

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
        let text = read_scene_text(path).map_err(|e| SceneError(format!("{name_or_path}: {e}")))?;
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

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are the point of these tests
mod tests;
