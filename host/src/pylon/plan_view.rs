//! The plan-view section at mid-height around the pylon (the reference study's Figs 5a,
//! 6b–c and 7b–c): the window-averaged velocity field on a plan grid, and the force chains
//! of a horizontal slab, both over the slab |z − h/2| ≤ r̄ (h the flow height, r̄ the mean
//! radius).
//!
//! - **Velocity field** (`sionne run --plan-view PATH`): the plan x–y from
//!   [`UPSTREAM_M`] upstream of the leading edge (or the domain's start) to
//!   [`DOWNSTREAM_M`] behind the pylon's back, over the whole width, cut into square cells
//!   of [`CELL_RADII`] mean radii. At every instrument sample from `[sensors] start` on,
//!   each particle whose centre is in the slab adds its velocity (u streamwise, v across)
//!   to its cell; at the end of the run the CSV `x_m,y_m,u_mps,v_mps,samples` gives, per
//!   cell (x fastest), the cell centre, the mean of the velocities added (m/s; empty when
//!   none was) and how many were added. Cells are written whether filled or not, so the
//!   grid is whole. An empty window (no instrument sample from the start on) writes the
//!   header only.
//! - **Force chains** (`sionne run --plan-chains PATH`): at the end of the run, every
//!   contact whose contact point lies in the slab and over the same plan area, as the
//!   force-chain section's CSV (`x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n`, see
//!   [`super::force_field::contacts_csv`]).

use super::{force_field, geometry, PylonScene};
use crate::driver::{Frame, Output};
use crate::error::Error;
use crate::output::OutputPath;
use sionne_kernel::{Real, Region, World};
use std::fmt::Write as _;

/// Side of a plan cell over the mean particle radius.
pub const CELL_RADII: f64 = 2.0;
/// Half-thickness of the mid-height slab over the mean particle radius.
pub const SLAB_RADII: f64 = 1.0;
/// How far upstream of the leading edge the plan reaches, m.
pub const UPSTREAM_M: f64 = 2.0;
/// How far downstream of the pylon's back the plan reaches, m.
pub const DOWNSTREAM_M: f64 = 1.0;

/// The plan area and slab of a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Lower corner (x, y), m.
    pub lo: [f64; 2],
    /// Cells along x and y.
    pub n: [usize; 2],
    /// Cell side, m.
    pub cell_m: f64,
    /// The slab's lower and upper height, m.
    pub z: (f64, f64),
}

impl Plan {
    /// The plan of scene `ps` whose flow domain starts at `x_min` and ends at `x_max`, m.
    #[must_use]
    pub fn of(ps: &PylonScene, x_min: f64, x_max: f64) -> Plan {
        let cell_m = CELL_RADII * ps.grains.radius_mean;
        let back = geometry::pylon_corners(ps)
            .iter()
            .fold(f64::MIN, |m, c| m.max(c[0]));
        let x0 = (ps.pylon.x - UPSTREAM_M).max(x_min);
        let x1 = (back + DOWNSTREAM_M).min(x_max).max(x0 + cell_m);
        let count = |l: f64| ((l / cell_m).ceil() as usize).max(1);
        let mid = 0.5 * ps.flow.height;
        let half = SLAB_RADII * ps.grains.radius_mean;
        Plan {
            lo: [x0, 0.0],
            n: [count(x1 - x0), count(ps.flow.width)],
            cell_m,
            z: (mid - half, mid + half),
        }
    }

    /// The cell index of a centre at `p` (None outside the plan or the slab).
    #[must_use]
    pub fn cell(&self, p: [f64; 3]) -> Option<usize> {
        if !(p[2] >= self.z.0 && p[2] <= self.z.1) {
            return None;
        }
        let at = |a: usize| {
            let k = ((p[a] - self.lo[a]) / self.cell_m).floor();
            (k >= 0.0 && k < self.n[a] as f64).then_some(k as usize)
        };
        Some(at(0)? + self.n[0] * at(1)?)
    }

    /// The plan area and slab as a kernel region.
    #[must_use]
    pub fn region(&self) -> Region {
        let hi = |a: usize| self.lo[a] + self.n[a] as f64 * self.cell_m;
        Region::Box {
            lo: [self.lo[0] as Real, self.lo[1] as Real, self.z.0 as Real],
            hi: [hi(0) as Real, hi(1) as Real, self.z.1 as Real],
        }
    }
}

/// Window sums of the velocity per plan cell.
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityField {
    plan: Plan,
    /// Σ u, Σ v (m/s) and the count per cell.
    sums: Vec<(f64, f64, u64)>,
    /// Instrument samples added.
    pub samples: u64,
}

impl VelocityField {
    /// An empty field over `plan`.
    #[must_use]
    pub fn new(plan: Plan) -> VelocityField {
        VelocityField {
            plan,
            sums: vec![(0.0, 0.0, 0); plan.n[0] * plan.n[1]],
            samples: 0,
        }
    }

    /// Add every particle of `world` whose centre is in the slab.
    pub fn sample(&mut self, world: &World<'_>) {
        for id in 0..world.len() {
            let (Some(x), Some(v)) = (world.position(id), world.velocity(id)) else {
                continue;
            };
            if let Some(k) = self.plan.cell(x.map(f64::from)) {
                let s = &mut self.sums[k];
                s.0 += f64::from(v[0]);
                s.1 += f64::from(v[1]);
                s.2 += 1;
            }
        }
        self.samples += 1;
    }

    /// The CSV `x_m,y_m,u_mps,v_mps,samples` (see the module docs).
    #[must_use]
    pub fn csv(&self) -> String {
        let mut out = String::from("x_m,y_m,u_mps,v_mps,samples\n");
        if self.samples == 0 {
            return out;
        }
        let p = &self.plan;
        for (k, &(su, sv, n)) in self.sums.iter().enumerate() {
            let centre = |a: usize, i: usize| p.lo[a] + (i as f64 + 0.5) * p.cell_m;
            let (x, y) = (centre(0, k % p.n[0]), centre(1, k / p.n[0]));
            if n == 0 {
                let _ = writeln!(out, "{x:.5},{y:.5},,,0");
            } else {
                let c = n as f64;
                let _ = writeln!(out, "{x:.5},{y:.5},{:.6e},{:.6e},{n}", su / c, sv / c);
            }
        }
        out
    }
}

/// The plan-view outputs of a run: the velocity field and the force chains, each when
/// asked for.
pub struct PlanView {
    velocity: Option<(OutputPath, VelocityField)>,
    chains: Option<OutputPath>,
    plan: Plan,
    /// Time from which instrument samples count, s since the flow start.
    start_s: f64,
}

impl PlanView {
    /// The plan view of scene `ps` in a flow domain from `x_min` to `x_max` (m): the
    /// velocity field to `velocity`, the force chains to `chains`, at the end of the run.
    #[must_use]
    pub fn new(
        ps: &PylonScene,
        (x_min, x_max): (f64, f64),
        velocity: Option<OutputPath>,
        chains: Option<OutputPath>,
    ) -> PlanView {
        let plan = Plan::of(ps, x_min, x_max);
        PlanView {
            velocity: velocity.map(|p| (p, VelocityField::new(plan))),
            chains,
            plan,
            start_s: ps.sensors.start,
        }
    }
}

impl Output for PlanView {
    fn write(&mut self, f: &Frame<'_, '_>) -> Result<(), Error> {
        if let (Some((_, field)), Some(s)) = (self.velocity.as_mut(), f.samples) {
            if s.pressure.time_s >= self.start_s - 1e-12 {
                field.sample(f.world);
            }
        }
        Ok(())
    }

    fn finish(&mut self, f: &Frame<'_, '_>) -> Result<(), Error> {
        let velocity = match &self.velocity {
            Some((path, field)) => path.write_whole(field.csv().as_bytes()),
            None => Ok(()),
        };
        let chains = match &self.chains {
            Some(path) => {
                let (text, _) = force_field::contacts_csv(f.world, f.params, self.plan.region());
                path.write_whole(text.as_bytes())
            }
            None => Ok(()),
        };
        velocity.and(chains)
    }
}
