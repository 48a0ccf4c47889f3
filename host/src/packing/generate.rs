//! The seeded generator: a jittered simple-cubic lattice filling a box region.

use super::rng::Rng;
use super::AXES;
use crate::scene::{GenerateSpec, ParticleInit};

/// Gap between neighbouring lattice cells' largest spheres, as a fraction of `radius_max`.
const GAP_RATIO: f64 = 0.1;

/// Jitter amplitude as a fraction of the free room of a sphere in its cell.
const JITTER: f64 = 0.9;

/// Refuse to generate more particles than this (memory guard).
const MAX_GENERATED: usize = 20_000_000;

/// Rejection-sampling budget for one radius.
const MAX_RADIUS_TRIES: u32 = 100_000;

/// The generator's lattice: cells per axis, their size, and the particles it will place.
#[derive(Clone, Copy)]
pub(super) struct Lattice {
    /// Cells along x, y, z.
    pub(super) n: [usize; 3],
    /// Cell size along each axis, m.
    pub(super) cell: [f64; 3],
    /// Particles to place: every site, or `count` when fewer.
    pub(super) total: usize,
}

/// Why a generator cannot fill its region (displayed without the scene's prefix; each
/// message names the `[particles.generate]` key to change).
#[derive(Debug, Clone, PartialEq)]
pub enum GenerateError {
    /// Not 0 < `radius_min` ≤ `radius_max` (finite).
    RadiusBounds {
        /// `radius_min`, m.
        min: f64,
        /// `radius_max`, m.
        max: f64,
    },
    /// `radius_mean` outside the bounds.
    MeanOutside {
        /// `radius_mean`, m.
        mean: f64,
    },
    /// A negative or non-finite `radius_std`.
    Std {
        /// `radius_std`, m.
        std: f64,
    },
    /// The region holds no lattice cell along an axis.
    RegionTooSmall {
        /// The region's length along the axis, m.
        len: f64,
        /// The axis.
        axis: &'static str,
        /// The lattice pitch, m.
        pitch: f64,
    },
    /// More particles than a generated packing may hold (20 million).
    TooMany {
        /// The particles the region would hold.
        total: usize,
    },
    /// The truncation rejects almost every draw.
    Truncation {
        /// `radius_min`, m.
        min: f64,
        /// `radius_max`, m.
        max: f64,
        /// `radius_mean`, m.
        mean: f64,
        /// `radius_std`, m.
        std: f64,
    },
}

impl std::fmt::Display for GenerateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GenerateError::RadiusBounds { min, max } => write!(
                f,
                "radius_min, radius_max: need 0 < radius_min <= radius_max, found {min}, {max}"
            ),
            GenerateError::MeanOutside { mean } => write!(
                f,
                "radius_mean: must lie in [radius_min, radius_max], found {mean}"
            ),
            GenerateError::Std { std } => write!(f, "radius_std: must be >= 0, found {std}"),
            GenerateError::RegionTooSmall { len, axis, pitch } => write!(
                f,
                "region: {len} m along {axis} holds no lattice cell of {pitch} m \
                 (2·radius_max + gap)"
            ),
            GenerateError::TooMany { total } => write!(
                f,
                "region: would generate {total} particles (limit {MAX_GENERATED}); \
                 set count or shrink the region"
            ),
            GenerateError::Truncation {
                min,
                max,
                mean,
                std,
            } => write!(
                f,
                "radius_std: the truncation [{min}, {max}] rejects almost every draw of \
                 N({mean}, {std}²)"
            ),
        }
    }
}

impl std::error::Error for GenerateError {}

impl Lattice {
    /// The lattice of `spec` (see the module docs), checked against [`MAX_GENERATED`]
    /// before anything is allocated.
    // Lattice counts are checked against MAX_GENERATED before the casts.
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        clippy::cast_precision_loss
    )]
    pub(super) fn of(spec: &GenerateSpec) -> Result<Lattice, GenerateError> {
        let (rmin, rmax, mean, std) = (
            spec.radius_min,
            spec.radius_max,
            spec.radius_mean,
            spec.radius_std,
        );
        if !(rmin > 0.0 && rmin <= rmax && rmax.is_finite()) {
            return Err(GenerateError::RadiusBounds {
                min: rmin,
                max: rmax,
            });
        }
        if !(rmin <= mean && mean <= rmax) {
            return Err(GenerateError::MeanOutside { mean });
        }
        if !(std >= 0.0 && std.is_finite()) {
            return Err(GenerateError::Std { std });
        }
        let pitch = rmax * (2.0 + GAP_RATIO);
        let mut n = [0_usize; 3];
        let mut cell = [0.0; 3];
        for k in 0..3 {
            let len = spec.hi[k] - spec.lo[k];
            let m = (len / pitch).floor();
            if !(m >= 1.0 && len.is_finite()) {
                return Err(GenerateError::RegionTooSmall {
                    len,
                    axis: AXES[k],
                    pitch,
                });
            }
            // Larger counts are refused below anyway; this keeps the cast exact.
            n[k] = m.min(MAX_GENERATED as f64 + 1.0) as usize;
            cell[k] = len / m;
        }
        let sites = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
        let total = spec.count.map_or(sites, |c| c.min(sites));
        if total > MAX_GENERATED {
            return Err(GenerateError::TooMany { total });
        }
        Ok(Lattice { n, cell, total })
    }
}

/// Fill the generator's region with a jittered simple-cubic lattice (see the module
/// docs).
#[cfg(test)]
pub(super) fn generate(spec: &GenerateSpec) -> Result<Vec<ParticleInit>, GenerateError> {
    generate_on(spec, &Lattice::of(spec)?)
}

/// Place the particles of `spec` on its `lattice`.
#[allow(clippy::cast_precision_loss)]
pub(super) fn generate_on(
    spec: &GenerateSpec,
    lattice: &Lattice,
) -> Result<Vec<ParticleInit>, GenerateError> {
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
fn draw_radius(rng: &mut Rng, spec: &GenerateSpec) -> Result<f64, GenerateError> {
    if spec.radius_std <= 0.0 || spec.radius_min >= spec.radius_max {
        return Ok(spec.radius_mean.max(spec.radius_min).min(spec.radius_max));
    }
    for _ in 0..MAX_RADIUS_TRIES {
        let r = spec.radius_mean + spec.radius_std * rng.normal();
        if spec.radius_min <= r && r <= spec.radius_max {
            return Ok(r);
        }
    }
    Err(GenerateError::Truncation {
        min: spec.radius_min,
        max: spec.radius_max,
        mean: spec.radius_mean,
        std: spec.radius_std,
    })
}
