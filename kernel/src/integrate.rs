//! Integration: velocity Verlet for translation and rotation (spheres, isotropic inertia).
//!
//! Each step: v ← v + (F/m)·dt/2, x ← x + v·dt, ω ← ω + (τ/I)·dt/2 ("kick-drift", here), then
//! forces at the new positions, then v ← v + (F/m)·dt/2, ω ← ω + (τ/I)·dt/2 (the closing
//! kick, fused into the gather). The same splitting as LAMMPS `fix nve/sphere`, so runs
//! port 1:1. Fixed particles have zero inverse mass and inertia and never move.

use crate::math::{self, Real, Vec3};
use crate::storage::{Aux, Body};

/// One chunk of the kick-drift phase.
pub(crate) struct DriftJob<'a> {
    pub bodies: &'a mut [Body],
    pub aux: &'a mut [Aux],
}

/// Half kick with the last step's loads, then drift.
pub(crate) fn kick_drift(job: &mut DriftJob<'_>, gravity: Vec3, dt: Real) {
    for (b, a) in job.bodies.iter_mut().zip(job.aux.iter_mut()) {
        kick_drift_one(b, a, gravity, dt);
    }
}

/// [`kick_drift`] of one particle (the assembly of a single range calls it just ahead of
/// the pairs that need the particle, while its record is in cache).
#[inline(always)]
pub(crate) fn kick_drift_one(b: &mut Body, a: &mut Aux, gravity: Vec3, dt: Real) {
    if b.inv_mass == 0.0 {
        return;
    }
    let half = 0.5 * dt;
    b.v += (a.force * b.inv_mass + gravity) * half;
    // Compensated (Kahan) drift: in f32 a slow particle's step v·dt is a few ulps of its
    // position, and plain rounding would bias its path by up to half an ulp per step,
    // always the same way; the carried error keeps the trajectory exact to rounding of the
    // sum instead.
    let y = b.v * dt - math::vec3(a.x_err);
    let t = b.x + y;
    a.x_err = ((t - b.x) - y).to_array();
    b.x = t;
    b.w += a.torque * (b.inv_inertia * half);
}

/// The closing half kick of one particle with its new loads.
#[inline(always)]
pub(crate) fn closing_kick(b: &mut Body, force: Vec3, torque: Vec3, gravity: Vec3, dt: Real) {
    if b.inv_mass == 0.0 {
        return;
    }
    let half = 0.5 * dt;
    b.v += (force * b.inv_mass + gravity) * half;
    b.w += torque * (b.inv_inertia * half);
}
