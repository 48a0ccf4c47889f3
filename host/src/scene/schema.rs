//! The scene schema: the resolved scene, every table as plain data.

use std::path::PathBuf;

/// A fully resolved scene: every default filled in, every path absolute.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Where the scene came from (file path or `preset:NAME`), for messages.
    pub origin: String,
    /// Simulation box.
    pub domain: DomainSpec,
    /// Where the particles come from.
    pub particles: ParticleSpec,
    /// Contact law between particles and between particles and walls.
    pub contact: ContactSpec,
    /// Integration settings.
    pub run: RunSpec,
    /// Extra planar walls (the floor is `domain.floor`).
    pub walls: Vec<WallSpec>,
    /// The parallel bond (cohesion), if `sigma_coh > 0`.
    pub bond: Option<BondSpec>,
    /// The original text of the scene (for recording as an attachment later).
    pub source_text: String,
    /// Set when the generated particles are one tile, settled and then copied across the
    /// domain (a scene with `[flow]`): what the memory estimates need to count; None for a
    /// plain scene, whose particles are placed as generated or read.
    pub tiling: Option<Tiling>,
}

/// Generated particles settled as one tile and copied across the domain, flowing past an
/// obstacle between end walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tiling {
    /// Copies of the tile placed across the domain.
    pub copies: usize,
}

/// Simulation box.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainSpec {
    /// Lower corner, m.
    pub lo: [f64; 3],
    /// Upper corner, m.
    pub hi: [f64; 3],
    /// Periodic axes (default none).
    pub periodic: [bool; 3],
    /// A frictional plane at z = lo.z with the contact law (default false).
    pub floor: bool,
}

/// Where particles come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ParticleSource {
    /// A packing file (CSV `x,y,z,r` or LAMMPS data), absolute path.
    Packing(PathBuf),
    /// A seeded generator.
    Generate(GenerateSpec),
}

/// Particle settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSpec {
    /// Source of the initial particles.
    pub source: ParticleSource,
    /// Particle density used when the packing has none, kg/m³ (default 500).
    pub density: f64,
    /// LAMMPS atom types whose particles are fixed (take part in contacts, never move).
    pub fixed_types: Vec<u32>,
}

/// Seeded particle generator: a jittered lattice filling a box region.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateSpec {
    /// PRNG seed (default 1).
    pub seed: u64,
    /// Region lower corner, m (default: domain lo).
    pub lo: [f64; 3],
    /// Region upper corner, m (default: domain hi).
    pub hi: [f64; 3],
    /// Mean radius, m (default 0.040).
    pub radius_mean: f64,
    /// Standard deviation of the radius, m (default 0.004).
    pub radius_std: f64,
    /// Lower truncation of the radius, m (default 0.032).
    pub radius_min: f64,
    /// Upper truncation of the radius, m (default 0.048).
    pub radius_max: f64,
    /// Maximum number of particles (default: as many as the lattice holds).
    pub count: Option<usize>,
}

/// Contact law.
#[derive(Debug, Clone, PartialEq)]
pub enum ContactSpec {
    /// LAMMPS `gran/hooke/history` semantics.
    Hooke {
        /// Normal stiffness, N/m.
        kn: f64,
        /// Tangential stiffness, N/m (default 2/7·kn, the LAMMPS `NULL`).
        kt: f64,
        /// Normal damping per unit effective mass, 1/s.
        gamma_n: f64,
        /// Tangential damping per unit effective mass, 1/s (default `gamma_n`/2, the
        /// LAMMPS `NULL`).
        gamma_t: f64,
        /// Coulomb friction coefficient, dimensionless.
        mu: f64,
    },
    /// PFC-style linear contact from an effective modulus.
    Linear {
        /// Effective modulus E*, Pa (kn = E*·π·min(R)²/(R1+R2)).
        modulus: f64,
        /// Normal-to-shear stiffness ratio κ, dimensionless (default 2.5).
        stiffness_ratio: f64,
        /// Normal critical-damping ratio `β_n`, dimensionless (default 0.1).
        damping_normal: f64,
        /// Shear critical-damping ratio `β_s`, dimensionless (default 0.1).
        damping_shear: f64,
        /// Coulomb friction coefficient, dimensionless.
        mu: f64,
    },
}

/// When a broken bond may form again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BondReform {
    /// After the pair has separated and touched again (default).
    AfterSeparation,
    /// Never.
    Never,
}

/// The parallel bond of a cohesive scene.
#[derive(Debug, Clone, PartialEq)]
pub struct BondSpec {
    /// Bond modulus, Pa (None: from the contact law).
    pub modulus: Option<f64>,
    /// Bond normal-to-shear stiffness ratio (None: the contact's).
    pub stiffness_ratio: Option<f64>,
    /// Bond radius multiplier λ̄ (default 1).
    pub radius_multiplier: f64,
    /// Moment-contribution factor β̄ (default 1).
    pub moment_factor: f64,
    /// Tensile strength σc, Pa (default `sigma_coh`).
    pub tensile_strength: f64,
    /// Cohesion c, Pa (default `sigma_coh`).
    pub cohesion: f64,
    /// Friction angle, degrees (default 0).
    pub friction_angle_deg: f64,
    /// Re-forming rule.
    pub reform: BondReform,
    /// Whether particles bond to walls too (default false).
    pub walls: bool,
}

/// `[run] overlap`: what large overlaps do (the kernel's `OverlapPolicy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OverlapSpec {
    /// Stop beyond `max_overlap_ratio`.
    Stop,
    /// Measure and report them; stop only on numerically broken states.
    Measure,
}

impl OverlapSpec {
    /// The scene-file spelling.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            OverlapSpec::Stop => "stop",
            OverlapSpec::Measure => "measure",
        }
    }
}

/// Integration settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Time step, s.
    pub dt: f64,
    /// Gravity, m/s² (default [0, 0, -9.81]).
    pub gravity: [f64; 3],
    /// Default number of steps when the command line gives neither steps nor duration.
    pub steps: Option<u64>,
    /// Default simulated duration, s.
    pub duration: Option<f64>,
    /// Neighbour-list skin as a fraction of the mean radius (default 0.4).
    pub skin_ratio: f64,
    /// dt may be at most this fraction of the critical step (default 0.2).
    pub dt_safety: f64,
    /// Largest overlap allowed, as a fraction of the smaller radius (default 0.5; with
    /// `overlap = "stop"` only).
    pub max_overlap_ratio: f64,
    /// What large overlaps do (`overlap`: "stop", the default of plain scenes, or
    /// "measure", the default of pylon scenes).
    pub overlap: OverlapSpec,
    /// Pair-table slots per particle to start with (default: a first guess from the skin,
    /// see [`crate::build::pair_capacity`]); a list build that needs more grows the table.
    pub pairs_per_particle: Option<u64>,
}

/// A planar wall.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSpec {
    /// A point on the plane at t = 0, m.
    pub point: [f64; 3],
    /// Normal pointing into the particle side (normalised by the parser).
    pub normal: [f64; 3],
    /// Wall velocity, m/s.
    pub velocity: [f64; 3],
}

/// One particle of an initial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleInit {
    /// Position, m.
    pub position: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Density, kg/m³ (None: the scene's density).
    pub density: Option<f64>,
    /// Atom type (1 when the source has none).
    pub kind: u32,
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub omega: [f64; 3],
}

/// A scene error: one line naming the offending file, field or line.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError(pub String);

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SceneError {}
