//! Walls: where they are at a given time, the closest point of a wall to a particle, and
//! the particle–wall contact (the same law as between particles, with the wall as a
//! partner of infinite mass and zero radius).
//!
//! Three shapes: an infinite plane, a plane segment acting on a band of centre heights
//! (one piece of a segmented end wall), and a vertical convex prism (the pylon). Each
//! contact is between a particle and the closest point of the wall's surface, so a
//! particle touches a convex prism once, also across an edge: on a face the normal is the
//! face's, over an edge it turns continuously from one face's to the next.

use crate::contact::{self, Coefficients, Law, Touch};
use crate::math::{self, Real, Vec3};
use crate::params::{Shape, Wall, MAX_PRISM_VERTICES};
use crate::storage::Body;

/// A wall's geometry resolved for the current step.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ShapeNow {
    /// A plane, optionally limited to centre heights `z_lo ≤ z < z_hi`.
    Plane {
        /// A point of the plane now, m.
        point: Vec3,
        /// Unit normal into the particle side.
        normal: Vec3,
        /// Lowest centre height it acts on, m (−∞ for a full plane).
        z_lo: Real,
        /// Centre height from which it no longer acts, m (+∞ for a full plane).
        z_hi: Real,
    },
    /// A vertical convex prism.
    Prism {
        /// Corners now (x, y), counter-clockwise, m.
        corners: [[Real; 2]; MAX_PRISM_VERTICES],
        /// Outward unit normal of the face from corner k to corner k+1.
        normals: [[Real; 2]; MAX_PRISM_VERTICES],
        /// Corners in use.
        count: usize,
    },
}

/// A wall resolved for the current step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallNow {
    /// Geometry now.
    pub shape: ShapeNow,
    /// Velocity, m/s.
    pub velocity: Vec3,
}

/// The drive's motion at `time` (s) for a ramp of `ramp` s: (the distance travelled per
/// unit of full velocity, s; the fraction of the full velocity reached). The velocity
/// rises linearly from 0 to full over the ramp, then stays.
#[inline]
pub(crate) fn ramp_motion(time: f64, ramp: Real) -> (Real, Real) {
    let ramp = f64::from(ramp);
    if ramp <= 0.0 || time >= ramp {
        ((time - 0.5 * ramp.max(0.0)) as Real, 1.0)
    } else {
        ((0.5 * time * time / ramp) as Real, (time / ramp) as Real)
    }
}

/// The closest point of a wall to a particle centre.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Closest {
    /// Signed distance of the centre from the surface, m (negative behind a plane or
    /// inside a prism).
    pub distance: Real,
    /// Unit normal of the surface there, pointing to the centre's side.
    pub normal: Vec3,
}

impl Closest {
    /// The surface point closest to the centre `x`, m.
    #[inline(always)]
    pub(crate) fn foot(&self, x: Vec3) -> Vec3 {
        x - self.normal * self.distance
    }
}

impl WallNow {
    /// The wall at simulated time `time`, s: it translates with its velocity, reached
    /// from rest over `ramp` s (see [`crate::Params::ramp_time`]).
    pub(crate) fn at(wall: &Wall, time: f64, ramp: Real) -> WallNow {
        let (travel, speed) = ramp_motion(time, ramp);
        let shift = math::vec3(wall.velocity) * travel;
        let v = math::vec3(wall.velocity) * speed;
        let shape = match wall.shape {
            Shape::Plane { point, normal } => ShapeNow::Plane {
                point: math::vec3(point) + shift,
                normal: math::vec3(normal),
                z_lo: Real::NEG_INFINITY,
                z_hi: Real::INFINITY,
            },
            Shape::Segment {
                point,
                normal,
                z_range,
            } => ShapeNow::Plane {
                point: math::vec3(point) + shift,
                normal: math::vec3(normal),
                z_lo: z_range[0] + shift.z,
                z_hi: z_range[1] + shift.z,
            },
            Shape::Prism { vertices, count } => {
                let count = count as usize;
                let mut corners = [[0.0; 2]; MAX_PRISM_VERTICES];
                let mut normals = [[0.0; 2]; MAX_PRISM_VERTICES];
                for k in 0..count {
                    corners[k] = [vertices[k][0] + shift.x, vertices[k][1] + shift.y];
                }
                for k in 0..count {
                    let (a, b) = (corners[k], corners[(k + 1) % count]);
                    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                    let len = math::sqrt(ex * ex + ey * ey);
                    normals[k] = [ey / len, -ex / len];
                }
                ShapeNow::Prism {
                    corners,
                    normals,
                    count,
                }
            }
        };
        WallNow { shape, velocity: v }
    }

    /// Whether a centre at `x` may come within `reach` (m) of the wall before the lists
    /// are rebuilt, given that centres move less than `skin` (m) in that time.
    #[inline]
    pub(crate) fn within(&self, x: Vec3, reach: Real, skin: Real) -> bool {
        match self.shape {
            ShapeNow::Plane {
                point,
                normal,
                z_lo,
                z_hi,
            } => {
                let d = (x - point).dot(normal);
                let segment = z_lo > Real::NEG_INFINITY || z_hi < Real::INFINITY;
                x.z >= z_lo - skin && x.z < z_hi + skin && d < reach && !(segment && d < -skin)
            }
            ShapeNow::Prism { .. } => self.closest(x).is_some_and(|c| c.distance < reach),
        }
    }

    /// The closest point of the wall to the centre `x`, or `None` when the wall does not
    /// act on a centre there (outside a segment's band).
    #[inline(always)]
    pub(crate) fn closest(&self, x: Vec3) -> Option<Closest> {
        match self.shape {
            ShapeNow::Plane {
                point,
                normal,
                z_lo,
                z_hi,
            } => {
                if x.z < z_lo || x.z >= z_hi {
                    return None;
                }
                let distance = (x - point).dot(normal);
                // A segment is a thin plate: a centre behind it (one that entered the band
                // from a neighbouring segment further along) has nothing to touch. A full
                // plane keeps the contact, so that the overlap guard sees a penetration.
                let segment = z_lo > Real::NEG_INFINITY || z_hi < Real::INFINITY;
                if segment && distance < 0.0 {
                    return None;
                }
                Some(Closest { distance, normal })
            }
            ShapeNow::Prism {
                corners,
                normals,
                count,
            } => Some(prism_closest(&corners[..count], &normals[..count], x)),
        }
    }
}

/// Closest point of a vertical convex prism to `x`: outside, the nearest point of the
/// nearest face (a corner included); inside, the face least deep, at negative distance.
fn prism_closest(corners: &[[Real; 2]], normals: &[[Real; 2]], x: Vec3) -> Closest {
    let n = corners.len();
    let (px, py) = (x.x, x.y);
    let mut deepest = (Real::NEG_INFINITY, 0usize);
    let mut best: Option<(Real, Real, Real)> = None; // (squared distance, dx, dy)
    for k in 0..n {
        let (a, b, nk) = (corners[k], corners[(k + 1) % n], normals[k]);
        let (rx, ry) = (px - a[0], py - a[1]);
        let s = rx * nk[0] + ry * nk[1];
        if s > deepest.0 {
            deepest = (s, k);
        }
        if s <= 0.0 {
            continue;
        }
        // Outside this face's plane: the nearest point of the face segment.
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let t = (rx * ex + ry * ey) / (ex * ex + ey * ey);
        let t = t.clamp(0.0, 1.0);
        let (dx, dy) = (rx - t * ex, ry - t * ey);
        let d2 = dx * dx + dy * dy;
        if best.is_none_or(|(b2, _, _)| d2 < b2) {
            best = Some((d2, dx, dy));
        }
    }
    match best {
        Some((d2, dx, dy)) if d2 > 0.0 => {
            let d = math::sqrt(d2);
            Closest {
                distance: d,
                normal: math::vec3([dx / d, dy / d, 0.0]),
            }
        }
        _ => {
            let nk = normals[deepest.1];
            Closest {
                distance: deepest.0,
                normal: math::vec3([nk[0], nk[1], 0.0]),
            }
        }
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
    /// The closest point it was evaluated at.
    pub closest: Closest,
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
    let Some(closest) = wall.closest(body.x) else {
        *shear = Vec3::ZERO;
        return None;
    };
    let d = closest.distance;
    if d >= body.radius {
        *shear = Vec3::ZERO;
        return None;
    }
    // A centre on or behind the surface has no usable normal distance: evaluate the law
    // at a tiny positive one (the force still pushes out) and report the true overlap,
    // which the overlap guard (ratio <= 1) then stops on.
    let d_eff = if d > body.radius * 1e-3 {
        d
    } else {
        body.radius * 1e-3
    };
    let del = closest.normal * d_eff;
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
        closest,
    })
}
