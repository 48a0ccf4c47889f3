//! The `--summary` JSON of a run: one set of types, written by the run
//! ([`crate::run`]) and read back by the study ([`crate::study::load`]).
//!
//! A value that was not measured (a window without samples, a probe that never held a
//! particle, no wall time) is `null`, never 0. Fields that summaries written before
//! [`SCHEMA_VERSION`] 2 lack are `#[serde(default)]` (or `Option`), so every committed
//! summary still loads; unknown fields are ignored.
//!
//! A plain scene's summary has the fields of [`Summary`]; a pylon scene's adds those of
//! [`PylonReport`] at the same level (flattened); a run that stopped early has `error`
//! (one line) and `stop` (what stopped it).

use crate::driver::Outcome;
use crate::threads::Threads;
use serde::{Deserialize, Serialize};
use sionne_kernel::{Params, World};

/// The version of the summary's layout written by this build (summaries without a
/// `schema_version` are version 1).
pub const SCHEMA_VERSION: u32 = 2;

fn version_1() -> u32 {
    1
}

pub use crate::driver::Stop;

/// The result of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Layout version ([`SCHEMA_VERSION`]; 1 when absent).
    #[serde(default = "version_1")]
    pub schema_version: u32,
    /// Where the scene came from (a path or `preset:NAME`).
    pub scene: String,
    /// Particles of the world that was stepped.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Critical time step, s.
    pub dt_crit_s: f64,
    /// Simulated time at the end, s.
    pub time_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Floating-point precision of the kernel build (`f32`, `f64`, `f32-approx`).
    pub precision: String,
    /// Wall-clock time of the stepping loop (setup excluded), s.
    pub wall_s: f64,
    /// Particles × steps / wall_s (`null` without steps or wall time).
    pub particle_steps_per_s: Option<f64>,
    /// Neighbour-list builds.
    pub rebuilds: u64,
    /// Translational kinetic energy at the end, J.
    pub ke_translational_j: f64,
    /// Rotational kinetic energy at the end, J.
    pub ke_rotational_j: f64,
    /// Touching pairs at the end (particle–particle plus particle–wall).
    pub contacts: u32,
    /// Largest overlap over the radius at the end.
    pub max_overlap_ratio: f64,
    /// Live parallel bonds at the end.
    pub bonds: u32,
    /// Bonds broken during the run (the priming evaluation included).
    pub bonds_broken: u64,
    /// Bonds formed during the run (the initial contacts of a cohesive packing included).
    pub bonds_formed: u64,
    /// FNV-1a over the bits of every position and velocity, in id order (hex).
    pub state_hash: String,
    /// Why the run stopped early, if it did (one line).
    pub error: Option<String>,
    /// What stopped it early (absent before version 2).
    #[serde(default)]
    pub stop: Option<Stop>,
    /// Bytes of the kernel's storage (particle records, pair, bond and wall tables, grid)
    /// over the particles stepped, B (absent before version 3; `null` without particles).
    #[serde(default)]
    pub storage_bytes_per_particle: Option<f64>,
    /// The pylon scene's results, for a pylon scene (flattened into the same object).
    #[serde(flatten)]
    pub pylon: Option<PylonReport>,
}

/// The pylon scene's part of the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PylonReport {
    /// Driving mode (`walls` or `recirculating`).
    pub mode: String,
    /// Velocity profile (`plug` or `shear`).
    pub profile: String,
    /// Imposed velocity U, the drive's velocity (the surface value for a shear profile), m/s.
    pub imposed_velocity_mps: f64,
    /// Flow height h, m.
    pub flow_height_m: f64,
    /// Cohesion σ_coh, Pa.
    pub sigma_coh_pa: f64,
    /// Fr = U/√(g·h), with the imposed U and the full flow height h.
    pub froude: f64,
    /// Bo = σ_coh/σzz, σzz at mid-depth upstream (`null` without a σzz reading).
    pub bond_number: Option<f64>,
    /// Mean bulk density at mid-depth in the reference region upstream, over the window
    /// (solid fraction × grain density in spheres of radius 5 r̄), kg/m³.
    pub bulk_density_kg_m3: Option<f64>,
    /// Mean σzz at mid-depth in the reference region, Pa.
    pub sigma_zz_pa: Option<f64>,
    /// Per sensor height, bottom up.
    pub sensors: Vec<SensorReport>,
    /// Simulated time of flow (settling excluded), s.
    pub flow_time_s: f64,
    /// Time step over the critical step.
    pub dt_ratio: f64,
    /// Steps between instrument samples: `[sensors] rate` in steps of dt.
    pub sample_every_steps: u64,
    /// Estimated overlap of a grain of mean radius meeting the pylon at U, over its radius:
    /// U·√(4ρ/3E) for the linear law.
    pub impact_overlap_ratio: f64,
    /// Largest overlap over the smaller radius seen during the flow.
    pub max_overlap_ratio_seen: f64,
    /// Particles generated before settling and cutting.
    pub particles_generated: usize,
    /// Whether the settled tile came from `particles.cache`.
    pub packing_from_cache: bool,
    /// Wall-clock time of the settling, s.
    pub settle_wall_s: f64,
    /// Mean particle speed at the end of the settling (how close to rest it got), m/s.
    pub settle_mean_speed_mps: f64,
    /// Wall-clock time per simulated second of flow, s/s (`null` without flow).
    pub wall_s_per_simulated_s: Option<f64>,
    /// Median normal contact force in the control volume in front of the pylon, mean
    /// over the window's samples, N.
    pub contact_force_median_n: Option<f64>,
    /// Largest normal contact force seen in the control volume in the window, N.
    pub contact_force_peak_n: Option<f64>,
    /// The window's streamwise normal-force profile, upstream to the leading edge.
    pub force_profile: Vec<Slab>,
}

/// One sensor height's statistics over the window (`sensors[]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorReport {
    /// Height of the cell and probe above the floor, m.
    pub height_m: f64,
    /// Mean cell pressure, Pa (`null` without samples).
    pub pressure_mean_pa: Option<f64>,
    /// Standard deviation of the cell pressure over the samples, Pa.
    pub pressure_std_pa: Option<f64>,
    /// Mean streamwise velocity in the probe over the samples that held particles, m/s.
    pub velocity_mean_mps: Option<f64>,
    /// Its standard deviation, m/s.
    pub velocity_std_mps: Option<f64>,
    /// Samples in the window.
    pub samples: u64,
    /// Samples in which the probe held no particle.
    pub empty_probe_samples: u64,
    /// Mean streamwise velocity of the approach flow at this height (beside the pylon,
    /// upstream), m/s.
    pub approach_velocity_mps: Option<f64>,
    /// The cell pressure over the window's first half in time (absent in summaries from
    /// before it was recorded).
    #[serde(default)]
    pub first_half: Option<HalfWindow>,
    /// The cell pressure over the window's second half.
    #[serde(default)]
    pub second_half: Option<HalfWindow>,
}

/// A cell's pressure over one half of the window (split midway in time from
/// `sensors.start` to the end of the flow): a steady load reads the same in both.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HalfWindow {
    /// Mean cell pressure, Pa (`null` without samples).
    pub pressure_mean_pa: Option<f64>,
    /// Standard deviation of the cell pressure over the half's samples, Pa.
    pub pressure_std_pa: Option<f64>,
    /// Samples in the half.
    pub samples: u64,
}

/// One streamwise slab of the contact-force profile in front of the pylon
/// (`force_profile[]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Slab {
    /// Slab centre, streamwise, relative to the pylon's leading edge (negative upstream), m.
    pub x_m: f64,
    /// Mean normal contact force magnitude of the slab's contacts over the window, N.
    pub mean_force_n: f64,
    /// Median normal contact force magnitude of the slab's contacts, mean over the
    /// samples in which the slab had contacts, N (the force distribution is skewed: its
    /// mean exceeds its median everywhere).
    pub median_force_n: f64,
    /// Mean number of contacts in the slab per sample.
    pub contacts: f64,
}

impl Slab {
    /// The slab's force compared with the threshold × the control volume's median, N:
    /// its median (like with like).
    #[must_use]
    pub fn force(&self) -> f64 {
        self.median_force_n
    }
}

impl Summary {
    /// The summary as pretty JSON with a final newline (non-finite numbers as `null`).
    #[must_use]
    pub fn to_json(&self) -> String {
        // Plain data with string keys: serialising cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Read a summary.
    ///
    /// # Errors
    ///
    /// serde_json's message when the text is not a summary.
    pub fn from_json(text: &str) -> Result<Summary, serde_json::Error> {
        serde_json::from_str(text)
    }
}

impl Summary {
    /// The summary of the world after a drive of step `dt` (s) that ended with `outcome`;
    /// `scene` is the scene's origin. The pylon part is added by the pylon scene.
    #[must_use]
    pub fn of(
        scene: &str,
        world: &World<'_>,
        params: &Params,
        dt: f64,
        threads: &Threads,
        outcome: &Outcome,
    ) -> Summary {
        let (ke_t, ke_r) = world.kinetic_energy();
        let done = world.step_count();
        let stats = &outcome.stats;
        let wall_s = outcome.wall_s;
        Summary {
            schema_version: SCHEMA_VERSION,
            scene: scene.to_owned(),
            particles: world.len(),
            steps: done,
            dt_s: dt,
            dt_crit_s: world.critical_step(params),
            time_s: done as f64 * dt,
            threads: threads.threads(),
            precision: sionne_kernel::math::PRECISION.to_owned(),
            wall_s,
            particle_steps_per_s: (wall_s > 0.0 && done > 0)
                .then(|| world.len() as f64 * done as f64 / wall_s),
            rebuilds: outcome.rebuilds,
            ke_translational_j: ke_t,
            ke_rotational_j: ke_r,
            contacts: stats.contacts + stats.wall_contacts,
            max_overlap_ratio: f64::from(stats.max_overlap_ratio),
            bonds: stats.bonds,
            bonds_broken: world.bond_totals().0,
            bonds_formed: world.bond_totals().1,
            state_hash: format!("{:016x}", world.state_hash()),
            error: outcome.error(),
            stop: outcome.stopped.as_ref().map(|(s, _)| *s),
            storage_bytes_per_particle: (!world.is_empty())
                .then(|| world.capacity().storage_bytes() as f64 / world.len() as f64),
            pylon: None,
        }
    }
}
