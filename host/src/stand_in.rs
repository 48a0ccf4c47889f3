//! A stand-in for the pylon's pressure cells and velocity sensors in a scene without
//! instruments (a pylon scene publishes its real cells and probes at `[sensors] rate`):
//! the domain's height is cut into [`STAND_IN_BANDS`] horizontal bands and each band is one
//! "cell" at the band's mid-height, reporting
//!
//! - as "pressure", the kinetic energy density of the band, ½ Σ m|v|² / V_band (J/m³ = Pa:
//!   the dynamic pressure scale of the flow there), and
//! - as "velocity", the mean speed of the particles whose centre is in the band, m/s (0 for
//!   an empty band).
//!
//! It is computed from the world's particles in id order (deterministic) and costs one pass
//! over the particles per sample.

use sionne_kernel::{Domain, PressureSample, VelocitySample, World, MAX_CELLS};

/// Height bands (stand-in cells).
pub const STAND_IN_BANDS: usize = 8;

/// The stand-in pressure and velocity samples of the world's current state; `dt` is the
/// scene's time step, s.
pub fn stand_in_samples(
    world: &World<'_>,
    domain: &Domain,
    dt: f64,
) -> (PressureSample, VelocitySample) {
    const _: () = assert!(STAND_IN_BANDS <= MAX_CELLS);
    let lo = f64::from(domain.lo[2]);
    let hi = f64::from(domain.hi[2]);
    let area = f64::from(domain.hi[0] - domain.lo[0]) * f64::from(domain.hi[1] - domain.lo[1]);
    let width = (hi - lo) / STAND_IN_BANDS as f64;
    let mut energy = [0.0f64; STAND_IN_BANDS];
    let mut speed = [0.0f64; STAND_IN_BANDS];
    let mut count = [0u32; STAND_IN_BANDS];
    for id in 0..world.len() {
        let (Some(x), Some(v), Some(m)) = (world.position(id), world.velocity(id), world.mass(id))
        else {
            continue;
        };
        let z = f64::from(x[2]);
        if !(z >= lo && z < hi) {
            continue;
        }
        let band = (((z - lo) / width) as usize).min(STAND_IN_BANDS - 1);
        let v2: f64 = v.iter().map(|&c| f64::from(c) * f64::from(c)).sum();
        energy[band] += 0.5 * f64::from(m) * v2;
        speed[band] += v2.sqrt();
        count[band] += 1;
    }
    let step = world.step_count();
    let time_s = step as f64 * dt;
    let mut p = PressureSample {
        time_s,
        step,
        count: STAND_IN_BANDS as u32,
        ..PressureSample::ZERO
    };
    let mut u = VelocitySample {
        time_s,
        step,
        count: STAND_IN_BANDS as u32,
        ..VelocitySample::ZERO
    };
    for k in 0..STAND_IN_BANDS {
        let h = lo + (k as f64 + 0.5) * width;
        p.height_m[k] = h;
        u.height_m[k] = h;
        p.pressure_pa[k] = energy[k] / (area * width);
        u.velocity_mps[k] = if count[k] > 0 {
            speed[k] / f64::from(count[k])
        } else {
            0.0
        };
    }
    (p, u)
}
