//! The CSV packing: a header naming the columns, one particle a line.

use super::{parse_f64, parse_type};
use crate::scene::{ParticleInit, SceneError};

const CSV_COLUMNS: [&str; 12] = [
    "x", "y", "z", "r", "density", "type", "vx", "vy", "vz", "wx", "wy", "wz",
];

/// Parse CSV text; returns the particles and their 1-based line numbers.
pub(super) fn parse_csv(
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
