//! From a resolved scene to the kernel's parameters and particles.

use crate::scene::{BondReform, ContactSpec, OverlapSpec, ParticleInit, Scene};
use sionne_kernel::{
    heapless, Bond, Capacity, Cause, ContactLaw, Domain, Error, OverlapPolicy, Params, Real,
    Reform, Sphere, Wall,
};

/// What the kernel needs to run a scene.
pub struct Built {
    /// Step parameters.
    pub params: Params,
    /// Initial particles, in id order.
    pub spheres: Vec<Sphere>,
    /// Storage capacities sized to the scene.
    pub capacity: Capacity,
}

/// Why a scene cannot be converted for the kernel; one line naming the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum BuildError {
    /// The floor and the `[[walls]]` pass the kernel's wall table.
    TooManyWalls {
        /// The scene (file path or `preset:NAME`).
        origin: String,
    },
    /// The storage would not fit in this machine's memory (boxed: the largest variant).
    OutOfMemory(Box<OutOfMemory>),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::TooManyWalls { origin } => {
                write!(f, "{origin}: more than {} walls", sionne_kernel::MAX_WALLS)
            }
            BuildError::OutOfMemory(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for BuildError {}

impl From<OutOfMemory> for BuildError {
    fn from(e: OutOfMemory) -> Self {
        BuildError::OutOfMemory(Box::new(e))
    }
}

impl From<BuildError> for crate::error::Error {
    fn from(e: BuildError) -> Self {
        crate::error::Error::Layer(Box::new(e))
    }
}

/// Convert a scene and its particles for the kernel.
///
/// # Errors
///
/// [`BuildError`]: more walls than the kernel holds, or storage beyond the memory.
pub fn build(scene: &Scene, particles: &[ParticleInit]) -> Result<Built, BuildError> {
    let r3 = |a: [f64; 3]| a.map(|c| c as Real);
    let contact = match scene.contact {
        ContactSpec::Hooke {
            kn,
            kt,
            gamma_n,
            gamma_t,
            mu,
        } => ContactLaw::Hooke {
            kn: kn as Real,
            kt: kt as Real,
            gamma_n: gamma_n as Real,
            gamma_t: gamma_t as Real,
            mu: mu as Real,
        },
        ContactSpec::Linear {
            modulus,
            stiffness_ratio,
            damping_normal,
            damping_shear,
            mu,
        } => ContactLaw::Linear {
            modulus: modulus as Real,
            stiffness_ratio: stiffness_ratio as Real,
            damping_normal: damping_normal as Real,
            damping_shear: damping_shear as Real,
            mu: mu as Real,
        },
    };
    let mut walls = heapless::Vec::<Wall, { sionne_kernel::MAX_WALLS }>::new();
    let too_many = || BuildError::TooManyWalls {
        origin: scene.origin.clone(),
    };
    if scene.domain.floor {
        walls
            .push(Wall::floor(scene.domain.lo[2] as Real))
            .map_err(|_| too_many())?;
    }
    for w in &scene.walls {
        walls
            .push(Wall::plane(r3(w.point), r3(w.normal)).moving(r3(w.velocity)))
            .map_err(|_| too_many())?;
    }
    let mean_radius = if particles.is_empty() {
        0.04
    } else {
        particles.iter().map(|p| p.radius).sum::<f64>() / particles.len() as f64
    };
    let params = Params {
        dt: scene.run.dt as Real,
        gravity: r3(scene.run.gravity),
        contact,
        domain: Domain {
            lo: r3(scene.domain.lo),
            hi: r3(scene.domain.hi),
            periodic: scene.domain.periodic,
        },
        skin: (scene.run.skin_ratio * mean_radius) as Real,
        dt_safety: scene.run.dt_safety as Real,
        max_overlap_ratio: scene.run.max_overlap_ratio as Real,
        overlap: match scene.run.overlap {
            OverlapSpec::Stop => OverlapPolicy::Stop,
            OverlapSpec::Measure => OverlapPolicy::Measure,
        },
        walls,
        forcing: None,
        ramp_time: 0.0,
        bond: scene.bond.as_ref().map(|b| Bond {
            modulus: b.modulus.map(|e| e as Real),
            stiffness_ratio: b.stiffness_ratio.map(|k| k as Real),
            radius_multiplier: b.radius_multiplier as Real,
            moment_factor: b.moment_factor as Real,
            tensile_strength: b.tensile_strength as Real,
            cohesion: b.cohesion as Real,
            friction_angle: b.friction_angle_deg.to_radians() as Real,
            reform: match b.reform {
                BondReform::AfterSeparation => Reform::AfterSeparation,
                BondReform::Never => Reform::Never,
            },
            walls: b.walls,
        }),
    };
    let spheres = particles
        .iter()
        .map(|p| Sphere {
            position: r3(p.position),
            velocity: r3(p.velocity),
            omega: r3(p.omega),
            radius: p.radius as Real,
            density: p.density.unwrap_or(scene.particles.density) as Real,
            fixed: scene.particles.fixed_types.contains(&p.kind),
        })
        .collect();
    let r_max = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    let capacity = capacity(
        scene,
        particles.len(),
        params.walls.len(),
        r_max,
        mean_radius,
    );
    check_memory(
        scene,
        capacity,
        particles.len(),
        0,
        "the kernel's storage and the particle lists",
    )?;
    Ok(Built {
        params,
        spheres,
        capacity,
    })
}

/// The limits a scene's `[run]` keys are checked against (defined with those checks).
pub use crate::scene::{MAX_PAIRS_PER_PARTICLE, MAX_SKIN_RATIO};

/// The storage capacities of `scene` for `particles` particles (largest radius `r_max` and
/// mean radius `mean_radius`, m; `r_max = 0` when not known yet: the grid then gets the
/// default cells) touching `walls` walls. First guesses: a run grows the tables a list
/// build finds too small ([`crate::arena::Stage`]).
#[must_use]
pub fn capacity(
    scene: &Scene,
    particles: usize,
    walls: usize,
    r_max: f64,
    mean_radius: f64,
) -> Capacity {
    // A trillion particles is beyond any machine's memory already; the clamp keeps the
    // arithmetic below exact (the estimate is then refused, never wrapped).
    let particles = particles.min(1 << 40);
    let floor = match scene.run.pairs_per_particle {
        Some(k) => particles
            .saturating_mul(usize::try_from(k).unwrap_or(usize::MAX))
            .saturating_add(64),
        None => 0,
    };
    let bonds = scene.bond.is_some();
    let mut capacity = first_guess(particles, walls, scene.run.skin_ratio, bonds, floor);
    if r_max > 0.0 {
        // The grid spans the domain's periodic axes and at most the domain on the others.
        let skin = (scene.run.skin_ratio * mean_radius) as Real;
        let cutoff = 2.0 * r_max + f64::from(skin);
        let cells: f64 = (0..3)
            .map(|a| ((scene.domain.hi[a] - scene.domain.lo[a]) / cutoff).floor() + 1.0)
            .product();
        capacity.cells = capacity.cells.max(cells.min(1e9) as usize);
    }
    capacity
}

/// The first guess of every table for `particles` touching `walls` walls with a neighbour
/// skin of `skin_ratio` mean radii, with or without `bonds`, at least `floor` pair slots;
/// the grid's cells are [`Capacity::for_particles`]'s.
#[must_use]
pub fn first_guess(
    particles: usize,
    walls: usize,
    skin_ratio: f64,
    bonds: bool,
    floor: usize,
) -> Capacity {
    let pairs = pair_capacity(particles, skin_ratio, bonds, floor);
    Capacity {
        pairs,
        histories: history_capacity(pairs),
        wall_contacts: wall_capacity(particles),
        bonds,
        // No scene applies a constant load to a particle.
        loads: false,
        // The cross pairs' outputs: none on one thread; on more, the first step finds how
        // many its cut needs and the run grows them, with the transpose index their
        // ranges need ([`crate::driver::drive`]).
        cross_pairs: 0,
        transpose_index: false,
        ..Capacity::for_particles(particles, walls)
    }
}

/// The host's own bytes per particle beside the kernel's storage: the list read or
/// generated (and, for a pylon scene, the settled and the placed copies), the labels
/// naming each particle's file line, and the kernel's spheres built from it.
#[must_use]
pub fn host_bytes_per_particle(scene: &Scene) -> u64 {
    let init = std::mem::size_of::<ParticleInit>() as u64;
    let lists = if scene.tiling.is_some() { 3 } else { 1 };
    lists * init + 16 + std::mem::size_of::<Sphere>() as u64
}

/// Bytes of memory this machine has available for a new allocation: `MemAvailable` of
/// `/proc/meminfo` (None where that cannot be read).
#[must_use]
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// A scene whose storage would not fit in the memory this machine has available.
#[derive(Clone, Debug, PartialEq)]
pub struct OutOfMemory {
    /// The scene (file path or `preset:NAME`).
    pub origin: String,
    /// Particles counted.
    pub particles: usize,
    /// Bytes the scene needs (saturated at `u64::MAX`).
    pub need: u64,
    /// Bytes available (`MemAvailable`), None where unknown.
    pub available: Option<u64>,
    /// Pair-table slots of the estimate.
    pub pairs: usize,
    /// Grid cells of the estimate.
    pub cells: usize,
    /// What was counted.
    pub what: &'static str,
    /// The scene keys that make it smaller.
    pub fewer: &'static str,
    /// The skin ratio, when a smaller one would help (above 1).
    pub skin_ratio: Option<f64>,
}

impl std::fmt::Display for OutOfMemory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let have = self.available.map_or_else(
            || "more than 64 bits can count".to_owned(),
            |a| format!("{} available (MemAvailable)", gigabytes(a)),
        );
        write!(
            f,
            "{}: {} particles need about {} of memory for {} ({} pair slots, {} grid cells), \
             but this machine has {have}: {}",
            self.origin,
            self.particles,
            gigabytes(self.need),
            self.what,
            self.pairs,
            self.cells,
            self.fewer
        )?;
        if let Some(skin) = self.skin_ratio {
            write!(
                f,
                ", or a smaller [run] skin_ratio (now {skin}: the pairs in reach grow with the \
                 cube of 2 + skin_ratio)"
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for OutOfMemory {}

impl From<OutOfMemory> for crate::scene::SceneError {
    fn from(e: OutOfMemory) -> Self {
        crate::scene::SceneError(e.to_string())
    }
}

/// Refuse a scene whose storage for `particles` particles (capacities `capacity`, plus
/// `extra` bytes such as a packing file's text) would not fit in the memory this machine
/// has available. `what` names what is counted.
///
/// # Errors
///
/// [`OutOfMemory`] (how much it needs, how much there is, which scene keys make it
/// smaller), when the estimate exceeds `MemAvailable` (or overflows 64 bits).
pub fn check_memory(
    scene: &Scene,
    capacity: Capacity,
    particles: usize,
    extra: u64,
    what: &'static str,
) -> Result<(), OutOfMemory> {
    let need = capacity
        .storage_bytes()
        .saturating_add((particles as u64).saturating_mul(host_bytes_per_particle(scene)))
        .saturating_add(extra);
    let available = available_memory();
    let fits = match available {
        Some(a) => need <= a,
        None => need < u64::MAX,
    };
    if fits {
        return Ok(());
    }
    let fewer = if scene.tiling.is_some() {
        "a smaller flow ([flow] length, width or height)"
    } else {
        match scene.particles.source {
            crate::scene::ParticleSource::Generate(_) => {
                "fewer particles ([particles.generate] count, or a smaller lo..hi region)"
            }
            crate::scene::ParticleSource::Packing(_) => {
                "a packing with fewer particles ([particles] packing)"
            }
        }
    };
    Err(OutOfMemory {
        origin: scene.origin.clone(),
        particles,
        need,
        available,
        pairs: capacity.pairs,
        cells: capacity.cells,
        what,
        fewer,
        skin_ratio: (scene.run.skin_ratio > 1.0).then_some(scene.run.skin_ratio),
    })
}

/// The scene key behind a kernel parameter name (`contact.kn` is `[contact] kn`), as the
/// user wrote it in the scene file.
#[must_use]
pub fn scene_key(field: &str) -> String {
    match field.split_once('.') {
        Some((table, key)) if !table.contains(' ') => format!("[{table}] {key}"),
        _ => field.to_owned(),
    }
}

/// A kernel refusal or stop of a plain scene as one line a user can act on: the scene
/// file, what happened, and the scene key to change.
#[must_use]
pub fn explain(scene: &Scene, particles: usize, err: &Error) -> String {
    format!("{}: {}", scene.origin, explain_detail(particles, err))
}

/// [`explain`] without the scene's name in front; `particles` sizes the advice on a
/// full table.
#[must_use]
pub fn explain_detail(particles: usize, err: &Error) -> String {
    match *err {
        Error::PairTableFull { needed, .. } => {
            let per = needed.div_ceil(particles.max(1));
            format!(
                "{needed} pairs in reach ({per} a particle), more than the contact table may \
                 grow to ({MAX_PAIRS_PER_PARTICLE} a particle): a smaller [run] skin_ratio, \
                 or fewer particles piled into one place"
            )
        }
        Error::GridFull { needed, capacity } => format!(
            "the neighbour grid needs {needed} cells, room for {capacity}: the particles \
             spread over more of the domain than expected: a smaller [domain] or a larger \
             [run] skin_ratio (coarser cells)"
        ),
        Error::WallTableFull { needed, capacity } => format!(
            "the wall-contact table is full: {needed} particle-wall pairs in reach, room \
             for {capacity}: fewer [[wall]] planes within reach of each particle"
        ),
        Error::PeriodicTooShort { axis, length, min } => {
            let a = ["x", "y", "z"][axis.min(2)];
            format!(
                "[domain] periodic axis {a} is {length:.4} m long, shorter than three neighbour \
                 cells ({min:.4} m: 3 x (2 x the largest radius + the skin)): lengthen [domain] \
                 lo..hi along {a} or lower [run] skin_ratio"
            )
        }
        Error::InvalidParameter { field } => {
            format!("{}: invalid value", scene_key(field))
        }
        Error::TimeStepTooLarge {
            dt,
            max_dt,
            dt_crit,
        } => format!(
            "[run] dt = {dt:.4e} s exceeds the stability bound {max_dt:.4e} s \
             ([run] dt_safety x the critical step {dt_crit:.4e} s): lower [run] dt"
        ),
        Error::Unstable {
            step,
            particle,
            cause,
        } => {
            let fix = match cause {
                Cause::NonFinite | Cause::TooFast => "lower [run] dt or raise [run] skin_ratio",
                Cause::Overlap => {
                    "stiffen the contact ([contact] kn or modulus), lower [run] dt, or allow \
                     more with [run] max_overlap_ratio"
                }
                Cause::Coincident | Cause::ThroughWall { .. } | Cause::ThroughPrism { .. } => {
                    "stiffen the contact ([contact] kn or modulus) or slow the particles: the \
                     state is no longer that of spheres touching"
                }
            };
            format!("unstable at step {step}, particle id {particle}: {cause}: {fix}")
        }
        ref other => other.to_string(),
    }
}

/// Bytes as gigabytes for a message ("12.3 GB").
fn gigabytes(bytes: u64) -> String {
    if bytes == u64::MAX {
        return "more than 18 EB".to_owned();
    }
    format!("{:.2} GB", bytes as f64 / 1e9)
}

/// Pair slots a cohesive run adds per particle for bonds stretched beyond the contact
/// reach (a particle's bonds are its few contacts; those stretched past the skin, fewer
/// still).
pub const STRETCHED_BONDS_PER_PARTICLE: usize = 1;

/// First guess of the pair-table capacity for `particles` with a neighbour skin of
/// `skin_ratio` mean radii, at least `floor`. The pairs in reach grow with the cube of the
/// reach 2r̄ + skin: a packing of solid fraction φ has φ·((2r̄ + skin)/r̄)³ neighbour
/// centres within it, half as many pairs per particle. The guess takes φ = 0.45, below
/// random close packing (0.64) because a settled granular bed lists fewer (measured at a
/// skin of one radius: 6.15 a particle on `mini-plug`, 0.71 of the φ = 0.64 count); a
/// bond stays listed beyond that reach until it breaks, so a cohesive run gets
/// [`STRETCHED_BONDS_PER_PARTICLE`] more.
#[must_use]
pub fn pair_capacity(particles: usize, skin_ratio: f64, bonds: bool, floor: usize) -> usize {
    let reach = 2.0 + skin_ratio.max(0.0);
    // `as` saturates: a skin beyond any limit gives usize::MAX, not a wrapped count.
    let per_particle = (0.5 * 0.45 * reach * reach * reach).ceil() as usize;
    let per_particle = if bonds {
        per_particle.saturating_add(STRETCHED_BONDS_PER_PARTICLE)
    } else {
        per_particle
    };
    floor.max(particles.saturating_mul(per_particle).saturating_add(64))
}

/// First guess of the history capacity for a pair table of `pairs` slots: the touching
/// and bonded pairs, a quarter to two fifths of the listed ones (measured at a skin of
/// one radius: 26 % on `mini-plug`, 40 % on the peer bed); a run that needs more grows it.
#[must_use]
pub fn history_capacity(pairs: usize) -> usize {
    pairs / 10 * 3 + 64
}

/// First guess of the wall-contact capacity for `particles`: an eighth of them within
/// reach of a wall (measured: 0.11 a particle at the end of `mini-plug`, its floor, end
/// walls and pylon); a run that needs more grows it.
#[must_use]
pub fn wall_capacity(particles: usize) -> usize {
    particles / 8 + 64
}

#[cfg(test)]
mod tests {
    use super::pair_capacity;

    #[test]
    fn pair_capacity_grows_with_the_skin() {
        // 7 (+64) a particle at a skin of one radius, 8 with bonds; at a skin of two radii
        // 15, near the 16.0 measured in reach of a settling pylon tile (5 061 particles,
        // 81 046 pairs): the run grows the table from there.
        assert_eq!(pair_capacity(1000, 1.0, false, 0), 7 * 1000 + 64);
        assert_eq!(pair_capacity(1000, 1.0, true, 0), 8 * 1000 + 64);
        assert_eq!(pair_capacity(5061, 2.0, false, 0), 15 * 5061 + 64);
        // A scene's `[run] pairs_per_particle` is a floor.
        assert_eq!(
            pair_capacity(1000, 0.4, false, 20 * 1000 + 64),
            20 * 1000 + 64
        );
    }
}
