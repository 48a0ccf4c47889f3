//! The contact-force field in front of the pylon: the streamwise profile of the normal
//! contact forces in the control volume (the box upstream of the leading edge, across the
//! pylon's width, over the flow depth), its median and peak over the sampling window —
//! what the mobilized domain and the standoff distance are read from — and the force-chain
//! section written at the end of a run.

use super::error::FlowError;
use super::{geometry, PylonScene};
use crate::driver::{Frame, Output};
use crate::error::Error;
use crate::output::OutputPath;
use sionne_kernel::{ContactForce, ForceSlab, Params, Real, Region, World};

/// Slab width of the profile over the mean particle radius.
const SLAB_RADII: f64 = 2.0;
/// Fewest slabs worth a profile.
const MIN_SLABS: usize = 3;
/// Half-thickness of the force-chain section over the mean particle radius.
const SECTION_RADII: f64 = 1.0;

/// One slab of the time-averaged profile (summary JSON `force_profile`).
pub use crate::output::summary::Slab as ProfileSlab;

/// The control volume's profile accumulated over the window.
pub struct ForceField {
    /// Lower corner of the control box, m.
    lo: [Real; 3],
    /// Upper corner of the control box, m (x: the leading edge).
    hi: [Real; 3],
    /// The leading edge's streamwise position, m.
    nose_x: f64,
    /// This sample's slabs.
    slabs: Vec<ForceSlab>,
    /// Σ over samples of the slab's summed force, N.
    force_sum: Vec<f64>,
    /// Σ over samples of the slab's contacts.
    contact_sum: Vec<f64>,
    /// Σ over the samples with contacts of the slab's median force, N, and their number.
    slab_median_sum: Vec<(f64, u64)>,
    /// One force per contact of the last sample, N.
    scratch: Vec<Real>,
    /// Samples taken.
    samples: u64,
    /// Σ over samples of the median force in the box, N.
    median_sum: f64,
    /// Largest force seen in the box, N.
    peak: f64,
}

impl ForceField {
    /// The control volume of a run of `duration` s (None when the room upstream of the
    /// pylon that stays clear of the drive all run is shorter than three slabs).
    #[must_use]
    pub fn new(ps: &PylonScene, duration: f64) -> Option<ForceField> {
        let width = SLAB_RADII * ps.grains.radius_mean;
        let x0 = geometry::upstream_start(ps, duration) + 0.2;
        let nose_x = ps.pylon.x;
        let room = (nose_x - x0) / width;
        if room.is_nan() || room < MIN_SLABS as f64 {
            return None;
        }
        let count = room.floor() as usize;
        let (yc, half) = (geometry::center_y(ps), 0.5 * ps.pylon.width);
        let lo = [nose_x - count as f64 * width, yc - half, 0.0];
        let hi = [nose_x, yc + half, ps.flow.height];
        Some(ForceField {
            lo: lo.map(|c| c as Real),
            hi: hi.map(|c| c as Real),
            nose_x,
            slabs: vec![ForceSlab::ZERO; count],
            force_sum: vec![0.0; count],
            contact_sum: vec![0.0; count],
            slab_median_sum: vec![(0.0, 0); count],
            scratch: Vec::new(),
            samples: 0,
            median_sum: 0.0,
            peak: 0.0,
        })
    }

    /// Add the current state's forces.
    ///
    /// # Errors
    ///
    /// A kernel error other than a short scratch buffer (which is grown and retried).
    pub fn sample(&mut self, world: &World<'_>, params: &Params) -> Result<(), FlowError> {
        let used = loop {
            match world.normal_force_profile(
                params,
                self.lo,
                self.hi,
                0,
                &mut self.slabs,
                &mut self.scratch,
            ) {
                Ok(n) => break n,
                Err(sionne_kernel::Error::StorageMismatch { required, .. }) => {
                    self.scratch.resize(required, 0.0);
                }
                Err(e) => return Err(FlowError::ForceProfile(e)),
            }
        };
        for (k, s) in self.slabs.iter().enumerate() {
            self.force_sum[k] += s.mean * f64::from(s.contacts);
            self.contact_sum[k] += f64::from(s.contacts);
            if s.contacts > 0 {
                self.slab_median_sum[k].0 += s.median;
                self.slab_median_sum[k].1 += 1;
            }
            self.peak = self.peak.max(s.max);
        }
        let forces = &mut self.scratch[..used];
        if !forces.is_empty() {
            let mid = forces.len() / 2;
            let (_, median, _) = forces.select_nth_unstable_by(mid, Real::total_cmp);
            self.median_sum += f64::from(*median);
        }
        self.samples += 1;
        Ok(())
    }

    /// The window's profile, upstream to downstream (empty without samples).
    #[must_use]
    pub fn profile(&self) -> Vec<ProfileSlab> {
        if self.samples == 0 {
            return Vec::new();
        }
        let n = self.samples as f64;
        self.slabs
            .iter()
            .enumerate()
            .map(|(k, s)| ProfileSlab {
                x_m: 0.5 * (f64::from(s.lo) + f64::from(s.hi)) - self.nose_x,
                mean_force_n: if self.contact_sum[k] > 0.0 {
                    self.force_sum[k] / self.contact_sum[k]
                } else {
                    0.0
                },
                median_force_n: match self.slab_median_sum[k] {
                    (_, 0) => 0.0,
                    (sum, samples) => sum / samples as f64,
                },
                contacts: self.contact_sum[k] / n,
            })
            .collect()
    }

    /// Mean over the samples of the median normal force in the box, N (None without
    /// samples).
    #[must_use]
    pub fn median(&self) -> Option<f64> {
        (self.samples > 0).then(|| self.median_sum / self.samples as f64)
    }

    /// Largest normal force seen in the box, N (None without samples).
    #[must_use]
    pub fn peak(&self) -> Option<f64> {
        (self.samples > 0).then_some(self.peak)
    }
}

/// The force-chain section at the current state: every contact whose contact point lies
/// within one mean radius of the pylon's centre plane y = y_c, from the upstream drive to
/// the pylon's back, as CSV `x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n` (particle
/// centre to partner centre, or to the foot point on a wall), and its row count.
#[must_use]
pub fn force_chains_csv(world: &World<'_>, params: &Params, ps: &PylonScene) -> (String, usize) {
    let (yc, half) = (
        geometry::center_y(ps),
        SECTION_RADII * ps.grains.radius_mean,
    );
    let back = geometry::pylon_corners(ps)
        .iter()
        .fold(f64::MIN, |m, c| m.max(c[0]));
    let region = Region::Box {
        lo: [
            params.domain.lo[0],
            (yc - half) as Real,
            params.domain.lo[2],
        ],
        hi: [back as Real, (yc + half) as Real, params.domain.hi[2]],
    };
    contacts_csv(world, params, region)
}

/// Every contact whose contact point lies in `region`, as CSV
/// `x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n` (particle centre to partner centre, or to
/// the foot point on a wall), and its row count.
#[must_use]
pub fn contacts_csv(world: &World<'_>, params: &Params, region: Region) -> (String, usize) {
    let mut rows: Vec<ContactForce> = Vec::new();
    world.for_each_contact_force(params, region, |c| rows.push(*c));
    let mut out = String::from("x0_m,y0_m,z0_m,x1_m,y1_m,z1_m,normal_force_n\n");
    for c in &rows {
        use std::fmt::Write as _;
        let _ = writeln!(
            out,
            "{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.6e}",
            c.from[0], c.from[1], c.from[2], c.to[0], c.to[1], c.to[2], c.normal_force
        );
    }
    (out, rows.len())
}

/// Write the force-chain section ([`force_chains_csv`]) to `path` as a whole (a temporary
/// file beside it, renamed into place; a device or FIFO directly). Returns the rows.
///
/// # Errors
///
/// The file cannot be written.
pub fn write_force_chains(
    path: &OutputPath,
    world: &World<'_>,
    params: &Params,
    ps: &PylonScene,
) -> Result<usize, Error> {
    let (text, rows) = force_chains_csv(world, params, ps);
    path.write_whole(text.as_bytes())?;
    Ok(rows)
}

/// The force-chain section as an output of the run loop: written once, at the end.
pub struct ForceChains {
    path: OutputPath,
    ps: PylonScene,
}

impl ForceChains {
    /// The section of scene `ps`, to be written to `path` at the end of the run.
    #[must_use]
    pub fn new(path: OutputPath, ps: PylonScene) -> ForceChains {
        ForceChains { path, ps }
    }
}

impl Output for ForceChains {
    fn write(&mut self, _: &Frame<'_, '_>) -> Result<(), Error> {
        Ok(())
    }

    fn finish(&mut self, f: &Frame<'_, '_>) -> Result<(), Error> {
        write_force_chains(&self.path, f.world, f.params, &self.ps).map(|_| ())
    }
}
