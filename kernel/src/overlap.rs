//! The overlaps of the current contacts, for measuring them (the statistics a run under
//! [`crate::OverlapPolicy::Measure`] reports instead of stopping).
//!
//! Geometry only: every touching listed pair and particle–wall contact of the tables the
//! last [`World::step`] (or [`World::prime`]) left, at the current positions, each once:
//! a range of particles visits its rows' pairs and a range of the wall table its wall
//! contacts, each in table order (fixed by the state). Nothing is allocated and no force
//! is evaluated.

use crate::exec::{even_bounds, Executor, Phase, MAX_CHUNKS};
use crate::math::{self, Real, Vec3};
use crate::neighbor;
use crate::params::Params;
use crate::storage::{Body, PairSlot, WallSlot};
use crate::wall::{self, WallNow};
use crate::world::World;

/// One contact's overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Overlap {
    /// Overlap over the smaller radius: (R₁ + R₂ − |x₁ − x₂|)/min(R₁, R₂) for a pair,
    /// (R − d)/R for a wall (d the signed distance of the centre from the surface,
    /// negative behind it, so the ratio exceeds 1 for a centre behind the surface).
    pub ratio: Real,
    /// The wall's index in [`Params::walls`], or `None` for a particle pair.
    pub wall: Option<u8>,
    /// The contact point, m: the middle of the overlap on the line of centres, or the
    /// foot point of the centre on the wall.
    pub point: [Real; 3],
    /// Whether the centre is on or inside a prism's surface (a deep penetration).
    pub inside: bool,
}

impl World<'_> {
    /// Visit the overlap of every touching contact (see the module docs) on `exec`'s
    /// threads: range `t` of the particles (and of the wall table) visits its contacts
    /// into `accs[t]`, in table order within the range; `accs.len()` ranges (at most
    /// [`MAX_CHUNKS`]; with one accumulator and [`crate::Serial`], the plain walk). Every
    /// contact is visited once, so what the accumulators sum in an order-independent way
    /// (counts, maxima) is the same for any number of them.
    pub fn for_each_overlap<E: Executor, A: Send>(
        &self,
        exec: &E,
        params: &Params,
        accs: &mut [A],
        visit: &(dyn Fn(&mut A, &Overlap) + Sync),
    ) {
        let k = accs.len().min(MAX_CHUNKS);
        if k == 0 {
            return;
        }
        let images = neighbor::image_shifts(&params.domain);
        let walls_now = wall::walls_at(params, self.time());
        let (bodies, aux, pairs) = (
            self.live_bodies(),
            self.live_aux(),
            self.active_pair_slots(),
        );
        let walls = self.active_walls();
        let particle_bounds = even_bounds(bodies.len(), k);
        let wall_bounds = even_bounds(walls.len(), k);
        let mut jobs: heapless::Vec<(usize, &mut A), MAX_CHUNKS> =
            accs.iter_mut().take(k).enumerate().collect();
        exec.run(Phase::Overlaps, &mut jobs, &|(t, acc)| {
            let first = particle_bounds[*t];
            let rows = &aux[first..particle_bounds[*t + 1]];
            for (i, slot) in neighbor::pairs_with_rows(pairs, rows) {
                if let Some(o) = pair_overlap(bodies, &images, first + i, slot) {
                    visit(acc, &o);
                }
            }
            for slot in &walls[wall_bounds[*t]..wall_bounds[*t + 1]] {
                if let Some(o) = wall_overlap(bodies, &walls_now, slot) {
                    visit(acc, &o);
                }
            }
        });
    }
}

/// The overlap of listed pair `slot` in particle `i`'s row, if the two touch.
fn pair_overlap(
    bodies: &[Body],
    images: &[Vec3; 27],
    i: usize,
    slot: &PairSlot,
) -> Option<Overlap> {
    let (a, b, del) = neighbor::pair_branch(bodies, images, i, slot)?;
    let rsq = del.length_squared();
    let radsum = a.radius + b.radius;
    if rsq >= radsum * radsum || rsq.is_nan() {
        return None;
    }
    let r = math::sqrt(rsq);
    let overlap = radsum - r;
    let rmin = if a.radius < b.radius {
        a.radius
    } else {
        b.radius
    };
    // The middle of the overlap, from i along −n (any direction for coincident centres:
    // the point is then i's centre).
    let inward = a.radius - 0.5 * overlap;
    let point = if r > 0.0 {
        a.x - del * (inward / r)
    } else {
        a.x
    };
    Some(Overlap {
        ratio: overlap / rmin,
        wall: None,
        point: math::array(point),
        inside: false,
    })
}

/// The overlap of wall contact `slot` with its wall as it is now (`walls_now`), if any.
fn wall_overlap(bodies: &[Body], walls_now: &[WallNow], slot: &WallSlot) -> Option<Overlap> {
    let (b, now) = (
        bodies.get(slot.particle as usize)?,
        walls_now.get(slot.wall as usize)?,
    );
    let c = now.closest(b.x)?;
    if c.distance >= b.radius {
        return None;
    }
    Some(Overlap {
        ratio: (b.radius - c.distance) / b.radius,
        wall: Some(slot.wall),
        point: math::array(c.foot(b.x)),
        inside: c.face.is_some(),
    })
}
