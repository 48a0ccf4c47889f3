//! What the analysis needs to know of each case beyond its summary: the scene it ran
//! (the sweep's base scene with `[set]` and the case's `params` laid over it), for the
//! mean radius, the particle density, the sampling rate and the pylon's outline; and the
//! case's coordinates in the sweep (profile, velocity, cohesion, time-step ratio) for
//! cases that have no summary (refused).
//!
//! Each value is taken from the first source that has it: the summary (what the run
//! reports of itself), the case's scene, then a documented default (the reference
//! scenes' values: mean radius 0.040 m, particle density 500 kg/m³, sampling rate
//! 1000 Hz).

use super::load::{CaseRecord, Study};
use super::Notes;
use crate::pylon::{geometry, ProfileKind, PylonScene};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// The sweep parameter of the imposed velocity.
pub const VELOCITY_PARAM: &str = "flow.velocity";
/// The sweep parameter of the contact's modulus E.
pub const MODULUS_PARAM: &str = "contact.modulus";

/// Mean particle radius when the scene cannot be read, m.
pub const DEFAULT_RADIUS_M: f64 = 0.040;
/// Particle density when the scene cannot be read, kg/m³.
pub const DEFAULT_PARTICLE_DENSITY: f64 = 500.0;
/// Sampling rate of the instruments when the scene cannot be read, Hz.
pub const DEFAULT_RATE_HZ: f64 = 1000.0;
/// Gravity's downward component when the scene cannot be read, m/s².
pub const DEFAULT_GRAVITY_MPS2: f64 = 9.81;

/// The imposed velocity profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Profile {
    /// u(z) = U.
    Plug,
    /// u(z) = 2v·z/h (v the depth average, 2v at the surface).
    Shear,
}

impl Profile {
    /// "plug" or "shear".
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Profile::Plug => "plug",
            Profile::Shear => "shear",
        }
    }

    fn parse(s: &str) -> Option<Profile> {
        match s {
            "plug" => Some(Profile::Plug),
            "shear" => Some(Profile::Shear),
            _ => None,
        }
    }

    /// The imposed streamwise velocity at height `z` (m) of a flow of depth-averaged
    /// velocity `v` (m/s) and height `h` (m), m/s.
    #[must_use]
    pub fn velocity_at(self, v: f64, h: f64, z: f64) -> f64 {
        match self {
            Profile::Plug => v,
            Profile::Shear => 2.0 * v * (z / h).clamp(0.0, 1.0),
        }
    }

    /// The surface velocity of a flow of depth-averaged velocity `v`, m/s.
    #[must_use]
    pub fn surface_velocity(self, v: f64) -> f64 {
        match self {
            Profile::Plug => v,
            Profile::Shear => 2.0 * v,
        }
    }
}

/// The pylon's shape: its section through the centre line (x–z) and its plan (x–y), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outline {
    /// Streamwise position of the leading edge (the wedge tip), m.
    pub leading_edge_m: f64,
    /// Streamwise length of the pylon from the tip to its back (wedge plus body), m.
    pub length_m: f64,
    /// Streamwise depth of the wedge, m (0 for a flat face).
    pub wedge_depth_m: f64,
    /// Width of the pylon across the flow, m.
    pub width_m: f64,
    /// Position across the flow of the pylon's centre line, m.
    pub centre_y_m: f64,
}

impl Outline {
    /// Whether the plan point (x, y) (scene coordinates, m) lies inside the pylon's plan:
    /// the wedge from the tip, then the body to the back, across the width.
    #[must_use]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (dx, dy, half) = (
            x - self.leading_edge_m,
            (y - self.centre_y_m).abs(),
            0.5 * self.width_m,
        );
        (0.0..=self.length_m).contains(&dx)
            && dy <= half
            && (dx >= self.wedge_depth_m || dy <= half * dx / self.wedge_depth_m)
    }
}

/// One case's coordinates and scene facts.
#[derive(Clone, Debug, PartialEq)]
pub struct Facts {
    /// Velocity profile, if known.
    pub profile: Option<Profile>,
    /// Depth-averaged imposed velocity v, m/s (plug: U; shear: half the surface velocity;
    /// the summary's, which reads an older shear summary's surface value as its half).
    pub velocity_mps: Option<f64>,
    /// Cohesion σ_coh, Pa.
    pub sigma_coh_pa: Option<f64>,
    /// Flow height h, m.
    pub flow_height_m: Option<f64>,
    /// Time step over the critical step.
    pub dt_ratio: Option<f64>,
    /// Mean particle radius r̄, m.
    pub radius_mean_m: f64,
    /// Particle density ρp, kg/m³.
    pub particle_density_kg_m3: f64,
    /// Instrument sampling rate, Hz.
    pub rate_hz: f64,
    /// Gravity's downward component g, m/s².
    pub gravity_mps2: f64,
    /// The contact's effective modulus E, Pa, when the sweep sets `contact.modulus` (its
    /// `[set]` or the case's params); None otherwise (a stiffness-given contact law, a
    /// scene that could not be read, or E left to the preset, which may have changed
    /// since the case ran).
    pub youngs_modulus_pa: Option<f64>,
    /// The pylon's section, when the scene could be read.
    pub outline: Option<Outline>,
    /// Kernel build: the case's `build`, else the summary's precision, else "f32".
    pub build: String,
}

/// The facts of every case of `study`, in case order; what could not be resolved is
/// noted.
pub fn facts(study: &Study, notes: &mut Notes) -> Vec<Facts> {
    let base = base_table(&study.dir, &study.sweep.scene);
    if base.is_none() && !study.sweep.scene.is_empty() {
        notes.push(format!(
            "the sweep's scene `{}` could not be read from the report folder: the mean radius \
             ({DEFAULT_RADIUS_M} m), particle density ({DEFAULT_PARTICLE_DENSITY} kg/m³) and \
             sampling rate ({DEFAULT_RATE_HZ} Hz) take the reference values unless a case sets \
             them, and the force-chain section has no pylon outline",
            super::report::display_path(&study.sweep.scene)
        ));
    }
    study
        .cases
        .iter()
        .map(|c| {
            let scene = base
                .as_ref()
                .and_then(|b| case_scene(b, &study.sweep.set, c, notes));
            // E as the sweep sets it (its `[set]` or the case's params): the scene read here
            // is the preset as it is now, which need not be the one the case ran
            let modulus = scene.as_ref().and_then(|s| match s.scene().contact {
                crate::scene::ContactSpec::Linear { modulus, .. } => Some(modulus),
                crate::scene::ContactSpec::Hooke { .. } => None,
            });
            let set_here =
                c.params.contains_key(MODULUS_PARAM) || study.sweep.set.contains_key(MODULUS_PARAM);
            Facts {
                youngs_modulus_pa: modulus.filter(|_| set_here),
                ..of(c, &study.sweep.set, scene.as_ref().and_then(|s| s.pylon()))
            }
        })
        .collect()
}

fn of(c: &CaseRecord, set: &BTreeMap<String, Value>, scene: Option<&PylonScene>) -> Facts {
    let s = c.summary.as_ref();
    let p = c.pylon();
    let num = |key: &str| c.param(key).or(set.get(key).and_then(Value::as_f64));
    let text = |key: &str| {
        c.params
            .get(key)
            .or(set.get(key))
            .and_then(Value::as_str)
            .map(str::to_owned)
    };
    let profile = p
        .map(|p| p.profile.as_str())
        .and_then(Profile::parse)
        .or_else(|| text("flow.profile").as_deref().and_then(Profile::parse))
        .or(scene.map(|p| match p.flow.profile {
            ProfileKind::Plug => Profile::Plug,
            ProfileKind::Shear => Profile::Shear,
        }));
    Facts {
        profile,
        velocity_mps: p
            .map(|p| p.imposed_velocity_mps)
            .or_else(|| num(VELOCITY_PARAM))
            .or(scene.map(|p| p.flow.velocity)),
        sigma_coh_pa: p
            .map(|p| p.sigma_coh_pa)
            .or_else(|| num("contact.sigma_coh"))
            .or(scene.map(|p| p.sigma_coh)),
        flow_height_m: p
            .map(|p| p.flow_height_m)
            .or_else(|| num("flow.height"))
            .or(scene.map(|p| p.flow.height)),
        dt_ratio: p
            .map(|p| p.dt_ratio)
            .or_else(|| num("run.dt_ratio"))
            .or(scene.and_then(|p| p.dt_ratio)),
        radius_mean_m: num("particles.radius_mean")
            .or(scene.map(|p| p.grains.radius_mean))
            .unwrap_or(DEFAULT_RADIUS_M),
        particle_density_kg_m3: num("particles.density")
            .or(scene.map(|p| p.grains.density))
            .unwrap_or(DEFAULT_PARTICLE_DENSITY),
        rate_hz: num("sensors.rate")
            .or(scene.map(|p| p.sensors.rate))
            .unwrap_or(DEFAULT_RATE_HZ),
        gravity_mps2: scene.map_or(DEFAULT_GRAVITY_MPS2, |p| p.gravity_down_mps2),
        youngs_modulus_pa: None,
        outline: scene.map(|p| Outline {
            leading_edge_m: p.pylon.x,
            length_m: geometry::wedge_depth(p) + p.pylon.length,
            wedge_depth_m: geometry::wedge_depth(p),
            width_m: p.pylon.width,
            centre_y_m: geometry::center_y(p),
        }),
        build: c
            .build
            .clone()
            .or_else(|| s.map(|s| s.precision.clone()))
            .unwrap_or_else(|| "f32".to_owned()),
    }
}

/// The sweep's scene as a TOML table (a file: its text; a preset: `base = NAME`),
/// looked for in the report folder, beside it, then as given; `None` if it is neither a
/// readable file nor a preset.
fn base_table(dir: &Path, scene: &str) -> Option<(toml::Table, std::path::PathBuf)> {
    if scene.is_empty() {
        return None;
    }
    let given = Path::new(scene);
    let candidates = [
        dir.join(scene),
        dir.parent()
            .map_or_else(|| given.to_path_buf(), |p| p.join(scene)),
        given.to_path_buf(),
    ];
    for path in candidates {
        if path.is_file() {
            let table = std::fs::read_to_string(&path).ok()?.parse().ok()?;
            let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
            return Some((table, folder));
        }
    }
    crate::scene::presets()
        .iter()
        .any(|(n, _)| *n == scene)
        .then(|| {
            let mut t = toml::Table::new();
            t.insert("base".into(), toml::Value::String(scene.to_owned()));
            (t, std::path::PathBuf::from("."))
        })
}

/// The case's scene: the base with `[set]` then the case's params laid over it.
fn case_scene(
    base: &(toml::Table, std::path::PathBuf),
    set: &BTreeMap<String, Value>,
    c: &CaseRecord,
    notes: &mut Notes,
) -> Option<crate::scene_file::LoadedScene> {
    let mut root = base.0.clone();
    for (key, value) in set.iter().chain(&c.params) {
        let Ok(v) = toml::Value::try_from(value) else {
            continue;
        };
        put(&mut root, key, v);
    }
    let text = toml::to_string(&root).ok()?;
    match crate::scene_file::parse(&text, &c.case, &base.1) {
        Ok(s) => Some(s),
        Err(e) => {
            notes.push(format!(
                "case {}: its scene does not parse ({}); the reference values are used for its mean \
                 radius, particle density and sampling rate",
                c.case,
                super::report::strip_dirs(&e.to_string())
            ));
            None
        }
    }
}

/// Set the dotted `key` (`flow.velocity`) in `root`, creating tables on the way.
fn put(root: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let Some(last) = parts.pop() else { return };
    let mut t = root;
    for p in parts {
        let entry = t
            .entry(p.to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        let toml::Value::Table(sub) = entry else {
            return;
        };
        t = sub;
    }
    t.insert(last.to_owned(), value);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shear_velocity_rises_linearly_and_plug_is_constant() {
        assert_eq!(Profile::Plug.velocity_at(4.0, 2.0, 0.5), 4.0);
        // depth average 10 m/s: 10 at mid-depth, 20 at (and above) the surface
        assert!((Profile::Shear.velocity_at(10.0, 2.5, 1.25) - 10.0).abs() < 1e-12);
        assert_eq!(Profile::Shear.velocity_at(10.0, 2.5, 3.0), 20.0);
        assert_eq!(Profile::Shear.surface_velocity(10.0), 20.0);
    }

    #[test]
    fn a_case_scene_is_the_preset_with_its_params() {
        let base = base_table(Path::new("."), "mini-plug").unwrap();
        let mut c: CaseRecord = serde_json::from_str(
            r#"{"case":"a","index":0,"status":"refused","params":{"flow.velocity":6.0,"pylon.x":2.1,"particles.density":450.0}}"#,
        )
        .unwrap();
        let mut set = BTreeMap::new();
        set.insert("run.dt_ratio".to_owned(), Value::from(0.2));
        let mut notes = Notes::default();
        let scene = case_scene(&base, &set, &c, &mut notes).unwrap();
        let f = of(&c, &set, scene.pylon());
        assert_eq!(f.velocity_mps, Some(6.0));
        assert_eq!(f.dt_ratio, Some(0.2));
        assert_eq!(f.particle_density_kg_m3, 450.0);
        assert_eq!(f.profile, Some(Profile::Plug));
        let o = f.outline.unwrap();
        assert!((o.leading_edge_m - 2.1).abs() < 1e-12);
        assert!((o.length_m - (0.3 + 0.4)).abs() < 1e-9, "{o:?}");
        c.params.insert("no.such_key".to_owned(), Value::from(1.0));
        assert!(case_scene(&base, &set, &c, &mut notes).is_none());
        assert_eq!(notes.0.len(), 1);
    }
}
