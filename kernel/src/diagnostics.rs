//! Whole-world diagnostics: energies, momentum, the state hash. Computed serially in id
//! order (f64 accumulation), so they are identical for any thread count.

use crate::bond::BondLaw;
use crate::contact::Law;
use crate::math::{self, Real};
use crate::params::Params;
use crate::wall::WallNow;
use crate::world::World;

/// FNV-1a, 64 bit: a tiny, fixed, platform-independent hash.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Fnv1a {
    /// The FNV offset basis.
    pub const fn new() -> Fnv1a {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    /// Mix in bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash so far.
    pub const fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

impl World<'_> {
    /// Translational and rotational kinetic energy, J: Σ ½mv² and Σ ½Iω² (I = 2/5·m·R²).
    pub fn kinetic_energy(&self) -> (f64, f64) {
        let mut trans = 0.0f64;
        let mut rot = 0.0f64;
        for b in self.bodies_by_id() {
            let m = f64::from(b.mass);
            let r = f64::from(b.radius);
            trans += 0.5 * m * f64::from(b.v.length_squared());
            rot += 0.5 * 0.4 * m * r * r * f64::from(b.w.length_squared());
        }
        (trans, rot)
    }

    /// Total momentum Σ m·v, kg·m/s.
    pub fn momentum(&self) -> [f64; 3] {
        let mut p = [0.0f64; 3];
        for b in self.bodies_by_id() {
            let m = f64::from(b.mass);
            p[0] += m * f64::from(b.v.x);
            p[1] += m * f64::from(b.v.y);
            p[2] += m * f64::from(b.v.z);
        }
        p
    }

    /// Gravitational potential energy Σ m·(−g·x), J, for gravity `g` (m/s²).
    pub fn potential_energy(&self, gravity: [f64; 3]) -> f64 {
        let mut e = 0.0f64;
        for b in self.bodies_by_id() {
            let m = f64::from(b.mass);
            e -= m
                * (gravity[0] * f64::from(b.x.x)
                    + gravity[1] * f64::from(b.x.y)
                    + gravity[2] * f64::from(b.x.z));
        }
        e
    }

    /// Elastic energy stored in the contact springs, J: Σ ½kₙδ² + ½k_t|s|² over touching
    /// pairs and wall contacts (s the shear displacement), with the coefficients of `params`,
    /// plus the bonds' ½F̄ₙ²/(k̄ₙA) + ½|F̄ₛ|²/(k̄ₛA) + ½|M̄ₜ|²/(k̄ₛJ) + ½|M̄_b|²/(k̄ₙI).
    pub fn elastic_energy(&self, params: &Params) -> f64 {
        let law = Law::new(params.contact);
        let images = crate::neighbor::image_shifts(&params.domain);
        let bodies = self.live_bodies();
        let mut e = 0.0f64;
        for (i, slot) in self.active_pairs() {
            let (a, b) = (&bodies[i], &bodies[slot.j() as usize]);
            let del = a.x - (b.x + images[slot.image()]);
            let overlap = a.radius + b.radius - math::length(del);
            if overlap > 0.0 {
                let (kn, kt) = law.stiffness(a.radius, b.radius);
                e += spring_energy(kn, overlap, kt, math::vec3(slot.shear).length_squared());
            }
        }
        if let Some(bond) = params.bond {
            let law = BondLaw::new(bond, &params.contact);
            for ((i, slot), b) in self.active_pairs().zip(self.active_bonds()) {
                if b.state != crate::bond::BONDED {
                    continue;
                }
                let (ri, rj) = (bodies[i].radius, bodies[slot.j() as usize].radius);
                let g = law.geometry(ri, rj);
                let (a, i) = (f64::from(g.area), f64::from(g.inertia));
                let (kn, ks) = (f64::from(g.kn), f64::from(g.ks));
                e += 0.5 * f64::from(b.normal) * f64::from(b.normal) / (kn * a)
                    + 0.5 * f64::from(math::vec3(b.shear).length_squared()) / (ks * a)
                    + 0.5 * f64::from(math::vec3(b.twist).length_squared()) / (ks * 2.0 * i)
                    + 0.5 * f64::from(math::vec3(b.bend).length_squared()) / (kn * i);
            }
        }
        for slot in self.active_walls() {
            let b = &bodies[slot.particle as usize];
            let Some(wall) = params.walls.get(slot.wall as usize) else {
                continue;
            };
            let Some(closest) = WallNow::at(wall, self.time(), params.ramp_time).closest(b.x)
            else {
                continue;
            };
            let overlap = b.radius - closest.distance;
            if overlap > 0.0 {
                let c = law.coefficients(b.radius, 0.0, b.mass);
                e += spring_energy(c.kn, overlap, c.kt, math::vec3(slot.shear).length_squared());
            }
        }
        e
    }

    /// FNV-1a over the bit patterns of every position and velocity, in particle-id order.
    pub fn state_hash(&self) -> u64 {
        let mut h = Fnv1a::new();
        for id in 0..self.len() {
            for a in [self.position(id), self.velocity(id)].into_iter().flatten() {
                for c in a {
                    h.write(&c.to_bits().to_le_bytes());
                }
            }
        }
        h.finish()
    }
}

fn spring_energy(kn: Real, overlap: Real, kt: Real, shear2: Real) -> f64 {
    0.5 * f64::from(kn) * f64::from(overlap) * f64::from(overlap)
        + 0.5 * f64::from(kt) * f64::from(shear2)
}
