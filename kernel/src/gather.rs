//! The gather phase: each particle sums its pair results in a fixed order (its pairs as `i`,
//! then as `j`, both ascending), adds its wall contacts, and takes the closing half kick.
//!
//! Parallel over particle ranges with no shared writes, so the sums — and every bit of the
//! state — are the same for any number of threads.

use crate::contact::Law;
use crate::integrate;
use crate::math::{self, Real, Vec3};
use crate::storage::{Aux, Body, PairOut, WallSlot};
use crate::wall::{self, WallNow};

/// What one gather chunk found.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct GatherStats {
    /// Largest bound on a particle's distance from its list-build position after the next
    /// drift, m.
    pub max_next_displacement: Real,
    /// Largest displacement of the next drift alone, m.
    pub max_next_step: Real,
    /// Touching particle–wall pairs.
    pub wall_contacts: u32,
    /// Largest wall overlap as a fraction of the radius.
    pub max_wall_overlap_ratio: Real,
    /// Storage index of that particle.
    pub worst_particle: u32,
    /// First particle with a non-finite state (storage index + 1; 0 = none).
    pub non_finite: u32,
}

/// One chunk of the gather phase: particles `first ..` with their wall slots.
pub(crate) struct GatherJob<'a> {
    pub first: usize,
    pub bodies: &'a mut [Body],
    pub aux: &'a mut [Aux],
    pub walls: &'a mut [WallSlot],
    pub wall_base: u32,
    pub stats: GatherStats,
}

/// Shared, read-only inputs of the gather.
pub(crate) struct GatherInput<'a> {
    pub pair_out: &'a [PairOut],
    pub pairs_by_j: &'a [u32],
    pub walls_now: &'a [WallNow],
    pub law: &'a Law,
    pub gravity: Vec3,
    /// Time step, s.
    pub dt: Real,
    /// Time by which shear histories advance (0 when priming), s.
    pub history_dt: Real,
    /// Whether to take the closing half kick.
    pub kick: bool,
}

/// Sum the loads of every particle of the chunk and close its step.
pub(crate) fn gather(job: &mut GatherJob<'_>, input: &GatherInput<'_>) {
    let mut stats = GatherStats::default();
    let dt = input.dt;
    for (k, (b, a)) in job.bodies.iter_mut().zip(job.aux.iter_mut()).enumerate() {
        let mut force = Vec3::ZERO;
        let mut lever = Vec3::ZERO;
        for out in &input.pair_out[a.pairs.0 as usize..a.pairs.1 as usize] {
            force += out.force;
            lever += out.lever;
        }
        for &q in &input.pairs_by_j[a.pairs_as_j.0 as usize..a.pairs_as_j.1 as usize] {
            let out = &input.pair_out[q as usize];
            force -= out.force;
            lever += out.lever;
        }
        let mut torque = lever * -b.radius;

        let lo = (a.walls.0 - job.wall_base) as usize;
        let hi = (a.walls.1 - job.wall_base) as usize;
        for slot in &mut job.walls[lo..hi] {
            let w = &input.walls_now[slot.wall as usize];
            if let Some(hit) =
                wall::wall_contact(b, w, input.law, input.history_dt, &mut slot.shear)
            {
                force += hit.force;
                torque += hit.torque;
                stats.wall_contacts += 1;
                if hit.overlap_ratio > stats.max_wall_overlap_ratio {
                    stats.max_wall_overlap_ratio = hit.overlap_ratio;
                    stats.worst_particle = (job.first + k) as u32;
                }
            }
        }

        a.force = force;
        a.torque = torque;
        if input.kick {
            integrate::closing_kick(b, force, torque, input.gravity, dt);
        }

        if !(b.x.is_finite() && b.v.is_finite() && b.w.is_finite() && force.is_finite()) {
            if stats.non_finite == 0 {
                stats.non_finite = (job.first + k) as u32 + 1;
            }
            continue;
        }
        if b.inv_mass != 0.0 {
            let next_step =
                math::length(b.v + (force * b.inv_mass + input.gravity) * (0.5 * dt)) * dt;
            let bound = math::length(b.x - a.x_ref) + next_step;
            if bound > stats.max_next_displacement {
                stats.max_next_displacement = bound;
            }
            if next_step > stats.max_next_step {
                stats.max_next_step = next_step;
            }
        }
    }
    job.stats = stats;
}
