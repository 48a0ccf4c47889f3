//! Initial particle states: packing files and a seeded generator.
//!
//! OWNED BY THE SCENE HELPER.
//!
//! Packing files (the format follows the extension):
//! - `*.csv`: a header naming the columns `x,y,z,r` (m) in any order, optionally
//!   `density` (kg/m³), `type`, `vx,vy,vz` (m/s) and `wx,wy,wz` (rad/s); then one
//!   particle a line. Blank lines and lines starting with `#` are skipped.
//! - anything else: a LAMMPS/LIGGGHTS data file (`write_data` with `atom_style sphere`,
//!   or LIGGGHTS `atom_style granular`): the first line is a title; header lines
//!   `N atoms`, `N atom types`, `lo hi xlo xhi`...; an `Atoms` section of lines
//!   `id type diameter density x y z [ix iy iz]` and an optional `Velocities` section
//!   `id vx vy vz wx wy wz`. Particles come out sorted by atom id. Image flags are
//!   read and dropped (positions are used as written).
//!
//! The generator fills its region with a jittered simple-cubic lattice: the region is
//! cut into `floor(L / (2.1·radius_max))` cells per axis, one sphere a cell, each sphere
//! jittered but kept strictly inside its own cell, so no two spheres (nor periodic
//! images) overlap. Sites are taken z-layer first, then y, then x, lowest first, up to
//! `count`. The random stream (`xoshiro256**` seeded by `SplitMix64`, radii by the polar
//! Box–Muller method with a portable logarithm) uses only IEEE-exact operations and
//! `sqrt`, so a seed gives the same bits on every platform.

mod csv;
mod generate;
mod lammps;
mod rng;

pub use lammps::write_lammps_data;

use csv::parse_csv;
#[cfg(test)]
use generate::generate;
pub use generate::GenerateError;
use generate::{generate_on, Lattice};
use lammps::parse_lammps_data;
pub use lammps::LineError;

use std::path::Path;

use super::scene::{GenerateSpec, ParticleInit, ParticleSource, Scene, SceneError};
use sionne_kernel::Real;

pub(super) const AXES: [&str; 3] = ["x", "y", "z"];

/// Read the scene's packing file or run its generator, then [`validate_particles`].
///
/// # Errors
///
/// A one-line [`SceneError`] naming the file and line (or the generator) when the
/// packing cannot be read or parsed, or a particle fails validation.
pub fn load_particles(scene: &Scene) -> Result<Vec<ParticleInit>, SceneError> {
    let (particles, labels) = match &scene.particles.source {
        ParticleSource::Packing(path) => read_packing(path, Some(scene))?,
        ParticleSource::Generate(spec) => {
            let source = format!("{}: [particles.generate]", scene.origin);
            let lattice = Lattice::of(spec).map_err(|e| SceneError(format!("{source} {e}")))?;
            check_generated_fits(scene, spec, lattice.total)?;
            let particles =
                generate_on(spec, &lattice).map_err(|e| SceneError(format!("{source} {e}")))?;
            (particles, Labels::Indexed(source, "particle"))
        }
    };
    check_particles(scene, &particles, &labels)?;
    Ok(particles)
}

/// Refuse a generated scene whose storage would not fit in memory, before generating:
/// `count` particles (for a pylon scene, one settling tile's: the flow holds a copy a
/// tile).
fn check_generated_fits(
    scene: &Scene,
    spec: &GenerateSpec,
    count: usize,
) -> Result<(), SceneError> {
    let (n, walls) = match scene.tiling {
        Some(t) => (count.saturating_mul(t.copies), 3),
        None => (count, scene.walls.len() + usize::from(scene.domain.floor)),
    };
    let capacity = crate::build::capacity(scene, n, walls, spec.radius_max, spec.radius_mean);
    crate::build::check_memory(
        scene,
        capacity,
        n,
        0,
        "the kernel's storage and the particle lists",
    )
    .map_err(SceneError::from)
}

/// Refuse a packing file whose particles (at most `rows`, one a line) would not fit in
/// memory with the file's `text` bytes, before parsing it.
fn check_packing_fits(
    scene: &Scene,
    rows: usize,
    text: u64,
    lammps: bool,
) -> Result<(), SceneError> {
    let walls = scene.walls.len() + usize::from(scene.domain.floor);
    let capacity = crate::build::capacity(scene, rows, walls, 0.0, 0.0);
    // A LAMMPS file is read into id-sorted maps first (atoms and velocities): a few
    // hundred bytes a line beside the text.
    let maps = if lammps { 256 * rows as u64 } else { 0 };
    crate::build::check_memory(
        scene,
        capacity,
        rows,
        text.saturating_add(maps),
        "the packing's text, the kernel's storage and the particle lists",
    )
    .map_err(SceneError::from)
}

/// Check particles against the scene: positive finite radius and density, finite
/// state, inside the domain on non-periodic axes, centre not behind the floor or a wall
/// (penetration by more than the radius). Names the particle by its 1-based index.
///
/// # Errors
///
/// A one-line [`SceneError`] naming the scene, the particle and what is wrong, or
/// that there are no particles.
pub fn validate_particles(scene: &Scene, particles: &[ParticleInit]) -> Result<(), SceneError> {
    check_particles(
        scene,
        particles,
        &Labels::Indexed(scene.origin.clone(), "particle"),
    )
}

/// How to name particle `i` in a message.
enum Labels {
    /// `"{source}: {noun} {i+1}"`.
    Indexed(String, &'static str),
    /// `"{file}: line {n}"`.
    Lines(String, Vec<usize>),
    /// `"{file}: atom {id} (line {n})"`.
    Atoms(String, Vec<(u64, usize)>),
}

impl Labels {
    fn label(&self, i: usize) -> String {
        match self {
            Self::Indexed(source, noun) => format!("{source}: {noun} {}", i + 1),
            Self::Lines(file, lines) => match lines.get(i) {
                Some(n) => format!("{file}: line {n}"),
                None => format!("{file}: particle {}", i + 1),
            },
            Self::Atoms(file, atoms) => match atoms.get(i) {
                Some((id, n)) => format!("{file}: atom {id} (line {n})"),
                None => format!("{file}: particle {}", i + 1),
            },
        }
    }

    /// The particle without the file: `line 5`, `atom 3 (line 9)`, `particle 2`.
    fn place(&self, i: usize) -> String {
        let label = self.label(i);
        let prefix = format!("{}: ", self.source());
        label
            .strip_prefix(&prefix)
            .map_or(label.clone(), str::to_owned)
    }

    fn source(&self) -> &str {
        match self {
            Self::Indexed(s, _) | Self::Lines(s, _) | Self::Atoms(s, _) => s,
        }
    }
}

fn check_particles(
    scene: &Scene,
    particles: &[ParticleInit],
    labels: &Labels,
) -> Result<(), SceneError> {
    if particles.is_empty() {
        return Err(SceneError(format!("{}: no particles", labels.source())));
    }
    let d = &scene.domain;
    for (i, p) in particles.iter().enumerate() {
        let bad = |msg: String| SceneError(format!("{}: {msg}", labels.label(i)));
        if !p.position.iter().all(|c| c.is_finite()) {
            return Err(bad(format!("position {:?} is not finite", p.position)));
        }
        if !(p.radius > 0.0 && p.radius.is_finite()) {
            return Err(bad(format!("radius must be > 0, found {}", p.radius)));
        }
        if let Some(rho) = p.density {
            if !(rho > 0.0 && rho.is_finite()) {
                return Err(bad(format!("density must be > 0, found {rho}")));
            }
        }
        let rho = p.density.unwrap_or(scene.particles.density);
        if let Some(what) = beyond_kernel_range(p.radius, rho) {
            return Err(bad(format!(
                "radius {:?} m with density {rho} kg/m³ gives {what} beyond the range of the \
                 kernel's {} arithmetic: give the radius in metres",
                p.radius,
                sionne_kernel::math::PRECISION
            )));
        }
        if p.kind == 0 {
            return Err(bad("atom type must be >= 1, found 0".to_owned()));
        }
        if !p.velocity.iter().chain(&p.omega).all(|c| c.is_finite()) {
            return Err(bad("velocity or angular velocity is not finite".to_owned()));
        }
        if d.floor && p.position[2] < d.lo[2] {
            return Err(bad(format!(
                "penetrates the floor by more than its radius (z = {}, floor at z = {})",
                p.position[2], d.lo[2]
            )));
        }
        for (k, axis) in AXES.iter().enumerate() {
            let c = p.position[k];
            let inside = d.lo[k] <= c && c <= d.hi[k];
            if !(d.periodic[k] || inside) {
                return Err(bad(format!(
                    "outside the domain: {axis} = {c} not in [{}, {}]",
                    d.lo[k], d.hi[k]
                )));
            }
        }
        for (w, wall) in scene.walls.iter().enumerate() {
            let dist: f64 = (0..3)
                .map(|k| (p.position[k] - wall.point[k]) * wall.normal[k])
                .sum();
            if dist < 0.0 {
                return Err(bad(format!(
                    "penetrates [[wall]] #{} by more than its radius (centre {} m behind the plane)",
                    w + 1,
                    -dist
                )));
            }
        }
    }
    if let Some((a, b)) = coincident(particles) {
        return Err(SceneError(format!(
            "{}: has the same centre as {} ({:?} m in the kernel's {} arithmetic; particle ids \
             {a} and {b}): two particles cannot coincide (their contact has no direction): \
             remove one or move it",
            labels.label(b),
            labels.place(a),
            particles[b].position,
            sionne_kernel::math::PRECISION
        )));
    }
    Ok(())
}

/// What of a sphere of `radius` (m) and `density` (kg/m³) the kernel's arithmetic cannot
/// hold: the radius, its mass or its moment of inertia overflowing to infinity or
/// vanishing to zero in [`Real`].
fn beyond_kernel_range(radius: f64, density: f64) -> Option<&'static str> {
    let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius * radius * radius;
    let inertia = 0.4 * mass * radius * radius;
    let held = |x: f64| {
        let r = x as Real;
        r.is_finite() && r > 0.0 && f64::from(r).is_normal()
    };
    if !held(radius) {
        Some("a radius")
    } else if !held(mass) {
        Some("a mass")
    } else if !held(inertia) {
        Some("a moment of inertia")
    } else {
        None
    }
}

/// The first two particles (lower index first) whose centres are the same in the kernel's
/// precision, if any.
fn coincident(particles: &[ParticleInit]) -> Option<(usize, usize)> {
    let key = |i: usize| particles[i].position.map(|c| c as Real);
    let mut order: Vec<usize> = (0..particles.len()).collect();
    order.sort_unstable_by(|&a, &b| {
        let (ka, kb) = (key(a), key(b));
        (0..3)
            .map(|k| ka[k].total_cmp(&kb[k]))
            .find(|o| o.is_ne())
            .unwrap_or_else(|| a.cmp(&b))
    });
    order
        .windows(2)
        .filter(|w| key(w[0]) == key(w[1]))
        .map(|w| (w[0].min(w[1]), w[0].max(w[1])))
        .min()
}

// ---- files ---------------------------------------------------------------------------

/// Read a packing file (CSV `x,y,z,r` when the extension is `.csv`, LAMMPS data
/// otherwise) without checking it against a scene.
///
/// # Errors
///
/// A one-line [`SceneError`] naming the file and line.
pub fn read_packing_file(path: &Path) -> Result<Vec<ParticleInit>, SceneError> {
    read_packing(path, None).map(|(p, _)| p)
}

/// Read a packing file, CSV when the extension is `.csv`, LAMMPS data otherwise; with a
/// scene, refuse first a file whose particles would not fit in memory.
fn read_packing(
    path: &Path,
    scene: Option<&Scene>,
) -> Result<(Vec<ParticleInit>, Labels), SceneError> {
    let name = path.display().to_string();
    let meta =
        std::fs::metadata(path).map_err(|e| SceneError(format!("{name}: cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(SceneError(format!(
            "{name}: not a regular file (a device, FIFO or folder): a packing is a file"
        )));
    }
    let csv = path
        .extension()
        .and_then(std::ffi::OsStr::to_str)
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if let Some(scene) = scene {
        check_packing_fits(scene, 0, meta.len(), !csv)?;
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError(format!("{name}: cannot read: {e}")))?;
    let rows = text.bytes().filter(|&b| b == b'\n').count() + 1;
    if let Some(scene) = scene {
        check_packing_fits(scene, rows, meta.len(), !csv)?;
    }
    if csv {
        let (particles, lines) = parse_csv(&text, &name, rows)?;
        Ok((particles, Labels::Lines(name, lines)))
    } else {
        let (particles, atoms) = parse_lammps_data(&text, &name)?;
        Ok((particles, Labels::Atoms(name, atoms)))
    }
}

/// What is wrong with one value of a packing file (the caller names the column).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ValueError {
    /// A number that is infinite or NaN.
    NotFinite(String),
    /// Not a number.
    NotANumber(String),
    /// Not an atom type (an integer ≥ 1).
    NotAType(String),
}

impl std::fmt::Display for ValueError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ValueError::NotFinite(s) => write!(f, "not finite: '{s}'"),
            ValueError::NotANumber(s) => write!(f, "not a number: '{s}'"),
            ValueError::NotAType(s) => write!(f, "not an atom type (an integer >= 1): '{s}'"),
        }
    }
}

impl std::error::Error for ValueError {}

pub(super) fn parse_f64(s: &str) -> Result<f64, ValueError> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(ValueError::NotFinite(s.to_owned())),
        Err(_) => Err(ValueError::NotANumber(s.to_owned())),
    }
}

pub(super) fn parse_type(s: &str) -> Result<u32, ValueError> {
    match s.parse::<u32>() {
        Ok(t) if t >= 1 => Ok(t),
        _ => Err(ValueError::NotAType(s.to_owned())),
    }
}

#[cfg(test)]
#[allow(
    clippy::float_cmp, // exact values are the point of these tests
    clippy::cast_precision_loss
)]
mod tests;
