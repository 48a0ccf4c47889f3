//! Scene files: the TOML description of a run, resolved to plain data.
//!
//! The module is split along its seams: [`reader`] (the strict TOML reader), [`schema`]
//! (the resolved types), `tables` (a plain scene's tables), [`mod@presets`] and [`base`]
//! (`base = …` merging and reading scene files). The format follows, from
//! `docs/scene-format.md` (the one place it is written; its examples are parsed by this
//! module's tests).
//!
#![doc = include_str!("../../../docs/scene-format.md")]

pub mod base;
pub mod presets;
pub mod reader;
pub mod schema;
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

/// The `[run]` keys of every scene (a pylon scene adds `dt_ratio`).
pub(crate) const RUN_KEYS: &[&str] = &[
    "dt",
    "gravity",
    "steps",
    "duration",
    "skin_ratio",
    "dt_safety",
    "max_overlap_ratio",
    "overlap",
    "pairs_per_particle",
];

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
        RUN_KEYS,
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
