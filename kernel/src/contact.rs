//! The contact phase: the linear spring–dashpot law with Coulomb friction, and the pass
//! that evaluates it for every listed pair (in parallel over pair ranges; each pair writes
//! only its own slot and output).

use crate::math::{self, Real, Vec3};
use crate::params::{ContactLaw, COINCIDENT_FRACTION};
use crate::storage::{Body, PairSlot};

/// Per-contact coefficients of the law.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coefficients {
    /// Normal stiffness, N/m.
    pub kn: Real,
    /// Tangential stiffness, N/m.
    pub kt: Real,
    /// Normal dashpot, N·s/m.
    pub cn: Real,
    /// Tangential dashpot, N·s/m.
    pub ct: Real,
}

/// The law with its per-step constants resolved.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Law {
    spec: ContactLaw,
    /// Friction coefficient.
    pub mu: Real,
    /// Whether the total normal force is clamped at zero (no pull).
    pub no_tension: bool,
    /// Whether the shear history keeps its magnitude when carried to the new plane.
    pub rotate_history: bool,
}

impl Law {
    pub(crate) fn new(law: ContactLaw) -> Law {
        let linear = matches!(law, ContactLaw::Linear { .. });
        Law {
            spec: law,
            mu: law.mu(),
            no_tension: linear,
            rotate_history: linear,
        }
    }

    /// Coefficients for a contact of radii `ri`, `rj` (`rj = 0` for a wall) and effective
    /// mass `meff`, kg.
    #[inline(always)]
    pub(crate) fn coefficients(&self, ri: Real, rj: Real, meff: Real) -> Coefficients {
        let (kn, kt) = self.stiffness(ri, rj);
        let (cn, ct) = match self.spec {
            ContactLaw::Hooke {
                gamma_n, gamma_t, ..
            } => (meff * gamma_n, meff * gamma_t),
            ContactLaw::Linear {
                damping_normal,
                damping_shear,
                ..
            } => (
                2.0 * damping_normal * math::sqrt(meff * kn),
                2.0 * damping_shear * math::sqrt(meff * kt),
            ),
        };
        Coefficients { kn, kt, cn, ct }
    }

    /// Normal and tangential stiffness (kₙ, kₜ) of a contact of radii `ri`, `rj` (`rj = 0`
    /// for a wall), N/m.
    #[inline(always)]
    pub(crate) fn stiffness(&self, ri: Real, rj: Real) -> (Real, Real) {
        match self.spec {
            ContactLaw::Hooke { kn, kt, .. } => (kn, kt),
            ContactLaw::Linear {
                modulus,
                stiffness_ratio,
                ..
            } => {
                let kn = linear_normal_stiffness(modulus, ri, rj);
                (kn, kn / stiffness_ratio)
            }
        }
    }
}

/// kₙ = E*·π·min(R₁,R₂)²/(R₁+R₂) for two spheres, E*·π·R²/R = E*·π·R for a wall (`rj = 0`).
#[inline(always)]
pub(crate) fn linear_normal_stiffness(modulus: Real, ri: Real, rj: Real) -> Real {
    if rj > 0.0 {
        let rmin = if ri < rj { ri } else { rj };
        modulus * math::PI * rmin * rmin / (ri + rj)
    } else {
        modulus * math::PI * ri
    }
}

/// Effective mass m₁m₂/(m₁+m₂); a fixed partner (inverse mass 0) contributes infinite mass.
#[inline(always)]
pub(crate) fn effective_mass(a: &Body, b: &Body) -> Real {
    if a.inv_mass == 0.0 {
        b.mass
    } else if b.inv_mass == 0.0 {
        a.mass
    } else {
        a.mass * b.mass / (a.mass + b.mass)
    }
}

/// The kinematics of one touching contact, seen from particle `i`.
pub(crate) struct Touch {
    /// Branch vector xᵢ − xⱼ (or from the wall's foot point), m.
    pub del: Vec3,
    /// |del|, m.
    pub r: Real,
    /// Rᵢ + Rⱼ (Rᵢ for a wall), m.
    pub radsum: Real,
    /// vᵢ − vⱼ, m/s.
    pub vrel: Vec3,
    /// Rᵢωᵢ + Rⱼωⱼ, m/s.
    pub spin: Vec3,
}

/// Force on `i` and the torque lever of one contact: F = (kₙδ − cₙ v·n) n + F_t with the
/// tangential law of [`ContactLaw`]; `lever` = (n × F_t) so that particle k gets torque
/// −R_k·lever. Updates the shear history `shear` (m) by `dt` (s).
#[inline(always)]
pub(crate) fn force(
    touch: &Touch,
    c: &Coefficients,
    law: &Law,
    dt: Real,
    shear: &mut Vec3,
) -> (Vec3, Vec3) {
    let del = touch.del;
    let r = touch.r;
    let rinv = 1.0 / r;
    let rsqinv = rinv * rinv;

    // Normal and tangential relative velocity.
    let vnnr = touch.vrel.dot(del);
    let vn = del * (vnnr * rsqinv);
    let vt = touch.vrel - vn;
    let wr = touch.spin * rinv;

    // Normal force per unit branch length: Hookean spring and dashpot.
    let damp = c.cn * vnnr * rsqinv;
    let mut ccel = c.kn * (touch.radsum - r) * rinv - damp;
    if law.no_tension && ccel < 0.0 {
        ccel = 0.0;
    }

    // Tangential relative velocity at the contact point.
    let vtr = vt + del.cross(wr);

    // Shear history: integrate, then carry into the current tangent plane.
    let mut s = *shear + vtr * dt;
    let shrmag2 = s.length_squared();
    let rsht = s.dot(del) * rsqinv;
    s -= del * rsht;
    if law.rotate_history {
        let proj2 = s.length_squared();
        if proj2 > 0.0 {
            s *= math::sqrt(shrmag2 / proj2);
        }
    }

    // Tangential force: spring and dashpot, capped by Coulomb.
    let mut fs = -(s * c.kt + vtr * c.ct);
    let fs2 = fs.length_squared();
    let fn_cap = law.mu * math::abs(ccel * r);
    if fs2 > fn_cap * fn_cap {
        if shrmag2 != 0.0 && c.kt > 0.0 {
            let ratio = fn_cap / math::sqrt(fs2);
            let damp_t = vtr * (c.ct / c.kt);
            s = (s + damp_t) * ratio - damp_t;
            fs *= ratio;
        } else {
            fs = Vec3::ZERO;
        }
    }
    *shear = s;

    let f = del * ccel + fs;
    let lever = del.cross(fs) * rinv;
    (f, lever)
}

/// What one pair-phase chunk found besides the forces.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PairStats {
    /// Touching pairs.
    pub contacts: u32,
    /// Largest δ / min(Rᵢ,Rⱼ).
    pub max_overlap_ratio: Real,
    /// Storage index of a particle in the pair with the largest ratio.
    pub worst_particle: u32,
    /// Smallest storage index `i` + 1 of a pair whose centres are coincident (closer than
    /// [`COINCIDENT_FRACTION`] of the radius sum); 0 = none.
    pub coincident: u32,
}

/// The contact of one listed pair (`a` = particle `i`, storage index `i`, `b` = particle
/// `j`, `del` the branch vector xᵢ − xⱼ with `j`'s periodic image): force on `i` and
/// torque lever, or `None` (history reset) when the spheres do not touch.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pair_contact(
    slot: &mut PairSlot,
    i: u32,
    a: &Body,
    b: &Body,
    del: Vec3,
    law: &Law,
    dt: Real,
    stats: &mut PairStats,
) -> Option<(Vec3, Vec3)> {
    let rsq = del.length_squared();
    let radsum = a.radius + b.radius;
    if rsq >= radsum * radsum {
        // Most listed pairs are apart with their history already reset: write only when
        // it is not (+0 in every component), so that they leave their cache line clean.
        if slot.shear.iter().any(|c| c.to_bits() != 0) {
            slot.shear = [0.0; 3];
        }
        return None;
    }
    let r = math::sqrt(rsq);
    if r < COINCIDENT_FRACTION * radsum {
        stats.coincident = first_of(stats.coincident, i + 1);
    }
    let touch = Touch {
        del,
        r,
        radsum,
        vrel: a.v - b.v,
        spin: a.w * a.radius + b.w * b.radius,
    };
    let c = law.coefficients(a.radius, b.radius, effective_mass(a, b));
    let mut shear = math::vec3(slot.shear);
    let out = force(&touch, &c, law, dt, &mut shear);
    slot.shear = shear.to_array();

    // Non-finite forces surface in the assembled sums; here only the overlap statistic.
    stats.contacts += 1;
    let rmin = if a.radius < b.radius {
        a.radius
    } else {
        b.radius
    };
    let overlap = radsum - r;
    if overlap > stats.max_overlap_ratio * rmin {
        stats.max_overlap_ratio = overlap / rmin;
        stats.worst_particle = i;
    }
    Some(out)
}

impl PairStats {
    /// Combine with another chunk's statistics (order-independent but for ties, which
    /// keep the earlier chunk).
    pub(crate) fn merge(&mut self, other: &PairStats) {
        self.contacts += other.contacts;
        if other.max_overlap_ratio > self.max_overlap_ratio {
            self.max_overlap_ratio = other.max_overlap_ratio;
            self.worst_particle = other.worst_particle;
        }
        self.coincident = first_of(self.coincident, other.coincident);
    }
}

/// The smaller of two "storage index + 1" markers, 0 meaning none: the same whichever
/// chunk found which, so the same for any thread count.
#[inline]
pub(crate) fn first_of(a: u32, b: u32) -> u32 {
    match (a, b) {
        (0, x) | (x, 0) => x,
        (x, y) => x.min(y),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hooke() -> Law {
        Law::new(ContactLaw::Hooke {
            kn: 1000.0,
            kt: 400.0,
            gamma_n: 0.0,
            gamma_t: 0.0,
            mu: 0.5,
        })
    }

    #[test]
    fn normal_spring_is_kn_delta() {
        let law = hooke();
        let c = law.coefficients(0.1, 0.1, 1.0);
        let t = Touch {
            del: Vec3::new(0.19, 0.0, 0.0),
            r: 0.19,
            radsum: 0.2,
            vrel: Vec3::ZERO,
            spin: Vec3::ZERO,
        };
        let mut s = Vec3::ZERO;
        let (f, lever) = force(&t, &c, &law, 1e-4, &mut s);
        assert!(math::abs(f.x - 10.0) < 1e-3, "{f:?}");
        assert_eq!(lever, Vec3::ZERO);
    }

    #[test]
    fn tangential_force_is_capped_by_coulomb() {
        let law = hooke();
        let c = law.coefficients(0.1, 0.1, 1.0);
        let t = Touch {
            del: Vec3::new(0.19, 0.0, 0.0),
            r: 0.19,
            radsum: 0.2,
            vrel: Vec3::new(0.0, 1.0, 0.0),
            spin: Vec3::ZERO,
        };
        let mut s = Vec3::new(0.0, 1.0, 0.0);
        let (f, _) = force(&t, &c, &law, 1e-4, &mut s);
        // |Ft| = mu * Fn = 0.5 * 10 N, opposing the sliding.
        assert!(math::abs(f.y + 5.0) < 1e-3, "{f:?}");
        // The history was set back so that kt·s matches the cap.
        assert!(math::abs(s.y * 400.0 - 5.0) < 1e-3, "{s:?}");
    }

    #[test]
    fn linear_stiffness_of_equal_spheres() {
        // E* = 1e5 Pa, R = 40 mm: kn = E·π·R/2 = 6283 N/m, the reference scene's number.
        let kn = linear_normal_stiffness(1e5, 0.04, 0.04);
        assert!(math::abs(kn - 6283.185) < 0.01, "{kn}");
        assert!(math::abs(linear_normal_stiffness(1e5, 0.04, 0.0) - 2.0 * kn) < 0.02);
    }
}
