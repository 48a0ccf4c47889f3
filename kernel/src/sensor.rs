//! Instruments, read from the state the last step left: pressure cells on a wall (the
//! pylon's load cells) and velocity probes (its optical velocity sensors).
//!
//! A **pressure cell** is a disc of area A on a wall's surface, centred at a point of the
//! surface. Its reading is p = Σ (F·n)/A over the touching contacts of that wall whose
//! contact point — the closest point of the surface to the particle centre — lies within
//! the disc's radius √(A/π) of the centre, where F is the force of the contact on the
//! particle and n the surface normal at the contact point (into the particle), so that
//! F·n is the force the particle presses on the face with, positive in compression. On a
//! face n is the face's normal; across a prism's edge the closest point lies on the edge
//! and n is the contact normal, so a cell straddling two faces reads each contact once
//! along its own direction of push, whichever face it belongs to. The contact forces are
//! recomputed exactly as for the stress (see [`crate::stress`]): same law, current
//! history, no history advance.
//!
//! The **upstream-face load** of a wall (the pylon) is the streamwise force the grains
//! press its upstream face with: Σ −F_x over the wall's touching contacts whose surface
//! normal at the contact point (out of the wall, into the particle, as for a cell) points
//! upstream, n_x < 0 — a prism's faces turned to the flow and the edges between them —,
//! F the force of the contact on the particle. The same sum is split into height bands by
//! the contact point's height. It is a plain sum in the wall table's order, so it gives
//! the same bits for any thread count.
//!
//! A **velocity probe** is an axis-aligned box; its reading is the mean streamwise (x)
//! velocity of the particles whose centres lie in it, and how many there were.
//!
//! Nothing here allocates; results go to caller slices.

use crate::error::Error;
use crate::math::{self, Real};
use crate::params::Params;
use crate::world::World;

/// Most velocity probes read at once by [`World::probe_velocities`].
pub const MAX_PROBES: usize = 32;

/// A pressure cell: a disc on a wall's surface.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PressureCell {
    /// Index of the wall in [`Params::walls`] it is mounted on.
    pub wall: u8,
    /// Centre of the disc (a point of the wall's surface at the reading time), m.
    pub center: [Real; 3],
    /// Area of the disc, m².
    pub area: Real,
}

/// A velocity probe: the box `lo ≤ x < hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct VelocityProbe {
    /// Lower corner, m.
    pub lo: [Real; 3],
    /// Upper corner, m.
    pub hi: [Real; 3],
}

/// One velocity probe's reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ProbeReading {
    /// Mean streamwise velocity of the particles in the probe, m/s (0 when empty).
    pub velocity: f64,
    /// Particles in the probe.
    pub count: u32,
}

impl World<'_> {
    /// The pressure of each cell, Pa, into `out[k]` for `cells[k]` (see the module docs).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] when `out` is shorter than `cells`, a cell names a wall
    /// that does not exist, or its area is not positive.
    pub fn cell_pressures(
        &self,
        params: &Params,
        cells: &[PressureCell],
        out: &mut [f64],
    ) -> Result<(), Error> {
        let bad = |field| Err(Error::InvalidParameter { field });
        if out.len() < cells.len() {
            return bad("sensors: output shorter than the cells");
        }
        let mut mounted = [false; crate::params::MAX_WALLS];
        for cell in cells {
            if cell.wall as usize >= params.walls.len() {
                return bad("sensors.cell wall");
            }
            if !(cell.area.is_finite() && cell.area > 0.0) {
                return bad("sensors.cell_area");
            }
            mounted[cell.wall as usize] = true;
        }
        let out = &mut out[..cells.len()];
        out.fill(0.0);
        self.for_each_wall_hit(
            params,
            |w| mounted[w as usize],
            |wall, b, hit| {
                let foot = hit.closest.foot(b.x);
                let push = f64::from(hit.force.dot(hit.closest.normal));
                for (cell, p) in cells.iter().zip(out.iter_mut()) {
                    if cell.wall != wall {
                        continue;
                    }
                    let reach2 = cell.area / math::PI;
                    if (foot - math::vec3(cell.center)).length_squared() <= reach2 {
                        *p += push;
                    }
                }
            },
        );
        for (cell, p) in cells.iter().zip(out.iter_mut()) {
            *p /= f64::from(cell.area);
        }
        Ok(())
    }

    /// The upstream-face load of wall `wall` (see the module docs), N, and the same load
    /// in height bands: `bands[k]` gets the part whose contact points lie at heights
    /// z_lo + k·band_height ≤ z < z_lo + (k+1)·band_height, m (contacts outside every band
    /// count in the total only). The band values are overwritten.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] when the wall does not exist, or `bands` is not empty
    /// and `band_height` is not a positive finite length or `z_lo` is not finite.
    pub fn upstream_face_load(
        &self,
        params: &Params,
        wall: u8,
        z_lo: Real,
        band_height: Real,
        bands: &mut [f64],
    ) -> Result<f64, Error> {
        let bad = |field| Err(Error::InvalidParameter { field });
        if wall as usize >= params.walls.len() {
            return bad("face load wall");
        }
        let bands_ok = band_height.is_finite() && band_height > 0.0 && z_lo.is_finite();
        if !bands.is_empty() && !bands_ok {
            return bad("face load bands");
        }
        bands.fill(0.0);
        let mut total = 0.0f64;
        self.for_each_wall_hit(
            params,
            |w| w == wall,
            |_, b, hit| {
                if hit.closest.normal.x >= 0.0 {
                    return;
                }
                let push = -f64::from(hit.force.x);
                total += push;
                let z = (hit.closest.foot(b.x).z - z_lo) / band_height;
                if z >= 0.0 && z < bands.len() as Real {
                    // In range: the cast truncates towards zero.
                    bands[z as usize] += push;
                }
            },
        );
        Ok(total)
    }

    /// Each probe's reading into `out[k]` for `probes[k]`; probes beyond `out` or beyond
    /// [`MAX_PROBES`] are not read.
    pub fn probe_velocities(&self, probes: &[VelocityProbe], out: &mut [ProbeReading]) {
        let probes = &probes[..probes.len().min(out.len())];
        let out = &mut out[..probes.len()];
        let probes = &probes[..probes.len().min(MAX_PROBES)];
        let out = &mut out[..probes.len()];
        let mut sums = [0.0f64; MAX_PROBES];
        let mut counts = [0u32; MAX_PROBES];
        // The probes' bounding box first: most particles are far from every probe.
        let mut lo = [Real::INFINITY; 3];
        let mut hi = [Real::NEG_INFINITY; 3];
        for p in probes {
            for a in 0..3 {
                lo[a] = if p.lo[a] < lo[a] { p.lo[a] } else { lo[a] };
                hi[a] = if p.hi[a] > hi[a] { p.hi[a] } else { hi[a] };
            }
        }
        let inside = |x: [Real; 3], lo: &[Real; 3], hi: &[Real; 3]| {
            (0..3).all(|a| x[a] >= lo[a] && x[a] < hi[a])
        };
        for b in self.live_bodies() {
            let x = math::array(b.x);
            if !inside(x, &lo, &hi) {
                continue;
            }
            for (k, p) in probes.iter().enumerate() {
                if inside(x, &p.lo, &p.hi) {
                    sums[k] += f64::from(b.v.x);
                    counts[k] += 1;
                }
            }
        }
        for (k, r) in out.iter_mut().enumerate() {
            *r = ProbeReading {
                velocity: if counts[k] > 0 {
                    sums[k] / f64::from(counts[k])
                } else {
                    0.0
                },
                count: counts[k],
            };
        }
    }
}
