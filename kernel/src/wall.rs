//! Planar walls: where they are at a given time, and the particle–wall contact (the same
//! law as between particles, with the wall as a partner of infinite mass and zero radius).

use crate::contact::{self, Coefficients, Law, Touch};
use crate::math::{self, Real, Vec3};
use crate::params::Wall;
use crate::storage::Body;

/// A wall resolved for the current step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallNow {
    /// A point of the plane now, m.
    pub point: Vec3,
    /// Unit normal into the particle side.
    pub normal: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
}

impl WallNow {
    /// The wall at simulated time `time`, s (it translates with its velocity).
    pub(crate) fn at(wall: &Wall, time: f64) -> WallNow {
        let v = math::vec3(wall.velocity);
        WallNow {
            point: math::vec3(wall.point) + v * (time as Real),
            normal: math::vec3(wall.normal),
            velocity: v,
        }
    }

    /// Signed distance of a point from the plane, m (positive on the particle side).
    #[inline(always)]
    pub(crate) fn distance(&self, x: Vec3) -> Real {
        (x - self.point).dot(self.normal)
    }
}

/// Result of one particle–wall contact.
pub(crate) struct WallHit {
    /// Force on the particle, N.
    pub force: Vec3,
    /// Torque on the particle, N·m.
    pub torque: Vec3,
    /// Overlap as a fraction of the radius.
    pub overlap_ratio: Real,
}

/// The particle–wall contact, or `None` (and the history reset) when they do not touch.
#[inline(always)]
pub(crate) fn wall_contact(
    body: &Body,
    wall: &WallNow,
    law: &Law,
    dt: Real,
    shear: &mut Vec3,
) -> Option<WallHit> {
    let d = wall.distance(body.x);
    if d >= body.radius {
        *shear = Vec3::ZERO;
        return None;
    }
    // A centre on or behind the plane has no usable normal distance: evaluate the law at a
    // tiny positive one (the force still pushes out) and report the true overlap, which the
    // overlap guard (ratio <= 1) then stops on.
    let d_eff = if d > body.radius * 1e-3 {
        d
    } else {
        body.radius * 1e-3
    };
    let del = wall.normal * d_eff;
    let touch = Touch {
        del,
        r: d_eff,
        radsum: body.radius,
        vrel: body.v - wall.velocity,
        spin: body.w * body.radius,
    };
    let c: Coefficients = law.coefficients(body.radius, 0.0, body.mass);
    let (force, lever) = contact::force(&touch, &c, law, dt, shear);
    Some(WallHit {
        force,
        torque: lever * -body.radius,
        overlap_ratio: (body.radius - d) / body.radius,
    })
}
