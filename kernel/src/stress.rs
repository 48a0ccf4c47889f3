//! Local averages over the contact network: the Christoffersen (Love–Weber) stress of a
//! region, the solid fraction and bulk density of a control sphere, coordination numbers
//! and profiles of the normal contact force.
//!
//! Everything here reads the state and the contact tables left by the last
//! [`World::step`], [`World::prime`] or [`World::compute_forces`] (before any of them the
//! tables are empty and no contact is seen). Results go to return values or to
//! caller-provided slices; nothing is allocated. Sums run serially in f64, in the order of
//! the pair table and then the wall table — an order fixed by the state (the cell order
//! of the last neighbour-list build), not by the thread count — so they are identical for
//! any executor.
//!
//! **The contact forces are recomputed**, because per-pair results are not kept in every
//! code path: each touching pair's force is evaluated at the current state with the same
//! law as the step ([`contact::force`] and the wall contact) with a history advance of
//! zero — the shear spring is the slot's current history — and the current (end-of-step)
//! velocities. The spring parts are therefore exactly those of the last force evaluation;
//! the dashpot parts use the end-of-step velocities where the step used the mid-step ones
//! (the difference is ½·dt·a, negligible in a settled packing, of first order in a flow).
//! In a run with cohesion ([`Params::bond`]) a live bond adds its force to its pair's —
//! the bond's own state as the last step left it (F̄ₙ along the normal plus F̄ₛ), so with
//! no recomputation — and a bonded pair is a contact of the stress and the force profile
//! even when its spheres do not overlap (a bond in tension). Bond moments do not enter
//! the (force-only) Love sum.
//!
//! **Contacts and periodic images.** A contact belongs to a region when its contact point
//! does; on periodic axes the point is brought into the periodic box and each of its
//! periodic images (shifts of −1, 0, +1 periods) is tested, each image inside counting.
//! A box region covering exactly one period along a periodic axis (`hi − lo` = the
//! period) therefore counts every contact exactly once; a region longer than the period
//! would count some twice (and its volume would too).
//!
//! **Contact points.** For a particle pair, the middle of the overlap on the line of
//! centres: c = xᵢ − n·(Rᵢ − δ/2), n = (xᵢ − xⱼ)/|xᵢ − xⱼ| (with the periodic image of j),
//! δ = Rᵢ + Rⱼ − |xᵢ − xⱼ|. For a particle–wall contact, the foot point of the centre on
//! the wall plane.

use crate::bond;
use crate::contact::{self, Law};
use crate::error::Error;
use crate::math::{self, Real, Vec3};
use crate::neighbor;
use crate::params::{Domain, Params};
use crate::storage::{Body, PairSlot};
use crate::wall;
use crate::world::World;

/// A region of space to average over.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Region {
    /// The axis-aligned box `lo ≤ x < hi` (half-open, so that boxes tiling a period count
    /// every contact once).
    Box {
        /// Lower corner, m.
        lo: [Real; 3],
        /// Upper corner, m.
        hi: [Real; 3],
    },
    /// The ball `|x − center| ≤ radius`.
    Sphere {
        /// Centre, m.
        center: [Real; 3],
        /// Radius, m.
        radius: Real,
    },
}

impl Region {
    /// Volume, m³: Π(hi − lo) for a box, 4/3·π·r³ for a sphere; 0 for an empty, inverted or
    /// non-finite region.
    pub fn volume(&self) -> f64 {
        let v = match *self {
            Region::Box { lo, hi } => (0..3)
                .map(|a| f64::from(hi[a]) - f64::from(lo[a]))
                .fold(1.0, |v, len| if len > 0.0 { v * len } else { 0.0 }),
            Region::Sphere { radius, .. } => {
                let r = f64::from(radius);
                if r > 0.0 {
                    4.0 / 3.0 * core::f64::consts::PI * r * r * r
                } else {
                    0.0
                }
            }
        };
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }

    /// Whether the point `p` (m) lies in the region.
    fn contains(&self, p: [f64; 3]) -> bool {
        match *self {
            Region::Box { lo, hi } => {
                (0..3).all(|a| p[a] >= f64::from(lo[a]) && p[a] < f64::from(hi[a]))
            }
            Region::Sphere { center, radius } => {
                let r = f64::from(radius);
                dist2(p, widen(center)) <= r * r
            }
        }
    }
}

/// Normal contact forces of one slab of a [`World::normal_force_profile`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ForceSlab {
    /// Lower bound of the slab along the profile axis, m.
    pub lo: Real,
    /// Upper bound of the slab along the profile axis, m (exclusive).
    pub hi: Real,
    /// Contacts whose contact point lies in the slab (particle pairs and walls).
    pub contacts: u32,
    /// Mean normal force magnitude |F·n|, N (0 when there is no contact).
    pub mean: f64,
    /// Median normal force magnitude, N: the middle value, or the mean of the two middle
    /// values for an even count (0 when there is no contact).
    pub median: f64,
    /// Largest normal force magnitude, N (0 when there is no contact).
    pub max: f64,
}

impl ForceSlab {
    /// An all-zero slab.
    pub const ZERO: ForceSlab = ForceSlab {
        lo: 0.0,
        hi: 0.0,
        contacts: 0,
        mean: 0.0,
        median: 0.0,
        max: 0.0,
    };
}

/// One touching contact or live bond of a [`World::for_each_contact_force`]: the branch
/// it loads and its normal force (for drawing force chains).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ContactForce {
    /// Centre of particle i (of the particle, for a wall contact), m.
    pub from: [f64; 3],
    /// Centre of particle j as seen from i (its periodic image next to i), or the foot
    /// point of the particle's centre on the wall, m.
    pub to: [f64; 3],
    /// Contact point, m.
    pub point: [f64; 3],
    /// Magnitude of the normal part of the force |F·n|, N (a bonded pair's includes the
    /// bond's).
    pub normal_force: f64,
}

/// One touching contact as the diagnostics see it.
struct Sample {
    /// Centre of particle i (of the particle for a wall), m.
    center: [f64; 3],
    /// Contact point, m.
    point: [f64; 3],
    /// Branch vector: xᵢ − xⱼ for a pair, centre minus foot point for a wall, m.
    branch: [f64; 3],
    /// Force on particle i (on the particle for a wall), N.
    force: [f64; 3],
    /// |F·n|, the magnitude of the normal part of the force, N.
    normal: f64,
    /// Lens volume of the two overlapping spheres (0 for a wall), m³.
    lens: f64,
    /// Mean density of the two particles (the particle's for a wall), kg/m³.
    density: f64,
}

/// The periodic images of a domain: shifts (m) of −1, 0, +1 periods on each periodic
/// axis, 0 on the others (`len` of the 27 entries are used).
struct Images {
    shifts: [[f64; 3]; 27],
    len: usize,
    /// Lower corner of the domain, m.
    lo: [f64; 3],
    /// Upper corner of the domain, m.
    hi: [f64; 3],
    periodic: [bool; 3],
}

impl Images {
    fn new(domain: &Domain) -> Images {
        let mut out = Images {
            shifts: [[0.0; 3]; 27],
            len: 0,
            lo: widen(domain.lo),
            hi: widen(domain.hi),
            periodic: domain.periodic,
        };
        for code in 0..27usize {
            let s = [code % 3, (code / 3) % 3, code / 9];
            if (0..3).any(|a| s[a] != 1 && !domain.periodic[a]) {
                continue;
            }
            let mut shift = [0.0; 3];
            for a in 0..3 {
                shift[a] = (s[a] as f64 - 1.0) * (out.hi[a] - out.lo[a]);
            }
            out.shifts[out.len] = shift;
            out.len += 1;
        }
        out
    }

    /// The shifts (for distances, which are continuous in them).
    fn iter(&self) -> impl Iterator<Item = &[f64; 3]> + '_ {
        self.shifts[..self.len].iter()
    }

    /// The images of a point (for membership tests): the point first brought into the
    /// periodic box `[lo, hi)` on the periodic axes, with a value that rounds onto `hi`
    /// folded to `lo` — so that a contact point on a periodic side belongs to exactly one
    /// of the boxes tiling the period (a shifted image of it could round onto a face).
    fn images(&self, p: [f64; 3]) -> impl Iterator<Item = [f64; 3]> + '_ {
        let mut q = p;
        for a in 0..3 {
            if !self.periodic[a] {
                continue;
            }
            let len = self.hi[a] - self.lo[a];
            // Contact points lie within a radius plus a skin of the box.
            if q[a] < self.lo[a] {
                q[a] += len;
            } else if q[a] >= self.hi[a] {
                q[a] -= len;
            }
            if !(q[a] >= self.lo[a] && q[a] < self.hi[a]) {
                q[a] = self.lo[a];
            }
        }
        self.iter().map(move |s| add(q, *s))
    }

    /// How many periodic images of `p` lie in `region`.
    fn count_in(&self, region: &Region, p: [f64; 3]) -> u32 {
        self.images(p).filter(|q| region.contains(*q)).count() as u32
    }
}

impl World<'_> {
    /// The average stress in `region`, Pa, **compression positive**: the Christoffersen
    /// (Love–Weber) sum
    ///
    /// σᵢⱼ = (1/V) · Σ_c lᵢ · fⱼ
    ///
    /// over the touching contacts and live bonds c whose contact point lies in the region
    /// (see the module docs for contact points, bonds and periodic images), V the region's
    /// volume. For a particle pair l = xᵢ − xⱼ (branch vector, with the periodic image of
    /// j) and f the contact (plus bond) force on i; for a particle–wall contact
    /// l = x − x_foot, from the foot point of the centre on the wall to the centre, and f
    /// the force on the particle — the particle's half of a branch whose other end (the
    /// wall) carries no particle. A repulsive contact
    /// has f along l, so compression gives positive normal stresses (a settled column has
    /// σ_zz > 0). The tensor is returned as computed: it is symmetric only up to the
    /// rotational imbalance of the particles in the region (exactly so in equilibrium in the
    /// limit of large regions).
    ///
    /// With this convention, for a static packing on a floor at height z₀ under gravity
    /// −g·ẑ and a region holding every contact, V·σ_zz = Σ_p m_p·g·(z_p − z₀) (the virial
    /// theorem): the weight times the height of the centre of mass above the floor.
    ///
    /// Forces are recomputed at the current state (module docs: the dashpot parts use the
    /// end-of-step velocities). An empty, inverted or non-finite region gives all zeros.
    pub fn stress(&self, params: &Params, region: Region) -> [[f64; 3]; 3] {
        let mut sigma = [[0.0f64; 3]; 3];
        let volume = region.volume();
        if volume <= 0.0 {
            return sigma;
        }
        let shifts = Images::new(&params.domain);
        self.for_each_contact(params, |c| {
            let images = shifts.count_in(&region, c.point);
            if images == 0 {
                return;
            }
            let w = f64::from(images);
            for (row, &l) in sigma.iter_mut().zip(&c.branch) {
                for (s, &f) in row.iter_mut().zip(&c.force) {
                    *s += w * l * f;
                }
            }
        });
        for row in &mut sigma {
            for s in row {
                *s /= volume;
            }
        }
        sigma
    }

    /// Solid volume fraction of the control sphere of `radius` (m) around `center` (m):
    ///
    /// φ = (Σ_p V(R_p, ρ, d_p) − Σ_c V(Rᵢ, Rⱼ, rᵢⱼ)·[c in sphere]) / (4/3·π·ρ³)
    ///
    /// with V(a, b, d) the exact intersection volume of two spheres of radii a, b whose
    /// centres are d apart (the lens formula). The first sum takes every particle and, on
    /// periodic axes, its periodic images (so a control sphere near a periodic side sees
    /// the particles across it). The second removes the doubly
    /// counted lens of each touching pair — approximately: the whole lens when the contact
    /// point is inside the control sphere, none otherwise, where the exact weight would be
    /// the fraction of the lens inside (the error is confined to the lenses cut by the
    /// control surface, of order δ/R of one particle volume each).
    ///
    /// Walls are not treated: a control sphere crossing a wall counts the empty space
    /// behind it in its volume and the particle caps pushed into the wall as solid, so the
    /// control sphere should lie inside the packing. Contacts are those of the last force
    /// evaluation's tables (overlaps are not corrected before the first step or
    /// [`World::prime`]). A non-positive or non-finite radius or centre gives 0.
    pub fn solid_fraction(&self, params: &Params, center: [Real; 3], radius: Real) -> f64 {
        self.control_sphere(params, center, radius, false)
    }

    /// Bulk density of the control sphere, kg/m³: [`World::solid_fraction`] with each
    /// particle's volume weighted by its density mass/(4/3·π·R³), and each removed lens
    /// by the mean density of its two particles. For particles of one density ρ it is
    /// φ·ρ.
    pub fn bulk_density(&self, params: &Params, center: [Real; 3], radius: Real) -> f64 {
        self.control_sphere(params, center, radius, true)
    }

    /// Coordination number Z = 2·C/N: C the touching particle pairs (δ > 0; walls, and
    /// bonded pairs that do not overlap, are not counted), N all particles (fixed ones
    /// included). 0 for an empty world.
    pub fn coordination_number(&self, params: &Params) -> f64 {
        let n = self.len();
        if n == 0 {
            return 0.0;
        }
        let images = neighbor::image_shifts(&params.domain);
        let bodies = self.live_bodies();
        let contacts = self
            .active_pairs()
            .filter(|&(i, s)| touching(i, s, bodies, &images).is_some())
            .count();
        2.0 * contacts as f64 / n as f64
    }

    /// Mechanical coordination number (Thornton): Z_m = (2·C − N₁)/(N − N₀ − N₁), with
    /// N₀, N₁ the particles with no and with one particle contact. It is the mean number of
    /// contacts of the particles that have at least two, i.e. the coordination of the load-
    /// bearing network with rattlers and dangling particles left out (the contacts of a
    /// one-contact particle drop out of that particle's count but stay in its partner's).
    /// Walls are not counted as contacts. 0 when no particle has two contacts.
    ///
    /// Counts in the list build's per-particle scratch, hence `&mut self`; nothing of the
    /// world's state changes.
    pub fn mechanical_coordination_number(&mut self, params: &Params) -> f64 {
        let images = neighbor::image_shifts(&params.domain);
        let (bodies, pairs, counts) = self.pairs_and_scratch();
        counts.fill(0);
        for (i, slot) in pairs {
            if touching(i, slot, bodies, &images).is_some() {
                for p in [i, slot.j() as usize] {
                    if let Some(c) = counts.get_mut(p) {
                        *c += 1;
                    }
                }
            }
        }
        let (mut sum, mut carriers) = (0u64, 0u64);
        for &count in counts.iter().filter(|&&c| c >= 2) {
            sum += u64::from(count);
            carriers += 1;
        }
        if carriers == 0 {
            0.0
        } else {
            sum as f64 / carriers as f64
        }
    }

    /// Visit every touching contact and live bond whose contact point lies in `region`
    /// (once per periodic image of the point in it), pair table order then wall table
    /// order, with its force recomputed as in the module docs.
    pub fn for_each_contact_force(
        &self,
        params: &Params,
        region: Region,
        mut visit: impl FnMut(&ContactForce),
    ) {
        let shifts = Images::new(&params.domain);
        self.for_each_contact(params, |c| {
            for _ in 0..shifts.count_in(&region, c.point) {
                visit(&ContactForce {
                    from: c.center,
                    to: [0, 1, 2].map(|k| c.center[k] - c.branch[k]),
                    point: c.point,
                    normal_force: c.normal,
                });
            }
        });
    }

    /// Profile of the normal contact force along `axis` (0 = x, 1 = y, 2 = z): the box
    /// `region_lo ≤ x < region_hi` is cut into `out.len()` equal slabs along the axis, and
    /// each slab gets the number of contacts whose contact point lies in it (particle pairs,
    /// live bonds and particle–wall contacts, periodic images as in the module docs) and
    /// the mean, median and largest normal force magnitude |F·n| of those contacts, N
    /// (forces recomputed as in the module docs; a bonded pair's F includes the bond's).
    ///
    /// `scratch` receives one force per counted contact (grouped by slab, each group sorted
    /// in place by a heap sort); returns the number of counted contacts, i.e. the length of
    /// `scratch` used. Errors: [`Error::InvalidParameter`] for an axis above 2 (`"axis"`) or
    /// a region with `lo ≥ hi` or non-finite bounds on some axis (`"region"`);
    /// [`Error::StorageMismatch`] naming `"scratch"`, its length and the length needed
    /// when it is too short (then `out` holds the slab bounds and not-yet-meaningful
    /// counts; nothing else is changed). An empty `out` counts nothing and returns 0.
    pub fn normal_force_profile(
        &self,
        params: &Params,
        region_lo: [Real; 3],
        region_hi: [Real; 3],
        axis: usize,
        out: &mut [ForceSlab],
        scratch: &mut [Real],
    ) -> Result<usize, Error> {
        if axis > 2 {
            return Err(Error::InvalidParameter { field: "axis" });
        }
        let valid = (0..3).all(|a| {
            region_lo[a].is_finite() && region_hi[a].is_finite() && region_lo[a] < region_hi[a]
        });
        if !valid {
            return Err(Error::InvalidParameter { field: "region" });
        }
        let slabs = out.len();
        if slabs == 0 {
            return Ok(0);
        }
        let region = Region::Box {
            lo: region_lo,
            hi: region_hi,
        };
        let lo = f64::from(region_lo[axis]);
        let width = (f64::from(region_hi[axis]) - lo) / slabs as f64;
        for (k, slab) in out.iter_mut().enumerate() {
            *slab = ForceSlab {
                lo: (lo + k as f64 * width) as Real,
                hi: (lo + (k + 1) as f64 * width) as Real,
                ..ForceSlab::ZERO
            };
        }
        out[slabs - 1].hi = region_hi[axis];
        // The cast truncates (the floor for the non-negative offsets of points in the
        // region) and saturates; the clamp catches rounding at the top.
        let slab_of = |p: f64| (((p - lo) / width) as usize).min(slabs - 1);
        let shifts = Images::new(&params.domain);

        // 1. Count per slab.
        self.for_each_contact(params, |c| {
            for p in shifts.images(c.point) {
                if region.contains(p) {
                    out[slab_of(p[axis])].contacts += 1;
                }
            }
        });
        let total: usize = out.iter().map(|s| s.contacts as usize).sum();
        if total > scratch.len() {
            return Err(Error::StorageMismatch {
                what: "scratch",
                len: scratch.len(),
                required: total,
            });
        }

        // 2. Fill: `contacts` becomes the end of the slab's group, then counts down to its
        // start as the group is filled (the order within a group does not matter, it is
        // sorted next).
        let mut end = 0u32;
        for slab in out.iter_mut() {
            end += slab.contacts;
            slab.contacts = end;
        }
        self.for_each_contact(params, |c| {
            for p in shifts.images(c.point) {
                if region.contains(p) {
                    let slab = &mut out[slab_of(p[axis])];
                    slab.contacts -= 1;
                    scratch[slab.contacts as usize] = c.normal as Real;
                }
            }
        });

        // 3. Sort each group and reduce.
        let mut end = total;
        for slab in out.iter_mut().rev() {
            let start = slab.contacts as usize;
            let group = &mut scratch[start..end];
            end = start;
            slab.contacts = group.len() as u32;
            if group.is_empty() {
                continue;
            }
            heap_sort(group);
            let n = group.len();
            let sum: f64 = group.iter().map(|&f| f64::from(f)).sum();
            slab.mean = sum / n as f64;
            slab.max = f64::from(group[n - 1]);
            slab.median = if n % 2 == 1 {
                f64::from(group[n / 2])
            } else {
                0.5 * (f64::from(group[n / 2 - 1]) + f64::from(group[n / 2]))
            };
        }
        Ok(total)
    }
}

impl World<'_> {
    /// Visit every touching particle–wall contact (wall table order) of the walls
    /// `wanted` accepts, with its force recomputed at the current state and no history
    /// advance: `visit(wall, particle, hit)`.
    pub(crate) fn for_each_wall_hit(
        &self,
        params: &Params,
        wanted: impl Fn(u8) -> bool,
        mut visit: impl FnMut(u8, &Body, &wall::WallHit),
    ) {
        let law = Law::new(params.contact);
        let bodies = self.live_bodies();
        let walls_now = wall::walls_at(params, self.time());
        for slot in self.active_walls() {
            if !wanted(slot.wall) {
                continue;
            }
            let (Some(b), Some(now)) = (
                bodies.get(slot.particle as usize),
                walls_now.get(slot.wall as usize),
            ) else {
                continue;
            };
            let (mut shear, mut side) = (math::vec3(slot.shear), slot.side);
            let hit = wall::wall_contact(b, now, &law, 0.0, params.overlap, &mut shear, &mut side);
            if let Some(hit) = hit {
                visit(slot.wall, b, &hit);
            }
        }
    }

    /// Visit every touching contact and every live bond (pair table order, then wall
    /// table order) with its force recomputed at the current state.
    fn for_each_contact(&self, params: &Params, mut visit: impl FnMut(&Sample)) {
        let law = Law::new(params.contact);
        let images = neighbor::image_shifts(&params.domain);
        let bodies = self.live_bodies();
        let bonds = if params.bond.is_some() {
            self.active_bonds()
        } else {
            &[]
        };
        for (k, (i, slot)) in self.active_pairs().enumerate() {
            let bonded = bonds.get(k).filter(|b| b.state == bond::BONDED);
            let Some((a, b, del)) = neighbor::pair_branch(bodies, &images, i, slot) else {
                continue;
            };
            let rsq = del.length_squared();
            let radsum = a.radius + b.radius;
            let touching = rsq < radsum * radsum;
            if !(touching || bonded.is_some()) || rsq == 0.0 || rsq.is_nan() {
                continue;
            }
            let r = math::sqrt(rsq);
            // The step's own contact law, on a copy of the slot, with no history advance.
            let mut copy = *slot;
            let mut unused = contact::PairStats::default();
            let mut force =
                contact::pair_contact(&mut copy, i as u32, a, b, del, &law, 0.0, &mut unused)
                    .map_or(Vec3::ZERO, |(f, _)| f);
            if let Some(bond) = bonded {
                // The bond's forces are its state (updated by the last step): F̄ₙ along
                // n (compression positive) plus F̄ₛ, on i.
                force += del * (bond.normal / r) + math::vec3(bond.shear);
            }
            let (l, rr) = (widen_v(del), f64::from(r));
            let inward = f64::from(a.radius) - 0.5 * (f64::from(radsum) - rr);
            let xi = widen_v(a.x);
            let f = widen_v(force);
            visit(&Sample {
                center: xi,
                point: [0, 1, 2].map(|k| xi[k] - l[k] / rr * inward),
                branch: l,
                force: f,
                normal: abs64(dot(f, l) / rr),
                lens: if touching {
                    lens_volume(f64::from(a.radius), f64::from(b.radius), rr)
                } else {
                    0.0
                },
                density: 0.5 * (density(a) + density(b)),
            });
        }
        self.for_each_wall_hit(
            params,
            |_| true,
            |_, b, hit| {
                let l = widen_v(hit.closest.normal * hit.closest.distance);
                let x = widen_v(b.x);
                let f = widen_v(hit.force);
                visit(&Sample {
                    center: x,
                    point: [0, 1, 2].map(|k| x[k] - l[k]),
                    branch: l,
                    force: f,
                    normal: abs64(dot(f, widen_v(hit.closest.normal))),
                    lens: 0.0,
                    density: density(b),
                });
            },
        );
    }

    /// Solid volume (or mass, `weighted`) in the control sphere over its volume.
    fn control_sphere(
        &self,
        params: &Params,
        center: [Real; 3],
        radius: Real,
        weighted: bool,
    ) -> f64 {
        let region = Region::Sphere { center, radius };
        let volume = region.volume();
        if volume <= 0.0 || !center.iter().all(|c| c.is_finite()) {
            return 0.0;
        }
        let rho = f64::from(radius);
        let c = widen(center);
        let shifts = Images::new(&params.domain);
        let mut solid = 0.0f64;
        for b in self.bodies_by_id() {
            let x = widen_v(b.x);
            let rp = f64::from(b.radius);
            let reach = rho + rp;
            let weight = if weighted { density(b) } else { 1.0 };
            for s in shifts.iter() {
                let d = [0, 1, 2].map(|k| x[k] + s[k] - c[k]);
                if d.iter().any(|&dk| abs64(dk) >= reach) {
                    continue;
                }
                let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                if d2 < reach * reach {
                    solid += weight * lens_volume(rp, rho, math::sqrt64(d2));
                }
            }
        }
        self.for_each_contact(params, |sample| {
            if sample.lens > 0.0 {
                let images = shifts.count_in(&region, sample.point);
                let weight = if weighted { sample.density } else { 1.0 };
                solid -= f64::from(images) * weight * sample.lens;
            }
        });
        solid / volume
    }
}

/// The intersection volume of two spheres of radii `a` and `b` (m) whose centres are `d`
/// apart (m), m³: the lens
///
/// V = π·(a + b − d)²·(d² + 2d·(a + b) − 3·(a − b)²) / (12·d)
///
/// for |a − b| < d < a + b; the smaller sphere's volume when one contains the other
/// (d ≤ |a − b|), 0 when they are apart (d ≥ a + b) or a radius is not positive.
pub(crate) fn lens_volume(a: f64, b: f64, d: f64) -> f64 {
    if !(a > 0.0 && b > 0.0) || d >= a + b {
        return 0.0;
    }
    if d <= abs64(a - b) {
        let m = if a < b { a } else { b };
        return 4.0 / 3.0 * core::f64::consts::PI * m * m * m;
    }
    let h = a + b - d;
    let e = a - b;
    core::f64::consts::PI * h * h * (d * d + 2.0 * d * (a + b) - 3.0 * e * e) / (12.0 * d)
}

/// The branch vector and distance of the listed pair `slot` of particle `i`'s row if it
/// touches (the step's criterion: |xᵢ − xⱼ| < Rᵢ + Rⱼ; coincident centres are skipped).
#[inline]
fn touching(
    i: usize,
    slot: &PairSlot,
    bodies: &[Body],
    images: &[Vec3; 27],
) -> Option<(Vec3, Real)> {
    let (a, b, del) = neighbor::pair_branch(bodies, images, i, slot)?;
    let rsq = del.length_squared();
    let radsum = a.radius + b.radius;
    (rsq < radsum * radsum && rsq > 0.0).then(|| (del, math::sqrt(rsq)))
}

/// Particle density mass/(4/3·π·R³), kg/m³.
fn density(b: &Body) -> f64 {
    let r = f64::from(b.radius);
    f64::from(b.mass) / (4.0 / 3.0 * core::f64::consts::PI * r * r * r)
}

/// In-place heap sort, ascending (no allocation; NaNs leave the order unspecified but
/// never panic).
fn heap_sort(v: &mut [Real]) {
    let n = v.len();
    for start in (0..n / 2).rev() {
        sift_down(v, start, n);
    }
    for end in (1..n).rev() {
        v.swap(0, end);
        sift_down(v, 0, end);
    }
}

/// Restore the max-heap property of `v[..end]` below `root`.
fn sift_down(v: &mut [Real], mut root: usize, end: usize) {
    loop {
        let mut child = 2 * root + 1;
        if child >= end {
            return;
        }
        if child + 1 < end && v[child] < v[child + 1] {
            child += 1;
        }
        if v[root] < v[child] {
            v.swap(root, child);
            root = child;
        } else {
            return;
        }
    }
}

fn widen(a: [Real; 3]) -> [f64; 3] {
    a.map(f64::from)
}

fn widen_v(v: Vec3) -> [f64; 3] {
    widen(math::array(v))
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    dot(d, d)
}

fn abs64(x: f64) -> f64 {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PI: f64 = core::f64::consts::PI;

    fn ball(r: f64) -> f64 {
        4.0 / 3.0 * PI * r * r * r
    }

    #[test]
    fn lens_limits() {
        assert_eq!(lens_volume(1.0, 2.0, 3.0), 0.0);
        assert_eq!(lens_volume(1.0, 2.0, 3.5), 0.0);
        assert!((lens_volume(1.0, 3.0, 1.5) - ball(1.0)).abs() < 1e-12);
        assert!((lens_volume(3.0, 1.0, 2.0) - ball(1.0)).abs() < 1e-12);
        assert!((lens_volume(1.0, 1.0, 0.0) - ball(1.0)).abs() < 1e-12);
        assert_eq!(lens_volume(0.0, 1.0, 0.5), 0.0);
        // Continuous at both ends of the partial range.
        assert!((lens_volume(1.0, 3.0, 2.0 + 1e-9) - ball(1.0)).abs() < 1e-6);
        assert!(lens_volume(1.0, 3.0, 4.0 - 1e-9) < 1e-12);
    }

    #[test]
    fn lens_of_equal_spheres_is_two_caps() {
        // Each cap has height h = (2R − d)/2: V = 2·π·h²·(3R − h)/3.
        let (r, d) = (1.0, 1.2);
        let h = 0.5 * (2.0 * r - d);
        let caps = 2.0 * PI * h * h * (3.0 * r - h) / 3.0;
        assert!((lens_volume(r, r, d) - caps).abs() < 1e-12);
    }

    #[test]
    fn lens_matches_a_midpoint_quadrature() {
        // Slice along the line of centres: area of the smaller disc of the two at each x.
        let (a, b, d) = (1.0f64, 0.6f64, 1.1f64);
        let steps = 200_000;
        let (x0, x1) = (d - b, a);
        let dx = (x1 - x0) / f64::from(steps);
        let mut v = 0.0;
        for k in 0..steps {
            let x = x0 + (f64::from(k) + 0.5) * dx;
            let ra2 = a * a - x * x;
            let rb2 = b * b - (x - d) * (x - d);
            let r2 = if ra2 < rb2 { ra2 } else { rb2 };
            if r2 > 0.0 {
                v += PI * r2 * dx;
            }
        }
        let exact = lens_volume(a, b, d);
        assert!(((v - exact) / exact).abs() < 1e-6, "{v} vs {exact}");
    }

    #[test]
    fn heap_sort_sorts() {
        let mut v: [Real; 9] = [5.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0, 5.0];
        heap_sort(&mut v);
        assert_eq!(v, [1.0, 1.0, 2.0, 4.0, 5.0, 5.0, 5.0, 6.0, 9.0]);
        let mut e: [Real; 0] = [];
        heap_sort(&mut e);
        let mut one: [Real; 1] = [3.0];
        heap_sort(&mut one);
        assert_eq!(one, [3.0]);
    }

    #[test]
    fn box_region_is_half_open() {
        let r = Region::Box {
            lo: [0.0; 3],
            hi: [1.0; 3],
        };
        assert!(r.contains([0.0, 0.5, 0.5]));
        assert!(!r.contains([1.0, 0.5, 0.5]));
        assert_eq!(r.volume(), 1.0);
        let inverted = Region::Box {
            lo: [1.0; 3],
            hi: [0.0; 3],
        };
        assert_eq!(inverted.volume(), 0.0);
    }
}
