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
use crate::params::{OverlapPolicy, Params, Shape, Wall, MAX_PRISM_VERTICES, MAX_WALLS};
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
    /// For a centre on or inside a prism's surface, the face that is least deep (the one
    /// whose normal this is); `None` outside a prism and for planes.
    pub face: Option<u8>,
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
                Some(Closest {
                    distance,
                    normal,
                    face: None,
                })
            }
            ShapeNow::Prism {
                corners,
                normals,
                count,
            } => Some(prism_closest(&corners[..count], &normals[..count], x)),
        }
    }
}

impl WallNow {
    /// Whether `x` lies in a segment's band, behind it (where the thin plate has nothing to
    /// touch).
    fn behind_segment(&self, x: Vec3) -> bool {
        match self.shape {
            ShapeNow::Plane {
                point,
                normal,
                z_lo,
                z_hi,
            } => {
                let segment = z_lo > Real::NEG_INFINITY || z_hi < Real::INFINITY;
                segment && x.z >= z_lo && x.z < z_hi && (x - point).dot(normal) < 0.0
            }
            ShapeNow::Prism { .. } => false,
        }
    }

    /// The outward normal of the face a centre inside a prism was least deep below at the
    /// last evaluation, from the history byte ([`side`]); `None` when it was not inside.
    fn inside_normal(&self, side: u8) -> Option<Vec3> {
        let ShapeNow::Prism { normals, count, .. } = self.shape else {
            return None;
        };
        let k = usize::from(side.checked_sub(side::INSIDE)?);
        (side != side::CROSSED && k < count)
            .then(|| math::vec3([normals[k][0], normals[k][1], 0.0]))
    }

    /// Whether the wall is a full (unbounded) plane.
    pub(crate) fn is_full_plane(&self) -> bool {
        matches!(self.shape, ShapeNow::Plane { z_lo, z_hi, .. }
            if z_lo == Real::NEG_INFINITY && z_hi == Real::INFINITY)
    }
}

/// The wall-contact history byte ([`crate::storage::WallSlot`]`::side`): where the centre
/// was at the contact's last evaluation. A crossing is a change of side that no contact
/// normal can follow, so it needs the step before: one byte per wall contact, no
/// allocation.
pub(crate) mod side {
    /// Not touching (or not evaluated yet).
    pub const NONE: u8 = 0;
    /// Touching from the particles' side of the surface.
    pub const FRONT: u8 = 1;
    /// Centre inside a prism, below face `k`: `INSIDE + k`.
    pub const INSIDE: u8 = 2;
    /// Crossed (the step stops under [`crate::OverlapPolicy::Measure`]).
    pub const CROSSED: u8 = u8::MAX;
}

/// Every wall of `params` where it stands at time `t`, s (in wall-table order; f64 time,
/// as the world keeps it).
pub(crate) fn walls_at(params: &Params, t: f64) -> heapless::Vec<WallNow, MAX_WALLS> {
    params
        .walls
        .iter()
        .map(|w| WallNow::at(w, t, params.ramp_time))
        .collect()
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
                face: None,
            }
        }
        _ => {
            let nk = normals[deepest.1];
            Closest {
                distance: deepest.0,
                normal: math::vec3([nk[0], nk[1], 0.0]),
                face: Some(deepest.1 as u8),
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
///
/// `side` is the contact's history byte ([`side`]); under [`OverlapPolicy::Measure`] it
/// becomes [`side::CROSSED`] (and no force acts) when the centre crossed the wall so that
/// the contact normal flips:
/// - a full plane: the centre is more than one radius behind it (d ≤ −R);
/// - a segment (a thin plate): the centre is behind it, and touched it from the front at
///   the last evaluation (a centre entering the band from a neighbouring segment while
///   behind it has nothing to touch, as with [`OverlapPolicy::Stop`]);
/// - a prism: a centre inside is pushed out through its least-deep face, with its depth
///   below it. Inside a convex prism the least-deep face changes on the prism's medial axis
///   (the points equally deep below two faces); the contact is crossed when it changes while
///   the centre is more than one radius deep — the whole grain inside the pylon, on its way
///   through to another face — or when the centre leaves a thin prism through the far side
///   (the face it now touches from outside opposes the one it was below). A change at less
///   than a radius deep is a grain over an edge (at the wedge's nose the medial axis meets
///   the surface, and a grain pushed onto the edge sits on it): it is held, the push turning
///   to the new face as it turns over an edge from outside.
///
/// A centre closer to the surface than 10⁻³ R (on or behind it) has no usable branch
/// vector; under `Measure` the law acts along the surface normal with the true overlap
/// R − d, Fₙ = kₙ·(R − d) (d < 0 behind the surface, so the push keeps growing with the
/// penetration); under `Stop` it acts at d = 10⁻³ R (the force stops growing, and the
/// overlap guard stops the run).
#[inline(always)]
pub(crate) fn wall_contact(
    body: &Body,
    wall: &WallNow,
    law: &Law,
    dt: Real,
    policy: OverlapPolicy,
    shear: &mut Vec3,
    side: &mut u8,
) -> Option<WallHit> {
    let measure = policy == OverlapPolicy::Measure;
    let Some(closest) = wall.closest(body.x) else {
        *side = if measure && *side == side::FRONT && wall.behind_segment(body.x) {
            side::CROSSED
        } else {
            side::NONE
        };
        *shear = Vec3::ZERO;
        return None;
    };
    let d = closest.distance;
    if d >= body.radius {
        *shear = Vec3::ZERO;
        *side = side::NONE;
        return None;
    }
    let was_inside = (side::INSIDE..side::CROSSED).contains(side);
    let crossed = measure
        && match closest.face {
            Some(k) => was_inside && *side != side::INSIDE + k && d < -body.radius,
            // Out of a prism through the far side: the push of the face it now touches
            // opposes the one it was below.
            None => {
                (d <= -body.radius && wall.is_full_plane())
                    || wall
                        .inside_normal(*side)
                        .is_some_and(|n| n.dot(closest.normal) < 0.0)
            }
        };
    if crossed {
        *side = side::CROSSED;
        *shear = Vec3::ZERO;
        return None;
    }
    *side = match closest.face {
        Some(k) => side::INSIDE + k,
        None => side::FRONT,
    };
    let near = body.radius * 1e-3;
    let (d_eff, radsum) = if d > near {
        (d, body.radius)
    } else if measure {
        // The branch vector at 10⁻³ R along the normal, and the radius sum that gives the
        // true overlap: radsum − r = R − d.
        (near, near + (body.radius - d))
    } else {
        // Evaluated at 10⁻³ R: the force still pushes out; the true overlap is reported,
        // and the overlap guard (ratio <= 1) stops on it.
        (near, body.radius)
    };
    let del = closest.normal * d_eff;
    let touch = Touch {
        del,
        r: d_eff,
        radsum,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{test_params, ContactLaw, Domain, OverlapPolicy};
    use crate::storage::InlineStorage;
    use crate::{Cause, Error, Serial, Sphere, World};

    const E: Real = 1e5;
    const R: Real = 0.04;

    /// A square prism of half-width `a` centred at (0.5, 0.5).
    fn square(a: Real) -> Wall {
        let (c0, c1) = (0.5 - a, 0.5 + a);
        Wall::prism(&[[c0, c0], [c1, c0], [c1, c1], [c0, c1]]).unwrap()
    }

    fn undamped() -> Law {
        Law::new(ContactLaw::Linear {
            modulus: E,
            stiffness_ratio: 2.5,
            damping_normal: 0.0,
            damping_shear: 0.0,
            mu: 0.5,
        })
    }

    fn body_at(x: Vec3) -> Body {
        let mass = 500.0 * (4.0 / 3.0) * math::PI * R * R * R;
        Body {
            x,
            v: Vec3::ZERO,
            w: Vec3::ZERO,
            radius: R,
            mass,
            inv_mass: 1.0 / mass,
            inv_inertia: 1.0 / (0.4 * mass * R * R),
        }
    }

    /// The contact of a sphere of radius R at rest at `x` with `wall`, from history `side`.
    fn touch(wall: &WallNow, x: Vec3, policy: OverlapPolicy, side: &mut u8) -> Option<WallHit> {
        let mut shear = Vec3::ZERO;
        wall_contact(
            &body_at(x),
            wall,
            &undamped(),
            1e-5,
            policy,
            &mut shear,
            side,
        )
    }

    #[test]
    fn a_centre_inside_the_prism_is_pushed_out_of_its_nearest_face_with_the_true_overlap() {
        let wall = WallNow::at(&square(0.2), 0.0, 0.0);
        // The wall stiffness E·π·R; centres 0.5 R and 1.5 R inside the face x = 0.3
        // (outward normal −x), off the medial axis.
        let kn = E * math::PI * R;
        for depth in [0.5 * R, 1.5 * R] {
            let x = Vec3::new(0.3 + depth, 0.45, 0.5);
            let mut side = side::NONE;
            let hit = touch(&wall, x, OverlapPolicy::Measure, &mut side).unwrap();
            let d = -depth;
            let expected = kn * (R - d);
            assert!(
                math::abs(hit.force.x + expected) < 1e-5 * expected,
                "{:?} vs {}",
                hit.force,
                -expected
            );
            assert!(math::abs(hit.force.y) < 1e-6 * expected && hit.force.z == 0.0);
            assert!(math::abs(hit.overlap_ratio - (R - d) / R) < 1e-5);
            // Face 3 runs from corner (c0, c1) to (c0, c0): the face x = 0.3.
            assert_eq!(side, side::INSIDE + 3);
        }
        // Under Stop the law acts at 10⁻³ R: the force stops growing.
        let x = Vec3::new(0.3 + 0.5 * R, 0.45, 0.5);
        let hit = touch(&wall, x, OverlapPolicy::Stop, &mut { side::NONE }).unwrap();
        let clamped = kn * (R - 1e-3 * R);
        assert!(
            math::abs(hit.force.x + clamped) < 1e-5 * clamped,
            "{:?}",
            hit.force
        );
    }

    #[test]
    fn a_grain_turning_over_an_edge_inside_the_prism_is_held() {
        // Below face 3 (x = 0.3) at the last step, now 1 mm below face 0 (y = 0.3) and
        // 20 mm below face 3: the least-deep face changed less than a radius deep.
        let wall = WallNow::at(&square(0.2), 0.0, 0.0);
        let mut side = side::INSIDE + 3;
        let x = Vec3::new(0.32, 0.301, 0.5);
        let hit = touch(&wall, x, OverlapPolicy::Measure, &mut side).unwrap();
        assert_eq!(side, side::INSIDE);
        let expected = E * math::PI * R * (R + 0.001);
        assert!(
            math::abs(hit.force.y + expected) < 1e-4 * expected,
            "{:?}",
            hit.force
        );
    }

    #[test]
    fn a_centre_behind_a_full_plane_is_held_up_to_one_radius_then_stops() {
        let wall = WallNow::at(&Wall::floor(0.0), 0.0, 0.0);
        let kn = E * math::PI * R;
        let contact = |z: Real, side: &mut u8| {
            touch(&wall, Vec3::new(0.5, 0.5, z), OverlapPolicy::Measure, side)
        };
        let mut s = side::NONE;
        let hit = contact(-0.5 * R, &mut s).unwrap();
        assert!(
            math::abs(hit.force.z - kn * 1.5 * R) < 1e-5 * kn * R,
            "{:?}",
            hit.force
        );
        assert_eq!(s, side::FRONT);
        assert!(contact(-1.01 * R, &mut s).is_none());
        assert_eq!(s, side::CROSSED);
    }

    #[test]
    fn a_centre_that_touched_a_segment_and_got_behind_it_crossed() {
        let seg = Wall::segment([0.1, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.5]);
        let wall = WallNow::at(&seg, 0.0, 0.0);
        let mut s = side::NONE;
        let at =
            |x: Real, s: &mut u8| touch(&wall, Vec3::new(x, 0.5, 0.25), OverlapPolicy::Measure, s);
        // Entering the band while behind it: nothing to touch, no crossing.
        assert!(at(0.09, &mut s).is_none());
        assert_eq!(s, side::NONE);
        // Touching from the front, then behind: crossed.
        assert!(at(0.12, &mut s).is_some());
        assert_eq!(s, side::FRONT);
        assert!(at(0.099, &mut s).is_none());
        assert_eq!(s, side::CROSSED);
    }

    fn world_params(policy: OverlapPolicy) -> crate::Params {
        let domain = Domain {
            lo: [0.0; 3],
            hi: [1.0; 3],
            periodic: [false; 3],
        };
        let mut p = test_params(domain, (0.0, 0.0), 0.01);
        p.contact = ContactLaw::Linear {
            modulus: E,
            stiffness_ratio: 2.5,
            damping_normal: 0.0,
            damping_shear: 0.0,
            mu: 0.5,
        };
        p.dt = 2e-5;
        p.max_overlap_ratio = 1.0;
        p.overlap = policy;
        let _ = p.walls.push(square(0.1));
        p
    }

    /// A sphere driven by a constant load into a square prism 0.2 m wide: the push of the
    /// face it entered by holds it up to the medial axis.
    fn drive_through(policy: OverlapPolicy) -> (Error, Real) {
        let mut storage: InlineStorage<2, 8, 8, 0, 8, 513> = InlineStorage::new();
        let mut world = World::new(storage.view()).unwrap();
        let params = world_params(policy);
        world
            .spawn(Sphere::at_rest([0.4 - R, 0.501, 0.5], R, 500.0))
            .unwrap();
        let kn = E * math::PI * R;
        // 1.5 times the entry face's push at the medial axis, kₙ·(R + 0.1 m).
        world.set_load(0, [1.5 * kn * (R + 0.1), 0.0, 0.0]).unwrap();
        for _ in 0..20_000 {
            if let Err(e) = world.step(&params, &Serial) {
                return (e, world.position(0).unwrap()[0]);
            }
        }
        panic!("no stop");
    }

    #[test]
    fn a_sphere_driven_to_the_prisms_medial_axis_stops_with_the_named_cause() {
        let (err, x) = drive_through(OverlapPolicy::Measure);
        assert!(
            matches!(
                err,
                Error::Unstable {
                    particle: 0,
                    cause: Cause::ThroughPrism { wall: 0 },
                    ..
                }
            ),
            "{err:?}"
        );
        // It entered by the face x = 0.4; at y = 0.501 the face y = 0.6 becomes the least
        // deep at x = 0.499, 0.099 m (more than a radius) inside: the stop comes there,
        // within a step's travel.
        assert!(x > 0.499 && x < 0.502, "{x}");
        // Under Stop the overlap guard stops it first, at the surface (ratio 1).
        let (err, x) = drive_through(OverlapPolicy::Stop);
        assert!(
            matches!(
                err,
                Error::Unstable {
                    cause: Cause::Overlap,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(x < 0.401, "{x}");
    }
}
