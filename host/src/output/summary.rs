//! The `--summary` JSON of a run: one set of types, written by the run
//! ([`crate::run`]) and read back by the study ([`crate::study::load`]).
//!
//! A value that was not measured (a window without samples, a probe that never held a
//! particle, no wall time) is `null`, never 0. Fields that summaries written before
//! [`SCHEMA_VERSION`] 3 lack are `#[serde(default)]` (or `Option`), so every committed
//! summary still loads; unknown fields are ignored. [`Summary::from_json`] brings an older
//! summary to this version's meaning where it can (see [`Summary::upgrade`]).
//!
//! Version 3: `[flow] velocity` is the depth-averaged velocity for both profiles (plug:
//! u = v; shear: u(z) = 2v·z/h), and a pylon summary gives the velocity of the profile
//! (`velocity_mean_mps`, `velocity_surface_mps`), the packing's `seed`, the study's own
//! definitions (`reference`), the load on the whole upstream face (`face_load`) and the
//! standard error of each cell's mean (`sensors[].pressure_se_pa`; how it was estimated:
//! `se_rule`, added later with `#[serde(default)]`).
//!
//! A plain scene's summary has the fields of [`Summary`]; a pylon scene's adds those of
//! [`PylonReport`] at the same level (flattened); a run that stopped early has `error`
//! (one line) and `stop` (what stopped it).

use crate::driver::Outcome;
use crate::threads::{PhaseTime, Threads};
use serde::{Deserialize, Serialize};
use sionne_kernel::{Params, World};

/// The version of the summary's layout written by this build (summaries without a
/// `schema_version` are version 1).
pub const SCHEMA_VERSION: u32 = 3;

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
    /// Particle pairs in the neighbour list at the end, touching or not (with cohesion also
    /// the pairs holding a bond state up to the bond's breaking stretch): beside
    /// `contacts`, how much of the pair loop is only a distance test (added later with
    /// `#[serde(default)]`).
    #[serde(default)]
    pub listed_pairs: Option<u64>,
    /// Times the kernel's storage grew during the run because a list build found a table
    /// too small (added later with `#[serde(default)]`; each growth keeps the bits).
    #[serde(default)]
    pub storage_growths: Option<u32>,
    /// Each parallel phase of the kernel over the stepping, the ones that never ran left
    /// out (added later with `#[serde(default)]`; empty in summaries before it).
    #[serde(default)]
    pub phases: Vec<PhaseReport>,
    /// The stepping's wall time outside the parallel phases — the kernel's serial code
    /// and the host's outputs — s (`wall_s` less every phase's `wall_s`; added later
    /// with `#[serde(default)]`).
    #[serde(default)]
    pub serial_s: Option<f64>,
    /// The pylon scene's results, for a pylon scene (flattened into the same object).
    #[serde(flatten)]
    pub pylon: Option<PylonReport>,
}

/// One parallel phase's times over the stepping ([`crate::threads::PhaseTime`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseReport {
    /// The phase ([`sionne_kernel::Phase::name`]).
    pub phase: String,
    /// Its times.
    #[serde(flatten)]
    pub time: PhaseTime,
}

/// The pylon scene's part of the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PylonReport {
    /// Driving mode (`walls` or `recirculating`).
    pub mode: String,
    /// Velocity profile (`plug` or `shear`).
    pub profile: String,
    /// The scene's `[flow] velocity` v, m/s: since version 3 the depth-averaged imposed
    /// velocity for both profiles (= `velocity_mean_mps`); summaries of versions 1–2 gave
    /// the surface value for a shear profile, and [`Summary::upgrade`] halves it on reading.
    pub imposed_velocity_mps: f64,
    /// Depth-averaged imposed velocity, m/s (plug: U; linear shear u(z) = 2v·z/h: v).
    #[serde(default)]
    pub velocity_mean_mps: f64,
    /// Imposed velocity at the flow surface z = h, m/s (plug: U; shear: 2v).
    #[serde(default)]
    pub velocity_surface_mps: f64,
    /// Seed of the packing generator (`[particles] seed`; replicas of a case differ in it;
    /// `null` in summaries from before version 3).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Flow height h, m.
    pub flow_height_m: f64,
    /// Cohesion σ_coh, Pa.
    pub sigma_coh_pa: f64,
    /// Fr = v/√(g·h), the project's definition: the depth-averaged imposed velocity v and
    /// the full flow height h (the study's, with h/2, is `reference.froude`).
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
    /// Estimated overlap of a grain of mean radius meeting the pylon at the surface
    /// velocity U_s, over its radius: U_s·√(4ρ/3E) for the linear law (before version 3,
    /// at `[flow] velocity`, which for shear was the surface velocity too).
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
    /// The overlaps over the measurement window (`null` in summaries before version 3).
    #[serde(default)]
    pub overlap: Option<OverlapReport>,
    /// The study's own definitions of its headline numbers (values at mid-depth, Fr with
    /// h/2), beside the project's (`null` in summaries from before version 3 that
    /// [`Summary::upgrade`] could not derive it for).
    #[serde(default)]
    pub reference: Option<StudyReference>,
    /// The streamwise load on the pylon's whole upstream face (`null` before version 3).
    #[serde(default)]
    pub face_load: Option<FaceLoad>,
    /// How the window means' standard errors (`sensors[].pressure_se_pa`, the face load's
    /// and its bands') were estimated: [`SE_RULE`]; `null` in summaries written before it
    /// was added, whose SEs are the batch means over [`FACE_LOAD_BATCHES`] batches alone
    /// (too small when a batch is shorter than twice the load's correlation time).
    #[serde(default)]
    pub se_rule: Option<String>,
    /// Standard error of the depth-averaged cell pressure p̄ ([`SE_RULE`]), from the series
    /// of the cells' mean at each sample, Pa: it holds the cells' covariance, which
    /// √(Σ SE_k²)/K from the cells' own SEs leaves out (neighbouring cells load together).
    /// `null` without cells and in summaries written before it was added.
    #[serde(default)]
    pub pressure_depth_average_se_pa: Option<f64>,
}

/// The standard-error rule of [`PylonReport::se_rule`] (`crate::pylon::instruments`, the
/// module docs): the larger of the batch-means SE and std·√(2τ/n), τ the integrated
/// autocorrelation time with Sokal's window.
pub const SE_RULE: &str = "larger of batch means (16 batches) and std*sqrt(2 tau/n) (tau: integrated autocorrelation time, Sokal window c = 5)";

/// The overlaps of a pylon run over the measurement window, ratios to the smaller radius
/// (`pylon.overlap`; see `host/src/pylon/overlap.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OverlapReport {
    /// `[run] overlap`: "stop" or "measure".
    pub policy: String,
    /// Largest overlap of any contact at any step of the window (the kernel's per-step
    /// maximum; `null` when the window holds no step).
    pub max_ratio: Option<f64>,
    /// 99th percentile over every contact of the sampling instants (histogram bins of
    /// 1/2000, linear within the bin).
    pub p99_ratio: Option<f64>,
    /// Fraction of the sampled contacts beyond 0.5.
    pub fraction_beyond_half_radius: Option<f64>,
    /// Fraction of the sampled contacts beyond 1 (a centre on or behind a wall's surface,
    /// or a grain's centre inside the smaller grain).
    pub fraction_beyond_radius: Option<f64>,
    /// Contacts sampled (every contact at each instrument sample of the window).
    pub contacts_sampled: u64,
    /// Σ over the window's steps of the particle centres inside the pylon (the deep
    /// penetrations the pylon's contact holds).
    pub pylon_deep_penetrations: u64,
    /// Steps of the window with a centre inside the pylon.
    pub steps_with_deep_penetration: u64,
    /// Steps in the window.
    pub window_steps: u64,
    /// The particle–pylon contacts of the sampling instants.
    pub pylon: OverlapSet,
    /// The particle pairs of the sampling instants in the jam: contact points from one
    /// pylon width upstream of the leading edge to the end of the wedge, within one pylon
    /// width of the axis, over the flow depth.
    pub jam: OverlapSet,
    /// Largest overlap at any step before the window (the impact of the flow on the pylon
    /// and its start), `null` when the window starts at the flow's start.
    pub before_window_max_ratio: Option<f64>,
}

/// Overlap statistics of a set of sampled contacts.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OverlapSet {
    /// Contacts sampled.
    pub contacts_sampled: u64,
    /// Largest sampled overlap ratio.
    pub max_ratio: Option<f64>,
    /// 99th percentile.
    pub p99_ratio: Option<f64>,
    /// Fraction beyond 0.5.
    pub fraction_beyond_half_radius: Option<f64>,
    /// Fraction beyond 1.
    pub fraction_beyond_radius: Option<f64>,
}

/// The reference study's definitions (SCENES.md, "How the study defines its numbers"):
/// representative values at mid-flow depth z = h/2, and Fr with the mid-flow depth.
///
/// A profile over the sensor heights (cells, probes) is read at h/2 by linear
/// interpolation between the two sensors around h/2; when h/2 lies outside the sensors'
/// span the nearest sensor is used if it is within half the sensor spacing of h/2, else
/// the value is `null` (never extrapolated). A sensor without a reading there (`null`)
/// gives `null`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyReference {
    /// Fr = v/√(g·h/2): the depth-averaged imposed velocity v (`velocity_mean_mps`) and the
    /// mid-flow depth h/2 (the study's quoted Froude numbers).
    pub froude: f64,
    /// The cells' mean-pressure profile at h/2, Pa.
    pub pressure_mid_pa: Option<f64>,
    /// The pylon probes' mean-velocity profile at h/2, m/s.
    pub velocity_mid_mps: Option<f64>,
    /// The imposed profile's velocity at h/2, u(h/2), m/s (plug: U; shear: v).
    pub imposed_velocity_mid_mps: f64,
    /// σzz at mid-depth upstream, Pa: the mean stress of the slab 0.4 h … 0.6 h of the
    /// reference region (symmetric about h/2, so a σzz linear in depth averages to its
    /// value at h/2): the same reading as `sigma_zz_pa`.
    pub sigma_zz_mid_pa: Option<f64>,
    /// Bo = σ_coh/σzz_mid (`null` without a positive σzz reading).
    pub bond_number: Option<f64>,
    /// The study's peak-to-median contact force: the largest slab-mean normal force of the
    /// streamwise profile (`force_profile[].mean_force_n`, slabs with contacts) over the
    /// window-mean median force of the control volume (`contact_force_median_n`).
    pub contact_force_peak_to_median: Option<f64>,
}

/// The streamwise force the grains press the pylon's upstream face with (the faces whose
/// outward normal points upstream, n_x < 0: both wedge faces and the leading edge), per
/// unit projected area, sampled with the cells (same rate, same window).
///
/// The projected area is the pylon's width × the flow height h (the nominal wetted
/// height). A sample's pressure is Σ(−F_x)/A over the face's contacts, F the contact
/// force on the grain. The standard error is the larger of that of batch means (the
/// window's samples in time order in [`FACE_LOAD_BATCHES`] consecutive batches of equal
/// length, the remainder dropped from the end, SE = std(batch means)/√batches) and
/// std·√(2τ/n) ([`SE_RULE`]; batch means alone before [`PylonReport::se_rule`]); `null`
/// with fewer than two samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceLoad {
    /// Projected area: pylon width × flow height, m².
    pub projected_area_m2: f64,
    /// Mean face pressure over the window, Pa (`null` without samples).
    pub pressure_mean_pa: Option<f64>,
    /// Standard deviation of the face pressure over the samples, Pa.
    pub pressure_std_pa: Option<f64>,
    /// Standard error of the mean ([`SE_RULE`]), Pa.
    pub pressure_se_pa: Option<f64>,
    /// Samples in the window.
    pub samples: u64,
    /// The face pressure over the window's first half in time.
    pub first_half: HalfWindow,
    /// The face pressure over the window's second half.
    pub second_half: HalfWindow,
    /// The face in 1 m height bands from the floor up, bottom up; each band's pressure is
    /// its force over pylon width × band height (contacts above the top band count in the
    /// whole face only).
    pub bands: Vec<FaceBand>,
}

/// Batches of the batch-means standard error ([`FaceLoad`], [`SensorReport`]): a mini
/// run's 0.2 s window at 1 kHz gives batches of 12 samples (12 ms), the passage of a grain
/// diameter at 6.7 m/s; at lower velocities a batch is shorter than that passage and the SE
/// may be too small (docs/pylon-scene.md, "What a run reports").
pub const FACE_LOAD_BATCHES: usize = 16;

/// One height band of the upstream face ([`FaceLoad::bands`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceBand {
    /// Bottom of the band, m above the floor.
    pub z_lo_m: f64,
    /// Top of the band, m.
    pub z_hi_m: f64,
    /// Mean pressure on the band (its force over pylon width × band height), Pa.
    pub pressure_mean_pa: Option<f64>,
    /// Standard error of the mean ([`SE_RULE`]), Pa.
    pub pressure_se_pa: Option<f64>,
    /// Samples in the window.
    pub samples: u64,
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
    /// Standard error of the mean cell pressure (as for [`FaceLoad`]), Pa (`null` before
    /// version 3 or with fewer than two samples).
    #[serde(default)]
    pub pressure_se_pa: Option<f64>,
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

    /// Read a summary, brought to this version's meaning ([`Summary::upgrade`]).
    ///
    /// # Errors
    ///
    /// serde_json's message when the text is not a summary.
    pub fn from_json(text: &str) -> Result<Summary, serde_json::Error> {
        let mut s: Summary = serde_json::from_str(text)?;
        s.upgrade();
        Ok(s)
    }

    /// Bring a summary of an older [`SCHEMA_VERSION`] to this version's meaning, deriving
    /// what the old fields determine (`schema_version` stays as written, so a reader can
    /// still tell). Versions 1–2: a shear summary's `imposed_velocity_mps` was the
    /// SURFACE velocity and its `froude` used it; both are halved to the depth-averaged
    /// v (`velocity_mean_mps`), `velocity_surface_mps` keeps the old value, and
    /// `reference` is derived from the sensors, σzz and the force profile (with g from the
    /// old Fr = U/√(g·h); 9.81 m/s² when that is 0). The seed, the face load and the
    /// cells' standard errors were not recorded and stay `null`.
    pub fn upgrade(&mut self) {
        if self.schema_version >= 3 {
            return;
        }
        let Some(p) = self.pylon.as_mut() else {
            return;
        };
        let surface = p.imposed_velocity_mps;
        let g = if p.froude > 0.0 && p.flow_height_m > 0.0 {
            surface * surface / (p.froude * p.froude * p.flow_height_m)
        } else {
            STANDARD_GRAVITY_MPS2
        };
        let mean = if p.profile == "shear" {
            0.5 * surface
        } else {
            surface
        };
        p.froude *= mean / surface.max(f64::MIN_POSITIVE);
        p.imposed_velocity_mps = mean;
        p.velocity_mean_mps = mean;
        p.velocity_surface_mps = surface;
        if p.reference.is_none() {
            p.reference = Some(StudyReference::of(p, g));
        }
    }
}

/// Gravity assumed for an old summary with Fr = 0 (g cannot be derived from it), m/s².
const STANDARD_GRAVITY_MPS2: f64 = 9.81;

/// A profile over heights read at `z`: linear between the two points around `z`; outside
/// their span the nearest point when it lies within half the spacing of its neighbour
/// (or exactly at `z` for a single point), else `None` (never extrapolated). A point
/// without a value (`None`) where it is needed gives `None`. `points` are (height, value)
/// bottom up.
#[must_use]
pub fn at_height(points: &[(f64, Option<f64>)], z: f64) -> Option<f64> {
    let (first, last) = (points.first()?, points.last()?);
    if let Some(k) = points.windows(2).position(|w| w[0].0 <= z && z <= w[1].0) {
        let ((z0, v0), (z1, v1)) = (points[k], points[k + 1]);
        let (v0, v1) = (v0?, v1?);
        if z1 - z0 <= 0.0 {
            return Some(v0);
        }
        let t = (z - z0) / (z1 - z0);
        return Some(v0 + t * (v1 - v0));
    }
    let n = points.len();
    let (nearest, spacing) = if z < first.0 {
        (first, points.get(1).map_or(0.0, |b| b.0 - first.0))
    } else {
        (last, if n > 1 { last.0 - points[n - 2].0 } else { 0.0 })
    };
    if (nearest.0 - z).abs() <= 0.5 * spacing {
        nearest.1
    } else {
        None
    }
}

impl StudyReference {
    /// The study's numbers from the fields of a pylon report, with gravity `g` (m/s²).
    #[must_use]
    pub fn of(p: &PylonReport, g: f64) -> StudyReference {
        let mid = 0.5 * p.flow_height_m;
        let sensors = |f: fn(&SensorReport) -> Option<f64>| -> Vec<(f64, Option<f64>)> {
            p.sensors.iter().map(|s| (s.height_m, f(s))).collect()
        };
        let imposed_mid = if p.profile == "shear" {
            // u(z) = 2v·z/h at z = h/2.
            p.velocity_mean_mps
        } else {
            p.velocity_surface_mps
        };
        let peak = p
            .force_profile
            .iter()
            .filter(|s| s.contacts > 0.0)
            .map(|s| s.mean_force_n)
            .fold(None, |m: Option<f64>, f| Some(m.map_or(f, |m| m.max(f))));
        StudyReference {
            froude: p.velocity_mean_mps / (g * mid).sqrt(),
            pressure_mid_pa: at_height(&sensors(|s| s.pressure_mean_pa), mid),
            velocity_mid_mps: at_height(&sensors(|s| s.velocity_mean_mps), mid),
            imposed_velocity_mid_mps: imposed_mid,
            sigma_zz_mid_pa: p.sigma_zz_pa,
            bond_number: p
                .sigma_zz_pa
                .filter(|s| *s > 0.0)
                .map(|s| p.sigma_coh_pa / s),
            contact_force_peak_to_median: match (peak, p.contact_force_median_n) {
                (Some(peak), Some(median)) if median > 0.0 => Some(peak / median),
                _ => None,
            },
        }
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
            listed_pairs: Some(world.listed().0 as u64),
            storage_growths: Some(outcome.growths),
            phases: sionne_kernel::Phase::ALL
                .iter()
                .zip(&outcome.phases)
                .filter(|(_, t)| t.calls > 0)
                .map(|(p, t)| PhaseReport {
                    phase: p.name().to_owned(),
                    time: *t,
                })
                .collect(),
            serial_s: (done > 0)
                .then(|| wall_s - outcome.phases.iter().map(|t| t.wall_s).sum::<f64>()),
            pylon: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_profile_is_read_at_mid_depth_linearly_and_never_extrapolated() {
        // Cells at 0.25, 0.75, 1.25 m reading p(z) = 1000 + 400 z.
        let p = |z: f64| Some(1000.0 + 400.0 * z);
        let cells: Vec<_> = [0.25, 0.75, 1.25].iter().map(|&z| (z, p(z))).collect();
        // Between two cells: the line through them (here exact, the profile is linear).
        assert!((at_height(&cells, 0.6).unwrap() - 1240.0).abs() < 1e-9);
        assert!((at_height(&cells, 1.0).unwrap() - 1400.0).abs() < 1e-9);
        // On a cell: its value.
        assert_eq!(at_height(&cells, 0.75), p(0.75));
        // Outside the span: the nearest cell within half a spacing (0.25 m), else None.
        assert_eq!(at_height(&cells, 0.05), p(0.25));
        assert_eq!(at_height(&cells, 1.5), p(1.25));
        assert_eq!(at_height(&cells, 0.0), p(0.25));
        assert_eq!(at_height(&cells, -0.01), None);
        assert_eq!(at_height(&cells, 1.51), None);
        // A cell without a reading where it is needed: None; elsewhere it does not matter.
        let gap = [(0.25, p(0.25)), (0.75, None), (1.25, p(1.25))];
        assert_eq!(at_height(&gap, 0.5), None);
        assert_eq!(at_height(&gap, 1.3), p(1.25));
        // One cell: only at its height; no cells: None.
        assert_eq!(at_height(&[(1.0, Some(3.0))], 1.0), Some(3.0));
        assert_eq!(at_height(&[(1.0, Some(3.0))], 1.1), None);
        assert_eq!(at_height(&[], 1.0), None);
    }

    /// A committed shear summary (version 1: the surface velocity as the imposed one),
    /// written as version 2 (which only added fields that are optional here).
    fn shear_v2() -> Summary {
        let text = include_str!(
            "../../../recordings/study/mini-shear-stiff/cases/002-velocity=15-sigma_coh=5000/summary.json"
        );
        let mut raw: serde_json::Value = serde_json::from_str(text).unwrap();
        assert!(raw.get("schema_version").is_none());
        assert_eq!(raw["imposed_velocity_mps"], 15.0);
        // Version 1 upgrades the same way.
        let v1 = Summary::from_json(text).unwrap();
        raw["schema_version"] = 2.into();
        raw["stop"] = serde_json::Value::Null;
        let v2 = Summary::from_json(&raw.to_string()).unwrap();
        assert_eq!((v1.schema_version, v2.schema_version), (1, 2));
        assert_eq!(v1.pylon, v2.pylon);
        v2
    }

    #[test]
    fn a_version_2_shear_summary_reads_with_the_depth_averaged_velocity() {
        let s = shear_v2();
        assert_eq!(s.schema_version, 2);
        let p = s.pylon.as_ref().unwrap();
        assert_eq!(p.profile, "shear");
        assert_eq!(p.velocity_surface_mps, 15.0);
        assert_eq!(p.velocity_mean_mps, 7.5);
        assert_eq!(p.imposed_velocity_mps, 7.5);
        // Its Fr was 15/√(g·1.2); now the depth average's, 7.5/√(g·1.2).
        assert!(
            (p.froude - 7.5 / (9.81f64 * 1.2).sqrt()).abs() < 1e-9,
            "{}",
            p.froude
        );
        let r = p.reference.as_ref().unwrap();
        // The study's Fr uses h/2: √2 × the project's.
        assert!((r.froude - 7.5 / (9.81f64 * 0.6).sqrt()).abs() < 1e-9);
        assert_eq!(r.imposed_velocity_mid_mps, 7.5);
        // h/2 = 0.6 m lies between the cells at 0.25 and 0.75 m.
        let (a, b) = (&p.sensors[0], &p.sensors[1]);
        assert_eq!((a.height_m, b.height_m), (0.25, 0.75));
        let want = a.pressure_mean_pa.unwrap()
            + 0.7 * (b.pressure_mean_pa.unwrap() - a.pressure_mean_pa.unwrap());
        assert!((r.pressure_mid_pa.unwrap() - want).abs() < 1e-9 * want.abs().max(1.0));
        assert_eq!(r.sigma_zz_mid_pa, p.sigma_zz_pa);
        assert_eq!(r.bond_number, p.bond_number);
        assert!(r.contact_force_peak_to_median.unwrap() >= 1.0);
        assert!(p.seed.is_none() && p.face_load.is_none());
        assert!(p.sensors.iter().all(|c| c.pressure_se_pa.is_none()));
    }

    #[test]
    fn a_version_3_summary_round_trips() {
        let mut s = shear_v2();
        s.schema_version = SCHEMA_VERSION;
        let p = s.pylon.as_mut().unwrap();
        p.seed = Some(7);
        p.sensors[0].pressure_se_pa = Some(12.5);
        let half = HalfWindow {
            pressure_mean_pa: Some(900.0),
            pressure_std_pa: Some(40.0),
            samples: 100,
        };
        p.face_load = Some(FaceLoad {
            projected_area_m2: 0.72,
            pressure_mean_pa: Some(1000.0),
            pressure_std_pa: Some(50.0),
            pressure_se_pa: Some(5.0),
            samples: 200,
            first_half: half.clone(),
            second_half: half,
            bands: vec![FaceBand {
                z_lo_m: 0.0,
                z_hi_m: 1.0,
                pressure_mean_pa: Some(1100.0),
                pressure_se_pa: None,
                samples: 200,
            }],
        });
        let back = Summary::from_json(&s.to_json()).unwrap();
        assert_eq!(back, s);
        // Version 3 is not upgraded again: the velocities stay as written.
        assert_eq!(back.pylon.unwrap().velocity_mean_mps, 7.5);
    }
}
