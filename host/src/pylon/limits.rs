//! Where the method fails in this scene, said plainly: a kernel stop explained as the
//! limit that was crossed, where, and what would fix it.
//!
//! The soft reference particles (E = 1e5 Pa) meet an obstacle at the flow velocity U with
//! an impact overlap of about U·√(m/kₙ); against a wall kₙ = E·π·R and m = ρ·4/3·πR³, so
//! δ/R ≈ U·√(4ρR/(3E)) — 0.16 at 10 m/s, 0.65 at 40 m/s for R = 40 mm, ρ = 500 kg/m³.
//! Under `[run] overlap = "stop"` the overlap guard (`run.max_overlap_ratio`) stops a run
//! whose contacts go past it: the physics of such a contact is no longer that of two
//! spheres touching. A smaller time step does not reduce it; a stiffer contact or a slower
//! flow does. Under `"measure"` (the pylon scenes' default) the overlaps are measured
//! ([`super::overlap`]) and a run stops only on a broken state: a grain through another
//! (coincident centres), a particle through the floor, an end wall or the pylon.

use super::error::FlowError;
use super::{geometry, Mode, PylonScene};
use crate::scene::{ContactSpec, Scene};
use sionne_kernel::{Cause, Error, Params, World};

/// The estimated impact overlap over the radius for the mean particle meeting a wall at
/// the profile's fastest velocity, the surface's (twice the depth average in shear flow;
/// linear law; for hooke, with its kₙ).
#[must_use]
pub fn impact_overlap_ratio(scene: &Scene, ps: &PylonScene) -> f64 {
    let r = ps.grains.radius_mean;
    let m = ps.grains.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let kn = match scene.contact {
        ContactSpec::Linear { modulus, .. } => modulus * std::f64::consts::PI * r,
        ContactSpec::Hooke { kn, .. } => kn,
    };
    geometry::surface_velocity(ps) * (m / kn).sqrt() / r
}

/// "the impact overlap at U_s m/s is about δ/R R for these particles", U_s the surface
/// velocity ([`impact_overlap_ratio`]).
fn impact(scene: &Scene, ps: &PylonScene) -> String {
    format!(
        "the impact overlap at {} m/s is about {:.2} R for these particles",
        geometry::surface_velocity(ps),
        impact_overlap_ratio(scene, ps)
    )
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
                 {}: \
                 fix with a stiffer contact (contact.modulus), a slower flow ([flow] velocity), \
                 a higher run.max_overlap_ratio, or measure instead of stopping ([run] overlap = \"measure\")",
                params.max_overlap_ratio,
                at(particle),
                impact(scene, ps)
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
        Error::Unstable {
            step,
            particle,
            cause: Cause::Coincident,
        } => format!(
            "{o}: limit crossed: a grain went through another: two centres came within {:.0} % of \
             their radius sum (the contact normal is undefined), {when} (step {step}), particle id {particle}{}; \
             {}: fix with a stiffer contact (contact.modulus) or a slower flow ([flow] velocity)",
            100.0 * f64::from(sionne_kernel::COINCIDENT_FRACTION),
            at(particle),
            impact(scene, ps)
        ),
        Error::Unstable {
            step,
            particle,
            cause: Cause::ThroughPrism { .. },
        } => format!(
            "{o}: limit crossed: a particle went through the pylon: the whole grain inside the pylon \
             (its centre more than a radius deep) crossed the pylon's medial axis (the face pushing \
             it out changed), {when} (step {step}), particle id {particle}{}; the pylon's contact \
             holds shallower penetrations: fix with a stiffer contact (contact.modulus) or a slower \
             flow ([flow] velocity)",
            at(particle)
        ),
        Error::Unstable {
            step,
            particle,
            cause: Cause::ThroughWall { wall },
        } => {
            let what = match wall {
                0 => "the floor (its centre pushed below it)",
                _ if usize::from(wall) + 1 == params.walls.len() => "the pylon",
                _ => "an end wall (behind the wall it touched)",
            };
            format!(
                "{o}: limit crossed: a particle went through {what}, {when} (step {step}), \
                 particle id {particle}{}: fix with a stiffer contact (contact.modulus) or a slower \
                 flow ([flow] velocity)",
                at(particle)
            )
        }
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
                     ramped start too (docs/where-the-method-fails.md, \"A start at full speed splashes\")"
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
        ref other => format!("{}, {when}", explain_setup(other, scene, ps, params, false)),
    }
}

/// A kernel refusal of a pylon scene's set-up (the settling when `settling`, else the
/// flow) as one line naming the scene file and the key the user wrote: the kernel's own
/// parameter names are the step's (the settling drag is a forcing band, `dt` comes from
/// `run.dt_ratio`), not the scene's.
#[must_use]
pub fn explain_setup(
    err: &Error,
    scene: &Scene,
    ps: &PylonScene,
    params: &Params,
    settling: bool,
) -> String {
    let o = &scene.origin;
    let phase = if settling { "settling" } else { "flow" };
    let dt = f64::from(params.dt);
    match *err {
        Error::InvalidParameter { field } if field.starts_with("flow.forcing_time") => {
            if settling {
                format!(
                    "{o}: [flow] settle_drag_time = {} s is shorter than the settling's time step \
                     ({dt:.3e} s): the drag must relax over at least a step: raise settle_drag_time",
                    ps.flow.settle_drag_time
                )
            } else {
                format!(
                    "{o}: [flow] forcing_time = {} s is shorter than the time step ({dt:.3e} s): \
                     raise forcing_time or lower [run] dt_ratio",
                    ps.flow.forcing_time
                )
            }
        }
        Error::InvalidParameter { field } if field.starts_with("run.dt") => format!(
            "{o}: {phase}: the time step is {dt:.3e} s, not a positive number the kernel can \
             step with: check [contact] (modulus or kn) and [run] dt_ratio or dt"
        ),
        Error::InvalidParameter { field } if field.starts_with("wall.prism") => format!(
            "{o}: [pylon] width, length, wedge_half_angle: the pylon's cross-section is not a \
             convex polygon in the kernel's arithmetic: make the pylon wider or longer"
        ),
        Error::TimeStepTooLarge { dt, max_dt, .. } => format!(
            "{o}: {phase}: [run] dt = {dt:.4e} s exceeds the stability bound {max_dt:.4e} s: \
             lower [run] dt, or give [run] dt_ratio (below [run] dt_safety) instead"
        ),
        ref other => format!(
            "{o}: {phase}: {}",
            crate::build::explain_detail(geometry::fill_region(ps).count, other)
        ),
    }
}

/// The samples each pressure cell and velocity probe takes in the measurement window, from
/// `[sensors] start` to the end of a flow of `duration` s, sampled at `[sensors] rate` with
/// time step `dt` (s) as the instruments do (every `round(1/(rate·dt))` steps, after each
/// step); without `dt` (derived from the particles later) every `1/rate` s.
///
/// # Errors
///
/// [`EmptyWindow`], naming the scene keys to change, when the window holds no sample: a
/// flow whose summary would otherwise report pressures and velocities never measured.
#[allow(
    clippy::cast_precision_loss,
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss
)]
pub fn window_samples(ps: &PylonScene, duration: f64, dt: Option<f64>) -> Result<u64, EmptyWindow> {
    let (rate, start) = (ps.sensors.rate, ps.sensors.start);
    let (period, last) = match dt {
        Some(dt) => {
            let every = ((1.0 / (rate * dt)).round() as u64).max(1);
            let steps = (duration / dt).round() as u64;
            (every as f64 * dt, steps / every)
        }
        None => (1.0 / rate, (duration * rate * (1.0 + 1e-9)).floor() as u64),
    };
    let first = (((start - 1e-12) / period).ceil() as u64).max(1);
    if last >= first {
        return Ok(last - first + 1);
    }
    Err(if start >= duration {
        EmptyWindow::StartsAtEnd { start, duration }
    } else {
        EmptyWindow::NoSample {
            rate,
            period,
            start,
            duration,
        }
    })
}

/// Why the measurement window holds no sample (the keys to change).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EmptyWindow {
    /// `[sensors] start` is not before the end of the flow.
    StartsAtEnd {
        /// `[sensors] start`, s.
        start: f64,
        /// The flow's length, s.
        duration: f64,
    },
    /// The sampling period is longer than the window.
    NoSample {
        /// `[sensors] rate`, Hz.
        rate: f64,
        /// The sampling period the instruments take, s.
        period: f64,
        /// `[sensors] start`, s.
        start: f64,
        /// The flow's length, s.
        duration: f64,
    },
}

impl std::fmt::Display for EmptyWindow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the measurement window is empty: ")?;
        match *self {
            EmptyWindow::StartsAtEnd { start, duration } => write!(
                f,
                "[sensors] start = {start} s is not before the end of the {duration} s flow: start \
                 the window earlier or run longer ([run] duration or --duration)"
            ),
            EmptyWindow::NoSample {
                rate,
                period,
                start,
                duration,
            } => write!(
                f,
                "[sensors] rate = {rate} Hz samples every {period:.4e} s, and the window from \
                 [sensors] start = {start} s to the end of the {duration} s flow holds no sample: \
                 raise the rate (at least {:.4e} Hz), start earlier or run longer",
                1.0 / (duration - start).max(f64::MIN_POSITIVE)
            ),
        }
    }
}

impl std::error::Error for EmptyWindow {}

/// [`window_samples`] for a flow of `duration` s at time step `dt` (s; None before the
/// settling, when the step is not known yet): the run checks the length it was given
/// before settling, and the steps it will take before the flow.
///
/// # Errors
///
/// One line naming the scene file and the keys to change, when the window is empty.
pub fn check_window(
    scene: &Scene,
    ps: &PylonScene,
    duration: f64,
    dt: Option<f64>,
) -> Result<(), FlowError> {
    window_samples(ps, duration, dt)
        .map(|_| ())
        .map_err(|why| FlowError::Window {
            origin: scene.origin.clone(),
            why,
        })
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

#[cfg(test)]
mod tests {
    use super::window_samples;

    #[test]
    fn the_window_counts_the_samples_the_instruments_take() {
        let mut ps = super::super::parse::preset("mini-plug").1;
        ps.sensors.rate = 1000.0;
        ps.sensors.start = 0.1;
        // dt = 1e-4 s: a sample every 10 steps, at 0.1 s (step 1000) … 0.3 s (step 3000).
        assert_eq!(window_samples(&ps, 0.3, Some(1e-4)), Ok(201));
        // Without dt, every 1/rate.
        assert_eq!(window_samples(&ps, 0.3, None), Ok(201));
        // A window that starts at the end holds the last sample only; after it, none.
        ps.sensors.start = 0.3;
        assert_eq!(window_samples(&ps, 0.3, Some(1e-4)), Ok(1));
        ps.sensors.start = 0.31;
        let e = window_samples(&ps, 0.3, Some(1e-4))
            .unwrap_err()
            .to_string();
        assert!(e.contains("[sensors] start = 0.31 s"), "{e}");
        // A sampling period longer than the flow.
        ps.sensors.start = 0.0;
        ps.sensors.rate = 2.0;
        let e = window_samples(&ps, 0.3, Some(1e-4))
            .unwrap_err()
            .to_string();
        assert!(e.contains("[sensors] rate = 2 Hz"), "{e}");
    }
}
