//! The Vallée de la Sionne pylon scene: an avalanche flow imposed on a settled snow
//! packing past the instrumented, wedge-fronted pylon.
//!
//! One phase per file:
//! - [`parse`]: the scene's `[flow]`, `[pylon]`, `[sensors]` tables (see the README);
//! - [`geometry`]: the pylon prism, the walls of each mode, the domains, cells and probes;
//! - [`settle`]: the polydisperse packing generated from a seed and settled under gravity,
//!   cached as a packing file keyed by everything it depends on;
//! - [`instruments`]: sampling the pressure cells and velocity probes, window statistics,
//!   the reference-region diagnostics (σzz, bulk density);
//! - [`limits`]: what a kernel stop means for this scene, and what would fix it;
//! - [`flow`]: the flow phase, and the report (table and summary fields);
//! - [`plan_view`]: the plan-view section at mid-height (velocity field, force chains).

pub mod error;
pub mod flow;
pub mod force_field;
pub mod geometry;
pub mod instruments;
pub mod limits;
pub mod overlap;
pub mod parse;
pub mod plan_view;
pub mod settle;

use serde::Serialize;
use std::path::PathBuf;

/// How the flow is driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The streamwise ends are walls (horizontal segments) moving with u(z).
    Walls,
    /// x periodic; a forcing band upstream relaxes velocities to u(z).
    Recirculating,
}

impl Mode {
    /// The scene-file spelling.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Mode::Walls => "walls",
            Mode::Recirculating => "recirculating",
        }
    }
}

/// The velocity profile's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileKind {
    /// u(z) = U.
    Plug,
    /// u(z) = U·z/h.
    Shear,
}

/// `[flow]`: the imposed avalanche.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowSpec {
    /// Driving mode (default walls).
    pub mode: Mode,
    /// Profile (default plug).
    pub profile: ProfileKind,
    /// Imposed velocity U, m/s (plug: everywhere; shear: at the surface).
    pub velocity: f64,
    /// Flow height h, m (the settled packing is cut to it).
    pub height: f64,
    /// Streamwise length of the snow (walls) or of the periodic box (recirculating), m.
    pub length: f64,
    /// Periodic width, m.
    pub width: f64,
    /// Height of one moving wall segment in shear flow, m (plug flow uses one segment).
    pub segment_height: f64,
    /// Streamwise length of the forcing band (recirculating), m.
    pub forcing_length: f64,
    /// Relaxation time of the forcing band, s.
    pub forcing_time: f64,
    /// Simulated settling time under gravity before the flow starts, s.
    pub settle_time: f64,
    /// Relaxation time of the settling drag (terminal velocity g·τ), s.
    pub settle_drag_time: f64,
    /// Time over which the drive rises from rest to U, s (0: the packing starts with u(z)).
    pub ramp_time: f64,
    /// Closest the upstream wall may come to the pylon's leading edge (walls mode), m.
    pub wall_clearance: f64,
}

/// `[pylon]`: the obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct PylonSpec {
    /// Streamwise position of the leading edge, m.
    pub x: f64,
    /// Width across the flow, m (0.60).
    pub width: f64,
    /// Streamwise length of the straight body behind the wedge, m.
    pub length: f64,
    /// Half-angle of the upstream wedge, degrees (90: a flat face).
    pub wedge_half_angle_deg: f64,
}

/// `[sensors]`: pressure cells and velocity probes.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSpec {
    /// Height of the lowest cell above the floor, m.
    pub lowest: f64,
    /// Vertical spacing of the cells, m (1.0 on the real pylon).
    pub spacing: f64,
    /// Number of cells (default: every height below the flow height).
    pub count: Option<usize>,
    /// Area of one cell, m² (0.008).
    pub cell_area: f64,
    /// Lateral offset of the cells from the leading edge, m (0: the cell straddles the
    /// edge; positive: on the +y face).
    pub cell_offset: f64,
    /// Sampling rate, Hz.
    pub rate: f64,
    /// Time after the flow start from which readings enter the statistics, s.
    pub start: f64,
    /// Streamwise length of a velocity probe, m.
    pub probe_length: f64,
    /// Width of a velocity probe, m.
    pub probe_width: f64,
    /// Height of a velocity probe, m.
    pub probe_height: f64,
    /// Gap between a probe's downstream face and the leading edge, m.
    pub probe_gap: f64,
    /// Rate of the reference diagnostics (σzz, bulk density), Hz.
    pub diagnostics_rate: f64,
}

/// `[particles]` of a pylon scene: the snow grains.
#[derive(Clone, Debug, PartialEq)]
pub struct GrainSpec {
    /// Seed of the packing generator.
    pub seed: u64,
    /// Mean radius, m.
    pub radius_mean: f64,
    /// Standard deviation of the radius, m.
    pub radius_std: f64,
    /// Lower truncation, m.
    pub radius_min: f64,
    /// Upper truncation, m.
    pub radius_max: f64,
    /// Particle density, kg/m³.
    pub density: f64,
    /// Folder caching settled packings (absolute), if any.
    pub cache: Option<PathBuf>,
    /// Particles generated for the settling, as a multiple of those that fill the flow
    /// height at the assumed packing fraction (the excess above the flow height is cut).
    pub fill: f64,
}

/// Everything a pylon scene adds to the generic scene.
#[derive(Clone, Debug, PartialEq)]
pub struct PylonScene {
    /// The flow.
    pub flow: FlowSpec,
    /// The obstacle.
    pub pylon: PylonSpec,
    /// The instruments.
    pub sensors: SensorSpec,
    /// The grains.
    pub grains: GrainSpec,
    /// Time step as a fraction of the critical step (used when `run.dt` is not given).
    pub dt_ratio: Option<f64>,
    /// Cohesion σ_coh, Pa (0: cohesionless).
    pub sigma_coh: f64,
    /// Gravity's downward component (−g_z, positive), m/s².
    pub gravity_down_mps2: f64,
}
