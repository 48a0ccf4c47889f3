//! The LAMMPS/LIGGGHTS data file: read (`atom_style sphere` or `granular`) and written.

use super::{parse_f64, parse_type, ValueError, AXES};
use crate::scene::{DomainSpec, ParticleInit, SceneError};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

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
pub(super) fn parse_lammps_data(
    text: &str,
    name: &str,
) -> Result<(Vec<ParticleInit>, AtomLabels), SceneError> {
    let err = |line: usize, msg: String| SceneError(format!("{name}: line {line}: {msg}"));
    let mut reader = DataReader::default();
    // The first line is a title, always skipped (as LAMMPS does).
    for (i, raw) in text.lines().enumerate().skip(1) {
        reader
            .line(i + 1, raw)
            .map_err(|m| err(i + 1, m.to_string()))?;
    }
    reader.finish(name)
}

/// What is wrong with one line of a LAMMPS data file (displayed without the file and the
/// line, which the caller puts in front).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LineError {
    /// A value of a column.
    Column {
        /// The column, as the format names it.
        column: &'static str,
        /// What is wrong with it.
        why: ValueError,
    },
    /// A box bound of the header (`xlo`, …).
    Bound {
        /// The bound's name.
        bound: String,
        /// What is wrong with it.
        why: ValueError,
    },
    /// A tilt factor of the header.
    Tilt(ValueError),
    /// Another number of columns than the section has.
    Columns {
        /// The columns the section takes, in words.
        expected: &'static str,
        /// The columns found.
        found: usize,
    },
    /// An atom id that is not an integer ≥ 1.
    Id(String),
    /// A type above the header's `atom types`.
    TypeAbove {
        /// The type.
        kind: u32,
        /// The header's count.
        types: u32,
    },
    /// An image flag that is not an integer.
    ImageFlag {
        /// The column.
        column: &'static str,
        /// Its text.
        value: String,
    },
    /// An atom id given twice.
    DuplicateAtom {
        /// The id.
        id: u64,
        /// The line it was first given on.
        first: usize,
    },
    /// A velocity given twice.
    DuplicateVelocity {
        /// The atom id.
        id: u64,
        /// The line it was first given on.
        first: usize,
    },
    /// A second `Atoms` or `Velocities` section.
    SecondSection(&'static str),
    /// An atom style other than sphere or granular.
    AtomStyle(String),
    /// A line that is neither a section nor a header line.
    UnknownSection(String),
    /// A header count that is not an integer.
    Count {
        /// `atom count` or `atom type count`.
        what: &'static str,
        /// Its text.
        value: String,
    },
    /// A box whose lower bound is not below its upper.
    BoxOrder {
        /// The lower bound's name.
        lo_name: String,
        /// The lower bound.
        lo: String,
        /// The upper bound's name.
        hi_name: String,
        /// The upper bound.
        hi: String,
    },
    /// A tilted box.
    Triclinic,
}

impl std::fmt::Display for LineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LineError::Column { column, why } => write!(f, "column '{column}': {why}"),
            LineError::Bound { bound, why } => write!(f, "{bound}: {why}"),
            LineError::Tilt(why) => write!(f, "{why}"),
            LineError::Columns { expected, found } => {
                write!(f, "expected {expected}, found {found}")
            }
            LineError::Id(s) => write!(f, "column 'id': not an atom id (an integer >= 1): '{s}'"),
            LineError::TypeAbove { kind, types } => write!(
                f,
                "column 'type': type {kind} exceeds the header's {types} atom types"
            ),
            LineError::ImageFlag { column, value } => write!(
                f,
                "column '{column}': not an image flag (an integer): '{value}'"
            ),
            LineError::DuplicateAtom { id, first } => {
                write!(f, "atom id {id} appears twice (first on line {first})")
            }
            LineError::DuplicateVelocity { id, first } => write!(
                f,
                "velocity of atom id {id} given twice (first on line {first})"
            ),
            LineError::SecondSection(name) => write!(f, "second {name} section"),
            LineError::AtomStyle(style) => write!(
                f,
                "Atoms style '{style}' is not supported (need atom_style sphere or granular)"
            ),
            LineError::UnknownSection(k) => write!(f, "unknown section or header line '{k}'"),
            LineError::Count { what, value } => write!(f, "{what} is not an integer: '{value}'"),
            LineError::BoxOrder {
                lo_name,
                lo,
                hi_name,
                hi,
            } => write!(
                f,
                "box bound {lo_name} = {lo} is not below {hi_name} = {hi}"
            ),
            LineError::Triclinic => {
                f.write_str("triclinic boxes are not supported (non-zero tilt)")
            }
        }
    }
}

impl std::error::Error for LineError {}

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
    /// One line (after the title).
    fn line(&mut self, ln: usize, raw: &str) -> Result<(), LineError> {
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
                    return Err(LineError::DuplicateAtom { id, first: *first });
                }
                self.atoms.insert(id, (ln, p));
                Ok(())
            }
            Part::Velocities => {
                let (id, v) = parse_velocity_line(&tokens)?;
                if let Some((first, _)) = self.velocities.get(&id) {
                    return Err(LineError::DuplicateVelocity { id, first: *first });
                }
                self.velocities.insert(id, (ln, v));
                Ok(())
            }
        }
    }

    /// A section header line such as `Atoms # sphere`.
    fn section(&mut self, keyword: &str, comment: &str) -> Result<(), LineError> {
        self.part = match keyword {
            "Atoms" => {
                if self.seen_atoms {
                    return Err(LineError::SecondSection("Atoms"));
                }
                if !comment.is_empty() && comment != "sphere" && comment != "granular" {
                    return Err(LineError::AtomStyle(comment.to_owned()));
                }
                self.seen_atoms = true;
                Part::Atoms
            }
            "Velocities" => {
                if self.seen_velocities {
                    return Err(LineError::SecondSection("Velocities"));
                }
                self.seen_velocities = true;
                Part::Velocities
            }
            k if SKIPPED_SECTIONS.contains(&k) => Part::Skip,
            _ => return Err(LineError::UnknownSection(keyword.to_owned())),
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
fn parse_velocity_line(tokens: &[&str]) -> Result<(u64, [f64; 6]), LineError> {
    if tokens.len() != VELOCITY_COLUMNS.len() {
        return Err(LineError::Columns {
            expected: "7 columns (id vx vy vz wx wy wz)",
            found: tokens.len(),
        });
    }
    let id = parse_id(tokens[0])?;
    let mut v = [0.0; 6];
    for (k, slot) in v.iter_mut().enumerate() {
        *slot = parse_f64(tokens[k + 1]).map_err(|why| LineError::Column {
            column: VELOCITY_COLUMNS[k + 1],
            why,
        })?;
    }
    Ok((id, v))
}

fn parse_id(s: &str) -> Result<u64, LineError> {
    match s.parse::<u64>() {
        Ok(id) if id >= 1 => Ok(id),
        _ => Err(LineError::Id(s.to_owned())),
    }
}

/// One numeric header line; unknown header lines (bonds, extra per atom...) are ignored.
fn parse_header_line(
    tokens: &[&str],
    n_atoms: &mut Option<u64>,
    n_types: &mut Option<u32>,
) -> Result<(), LineError> {
    match tokens {
        [n, "atoms"] => {
            *n_atoms = Some(n.parse().map_err(|_| LineError::Count {
                what: "atom count",
                value: (*n).to_owned(),
            })?);
        }
        [n, "atom", "types"] => {
            *n_types = Some(n.parse().map_err(|_| LineError::Count {
                what: "atom type count",
                value: (*n).to_owned(),
            })?);
        }
        [lo, hi, a, b] if a.ends_with("lo") && b.ends_with("hi") && a.len() == 3 => {
            let bound = |name: &str, why| LineError::Bound {
                bound: name.to_owned(),
                why,
            };
            let lo = parse_f64(lo).map_err(|why| bound(a, why))?;
            let hi = parse_f64(hi).map_err(|why| bound(b, why))?;
            if lo >= hi {
                return Err(LineError::BoxOrder {
                    lo_name: (*a).to_owned(),
                    lo: lo.to_string(),
                    hi_name: (*b).to_owned(),
                    hi: hi.to_string(),
                });
            }
        }
        [xy, xz, yz, "xy", "xz", "yz"] => {
            for t in [xy, xz, yz] {
                if parse_f64(t).map_err(LineError::Tilt)? != 0.0 {
                    return Err(LineError::Triclinic);
                }
            }
        }
        _ => {}
    }
    Ok(())
}

/// `id type diameter density x y z [ix iy iz]`.
fn parse_atom_line(
    tokens: &[&str],
    n_types: Option<u32>,
) -> Result<(u64, ParticleInit), LineError> {
    if tokens.len() != 7 && tokens.len() != 10 {
        return Err(LineError::Columns {
            expected: "7 or 10 columns (id type diameter density x y z [ix iy iz])",
            found: tokens.len(),
        });
    }
    let id = parse_id(tokens[0])?;
    let kind = parse_type(tokens[1]).map_err(|why| LineError::Column {
        column: "type",
        why,
    })?;
    if let Some(n) = n_types {
        if kind > n {
            return Err(LineError::TypeAbove { kind, types: n });
        }
    }
    let num = |k: usize| {
        parse_f64(tokens[k]).map_err(|why| LineError::Column {
            column: ATOM_COLUMNS[k],
            why,
        })
    };
    let diameter = num(2)?;
    let density = num(3)?;
    let position = [num(4)?, num(5)?, num(6)?];
    for k in 7..tokens.len() {
        tokens[k].parse::<i64>().map_err(|_| LineError::ImageFlag {
            column: ATOM_COLUMNS[k],
            value: tokens[k].to_owned(),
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

/// A particle a LAMMPS data file cannot hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unwritable {
    /// Type 0 (LAMMPS types start at 1); the particle's 1-based index.
    TypeZero(usize),
    /// No density.
    NoDensity(usize),
    /// A non-finite value.
    NonFinite(usize),
    /// The text could not be formatted.
    Format,
}

impl std::fmt::Display for Unwritable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unwritable::TypeZero(n) => {
                write!(f, "particle {n}: atom type 0 (LAMMPS types start at 1)")
            }
            Unwritable::NoDensity(n) => write!(
                f,
                "particle {n}: no density (fill it from the scene before writing)"
            ),
            Unwritable::NonFinite(n) => write!(f, "particle {n}: non-finite value"),
            Unwritable::Format => write!(f, "{}", std::fmt::Error),
        }
    }
}

impl std::error::Error for Unwritable {}

fn format_lammps_data(
    domain: &DomainSpec,
    particles: &[ParticleInit],
) -> Result<String, Unwritable> {
    let mut types = 1;
    for (i, p) in particles.iter().enumerate() {
        let n = i + 1;
        if p.kind == 0 {
            return Err(Unwritable::TypeZero(n));
        }
        let Some(rho) = p.density else {
            return Err(Unwritable::NoDensity(n));
        };
        let scalars = [p.radius, rho];
        let mut all = p
            .position
            .iter()
            .chain(&p.velocity)
            .chain(&p.omega)
            .chain(&scalars);
        if !all.all(|c| c.is_finite()) {
            return Err(Unwritable::NonFinite(n));
        }
        types = types.max(p.kind);
    }
    build_lammps_text(domain, particles, types).map_err(|_| Unwritable::Format)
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
