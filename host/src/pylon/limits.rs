//! Where the method fails in this scene, said plainly: a kernel stop explained as the
//! limit that was crossed, where, and what would fix it.
//!
//! The soft reference particles (E = 1e5 Pa) meet an obstacle at the flow velocity U with
//! an impact overlap of about U·√(m/kₙ); against a wall kₙ = E·π·R and m = ρ·4/3·πR³, so
//! δ/R ≈ U·√(4ρR/(3E)) — 0.16 at 10 m/s, 0.65 at 40 m/s for R = 40 mm, ρ = 500 kg/m³.
//! The overlap guard (`run.max_overlap_ratio`) stops a run whose contacts go past it: the
//! physics of such a contact is no longer that of two spheres touching. A smaller time
//! step does not reduce it; a stiffer contact or a slower flow does.

use super::{geometry, Mode, PylonScene};
use crate::scene::{ContactSpec, Scene};
use sionne_kernel::{Cause, Error, Params, World};

/// The estimated impact overlap over the radius at the flow velocity for the mean
/// particle against a wall (linear law; for hooke, with its kₙ).
#[must_use]
pub fn impact_overlap_ratio(scene: &Scene, ps: &PylonScene) -> f64 {
    let r = ps.grains.radius_mean;
    let m = ps.grains.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let kn = match scene.contact {
        ContactSpec::Linear { modulus, .. } => modulus * std::f64::consts::PI * r,
        ContactSpec::Hooke { kn, .. } => kn,
    };
    ps.flow.velocity * (m / kn).sqrt() / r
}

/// A one-line explanation of a kernel stop during the flow phase.
#[must_use]
pub fn explain(
    err: &Error,
    world: &World<'_>,
    scene: &Scene,
    ps: &PylonScene,
    params: &Params,
    flow_time: f64,
) -> String {
    let at = |id: u32| -> String {
        world.position(id as usize).map_or_else(String::new, |x| {
            let place = if inside_pylon(ps, [f64::from(x[0]), f64::from(x[1])]) {
                ", inside the pylon"
            } else if near_pylon(ps, [f64::from(x[0]), f64::from(x[1])]) {
                ", at the pylon"
            } else {
                ""
            };
            format!(" at ({:.3}, {:.3}, {:.3}) m{place}", x[0], x[1], x[2])
        })
    };
    let when = format!("t = {flow_time:.4} s after the flow start");
    let o = &scene.origin;
    match *err {
        Error::Unstable {
            step,
            particle,
            cause: Cause::Overlap,
        } => {
            let through = world.position(particle as usize).is_some_and(|x| {
                inside_pylon(ps, [f64::from(x[0]), f64::from(x[1])])
            });
            let what = if through {
                "a particle went through the pylon's surface (a contact through a wall, \
                 overlap beyond run.max_overlap_ratio"
            } else {
                "a contact overlapped beyond run.max_overlap_ratio"
            };
            let close = if through { ")" } else { "" };
            format!(
                "{o}: limit crossed: {what} = {} of the radius{close}, {when} (step {step}), particle id {particle}{}; \
                 the impact overlap at {} m/s is about {:.2} R for these particles: \
                 fix with a stiffer contact (contact.modulus), a slower flow ([flow] velocity) \
                 or, if the overlap is acceptable, a higher run.max_overlap_ratio",
                params.max_overlap_ratio,
                at(particle),
                ps.flow.velocity,
                impact_overlap_ratio(scene, ps)
            )
        }
        Error::Unstable {
            step,
            particle,
            cause: Cause::TooFast,
        } => format!(
            "{o}: limit crossed: a particle moved more than half the neighbour skin ({:.4} m) in one step, \
             {when} (step {step}), particle id {particle}{}: \
             fix with a smaller time step (run.dt_ratio, now dt = {:.3e} s), a larger run.skin_ratio \
             or a slower flow ([flow] velocity)",
            0.5 * f64::from(params.skin),
            at(particle),
            params.dt
        ),
        Error::Unstable {
            step,
            particle,
            cause: Cause::NonFinite,
        } => format!(
            "{o}: limit crossed: the state became non-finite {when} (step {step}), particle id {particle}: \
             the integration is unstable: fix with a smaller time step (run.dt_ratio, now dt = {:.3e} s)",
            params.dt
        ),
        Error::LeftDomain { step, particle } => {
            let start = match ps.flow.mode {
                Mode::Recirculating if ps.flow.ramp_time <= 0.0 => {
                    "; the recirculating flow starts at full speed against the pylon, and that \
                     impact splashes (grains thrown up at up to 1.5 U): a ramped start \
                     (flow.ramp_time, 0.05 s or more) removes the splash"
                }
                Mode::Walls => {
                    "; in walls mode the end wall drives the block into the pylon at U whatever \
                     the jam resists, and the jam throws grains up at up to 1.75 U, with a \
                     ramped start too (README, \"A start at full speed splashes\")"
                }
                Mode::Recirculating => "",
            };
            format!(
                "{o}: limit crossed: particle id {particle} left the flow domain {when} (step {step}){}; \
                 the domain has 2u²/g = {:.2} m of headroom above the flow for the run-up at the pylon: \
                 a particle thrown higher or further means a violent impact: fix with a slower flow \
                 ([flow] velocity) or a stiffer, more dissipative contact{start}",
                at(particle),
                geometry::headroom(ps)
            )
        }
        ref other => format!("{o}: {when}: {other}"),
    }
}

/// Whether the point (x, y) lies inside the pylon's cross-section.
#[must_use]
pub fn inside_pylon(ps: &PylonScene, p: [f64; 2]) -> bool {
    geometry::distance_to_pylon(ps, p) <= 0.0
}

/// Whether (x, y) is within a particle diameter of the pylon's bounding box.
fn near_pylon(ps: &PylonScene, p: [f64; 2]) -> bool {
    let c = geometry::pylon_corners(ps);
    let margin = 2.0 * ps.grains.radius_max;
    (0..2).all(|a| {
        let lo = c.iter().map(|v| v[a]).fold(f64::INFINITY, f64::min) - margin;
        let hi = c.iter().map(|v| v[a]).fold(f64::NEG_INFINITY, f64::max) + margin;
        p[a] >= lo && p[a] <= hi
    })
}
