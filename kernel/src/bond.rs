//! The parallel bond: sintered snow between two particles, in parallel with the contact
//! (see [`crate::Bond`] for the law). Only touched when the run has cohesion.

use crate::math::{self, Real, Vec3};
use crate::params::{Bond, ContactLaw, Reform};
use crate::storage::{Body, BondSlot};

/// No bond.
pub(crate) const NONE: u8 = 0;
/// A live bond.
pub(crate) const BONDED: u8 = 1;
/// A broken bond: the pair must separate before it can bond again.
pub(crate) const BROKEN: u8 = 2;
/// A bond that broke in the current step (becomes [`BROKEN`] once the step has listed it).
pub(crate) const JUST_BROKEN: u8 = 3;

/// Most bond breakages kept per step (the counts are always complete).
pub const MAX_BREAKS: usize = 256;

/// One bond breakage, for the host to record.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BondBreak {
    /// Step at which it broke.
    pub step: u64,
    /// Stable ids of the two particles, ascending (for a wall bond: the particle twice).
    pub particles: [u32; 2],
    /// The wall (index in [`crate::Params::walls`]) of a wall bond.
    pub wall: Option<u8>,
    /// Contact point (the bond's centre), m.
    pub position: [Real; 3],
}

/// Bond counts of one range.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct BondEvents {
    /// Live bonds after the step.
    pub bonds: u32,
    /// Bonds that broke this step.
    pub broken: u32,
    /// Bonds that formed this step.
    pub formed: u32,
}

impl BondEvents {
    pub(crate) fn merge(&mut self, o: &BondEvents) {
        self.bonds += o.bonds;
        self.broken += o.broken;
        self.formed += o.formed;
    }
}

/// Breakages one range logs in a step before its log counts as overflowed.
pub(crate) const BREAK_LOG: usize = 32;

/// Pair numbers (in the active pair table, ascending) of the bonds one range broke this
/// step, so that listing them does not need a pass over the whole table.
#[derive(Clone, Debug, Default)]
pub(crate) struct BreakLog {
    /// The pair numbers, in the order the range evaluated them.
    pub pairs: heapless::Vec<u32, BREAK_LOG>,
    /// Whether more broke than the log holds (then the table is scanned instead).
    pub overflow: bool,
}

impl BreakLog {
    /// Log pair `pair` when the bond counter shows a breakage since `before`.
    #[inline(always)]
    pub(crate) fn note(&mut self, pair: usize, before: u32, events: &BondEvents) {
        if events.broken != before && self.pairs.push(pair as u32).is_err() {
            self.overflow = true;
        }
    }
}

/// The bond law with its per-run constants resolved.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BondLaw {
    pub bond: Bond,
    /// κ̄.
    kappa: Real,
    /// The contact kₙ (hooke) from which the default modulus derives, N/m.
    contact_kn: Option<Real>,
    /// The contact modulus E* (linear), Pa.
    contact_modulus: Option<Real>,
    /// tan φ̄.
    tan_phi: Real,
}

/// Bond geometry and stiffness for a pair of radii.
pub(crate) struct BondGeometry {
    /// Bond radius R̄, m.
    pub radius: Real,
    /// Area A, m².
    pub area: Real,
    /// Second moment I, m⁴ (J = 2I).
    pub inertia: Real,
    /// k̄ₙ, Pa/m.
    pub kn: Real,
    /// k̄ₛ, Pa/m.
    pub ks: Real,
}

impl BondLaw {
    pub(crate) fn new(bond: Bond, contact: &ContactLaw) -> BondLaw {
        let (kappa, contact_kn, contact_modulus) = match *contact {
            ContactLaw::Hooke { kn, kt, .. } => {
                (if kt > 0.0 { kn / kt } else { 2.5 }, Some(kn), None)
            }
            ContactLaw::Linear {
                modulus,
                stiffness_ratio,
                ..
            } => (stiffness_ratio, None, Some(modulus)),
        };
        let phi = bond.friction_angle;
        BondLaw {
            bond,
            kappa: bond.stiffness_ratio.unwrap_or(kappa),
            contact_kn,
            contact_modulus,
            tan_phi: math::sin(phi) / math::cos(phi),
        }
    }

    /// Geometry and stiffness of a bond between radii `ri`, `rj` (m); `rj = 0` is a wall
    /// (R̄ = λ̄·Rᵢ, L = Rᵢ).
    #[inline]
    pub(crate) fn geometry(&self, ri: Real, rj: Real) -> BondGeometry {
        let rmin = if rj > 0.0 && rj < ri { rj } else { ri };
        let length = ri + rj;
        let modulus = match (self.bond.modulus, self.contact_modulus, self.contact_kn) {
            (Some(e), _, _) | (None, Some(e), _) => e,
            (None, None, Some(kn)) => kn * length / (math::PI * rmin * rmin),
            (None, None, None) => 0.0,
        };
        let radius = self.bond.radius_multiplier * rmin;
        let area = math::PI * radius * radius;
        let kn = modulus / length;
        BondGeometry {
            radius,
            area,
            inertia: 0.25 * math::PI * radius * radius * radius * radius,
            kn,
            ks: kn / self.kappa,
        }
    }
}

/// One bonded pair's step. `del` = xᵢ − xⱼ (image-shifted), `touching` whether the spheres
/// overlap. Returns the bond's force on `i`, torque lever (particle k gets −R_k·lever) and
/// moment on `i`, when the bond is live after the step.
#[inline]
pub(crate) fn update(
    packed: &mut BondSlot,
    a: &Body,
    b: &Body,
    del: Vec3,
    touching: bool,
    law: &BondLaw,
    dt: Real,
    events: &mut BondEvents,
) -> Option<(Vec3, Vec3, Vec3)> {
    // Pairs without a live bond change at most their state byte: handled on the packed
    // record, so that the many listed pairs without a bond are neither unpacked nor
    // written back.
    match packed.state {
        BROKEN | JUST_BROKEN => {
            if !touching && law.bond.reform == Reform::AfterSeparation {
                packed.state = NONE;
            }
            return None;
        }
        NONE => {
            if touching {
                *packed = BondSlot {
                    state: BONDED,
                    ..BondSlot::ZERO
                };
                events.formed += 1;
                events.bonds += 1;
            }
            // A new bond is stress-free: it carries load from the next step on.
            return None;
        }
        _ => {}
    }
    let mut state = BondState::load(packed);
    let slot = &mut state;
    let mut step = || -> Option<(Vec3, Vec3, Vec3)> {
        let g = law.geometry(a.radius, b.radius);
        let r = math::length(del);
        let n = del * (1.0 / r);

        // Carry the vector quantities into the current contact frame (magnitudes kept).
        slot.shear = onto_plane(slot.shear, n);
        slot.bend = onto_plane(slot.bend, n);
        let twist = math::length(slot.twist);
        slot.twist = n * if slot.twist.dot(n) < 0.0 {
            -twist
        } else {
            twist
        };

        // Increments: overlap, tangential displacement at the contact, relative rotation.
        let vrel = a.v - b.v;
        let vn = vrel.dot(n);
        let vt = vrel - n * vn;
        let vtr = vt + n.cross(a.w * a.radius + b.w * b.radius);
        let dtheta = (a.w - b.w) * dt;
        let dtwist = n * dtheta.dot(n);
        let dbend = dtheta - dtwist;
        let j = 2.0 * g.inertia;
        slot.normal -= g.kn * g.area * vn * dt;
        slot.shear -= vtr * (g.ks * g.area * dt);
        slot.twist -= dtwist * (g.ks * j);
        slot.bend -= dbend * (g.kn * g.inertia);

        // Edge stresses and brittle failure.
        let beta = law.bond.moment_factor;
        let sigma = -slot.normal / g.area + beta * math::length(slot.bend) * g.radius / g.inertia;
        let tau =
            math::length(slot.shear) / g.area + beta * math::length(slot.twist) * g.radius / j;
        let shear_strength = law.bond.cohesion + slot.normal / g.area * law.tan_phi;
        if sigma >= law.bond.tensile_strength || tau >= shear_strength {
            *slot = BondState {
                state: JUST_BROKEN,
                ..BondState::ZERO
            };
            events.broken += 1;
            return None;
        }
        events.bonds += 1;
        let force = n * slot.normal + slot.shear;
        Some((force, n.cross(slot.shear), slot.twist + slot.bend))
    };
    let out = step();
    state.store(packed);
    out
}

/// A [`BondSlot`] unpacked into vectors for the step.
#[derive(Clone, Copy)]
pub(crate) struct BondState {
    /// [`crate::bond`] state: none, bonded, or broken.
    pub state: u8,
    /// Normal bond force F̄ₙ, N (compression positive).
    pub normal: Real,
    /// Shear bond force F̄ₛ on `i`, N.
    pub shear: Vec3,
    /// Twisting moment M̄ₜ on `i`, N·m.
    pub twist: Vec3,
    /// Bending moment M̄_b on `i`, N·m.
    pub bend: Vec3,
}

impl BondState {
    const ZERO: BondState = BondState {
        state: NONE,
        normal: 0.0,
        shear: Vec3::ZERO,
        twist: Vec3::ZERO,
        bend: Vec3::ZERO,
    };

    #[inline(always)]
    pub(crate) fn load(p: &BondSlot) -> BondState {
        BondState {
            state: p.state,
            normal: p.normal,
            shear: math::vec3(p.shear),
            twist: math::vec3(p.twist),
            bend: math::vec3(p.bend),
        }
    }

    #[inline(always)]
    fn store(&self, p: &mut BondSlot) {
        *p = BondSlot {
            state: self.state,
            normal: self.normal,
            shear: self.shear.to_array(),
            twist: self.twist.to_array(),
            bend: self.bend.to_array(),
        };
    }
}

/// `v` projected onto the plane normal to `n`, with its magnitude restored.
#[inline]
fn onto_plane(v: Vec3, n: Vec3) -> Vec3 {
    let len2 = v.length_squared();
    if len2 == 0.0 {
        return v;
    }
    let p = v - n * v.dot(n);
    let p2 = p.length_squared();
    if p2 > 0.0 {
        p * math::sqrt(len2 / p2)
    } else {
        p
    }
}

impl BondSlot {
    /// The same bond seen with `i` and `j` exchanged.
    pub(crate) fn flipped(self) -> BondSlot {
        BondSlot {
            shear: self.shear.map(|c| -c),
            twist: self.twist.map(|c| -c),
            bend: self.bend.map(|c| -c),
            ..self
        }
    }
}
