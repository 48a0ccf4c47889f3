//! The overlaps of the current contacts, for measuring them (the statistics a run under
//! [`crate::OverlapPolicy::Measure`] reports instead of stopping).
//!
//! Geometry only: every touching listed pair and particle–wall contact of the tables the
//! last [`World::step`] (or [`World::prime`]) left, at the current positions, in pair
//! table order then wall table order (fixed by the state, so the same for any thread
//! count). Nothing is allocated and no force is evaluated.

use crate::math::{self, Real};
use crate::neighbor;
use crate::params::Params;
use crate::wall;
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
    /// Visit the overlap of every touching contact (see the module docs).
    pub fn for_each_overlap(&self, params: &Params, mut visit: impl FnMut(&Overlap)) {
        let images = neighbor::image_shifts(&params.domain);
        let bodies = self.live_bodies();
        for (i, slot) in self.active_pairs() {
            let Some((a, b, del)) = neighbor::pair_branch(bodies, &images, i, slot) else {
                continue;
            };
            let rsq = del.length_squared();
            let radsum = a.radius + b.radius;
            if rsq >= radsum * radsum || rsq.is_nan() {
                continue;
            }
            let r = math::sqrt(rsq);
            let overlap = radsum - r;
            let rmin = if a.radius < b.radius {
                a.radius
            } else {
                b.radius
            };
            // The middle of the overlap, from i along −n (any direction for coincident
            // centres: the point is then i's centre).
            let inward = a.radius - 0.5 * overlap;
            let point = if r > 0.0 {
                a.x - del * (inward / r)
            } else {
                a.x
            };
            visit(&Overlap {
                ratio: overlap / rmin,
                wall: None,
                point: math::array(point),
                inside: false,
            });
        }
        let walls_now = wall::walls_at(params, self.time());
        for slot in self.active_walls() {
            let (Some(b), Some(now)) = (
                bodies.get(slot.particle as usize),
                walls_now.get(slot.wall as usize),
            ) else {
                continue;
            };
            let Some(c) = now.closest(b.x) else { continue };
            if c.distance >= b.radius {
                continue;
            }
            visit(&Overlap {
                ratio: (b.radius - c.distance) / b.radius,
                wall: Some(slot.wall),
                point: math::array(c.foot(b.x)),
                inside: c.face.is_some(),
            });
        }
    }
}
