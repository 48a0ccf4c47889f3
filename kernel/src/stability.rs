//! The critical time step.
//!
//! For the stiffest contact k a particle of mass m can have, the undamped oscillation has
//! ω = √(k/m); we call `dt_crit = √(m/k)·(√(1+ζ²) − ζ)` the critical step (the minimum over
//! particles, for translation with kₙ and for rotation with k_t acting at the radius on the
//! moment of inertia 2/5·m·R², i.e. √(0.4·m/k_t)); ζ is the largest damping ratio of the
//! law, which shortens the step the same way it does for one damped spring under
//! velocity Verlet. Velocity Verlet on one spring is stable below 2/ω; a dense packing's
//! highest mode is a few times stiffer than one contact, so runs keep `dt` below
//! `dt_safety · dt_crit` (default 0.2).

use crate::bond::BondLaw;
use crate::contact::linear_normal_stiffness;
use crate::math::sqrt64;
use crate::params::ContactLaw;
use crate::storage::Body;

/// `dt_crit` in seconds over the movable particles (infinite if there are none).
///
/// With a parallel bond, its stiffnesses add: kₙ + k̄ₙA for translation, and
/// (k_t + k̄ₛA)·R² + k̄ₙI against the moment of inertia for rotation (a bond to an equal
/// sphere, the stiffest).
pub(crate) fn critical_step(
    bodies: &[Body],
    law: &ContactLaw,
    bond: Option<&BondLaw>,
    has_walls: bool,
) -> f64 {
    let mut dt = f64::INFINITY;
    let mut m_max: f64 = 0.0;
    for b in bodies.iter().filter(|b| b.inv_mass != 0.0) {
        let m = f64::from(b.mass);
        let r = f64::from(b.radius);
        let (mut kn, kt) = stiffest(law, r, has_walls);
        let mut k_rot = kt * r * r;
        if let Some(bond) = bond {
            let g = bond.geometry(b.radius, b.radius);
            let (area, inertia) = (f64::from(g.area), f64::from(g.inertia));
            kn += f64::from(g.kn) * area;
            k_rot += f64::from(g.ks) * area * r * r + f64::from(g.kn) * inertia;
        }
        let translation = sqrt64(m / kn);
        let rotation = if k_rot > 0.0 {
            sqrt64(0.4 * m * r * r / k_rot)
        } else {
            f64::INFINITY
        };
        dt = dt.min(translation).min(rotation);
        m_max = m_max.max(m);
    }
    if !dt.is_finite() {
        return dt;
    }
    let zeta = damping_ratio(law, m_max);
    dt * (sqrt64(1.0 + zeta * zeta) - zeta)
}

/// The stiffest normal and tangential stiffness a particle of radius `r` (m) can meet.
fn stiffest(law: &ContactLaw, r: f64, has_walls: bool) -> (f64, f64) {
    match *law {
        ContactLaw::Hooke { kn, kt, .. } => (f64::from(kn), f64::from(kt)),
        ContactLaw::Linear {
            modulus,
            stiffness_ratio,
            ..
        } => {
            // Against an equal sphere kₙ = E·π·R/2, against a wall E·π·R; smaller partners
            // make it softer, larger ones too (min(R)²/(R₁+R₂) peaks at equal radii).
            let rr = r as crate::math::Real;
            let partner = if has_walls { 0.0 } else { rr };
            let kn = f64::from(linear_normal_stiffness(modulus, rr, partner));
            (kn, kn / f64::from(stiffness_ratio))
        }
    }
}

/// Largest damping ratio ζ of a contact (for the hooke law it grows with the effective mass;
/// the heaviest particle against a wall or a fixed particle is the worst case).
fn damping_ratio(law: &ContactLaw, m_max: f64) -> f64 {
    match *law {
        ContactLaw::Hooke {
            kn,
            kt,
            gamma_n,
            gamma_t,
            ..
        } => {
            let zn = 0.5 * f64::from(gamma_n) * sqrt64(m_max / f64::from(kn));
            let zt = if kt > 0.0 {
                0.5 * f64::from(gamma_t) * sqrt64(m_max / f64::from(kt))
            } else {
                0.0
            };
            zn.max(zt)
        }
        ContactLaw::Linear {
            damping_normal,
            damping_shear,
            ..
        } => f64::from(damping_normal.max(damping_shear)),
    }
}
