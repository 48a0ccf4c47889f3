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

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::scene::{DomainSpec, GenerateSpec, ParticleInit, ParticleSource, Scene, SceneError};
use sionne_kernel::Real;

/// Gap between neighbouring lattice cells' largest spheres, as a fraction of `radius_max`.
const GAP_RATIO: f64 = 0.1;
/// Jitter amplitude as a fraction of the free room of a sphere in its cell.
const JITTER: f64 = 0.9;
/// Refuse to generate more particles than this (memory guard).
const MAX_GENERATED: usize = 20_000_000;
/// Rejection-sampling budget for one radius.
const MAX_RADIUS_TRIES: u32 = 100_000;

const AXES: [&str; 3] = ["x", "y", "z"];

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
fn check_generated_fits(scene: &Scene, spec: &GenerateSpec, count: usize) -> Result<(), SceneError> {
    let (n, walls) = match &scene.pylon {
        Some(ps) => {
            let t = crate::pylon::geometry::tile(ps);
            (count.saturating_mul(t.n[0]).saturating_mul(t.n[1]), 3)
        }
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
    .map_err(SceneError)
}

/// Refuse a packing file whose particles (at most `rows`, one a line) would not fit in
/// memory with the file's `text` bytes, before parsing it.
fn check_packing_fits(scene: &Scene, rows: usize, text: u64, lammps: bool) -> Result<(), SceneError> {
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
    .map_err(SceneError)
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

/// Write particles as a LAMMPS data file (`atom_style sphere`: Atoms and Velocities),
/// ids 1..=N in slice order, numbers in shortest round-trip form so that reading the
/// file back gives the same bits. Every particle needs a density.
///
/// # Errors
///
/// `InvalidInput` for a particle without density, with type 0 or with a non-finite
/// value; any error of writing the file.
pub fn write_lammps_data(
    path: &Path,
    domain: &DomainSpec,
    particles: &[ParticleInit],
) -> std::io::Result<()> {
    let text = format_lammps_data(domain, particles)
        .map_err(|m| std::io::Error::new(std::io::ErrorKind::InvalidInput, m))?;
    std::fs::write(path, text)
}

// ---- labels for messages -----------------------------------------------------------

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
        label.strip_prefix(&prefix).map_or(label.clone(), str::to_owned)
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
                crate::run::precision()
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
            crate::run::precision()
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
fn read_packing(path: &Path, scene: Option<&Scene>) -> Result<(Vec<ParticleInit>, Labels), SceneError> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path)
        .map_err(|e| SceneError(format!("{name}: cannot read: {e}")))?;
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

fn parse_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("not finite: '{s}'")),
        Err(_) => Err(format!("not a number: '{s}'")),
    }
}

fn parse_type(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(t) if t >= 1 => Ok(t),
        _ => Err(format!("not an atom type (an integer >= 1): '{s}'")),
    }
}

const CSV_COLUMNS: [&str; 12] = [
    "x", "y", "z", "r", "density", "type", "vx", "vy", "vz", "wx", "wy", "wz",
];

/// Parse CSV text; returns the particles and their 1-based line numbers.
fn parse_csv(
    text: &str,
    name: &str,
    rows: usize,
) -> Result<(Vec<ParticleInit>, Vec<usize>), SceneError> {
    let err = |line: usize, msg: String| SceneError(format!("{name}: line {line}: {msg}"));
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err(SceneError(format!(
            "{name}: empty file: need a header line naming the columns x,y,z,r"
        )));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut col: [Option<usize>; 12] = [None; 12];
    for (c, n) in names.iter().enumerate() {
        let lower = n.to_ascii_lowercase();
        let Some(k) = CSV_COLUMNS.iter().position(|&k| k == lower) else {
            return Err(err(
                hline,
                format!(
                    "unknown column '{n}' (the first line must be a header naming x,y,z,r; \
                     optional: density, type, vx, vy, vz, wx, wy, wz)"
                ),
            ));
        };
        if col[k].is_some() {
            return Err(err(hline, format!("duplicate column '{n}'")));
        }
        col[k] = Some(c);
    }
    if let Some(k) = (0..4).find(|&k| col[k].is_none()) {
        return Err(err(
            hline,
            format!("header lacks column '{}' (need x,y,z,r)", CSV_COLUMNS[k]),
        ));
    }
    for group in [6..9, 9..12] {
        let present = col[group.clone()].iter().filter(|c| c.is_some()).count();
        if present != 0 && present != 3 {
            return Err(err(
                hline,
                format!(
                    "columns {} must be given together",
                    CSV_COLUMNS[group].join(",")
                ),
            ));
        }
    }

    // Pre-sized from the line count: a growing vector would briefly hold twice its size.
    let mut particles = Vec::with_capacity(rows);
    let mut numbers = Vec::with_capacity(rows);
    let mut fields: Vec<&str> = Vec::with_capacity(names.len());
    for (ln, line) in lines {
        fields.clear();
        fields.extend(line.split(',').map(str::trim));
        if fields.len() != names.len() {
            return Err(err(
                ln,
                format!("expected {} fields, found {}", names.len(), fields.len()),
            ));
        }
        let field = |k: usize| col[k].map(|c| fields[c]);
        let num = |k: usize| -> Result<f64, SceneError> {
            field(k).map_or(Ok(0.0), |s| {
                parse_f64(s).map_err(|m| err(ln, format!("column '{}': {m}", CSV_COLUMNS[k])))
            })
        };
        let density = match field(4) {
            Some(s) => Some(parse_f64(s).map_err(|m| err(ln, format!("column 'density': {m}")))?),
            None => None,
        };
        let kind = match field(5) {
            Some(s) => parse_type(s).map_err(|m| err(ln, format!("column 'type': {m}")))?,
            None => 1,
        };
        particles.push(ParticleInit {
            position: [num(0)?, num(1)?, num(2)?],
            radius: num(3)?,
            density,
            kind,
            velocity: [num(6)?, num(7)?, num(8)?],
            omega: [num(9)?, num(10)?, num(11)?],
        });
        numbers.push(ln);
    }
    Ok((particles, numbers))
}

/// Section names of LAMMPS data files that are skipped.
const SKIPPED_SECTIONS: &[&str] = &[
    "Masses",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "BondBond Coeffs",
    "BondAngle Coeffs",
    "MiddleBondTorsion Coeffs",
    "EndBondTorsion Coeffs",
    "AngleTorsion Coeffs",
    "AngleAngleTorsion Coeffs",
    "BondBond13 Coeffs",
    "AngleAngle Coeffs",
];

const ATOM_COLUMNS: [&str; 10] = [
    "id", "type", "diameter", "density", "x", "y", "z", "ix", "iy", "iz",
];
const VELOCITY_COLUMNS: [&str; 7] = ["id", "vx", "vy", "vz", "wx", "wy", "wz"];

#[derive(Clone, Copy, PartialEq)]
enum Part {
    Header,
    Atoms,
    Velocities,
    Skip,
}

/// (atom id, 1-based line) of each particle read from a LAMMPS data file.
type AtomLabels = Vec<(u64, usize)>;

/// Parse a LAMMPS/LIGGGHTS data file; returns the particles sorted by atom id with
/// their (id, line) pairs.
fn parse_lammps_data(
    text: &str,
    name: &str,
) -> Result<(Vec<ParticleInit>, AtomLabels), SceneError> {
    let err = |line: usize, msg: String| SceneError(format!("{name}: line {line}: {msg}"));
    let mut reader = DataReader::default();
    // The first line is a title, always skipped (as LAMMPS does).
    for (i, raw) in text.lines().enumerate().skip(1) {
        reader.line(i + 1, raw).map_err(|m| err(i + 1, m))?;
    }
    reader.finish(name)
}

/// State of a LAMMPS data file being read.
struct DataReader {
    n_atoms: Option<u64>,
    n_types: Option<u32>,
    part: Part,
    seen_atoms: bool,
    seen_velocities: bool,
    /// id -> (line, particle); a `BTreeMap` so output is sorted by id.
    atoms: BTreeMap<u64, (usize, ParticleInit)>,
    /// id -> (line, [vx vy vz wx wy wz]).
    velocities: BTreeMap<u64, (usize, [f64; 6])>,
}

impl Default for DataReader {
    fn default() -> Self {
        Self {
            n_atoms: None,
            n_types: None,
            part: Part::Header,
            seen_atoms: false,
            seen_velocities: false,
            atoms: BTreeMap::new(),
            velocities: BTreeMap::new(),
        }
    }
}

impl DataReader {
    /// One line (after the title); errors are messages without file and line.
    fn line(&mut self, ln: usize, raw: &str) -> Result<(), String> {
        let (body, comment) = match raw.split_once('#') {
            Some((b, c)) => (b.trim(), c.trim()),
            None => (raw.trim(), ""),
        };
        if body.is_empty() {
            return Ok(());
        }
        let tokens: Vec<&str> = body.split_whitespace().collect();
        let numeric = body.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c));
        if !numeric {
            return self.section(&tokens.join(" "), comment);
        }
        match self.part {
            Part::Header => parse_header_line(&tokens, &mut self.n_atoms, &mut self.n_types),
            Part::Skip => Ok(()),
            Part::Atoms => {
                let (id, p) = parse_atom_line(&tokens, self.n_types)?;
                if let Some((first, _)) = self.atoms.get(&id) {
                    return Err(format!(
                        "atom id {id} appears twice (first on line {first})"
                    ));
                }
                self.atoms.insert(id, (ln, p));
                Ok(())
            }
            Part::Velocities => {
                let (id, v) = parse_velocity_line(&tokens)?;
                if let Some((first, _)) = self.velocities.get(&id) {
                    return Err(format!(
                        "velocity of atom id {id} given twice (first on line {first})"
                    ));
                }
                self.velocities.insert(id, (ln, v));
                Ok(())
            }
        }
    }

    /// A section header line such as `Atoms # sphere`.
    fn section(&mut self, keyword: &str, comment: &str) -> Result<(), String> {
        self.part = match keyword {
            "Atoms" => {
                if self.seen_atoms {
                    return Err("second Atoms section".to_owned());
                }
                if !comment.is_empty() && comment != "sphere" && comment != "granular" {
                    return Err(format!(
                        "Atoms style '{comment}' is not supported \
                         (need atom_style sphere or granular)"
                    ));
                }
                self.seen_atoms = true;
                Part::Atoms
            }
            "Velocities" => {
                if self.seen_velocities {
                    return Err("second Velocities section".to_owned());
                }
                self.seen_velocities = true;
                Part::Velocities
            }
            k if SKIPPED_SECTIONS.contains(&k) => Part::Skip,
            _ => return Err(format!("unknown section or header line '{keyword}'")),
        };
        Ok(())
    }

    /// Cross-check counts, attach velocities, return particles sorted by id.
    fn finish(mut self, name: &str) -> Result<(Vec<ParticleInit>, AtomLabels), SceneError> {
        if !self.seen_atoms {
            return Err(SceneError(format!(
                "{name}: no Atoms section (is this a LAMMPS data file? \
                 CSV files need the .csv extension)"
            )));
        }
        if let Some(n) = self.n_atoms {
            if n != self.atoms.len() as u64 {
                return Err(SceneError(format!(
                    "{name}: the header says {n} atoms but the Atoms section has {}",
                    self.atoms.len()
                )));
            }
        }
        if self.seen_velocities && self.velocities.len() != self.atoms.len() {
            return Err(SceneError(format!(
                "{name}: the Velocities section has {} lines for {} atoms",
                self.velocities.len(),
                self.atoms.len()
            )));
        }
        for (id, (ln, v)) in &self.velocities {
            let Some((_, p)) = self.atoms.get_mut(id) else {
                return Err(SceneError(format!(
                    "{name}: line {ln}: velocity for atom id {id}, which is not in the Atoms section"
                )));
            };
            p.velocity = [v[0], v[1], v[2]];
            p.omega = [v[3], v[4], v[5]];
        }
        let mut labels = Vec::with_capacity(self.atoms.len());
        let particles = self
            .atoms
            .into_iter()
            .map(|(id, (ln, p))| {
                labels.push((id, ln));
                p
            })
            .collect();
        Ok((particles, labels))
    }
}

/// `id vx vy vz wx wy wz`.
fn parse_velocity_line(tokens: &[&str]) -> Result<(u64, [f64; 6]), String> {
    if tokens.len() != VELOCITY_COLUMNS.len() {
        return Err(format!(
            "expected 7 columns (id vx vy vz wx wy wz), found {}",
            tokens.len()
        ));
    }
    let id = parse_id(tokens[0])?;
    let mut v = [0.0; 6];
    for (k, slot) in v.iter_mut().enumerate() {
        *slot = parse_f64(tokens[k + 1])
            .map_err(|m| format!("column '{}': {m}", VELOCITY_COLUMNS[k + 1]))?;
    }
    Ok((id, v))
}

fn parse_id(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(id) if id >= 1 => Ok(id),
        _ => Err(format!(
            "column 'id': not an atom id (an integer >= 1): '{s}'"
        )),
    }
}

/// One numeric header line; unknown header lines (bonds, extra per atom...) are ignored.
fn parse_header_line(
    tokens: &[&str],
    n_atoms: &mut Option<u64>,
    n_types: &mut Option<u32>,
) -> Result<(), String> {
    match tokens {
        [n, "atoms"] => {
            *n_atoms = Some(
                n.parse()
                    .map_err(|_| format!("atom count is not an integer: '{n}'"))?,
            );
        }
        [n, "atom", "types"] => {
            *n_types = Some(
                n.parse()
                    .map_err(|_| format!("atom type count is not an integer: '{n}'"))?,
            );
        }
        [lo, hi, a, b] if a.ends_with("lo") && b.ends_with("hi") && a.len() == 3 => {
            let lo = parse_f64(lo).map_err(|m| format!("{a}: {m}"))?;
            let hi = parse_f64(hi).map_err(|m| format!("{b}: {m}"))?;
            if lo >= hi {
                return Err(format!("box bound {a} = {lo} is not below {b} = {hi}"));
            }
        }
        [xy, xz, yz, "xy", "xz", "yz"] => {
            for t in [xy, xz, yz] {
                if parse_f64(t)? != 0.0 {
                    return Err("triclinic boxes are not supported (non-zero tilt)".to_owned());
                }
            }
        }
        _ => {}
    }
    Ok(())
}

/// `id type diameter density x y z [ix iy iz]`.
fn parse_atom_line(tokens: &[&str], n_types: Option<u32>) -> Result<(u64, ParticleInit), String> {
    if tokens.len() != 7 && tokens.len() != 10 {
        return Err(format!(
            "expected 7 or 10 columns (id type diameter density x y z [ix iy iz]), found {}",
            tokens.len()
        ));
    }
    let id = parse_id(tokens[0])?;
    let kind = parse_type(tokens[1]).map_err(|m| format!("column 'type': {m}"))?;
    if let Some(n) = n_types {
        if kind > n {
            return Err(format!(
                "column 'type': type {kind} exceeds the header's {n} atom types"
            ));
        }
    }
    let num =
        |k: usize| parse_f64(tokens[k]).map_err(|m| format!("column '{}': {m}", ATOM_COLUMNS[k]));
    let diameter = num(2)?;
    let density = num(3)?;
    let position = [num(4)?, num(5)?, num(6)?];
    for k in 7..tokens.len() {
        tokens[k].parse::<i64>().map_err(|_| {
            format!(
                "column '{}': not an image flag (an integer): '{}'",
                ATOM_COLUMNS[k], tokens[k]
            )
        })?;
    }
    Ok((
        id,
        ParticleInit {
            position,
            radius: 0.5 * diameter,
            density: Some(density),
            kind,
            velocity: [0.0; 3],
            omega: [0.0; 3],
        },
    ))
}

/// Shortest decimal that reads back to the same bits (plain or exponent form).
fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn format_lammps_data(domain: &DomainSpec, particles: &[ParticleInit]) -> Result<String, String> {
    let mut types = 1;
    for (i, p) in particles.iter().enumerate() {
        let n = i + 1;
        if p.kind == 0 {
            return Err(format!(
                "particle {n}: atom type 0 (LAMMPS types start at 1)"
            ));
        }
        let Some(rho) = p.density else {
            return Err(format!(
                "particle {n}: no density (fill it from the scene before writing)"
            ));
        };
        let scalars = [p.radius, rho];
        let mut all = p
            .position
            .iter()
            .chain(&p.velocity)
            .chain(&p.omega)
            .chain(&scalars);
        if !all.all(|c| c.is_finite()) {
            return Err(format!("particle {n}: non-finite value"));
        }
        types = types.max(p.kind);
    }
    build_lammps_text(domain, particles, types).map_err(|e| e.to_string())
}

fn build_lammps_text(
    domain: &DomainSpec,
    particles: &[ParticleInit],
    types: u32,
) -> Result<String, std::fmt::Error> {
    let mut s = String::with_capacity(128 + particles.len() * 160);
    writeln!(s, "LAMMPS data file written by sionne (atom_style sphere)")?;
    writeln!(s)?;
    writeln!(s, "{} atoms", particles.len())?;
    writeln!(s, "{types} atom types")?;
    writeln!(s)?;
    for (k, a) in AXES.iter().enumerate() {
        writeln!(
            s,
            "{} {} {a}lo {a}hi",
            fmt_f64(domain.lo[k]),
            fmt_f64(domain.hi[k])
        )?;
    }
    writeln!(s)?;
    writeln!(s, "Atoms # sphere")?;
    writeln!(s)?;
    for (i, p) in particles.iter().enumerate() {
        writeln!(
            s,
            "{} {} {} {} {} {} {} 0 0 0",
            i + 1,
            p.kind,
            fmt_f64(2.0 * p.radius),
            fmt_f64(p.density.unwrap_or(0.0)),
            fmt_f64(p.position[0]),
            fmt_f64(p.position[1]),
            fmt_f64(p.position[2]),
        )?;
    }
    writeln!(s)?;
    writeln!(s, "Velocities")?;
    writeln!(s)?;
    for (i, p) in particles.iter().enumerate() {
        writeln!(
            s,
            "{} {} {} {} {} {} {}",
            i + 1,
            fmt_f64(p.velocity[0]),
            fmt_f64(p.velocity[1]),
            fmt_f64(p.velocity[2]),
            fmt_f64(p.omega[0]),
            fmt_f64(p.omega[1]),
            fmt_f64(p.omega[2]),
        )?;
    }
    Ok(s)
}

// ---- generator -------------------------------------------------------------------------

/// The generator's lattice: cells per axis, their size, and the particles it will place.
#[derive(Clone, Copy)]
struct Lattice {
    /// Cells along x, y, z.
    n: [usize; 3],
    /// Cell size along each axis, m.
    cell: [f64; 3],
    /// Particles to place: every site, or `count` when fewer.
    total: usize,
}

impl Lattice {
    /// The lattice of `spec` (see the module docs), checked against [`MAX_GENERATED`]
    /// before anything is allocated. Errors are messages without the scene prefix.
    // Lattice counts are checked against MAX_GENERATED before the casts.
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        clippy::cast_precision_loss
    )]
    fn of(spec: &GenerateSpec) -> Result<Lattice, String> {
        let (rmin, rmax, mean, std) = (
            spec.radius_min,
            spec.radius_max,
            spec.radius_mean,
            spec.radius_std,
        );
        if !(rmin > 0.0 && rmin <= rmax && rmax.is_finite()) {
            return Err(format!(
                "radius_min, radius_max: need 0 < radius_min <= radius_max, found {rmin}, {rmax}"
            ));
        }
        if !(rmin <= mean && mean <= rmax) {
            return Err(format!(
                "radius_mean: must lie in [radius_min, radius_max], found {mean}"
            ));
        }
        if !(std >= 0.0 && std.is_finite()) {
            return Err(format!("radius_std: must be >= 0, found {std}"));
        }
        let pitch = rmax * (2.0 + GAP_RATIO);
        let mut n = [0_usize; 3];
        let mut cell = [0.0; 3];
        for k in 0..3 {
            let len = spec.hi[k] - spec.lo[k];
            let m = (len / pitch).floor();
            if !(m >= 1.0 && len.is_finite()) {
                return Err(format!(
                    "region: {len} m along {} holds no lattice cell of {pitch} m \
                     (2·radius_max + gap)",
                    AXES[k]
                ));
            }
            // Larger counts are refused below anyway; this keeps the cast exact.
            n[k] = m.min(MAX_GENERATED as f64 + 1.0) as usize;
            cell[k] = len / m;
        }
        let sites = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
        let total = spec.count.map_or(sites, |c| c.min(sites));
        if total > MAX_GENERATED {
            return Err(format!(
                "region: would generate {total} particles (limit {MAX_GENERATED}); \
                 set count or shrink the region"
            ));
        }
        Ok(Lattice { n, cell, total })
    }
}

/// Fill the generator's region with a jittered simple-cubic lattice (see the module
/// docs). Errors are messages without the scene prefix.
#[cfg(test)]
fn generate(spec: &GenerateSpec) -> Result<Vec<ParticleInit>, String> {
    generate_on(spec, &Lattice::of(spec)?)
}

/// Place the particles of `spec` on its `lattice`.
#[allow(clippy::cast_precision_loss)]
fn generate_on(spec: &GenerateSpec, lattice: &Lattice) -> Result<Vec<ParticleInit>, String> {
    let Lattice { n, cell, total } = *lattice;
    let mut rng = Rng::new(spec.seed);
    let mut out = Vec::with_capacity(total);
    'fill: for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                if out.len() == total {
                    break 'fill;
                }
                let radius = draw_radius(&mut rng, spec)?;
                let site = [i, j, k];
                let mut position = [0.0; 3];
                for a in 0..3 {
                    let centre = spec.lo[a] + (site[a] as f64 + 0.5) * cell[a];
                    let room = JITTER * (0.5 * cell[a] - radius);
                    position[a] = centre + room * (2.0 * rng.uniform() - 1.0);
                }
                out.push(ParticleInit {
                    position,
                    radius,
                    density: None,
                    kind: 1,
                    velocity: [0.0; 3],
                    omega: [0.0; 3],
                });
            }
        }
    }
    Ok(out)
}

/// A radius from the normal distribution truncated (by rejection) to the bounds.
fn draw_radius(rng: &mut Rng, spec: &GenerateSpec) -> Result<f64, String> {
    if spec.radius_std <= 0.0 || spec.radius_min >= spec.radius_max {
        return Ok(spec.radius_mean.max(spec.radius_min).min(spec.radius_max));
    }
    for _ in 0..MAX_RADIUS_TRIES {
        let r = spec.radius_mean + spec.radius_std * rng.normal();
        if spec.radius_min <= r && r <= spec.radius_max {
            return Ok(r);
        }
    }
    Err(format!(
        "radius_std: the truncation [{}, {}] rejects almost every draw of N({}, {}²)",
        spec.radius_min, spec.radius_max, spec.radius_mean, spec.radius_std
    ))
}

/// `xoshiro256**` seeded through `SplitMix64`.
struct Rng {
    s: [u64; 4],
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    fn new(seed: u64) -> Self {
        let mut sm = seed;
        Self {
            s: [
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
            ],
        }
    }

    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1), 53 random bits (the cast is exact).
    #[allow(clippy::cast_precision_loss)]
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Standard normal, Marsaglia's polar form of Box–Muller.
    fn normal(&mut self) -> f64 {
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                return u * (-2.0 * ln(s) / s).sqrt();
            }
        }
    }
}

/// Natural logarithm of a finite x > 0 from IEEE-exact operations only, so it gives
/// the same bits on every platform (the platform `ln` may differ in the last ulp).
/// Accurate to a few ulps.
fn ln(value: f64) -> f64 {
    let (mut value, mut exponent) = (value, 0_i32);
    if value < f64::MIN_POSITIVE {
        value *= 18_014_398_509_481_984.0; // 2^54: make subnormals normal
        exponent = -54;
    }
    let bits = value.to_bits();
    exponent += ((bits >> 52) & 0x7ff) as i32 - 1023;
    let mut mantissa = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if mantissa > std::f64::consts::SQRT_2 {
        mantissa *= 0.5;
        exponent += 1;
    }
    // ln m = 2·atanh(s), s = (m−1)/(m+1), |s| <= 0.1716: atanh(s)/s = Σ s^2k/(2k+1).
    let s = (mantissa - 1.0) / (mantissa + 1.0);
    let s2 = s * s;
    let mut series = 0.0;
    for k in (0..=12_u32).rev() {
        series = series * s2 + 1.0 / f64::from(2 * k + 1);
    }
    2.0 * s * series + f64::from(exponent) * std::f64::consts::LN_2
}

#[cfg(test)]
#[allow(
    clippy::float_cmp, // exact values are the point of these tests
    clippy::cast_precision_loss
)]
mod tests {
    use super::super::scene::{self, parse, ContactSpec, RunSpec, WallSpec};
    use super::*;
    use std::path::PathBuf;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("sionne-packing-test-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        dir
    }

    fn spec() -> GenerateSpec {
        GenerateSpec {
            seed: 1,
            lo: [0.0; 3],
            hi: [0.8, 0.8, 1.0],
            radius_mean: 0.040,
            radius_std: 0.004,
            radius_min: 0.032,
            radius_max: 0.048,
            count: None,
        }
    }

    fn scene_with(source: ParticleSource, periodic: [bool; 3], walls: Vec<WallSpec>) -> Scene {
        Scene {
            origin: "t.toml".to_owned(),
            domain: DomainSpec {
                lo: [0.0; 3],
                hi: [0.8, 0.8, 1.0],
                periodic,
                floor: !periodic[2],
            },
            particles: scene::ParticleSpec {
                source,
                density: 500.0,
                fixed_types: Vec::new(),
            },
            contact: ContactSpec::Hooke {
                kn: 1.0,
                kt: 1.0,
                gamma_n: 0.0,
                gamma_t: 0.0,
                mu: 0.5,
            },
            run: RunSpec {
                dt: 1e-4,
                gravity: [0.0, 0.0, -9.81],
                steps: None,
                duration: None,
                skin_ratio: 0.4,
                dt_safety: 0.2,
                max_overlap_ratio: 0.5,
                pairs_per_particle: None,
            },
            walls,
            bond: None,
            source_text: String::new(),
            pylon: None,
        }
    }

    fn particle(position: [f64; 3], radius: f64) -> ParticleInit {
        ParticleInit {
            position,
            radius,
            density: None,
            kind: 1,
            velocity: [0.0; 3],
            omega: [0.0; 3],
        }
    }

    /// FNV-1a over every bit of the particles.
    fn fingerprint(particles: &[ParticleInit]) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325_u64;
        for p in particles {
            let words = p
                .position
                .iter()
                .chain(&p.velocity)
                .chain(&p.omega)
                .map(|x| x.to_bits())
                .chain([
                    p.radius.to_bits(),
                    p.density.map_or(0, f64::to_bits),
                    u64::from(p.kind),
                ]);
            for w in words {
                for b in w.to_le_bytes() {
                    h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
        h
    }

    /// Brute-force check that no two spheres overlap, with minimum images on periodic axes.
    fn assert_no_overlap(
        particles: &[ParticleInit],
        lo: [f64; 3],
        hi: [f64; 3],
        periodic: [bool; 3],
    ) {
        for (i, a) in particles.iter().enumerate() {
            for (j, b) in particles.iter().enumerate().skip(i + 1) {
                let mut d2 = 0.0;
                for k in 0..3 {
                    let mut d = (a.position[k] - b.position[k]).abs();
                    if periodic[k] {
                        d = d.min(hi[k] - lo[k] - d);
                    }
                    d2 += d * d;
                }
                let rr = a.radius + b.radius;
                assert!(d2 > rr * rr, "particles {} and {} overlap", i + 1, j + 1);
            }
        }
    }

    #[test]
    fn prng_reference_vectors() {
        // SplitMix64 reference outputs for seed 1234567.
        let mut sm = 1_234_567_u64;
        let got: Vec<u64> = (0..3).map(|_| splitmix64(&mut sm)).collect();
        assert_eq!(
            got,
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423
            ]
        );
        // xoshiro256** from state [1, 2, 3, 4].
        let mut r = Rng { s: [1, 2, 3, 4] };
        let got: Vec<u64> = (0..4).map(|_| r.next_u64()).collect();
        assert_eq!(got, [11_520, 0, 1_509_978_240, 1_215_971_899_390_074_240]);
    }

    #[test]
    fn portable_ln_matches_std() {
        let mut x = 1e-310_f64;
        while x < 1e300 {
            let (a, b) = (ln(x), x.ln());
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0),
                "ln({x}) = {a}, std {b}"
            );
            x *= 1.37;
        }
        for x in [
            1.0,
            0.5,
            2.0,
            std::f64::consts::SQRT_2,
            0.999_999,
            1.000_001,
            0.7,
        ] {
            assert!((ln(x) - x.ln()).abs() <= 2.0 * f64::EPSILON, "ln({x})");
        }
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn normal_has_right_moments() {
        let mut r = Rng::new(42);
        let n = 200_000;
        let (mut m1, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            m1 += z;
            m2 += z * z;
        }
        let mean = m1 / f64::from(n);
        let var = m2 / f64::from(n) - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "variance {var}");
    }

    #[test]
    fn generator_is_deterministic_ordered_and_non_overlapping() {
        let s = spec();
        let a = generate(&s).expect("generates");
        let b = generate(&s).expect("generates");
        assert_eq!(fingerprint(&a), fingerprint(&b));
        // 0.8 / 0.1008 -> 7 cells in x and y, 1.0 / 0.1008 -> 9 in z.
        assert_eq!(a.len(), 7 * 7 * 9);
        // Golden value: the same bits on every platform and every build.
        assert_eq!(
            fingerprint(&a),
            GOLDEN_BED_SMALL,
            "generator output changed"
        );
        let other = generate(&GenerateSpec {
            seed: 2,
            ..s.clone()
        })
        .expect("generates");
        assert_ne!(fingerprint(&a), fingerprint(&other));

        for p in &a {
            assert!((s.radius_min..=s.radius_max).contains(&p.radius));
            for k in 0..3 {
                assert!(p.position[k] - p.radius > s.lo[k] && p.position[k] + p.radius < s.hi[k]);
            }
            assert_eq!(
                (p.kind, p.density, p.velocity, p.omega),
                (1, None, [0.0; 3], [0.0; 3])
            );
        }
        assert_no_overlap(&a, s.lo, s.hi, [true; 3]);
        // Ordered by z layer, then y, then x.
        let cell = [0.8 / 7.0, 0.8 / 7.0, 1.0 / 9.0];
        let site = |p: &ParticleInit| {
            let c = |k: usize| ((p.position[k] - s.lo[k]) / cell[k]).floor();
            (c(2), c(1), c(0))
        };
        assert!(a.windows(2).all(|w| site(&w[0]) < site(&w[1])));
        let mean = a.iter().map(|p| p.radius).sum::<f64>() / a.len() as f64;
        assert!((mean - 0.040).abs() < 0.001, "mean radius {mean}");
    }

    /// Fingerprint of `generate(&spec())`; update only on a deliberate format change.
    const GOLDEN_BED_SMALL: u64 = 8_826_576_246_945_932_457;

    #[test]
    fn generator_count_takes_lowest_sites_first() {
        let s = spec();
        let all = generate(&s).expect("generates");
        let some = generate(&GenerateSpec {
            count: Some(60),
            ..s.clone()
        })
        .expect("generates");
        assert_eq!(some.len(), 60);
        assert_eq!(some[..], all[..60]);
        // A layer holds 49: the 60 lowest fill the first layer and start the second.
        assert!(some[..49].iter().all(|p| p.position[2] < 1.0 / 9.0));
        assert!(some[49..].iter().all(|p| p.position[2] > 1.0 / 9.0));
        let huge = generate(&GenerateSpec {
            count: Some(1_000_000),
            ..s
        })
        .expect("generates");
        assert_eq!(huge.len(), all.len());
    }

    #[test]
    fn generator_edge_cases() {
        let s = spec();
        let fixed = GenerateSpec {
            radius_std: 0.0,
            radius_mean: 0.04,
            ..s.clone()
        };
        assert!(generate(&fixed)
            .expect("generates")
            .iter()
            .all(|p| p.radius == 0.04));
        let narrow = GenerateSpec {
            radius_min: 0.04,
            radius_max: 0.04,
            ..s.clone()
        };
        assert!(generate(&narrow)
            .expect("generates")
            .iter()
            .all(|p| p.radius == 0.04));
        let wide = GenerateSpec {
            radius_min: 0.01,
            radius_max: 0.06,
            radius_std: 0.02,
            ..s.clone()
        };
        let w = generate(&wide).expect("generates");
        assert_no_overlap(&w, s.lo, s.hi, [true; 3]);
        let e = generate(&GenerateSpec {
            hi: [0.8, 0.05, 1.0],
            ..s.clone()
        })
        .expect_err("too thin");
        assert!(e.contains("along y holds no lattice cell"), "{e}");
        let e = generate(&GenerateSpec {
            hi: [1e4, 1e4, 1e4],
            ..s.clone()
        })
        .expect_err("too many");
        assert!(e.contains("would generate"), "{e}");
        generate(&GenerateSpec {
            hi: [1e4, 1e4, 1e4],
            count: Some(10),
            ..s.clone()
        })
        .expect("count caps a huge region");
        let e = generate(&GenerateSpec {
            radius_min: 0.05,
            ..s
        })
        .expect_err("min > max");
        assert!(e.contains("radius_min"), "{e}");
    }

    #[test]
    fn load_particles_generates_and_validates() {
        let scene = scene_with(
            ParticleSource::Generate(spec()),
            [true, true, false],
            Vec::new(),
        );
        let p = load_particles(&scene).expect("loads");
        assert_eq!(p.len(), 441);
        // A wall through the lattice: the generated particle behind it is named.
        let wall = WallSpec {
            point: [0.0, 0.0, 0.5],
            normal: [0.0, 0.0, -1.0],
            velocity: [0.0; 3],
        };
        let scene = scene_with(
            ParticleSource::Generate(spec()),
            [true, true, false],
            vec![wall],
        );
        let e = load_particles(&scene).expect_err("behind the wall").0;
        assert!(
            e.starts_with("t.toml: [particles.generate]: particle ")
                && e.contains("penetrates [[wall]] #1 by more than its radius"),
            "{e}"
        );
    }

    #[test]
    fn presets_generate_valid_packings() {
        for (name, _) in scene::presets() {
            let sc = scene::load(name).expect("preset");
            let p = load_particles(&sc).expect("preset particles");
            assert!(!p.is_empty(), "{name}");
        }
        let bed = scene::load("bed").expect("bed");
        let p = load_particles(&bed).expect("bed particles");
        assert_eq!(p.len(), 23 * 23 * 42);
    }

    #[test]
    fn validate_particles_messages() {
        let scene = scene_with(
            ParticleSource::Generate(spec()),
            [true, true, false],
            vec![WallSpec {
                point: [0.1, 0.0, 0.0],
                normal: [1.0, 0.0, 0.0],
                velocity: [0.0; 3],
            }],
        );
        // Periodic axes must not be checked; x is periodic here but the wall is only for the test.
        let ok = particle([0.5, 1.5, 0.5], 0.04);
        validate_particles(&scene, &[ok]).expect("periodic y may be outside");
        let cases: [(ParticleInit, &str); 7] = [
            (
                particle([0.5, 0.5, 0.5], 0.0),
                "t.toml: particle 2: radius must be > 0, found 0",
            ),
            (particle([0.5, 0.5, 0.5], -1.0), "radius must be > 0"),
            (particle([0.5, 0.5, f64::NAN], 0.04), "position"),
            (
                particle([0.5, 0.5, -0.01], 0.04),
                "t.toml: particle 2: penetrates the floor by more than its radius",
            ),
            (
                particle([0.5, 0.5, 1.2], 0.04),
                "outside the domain: z = 1.2 not in [0, 1]",
            ),
            (
                particle([0.05, 0.5, 0.5], 0.04),
                "penetrates [[wall]] #1 by more than its radius",
            ),
            (
                ParticleInit {
                    density: Some(0.0),
                    ..ok
                },
                "density must be > 0",
            ),
        ];
        for (p, msg) in cases {
            let e = validate_particles(&scene, &[ok, p]).expect_err(msg).0;
            assert!(e.contains(msg), "{e:?} lacks {msg:?}");
            assert!(e.starts_with("t.toml: particle 2: "), "{e}");
        }
        let e = validate_particles(&scene, &[ParticleInit { kind: 0, ..ok }])
            .expect_err("type 0")
            .0;
        assert!(e.contains("atom type must be >= 1"), "{e}");
        let e = validate_particles(
            &scene,
            &[ParticleInit {
                velocity: [f64::INFINITY, 0.0, 0.0],
                ..ok
            }],
        )
        .expect_err("inf")
        .0;
        assert!(e.contains("velocity"), "{e}");
        let e = validate_particles(&scene, &[]).expect_err("empty").0;
        assert_eq!(e, "t.toml: no particles");
        // Non-periodic x: outside is an error.
        let scene = scene_with(
            ParticleSource::Generate(spec()),
            [false, true, false],
            Vec::new(),
        );
        let e = validate_particles(&scene, &[particle([-0.1, 0.5, 0.5], 0.04)])
            .expect_err("x")
            .0;
        assert!(
            e.contains("outside the domain: x = -0.1 not in [0, 0.8]"),
            "{e}"
        );
    }

    #[test]
    fn csv_reads_columns_by_name() {
        let text = "# comment\n\nr , z,y,x,vx,vy,vz,type,density\n0.04,0.5,0.4,0.3,1,2,3,2,450\n\n# more\n0.03,0.6,0.5,0.4,0,0,-1,1,500\n";
        let (p, lines) = parse_csv(text, "p.csv", 0).expect("parses");
        assert_eq!(lines, [4, 7]);
        assert_eq!(
            p[0],
            ParticleInit {
                position: [0.3, 0.4, 0.5],
                radius: 0.04,
                density: Some(450.0),
                kind: 2,
                velocity: [1.0, 2.0, 3.0],
                omega: [0.0; 3],
            }
        );
        assert_eq!(p[1].velocity, [0.0, 0.0, -1.0]);
        let (p, _) = parse_csv("x,y,z,r,wx,wy,wz\r\n1,2,3,0.1,4,5,6\r\n", "p.csv", 0).expect("crlf");
        assert_eq!(
            (p[0].omega, p[0].density, p[0].kind),
            ([4.0, 5.0, 6.0], None, 1)
        );
    }

    #[test]
    fn csv_errors_name_line_and_column() {
        let cases = [
            ("", "p.csv: empty file"),
            (
                "0.1,0.2,0.3,0.04\n",
                "p.csv: line 1: unknown column '0.1' (the first line must be a header",
            ),
            ("x,y,z\n", "p.csv: line 1: header lacks column 'r'"),
            ("x,y,z,r,x\n", "p.csv: line 1: duplicate column 'x'"),
            (
                "x,y,z,r,vx\n",
                "p.csv: line 1: columns vx,vy,vz must be given together",
            ),
            ("x,y,z,r,radius\n", "p.csv: line 1: unknown column 'radius'"),
            (
                "x,y,z,r\n1,2,3,0.1\n1,2,3\n",
                "p.csv: line 3: expected 4 fields, found 3",
            ),
            (
                "x,y,z,r\n# c\n1,2,abc,0.1\n",
                "p.csv: line 3: column 'z': not a number: 'abc'",
            ),
            (
                "x,y,z,r\n1,2,3,inf\n",
                "p.csv: line 2: column 'r': not finite: 'inf'",
            ),
            (
                "x,y,z,r,type\n1,2,3,0.1,0\n",
                "p.csv: line 2: column 'type': not an atom type",
            ),
            (
                "x,y,z,r,type\n1,2,3,0.1,1.5\n",
                "p.csv: line 2: column 'type'",
            ),
            (
                "x,y,z,r,density\n1,2,3,0.1,\n",
                "p.csv: line 2: column 'density': not a number: ''",
            ),
        ];
        for (text, msg) in cases {
            let e = parse_csv(text, "p.csv", 0).expect_err(msg).0;
            assert!(e.starts_with(msg), "{e:?} does not start with {msg:?}");
            assert!(!e.contains('\n'));
        }
    }

    const LAMMPS: &str =
        "LAMMPS data file via write_data, version 2 Aug 2023, timestep = 5000, units = si

3 atoms
2 atom types

0 2.4 xlo xhi
0 2.4 ylo yhi
0 4.27 zlo zhi

Atoms # sphere

3 1 0.08 500 1.0 1.1 0.04 0 0 0
1 2 0.09 510 0.2 0.3 0.045 1 -1 0
2 1 0.07 500 0.5 0.6 0.5 0 0 0

Velocities

2 0.1 0.2 0.3 0.4 0.5 0.6
1 -1 0 0 0 0 1e-3
3 0 0 -0.5 0 0 0
";

    #[test]
    fn lammps_reads_atoms_and_velocities_sorted_by_id() {
        let (p, labels) = parse_lammps_data(LAMMPS, "bed.data").expect("parses");
        assert_eq!(labels, [(1, 13), (2, 14), (3, 12)]);
        assert_eq!(
            p[0],
            ParticleInit {
                position: [0.2, 0.3, 0.045],
                radius: 0.045,
                density: Some(510.0),
                kind: 2,
                velocity: [-1.0, 0.0, 0.0],
                omega: [0.0, 0.0, 1e-3],
            }
        );
        assert_eq!(p[1].velocity, [0.1, 0.2, 0.3]);
        assert_eq!(p[1].omega, [0.4, 0.5, 0.6]);
        assert_eq!(p[2].velocity, [0.0, 0.0, -0.5]);
        // LIGGGHTS style: no image flags, granular comment, Masses/Pair Coeffs skipped.
        let liggghts =
            "title\n2 atoms\n1 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n0 0 0 xy xz yz\n\
                        Masses\n\n1 1\n\nPair Coeffs # gran\n\n1 1\n\nAtoms # granular\n\n\
                        2 1 0.1 500 0.5 0.5 0.5\n1 1 0.1 500 0.2 0.2 0.2 # comment\n";
        let (p, _) = parse_lammps_data(liggghts, "g.data").expect("parses");
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].position, [0.2, 0.2, 0.2]);
        assert_eq!(p[0].velocity, [0.0; 3]);
    }

    #[test]
    fn lammps_errors_name_lines() {
        let edit = |from: &str, to: &str| {
            assert!(LAMMPS.contains(from), "test bug: {from}");
            LAMMPS.replacen(from, to, 1)
        };
        let cases = [
            (edit("3 atoms", "4 atoms"), "bed.data: the header says 4 atoms but the Atoms section has 3"),
            (edit("3 atoms", "3.5 atoms"), "bed.data: line 3: atom count is not an integer: '3.5'"),
            (edit("0 2.4 ylo", "3 2.4 ylo"), "bed.data: line 7: box bound ylo = 3 is not below yhi = 2.4"),
            (edit("Atoms # sphere", "Atoms # atomic"), "bed.data: line 10: Atoms style 'atomic' is not supported"),
            (edit("3 1 0.08 500 1.0 1.1 0.04 0 0 0", "3 1 0.08 500 1.0 1.1"), "bed.data: line 12: expected 7 or 10 columns"),
            (edit("3 1 0.08 500 1.0 1.1 0.04", "3 1 0.08 500 1.0 1.1 z"), "bed.data: line 12: column 'z': not a number: 'z'"),
            (edit("3 1 0.08 500 1.0 1.1 0.04 0 0 0", "3 1 0.08 500 1.0 1.1 0.04 0 0.5 0"), "bed.data: line 12: column 'iy': not an image flag"),
            (edit("3 1 0.08", "3 3 0.08"), "bed.data: line 12: column 'type': type 3 exceeds the header's 2 atom types"),
            (edit("3 1 0.08", "0 1 0.08"), "bed.data: line 12: column 'id': not an atom id"),
            (edit("2 1 0.07", "1 1 0.07"), "bed.data: line 14: atom id 1 appears twice (first on line 13)"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "2 0.1 0.2 0.3"), "bed.data: line 18: expected 7 columns (id vx vy vz wx wy wz), found 4"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "2 0.1 0.2 0.3 0.4 0.5 nan"), "bed.data: line 18: column 'wz': not finite"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "7 0.1 0.2 0.3 0.4 0.5 0.6"), "bed.data: line 18: velocity for atom id 7, which is not in the Atoms section"),
            (edit("2 0.1 0.2 0.3 0.4 0.5 0.6", "1 0.1 0.2 0.3 0.4 0.5 0.6"), "bed.data: line 19: velocity of atom id 1 given twice (first on line 18)"),
            (edit("3 0 0 -0.5 0 0 0\n", ""), "bed.data: the Velocities section has 2 lines for 3 atoms"),
            (edit("Velocities", "Velocity"), "bed.data: line 16: unknown section or header line 'Velocity'"),
            (edit("Atoms # sphere", "Bonds"), "bed.data: no Atoms section"),
            (edit("2 1 0.07", "\nAtoms\n\n2 1 0.07"), "bed.data: line 15: second Atoms section"),
            ("x,y,z,r\n0.1,0.2,0.3,0.04\n".to_owned(), "bed.data: no Atoms section (is this a LAMMPS data file? CSV files need the .csv extension)"),
            ("t\n0 1 xlo xhi\n0.5 0 0 xy xz yz\n".to_owned(), "bed.data: line 3: triclinic boxes are not supported"),
        ];
        for (text, msg) in cases {
            let e = parse_lammps_data(&text, "bed.data").expect_err(msg).0;
            assert!(e.starts_with(msg), "{e:?} does not start with {msg:?}");
            assert!(!e.contains('\n'));
        }
    }

    #[test]
    fn lammps_round_trip_is_bit_exact() {
        let mut p = generate(&GenerateSpec {
            count: Some(50),
            ..spec()
        })
        .expect("generates");
        let mut r = Rng::new(9);
        for (i, q) in p.iter_mut().enumerate() {
            q.density = Some(400.0 + 200.0 * r.uniform());
            q.kind = [1, 2, 3][i % 3];
            q.velocity = [r.normal(), r.normal(), -r.uniform()];
            q.omega = [r.normal() * 1e-7, r.normal() * 1e20, 0.0];
        }
        p[0].velocity = [-0.0, 1e-300, 5e-324];
        p[1].position = [1.234_567_890_123_456_7e-17, 0.1 + 0.2, 1.0 / 3.0];
        p[2].radius = 0.048 * (1.0 - f64::EPSILON);
        let domain = DomainSpec {
            lo: [0.0, -0.1, 0.0],
            hi: [0.8, 0.8, 1.0],
            periodic: [true; 3],
            floor: false,
        };
        let dir = temp_dir("roundtrip");
        let file = dir.join("state.data");
        write_lammps_data(&file, &domain, &p).expect("writes");
        let (back, _) = read_packing(&file).expect("reads back");
        assert_eq!(back.len(), p.len());
        assert_eq!(fingerprint(&back), fingerprint(&p));
        assert_eq!(back[0].velocity[0].to_bits(), (-0.0_f64).to_bits());
        let text = std::fs::read_to_string(&file).expect("read");
        assert!(text.contains("\n50 atoms\n3 atom types\n"), "{text}");
        assert!(
            text.contains("\n0 0.8 xlo xhi\n-0.1 0.8 ylo yhi\n"),
            "{text}"
        );
        assert!(text.contains("Atoms # sphere") && text.contains("\nVelocities\n"));

        // Particles without density or with type 0 cannot be written.
        let e =
            write_lammps_data(&file, &domain, &[particle([0.1; 3], 0.04)]).expect_err("no density");
        assert!(e.to_string().contains("particle 1: no density"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn packing_files_load_through_the_scene() {
        let dir = temp_dir("files");
        std::fs::write(dir.join("bed.data"), LAMMPS).expect("write");
        std::fs::write(dir.join("p.CSV"), "x,y,z,r\n1,1,1,0.04\n1,1,-3,0.04\n").expect("write");
        let scene_text = |packing: &str| {
            format!(
                "[domain]\nlo = [0, 0, 0]\nhi = [2.4, 2.4, 4.27]\nperiodic = [true, true, false]\nfloor = true\n\
                 [particles]\npacking = '{packing}'\n[contact]\nlaw = 'hooke'\nkn = 1\ngamma_n = 0\nmu = 0.5\n[run]\ndt = 1e-4\n"
            )
        };
        let scene = parse(&scene_text("bed.data"), "s.toml", &dir).expect("scene");
        let p = load_particles(&scene).expect("particles");
        assert_eq!(p.len(), 3);
        assert_eq!(p[2].velocity, [0.0, 0.0, -0.5]);
        let scene = parse(&scene_text("p.CSV"), "s.toml", &dir).expect("scene");
        let e = load_particles(&scene).expect_err("below the floor").0;
        let csv = dir.join("p.CSV").display().to_string();
        assert!(
            e.starts_with(&format!("{csv}: line 3: penetrates the floor")),
            "{e}"
        );
        // A LAMMPS particle is named by atom id and line.
        std::fs::write(
            dir.join("bed.data"),
            LAMMPS.replace("1 2 0.09 510 0.2 0.3 0.045", "1 2 0 510 0.2 0.3 0.045"),
        )
        .expect("write");
        let scene = parse(&scene_text("bed.data"), "s.toml", &dir).expect("scene");
        let e = load_particles(&scene).expect_err("zero diameter").0;
        let data = dir.join("bed.data").display().to_string();
        assert_eq!(
            e,
            format!("{data}: atom 1 (line 13): radius must be > 0, found 0")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
