//! Loading a scene by name: a scene file or a preset, its `base` merged in, read as a
//! plain scene ([`crate::scene`]) or, when it has a `[flow]` table, as a pylon scene
//! ([`crate::pylon`]). This module sits above both, so that neither names the other.

use crate::pylon::PylonScene;
use crate::scene::{self, Scene, SceneError, PRESETS};
use std::path::Path;

/// A loaded scene: plain, or a pylon scene (the generic scene the kernel runs — the
/// settling's domain and generator — and the pylon scene's own tables).
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // one a run, held by reference: boxing would buy nothing
pub enum LoadedScene {
    /// A scene of `[domain]`, `[particles]`, `[contact]`, `[run]` and walls.
    Plain(Scene),
    /// A scene with `[flow]`: the avalanche past the instrumented pylon.
    Pylon(Scene, PylonScene),
}

impl LoadedScene {
    /// The generic scene (for a pylon scene, the settling's).
    #[must_use]
    pub fn scene(&self) -> &Scene {
        match self {
            LoadedScene::Plain(s) | LoadedScene::Pylon(s, _) => s,
        }
    }

    /// The pylon scene's flow, obstacle and instruments; None for a plain scene.
    #[must_use]
    pub fn pylon(&self) -> Option<&PylonScene> {
        match self {
            LoadedScene::Plain(_) => None,
            LoadedScene::Pylon(_, ps) => Some(ps),
        }
    }

    /// The pylon scene's own tables, dropping the generic scene; None for a plain scene.
    #[must_use]
    pub fn into_pylon(self) -> Option<PylonScene> {
        match self {
            LoadedScene::Plain(_) => None,
            LoadedScene::Pylon(_, ps) => Some(ps),
        }
    }
}

/// Load a scene from a TOML file or a preset name.
///
/// An existing file wins over a preset of the same name; relative paths in a file
/// resolve against the file's folder.
///
/// # Errors
///
/// A one-line [`SceneError`] when the file cannot be read, the text does not parse or
/// validate (see [`parse`]), or the name is neither a file nor a preset.
pub fn load(name_or_path: &str) -> Result<LoadedScene, SceneError> {
    let path = Path::new(name_or_path);
    let preset = PRESETS.iter().any(|p| p.0 == name_or_path);
    if path.is_file() || (path.exists() && !preset) {
        let text =
            scene::read_scene_text(path).map_err(|e| SceneError(format!("{name_or_path}: {e}")))?;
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

/// Parse scene TOML text from `origin`; `base` is the folder relative paths resolve
/// against. A `[flow]` table (after `base` is merged) makes it a pylon scene.
///
/// # Errors
///
/// A one-line [`SceneError`] naming `origin`, the table and the key: TOML syntax,
/// unknown keys, wrong types, non-finite or out-of-range values, inconsistent
/// geometry (walls, floor, generator region, the pylon's tables) or a missing packing
/// file.
pub fn parse(text: &str, origin: &str, base: &Path) -> Result<LoadedScene, SceneError> {
    let root = scene::root_table(text, origin, base)?;
    if root.contains_key("flow") {
        let (scene, ps) = crate::pylon::parse::parse(&root, origin, text, base)?;
        return Ok(LoadedScene::Pylon(scene, ps));
    }
    scene::parse_plain(&root, origin, text, base).map(LoadedScene::Plain)
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are the point of these tests
mod tests {
    use super::*;
    use crate::scene::{presets, ContactSpec, ParticleSource};
    use std::path::PathBuf;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("sionne-scene-file-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    #[test]
    fn presets_all_load_and_are_self_contained() {
        let names: Vec<_> = presets().iter().map(|p| p.0).collect();
        assert!(names.contains(&"bed"));
        assert!(names.contains(&"bed-small"));
        for (name, description) in presets() {
            assert!(!description.is_empty());
            let loaded = load(name).expect("preset loads");
            let s = loaded.scene();
            assert_eq!(s.origin, format!("preset:{name}"));
            assert!(
                matches!(s.particles.source, ParticleSource::Generate(_)),
                "preset {name} must generate its particles"
            );
            if let Some(ps) = loaded.pylon() {
                let mode = ps.flow.mode.name();
                assert!(
                    description.contains(mode),
                    "preset {name} runs {mode} mode, its description says {description:?}"
                );
                assert!(s.tiling.is_some(), "preset {name}: a pylon scene is tiled");
            } else {
                assert!(
                    s.tiling.is_none(),
                    "preset {name}: a plain scene is not tiled"
                );
            }
        }
        let LoadedScene::Plain(bed) = load("bed").expect("bed") else {
            panic!("bed is a plain scene")
        };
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
        assert_eq!(small.scene().domain.hi, [0.8, 0.8, 1.0]);
        assert_eq!(
            (&small.scene().contact, &small.scene().run),
            (&bed.contact, &bed.run)
        );
    }

    #[test]
    fn presets_generate_valid_packings() {
        for (name, _) in presets() {
            let sc = load(name).expect("preset");
            let p = crate::packing::load_particles(sc.scene()).expect("preset particles");
            assert!(!p.is_empty(), "{name}");
        }
        let bed = load("bed").expect("bed");
        let p = crate::packing::load_particles(bed.scene()).expect("bed particles");
        assert_eq!(p.len(), 23 * 23 * 42);
    }

    #[test]
    fn load_file_and_unknown() {
        let dir = temp_dir("load");
        std::fs::write(dir.join("p.csv"), "x,y,z,r\n0.5,0.5,0.5,0.04\n").expect("write");
        let file = dir.join("s.toml");
        let name = file.display().to_string();
        let plain = "[domain]\nlo = [0.0, 0.0, 0.0]\nhi = [1.0, 1.0, 1.0]\n\
                     [particles]\npacking = 'p.csv'\n\
                     [contact]\nlaw = 'hooke'\nkn = 1000.0\ngamma_n = 0.0\nmu = 0.5\n\
                     [run]\ndt = 1.0e-4\n";
        std::fs::write(&file, plain).expect("write");
        let s = load(&name).expect("loads");
        assert_eq!(s.scene().origin, name);
        assert_eq!(
            s.scene().particles.source,
            ParticleSource::Packing(dir.join("p.csv"))
        );
        assert_eq!(
            load("no-such-scene").expect_err("unknown").0,
            "unknown scene 'no-such-scene': not a file and not a preset (sionne scenes lists them)"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_base_file_with_flow_makes_a_pylon_scene() {
        let dir = temp_dir("base-flow");
        std::fs::create_dir_all(dir.join("sub/deeper")).expect("mkdir");
        std::fs::write(
            dir.join("sub/deeper/plug.toml"),
            "base = 'mini-plug'\n[flow]\nvelocity = 2.0\n",
        )
        .expect("write");
        let s = parse("base = 'sub/deeper/plug.toml'\n", "t.toml", &dir).expect("parses");
        assert_eq!(s.pylon().expect("pylon").flow.velocity, 2.0);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn shipped_file_scene_loads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/drop.toml");
        let s = load(&path.display().to_string()).expect("drop.toml loads");
        assert!(matches!(
            s.scene().particles.source,
            ParticleSource::Packing(_)
        ));
    }

    #[test]
    fn the_format_doc_examples_parse() {
        let doc = include_str!("../../docs/scene-format.md");
        let blocks: Vec<&str> = doc
            .split("```toml\n")
            .skip(1)
            .map(|b| b.split("```").next().unwrap_or(""))
            .collect();
        assert_eq!(blocks.len(), 3, "the base, plain and pylon examples");
        for b in &blocks {
            let s = parse(b, "scene-format.md", Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.scene().origin, "scene-format.md");
        }
        let LoadedScene::Plain(plain) = parse(blocks[1], "p", Path::new(".")).expect("plain")
        else {
            panic!("the plain example is plain")
        };
        assert_eq!(plain.walls.len(), 1);
        let pylon = parse(blocks[2], "q", Path::new(".")).expect("pylon");
        assert_eq!(pylon.pylon().expect("pylon").sigma_coh, 15600.0);
    }
}
