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
pub use tables::{MAX_PAIRS_PER_PARTICLE, MAX_SKIN_RATIO};

use std::path::Path;
use toml::Table;

/// The `[run]` keys of every scene (a scene with `[flow]` adds `dt_ratio`).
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

/// The root table of scene TOML `text` from `origin` (whose folder is `base`), with its
/// `base = …` merged in: what [`parse_plain`] and a scene with a `[flow]` table start from.
///
/// # Errors
///
/// A one-line [`SceneError`] naming `origin`: TOML syntax, or a `base` that cannot be read.
pub fn root_table(text: &str, origin: &str, base: &Path) -> Result<Table, SceneError> {
    let mut root: Table = text
        .parse()
        .map_err(|e: toml::de::Error| syntax_error(origin, text, &e))?;
    if let Some(name) = root.remove("base") {
        let mut merged = base_table(&name, origin, base, 0)?;
        merge(&mut merged, root);
        root = merged;
    }
    Ok(root)
}

/// Parse a plain scene (no `[flow]` table) from its base-merged `root` table
/// ([`root_table`]); `text` is the scene's own text, `base` the folder relative paths
/// resolve against.
///
/// # Errors
///
/// A one-line [`SceneError`] naming `origin`, the table and the key: unknown keys, wrong
/// types, non-finite or out-of-range values, inconsistent geometry (walls, floor,
/// generator region) or a missing packing file.
pub fn parse_plain(
    root: &Table,
    origin: &str,
    text: &str,
    base: &Path,
) -> Result<Scene, SceneError> {
    let top = Section::new(
        origin,
        String::new(),
        root,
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
        tiling: None,
    })
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are the point of these tests
mod tests;
