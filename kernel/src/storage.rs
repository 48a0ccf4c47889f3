//! Caller-owned, fixed-capacity storage.
//!
//! The kernel never allocates: every array it works on is a slice the caller hands to
//! [`crate::World::new`]. The element types are opaque (their fields are the kernel's
//! business) but all-zero constructible, so a host can allocate them zeroed on the heap
//! (`vec![Body::ZERO; n]`) and a firmware can place them in a `static`.
//!
//! Layout is chosen for the step's access pattern rather than by kind: the pair kernel
//! gathers, for each pair, everything it needs of particle `j` in one [`Body`] record (one
//! 64-byte cache line in `f32`), so the hot per-particle data is array-of-structures;
//! per-pair state is structure-of-arrays by phase (persistent [`PairSlot`]s, and per-step
//! [`PairOut`]s for the pairs that cross between the parallel assembly's ranges).

use crate::math::{Real, Vec3};

/// Hot per-particle state: everything the pair kernel reads of a particle. In `f32` it is
/// exactly one 64-byte cache line and aligned to one, so the pair kernel's gather of a
/// partner `j` costs one line, not two.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(not(feature = "f64"), repr(C, align(64)))]
pub struct Body {
    /// Position, m.
    pub(crate) x: Vec3,
    /// Velocity, m/s.
    pub(crate) v: Vec3,
    /// Angular velocity, rad/s.
    pub(crate) w: Vec3,
    /// Radius, m.
    pub(crate) radius: Real,
    /// Mass, kg (kept for fixed particles too: it sets the effective mass of their contacts).
    pub(crate) mass: Real,
    /// 1/mass, 1/kg; 0 for a fixed particle.
    pub(crate) inv_mass: Real,
    /// 1/moment of inertia, 1/(kg·m²); 0 for a fixed particle.
    pub(crate) inv_inertia: Real,
}

// The cache-line layout above, checked at compile time.
#[cfg(not(feature = "f64"))]
const _: () = assert!(
    core::mem::size_of::<Body>() == 64
        && core::mem::size_of::<Aux>() == 64
        && core::mem::size_of::<BondSlot>() == 44
        && core::mem::size_of::<WallSlot>() == 64
        && core::mem::size_of::<PairSlot>() == 16
        && core::mem::size_of::<Listed>() == 12
        && core::mem::size_of::<HistorySlot>() == 16
);

// A float right after each packed 3-vector of the bond and wall records (see [`BondSlot`]).
const _: () = {
    use core::mem::{offset_of, size_of};
    let v = size_of::<[Real; 3]>();
    assert!(
        offset_of!(BondSlot, shear) == 0
            && offset_of!(BondSlot, twist) == v
            && offset_of!(BondSlot, bend) == 2 * v
            && offset_of!(BondSlot, normal) == 3 * v
            && offset_of!(WallSlot, shear) == 0
            && offset_of!(WallSlot, bond) == v
    );
};

impl Body {
    /// An all-zero record (an empty pool slot).
    pub const ZERO: Body = Body {
        x: Vec3::ZERO,
        v: Vec3::ZERO,
        w: Vec3::ZERO,
        radius: 0.0,
        mass: 0.0,
        inv_mass: 0.0,
        inv_inertia: 0.0,
    };
}

/// Per-particle sums and table ranges: what the step writes of a particle besides its
/// [`Body`].
///
/// One aligned 64-byte cache line in `f32`: what the pair sweep accumulates for a partner
/// `j` (force, lever sum), what the drift reads (force, torque, carried rounding error),
/// and the ranges the particle's own row and closing read. What only some runs or phases
/// need has slices of its own ([`Listed`], [`Moment`], [`Load`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(not(feature = "f64"), repr(C, align(64)))]
pub struct Aux {
    /// Force of the last step, N.
    pub(crate) force: Vec3,
    /// Torque of the last step, N·m (during the assembly: the lever sum).
    pub(crate) torque: Vec3,
    /// Rounding error carried by the compensated drift (position = x − x_err), m (packed,
    /// so that the record is one cache line).
    pub(crate) x_err: [Real; 3],
    /// This particle's pairs (as `i`) in the active pair table: `pairs.0 .. pairs.1`
    /// (during a rebuild: scratch counts).
    pub(crate) pairs: (u32, u32),
    /// This particle's wall contacts in the active wall table.
    pub(crate) walls: (u32, u32),
    /// Stable id (spawn order), for output.
    pub(crate) id: u32,
}

impl Aux {
    /// An all-zero record.
    pub const ZERO: Aux = Aux {
        force: Vec3::ZERO,
        torque: Vec3::ZERO,
        x_err: [0.0; 3],
        pairs: (0, 0),
        walls: (0, 0),
        id: 0,
    };
}

/// Where one particle was at the last list build: the skin check of every step measures
/// its displacement from there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Listed {
    /// Position at the last neighbour-list build, m.
    pub(crate) x_ref: [Real; 3],
}

impl Listed {
    /// An all-zero record.
    pub const ZERO: Listed = Listed { x_ref: [0.0; 3] };
}

/// One particle's column of the pair table: where the pairs in which it is `j` are in the
/// transpose index (held with it, [`Capacity::transpose_index`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    /// Positions in the transpose index, `range.0 .. range.1`.
    pub(crate) range: (u32, u32),
}

impl Column {
    /// An all-zero record.
    pub const ZERO: Column = Column { range: (0, 0) };
}

/// The bond moments on one particle summed during the assembly (only with cohesion).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moment {
    /// Sum of the bond moments, N·m.
    pub(crate) sum: Vec3,
}

impl Moment {
    /// No moment.
    pub const ZERO: Moment = Moment { sum: Vec3::ZERO };
}

/// A constant external force on one particle ([`crate::World::set_load`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    /// Force applied every step besides gravity and the contacts, N.
    pub(crate) force: Vec3,
}

impl Load {
    /// No load.
    pub const ZERO: Load = Load { force: Vec3::ZERO };
}

/// The largest number of particles a world holds: a pair slot packs its partner's
/// storage index into the low 27 bits of a word and the periodic image into the top 5.
pub const MAX_PARTICLES: usize = 1 << PARTNER_BITS;

/// Bits of a pair slot's partner word that hold the partner's storage index.
const PARTNER_BITS: u32 = 27;

/// Persistent state of one particle pair within reach (cutoff plus skin), in the row of
/// its first particle `i` (`i < j`; the rows, `Aux::pairs`, give `i`). 16 bytes in `f32`:
/// the partner and its periodic image share a word, the shear history is stored packed,
/// and the dashpots are found from the radii and masses when the pair touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairSlot {
    /// Second particle `j` (storage index, below [`MAX_PARTICLES`]) in the low 27 bits; the
    /// periodic image of `j` seen from `i` in the top 5 (index into the 27 image shifts;
    /// 13 = none).
    pub(crate) partner: u32,
    /// Tangential spring displacement (shear history), m.
    pub(crate) shear: [Real; 3],
}

impl PairSlot {
    /// An all-zero record.
    pub const ZERO: PairSlot = PairSlot {
        partner: 0,
        shear: [0.0; 3],
    };

    /// A pair with partner `j` (below [`MAX_PARTICLES`]) under periodic image `image`
    /// (below 27), and no history.
    #[inline(always)]
    pub(crate) const fn new(j: u32, image: u8) -> PairSlot {
        PairSlot {
            partner: j | (image as u32) << PARTNER_BITS,
            shear: [0.0; 3],
        }
    }

    /// The second particle (storage index).
    #[inline(always)]
    pub(crate) const fn j(&self) -> u32 {
        self.partner & ((1 << PARTNER_BITS) - 1)
    }

    /// The periodic image of `j` seen from `i` (index into the 27 image shifts).
    #[inline(always)]
    pub(crate) const fn image(&self) -> usize {
        (self.partner >> PARTNER_BITS) as usize
    }

    /// The same pair with partner `j` (the image kept).
    #[inline(always)]
    pub(crate) const fn with_j(self, j: u32) -> PairSlot {
        PairSlot {
            partner: j | (self.partner & !((1 << PARTNER_BITS) - 1)),
            ..self
        }
    }
}

/// What a list build keeps of an old pair with a history while it searches the new pairs,
/// in the row of its first particle `i` (after the renumbering; `i < j`): the partner and
/// the shear displacement (the dashpots and the periodic image are found again for the
/// new table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HistorySlot {
    /// Second particle (storage index, after the renumbering).
    pub(crate) j: u32,
    /// Tangential spring displacement (shear history), m.
    pub(crate) shear: [Real; 3],
}

impl HistorySlot {
    /// An all-zero record.
    pub const ZERO: HistorySlot = HistorySlot {
        j: 0,
        shear: [0.0; 3],
    };
}

/// What the pair kernel wrote this step for one pair that crosses from one range of the
/// parallel assembly to the next; the later range reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairOut {
    /// Force on `i` (on `j` it is the opposite), N.
    pub(crate) force: Vec3,
    /// Torque per unit radius: particle `k` of the pair receives `-radius_k · lever`, N.
    pub(crate) lever: Vec3,
    /// Bond moment on `i` (on `j` it is the opposite), N·m.
    pub(crate) moment: Vec3,
}

impl PairOut {
    /// An all-zero record.
    pub const ZERO: PairOut = PairOut {
        force: Vec3::ZERO,
        lever: Vec3::ZERO,
        moment: Vec3::ZERO,
    };
}

/// Parallel-bond state of one listed pair (kept beside its [`PairSlot`], same index).
///
/// Stored packed (plain arrays, 44 bytes in `f32` instead of the 64 of three aligned
/// vectors: a bonded run holds two of these per pair slot); the kernel's bond module unpacks it into
/// vectors for the step and packs it back, which changes no bit.
///
/// The field order is fixed so that a float follows each 3-vector: the compiler loads a
/// packed vector 16 bytes wide when the record has them, and multiplies the fourth lane
/// with the other three. Read from the state byte, that lane is a subnormal float, which
/// an x86 core without flush-to-zero multiplies on a slow path (about a quarter of a
/// bonded run's assembly time, docs/performance.md, round 9).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct BondSlot {
    /// Shear bond force F̄ₛ on `i`, N.
    pub(crate) shear: [Real; 3],
    /// Twisting moment M̄ₜ on `i` (along the normal), N·m.
    pub(crate) twist: [Real; 3],
    /// Bending moment M̄_b on `i` (in the contact plane), N·m.
    pub(crate) bend: [Real; 3],
    /// Normal bond force F̄ₙ, N (compression positive).
    pub(crate) normal: Real,
    /// [`crate::bond`] state: none, bonded, or broken (waiting for the pair to separate).
    pub(crate) state: u8,
}

impl BondSlot {
    /// No bond.
    pub const ZERO: BondSlot = BondSlot {
        state: 0,
        normal: 0.0,
        shear: [0.0; 3],
        twist: [0.0; 3],
        bend: [0.0; 3],
    };
}

/// Persistent state of one particle–wall pair within reach.
///
/// Its fields are in a fixed order for the reason [`BondSlot`] gives: the shear history is
/// followed by the bond's shear, a float.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct WallSlot {
    /// Tangential spring displacement, m (packed like [`BondSlot`]: 64 bytes a slot in
    /// `f32` instead of 96).
    pub(crate) shear: [Real; 3],
    /// Bond to the wall (only used when the run bonds walls).
    pub(crate) bond: BondSlot,
    /// Particle (storage index).
    pub(crate) particle: u32,
    /// Wall index in [`crate::Params::walls`].
    pub(crate) wall: u8,
    /// Where the centre was at the last evaluation (`wall::side`; fits the padding).
    pub(crate) side: u8,
}

impl WallSlot {
    /// An all-zero record.
    pub const ZERO: WallSlot = WallSlot {
        particle: 0,
        wall: 0,
        side: 0,
        shear: [0.0; 3],
        bond: BondSlot::ZERO,
    };
}

/// Every slice the world works in. Lengths set the capacities:
///
/// | slice | length |
/// |---|---|
/// | `bodies`, `aux`, `listed`, `sorted`, `index` | particle capacity N |
/// | `moments` | N with cohesion, or 0 without |
/// | `loads` | N, or 0 when no particle carries an external load |
/// | `pairs` | pair capacity P |
/// | `bonds` | P with cohesion (beside `pairs`), or 0 without |
/// | `history`, `history_bonds` | history capacity H (the pairs with a contact history or a
///   bond state, set aside during a list build); `history_bonds` 0 without cohesion |
/// | `pairs_by_j` | P, or 0: without the transpose index the world steps on one range (the
///   same bits) |
/// | `columns` | N with the transpose index, or 0 |
/// | `pair_out` | cross-pair capacity X: the outputs of the pairs that cross from one
///   range of the parallel assembly to the next; 0 for one thread (see
///   [`crate::World::cross_pairs_wanted`]) |
/// | `walls` | 2 × wall-contact capacity W |
/// | `cells` | cell capacity C + 1 |
pub struct Storage<'a> {
    /// Hot particle records.
    pub bodies: &'a mut [Body],
    /// Particle sums and table ranges.
    pub aux: &'a mut [Aux],
    /// Neighbour-list bookkeeping of each particle.
    pub listed: &'a mut [Listed],
    /// Bond moment sums, or empty when no run has cohesion.
    pub moments: &'a mut [Moment],
    /// External loads, or empty when no particle carries one.
    pub loads: &'a mut [Load],
    /// The pair table.
    pub pairs: &'a mut [PairSlot],
    /// Bond states beside the pair table, or empty when no run has cohesion.
    pub bonds: &'a mut [BondSlot],
    /// Where a list build keeps the pairs with a history (a shear displacement or a bond
    /// state) while it searches the new pairs into the pair table.
    pub history: &'a mut [HistorySlot],
    /// Their bond states (empty when no run has cohesion).
    pub history_bonds: &'a mut [BondSlot],
    /// Per-step results of the pairs that cross from one range to the next.
    pub pair_out: &'a mut [PairOut],
    /// Transpose index: pair numbers grouped by their `j` particle (empty on one range).
    pub pairs_by_j: &'a mut [u32],
    /// Each particle's group in the transpose index (empty without it).
    pub columns: &'a mut [Column],
    /// Wall-contact tables (two halves).
    pub walls: &'a mut [WallSlot],
    /// Cell start offsets of the neighbour grid.
    pub cells: &'a mut [u32],
    /// Scratch of the rebuild: particle indices sorted by cell.
    pub sorted: &'a mut [u32],
    /// Storage slot of each stable particle id (particles are renumbered in cell order at
    /// every neighbour-list rebuild, so that neighbours are neighbours in memory).
    pub index: &'a mut [u32],
}

/// Storage capacities, for sizing the slices of [`Storage`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Capacity {
    /// Particles.
    pub particles: usize,
    /// Particle pairs within reach.
    pub pairs: usize,
    /// Pairs with a contact history or a bond state, kept aside through a list build.
    pub histories: usize,
    /// Outputs of the pairs that cross from one range of the parallel assembly to the
    /// next (0 steps on one range; fewer than a cut needs steps on fewer ranges, with the
    /// same bits).
    pub cross_pairs: usize,
    /// Particle–wall pairs within reach.
    pub wall_contacts: usize,
    /// Neighbour-grid cells.
    pub cells: usize,
    /// Whether to hold parallel-bond state (one per pair slot, and a bond moment sum per
    /// particle).
    pub bonds: bool,
    /// Whether to hold an external load per particle ([`crate::World::set_load`]).
    pub loads: bool,
    /// Whether to hold the transpose index of the pair table (a pair number per pair
    /// slot): the parallel assembly needs it to step on more than one range. Without it
    /// the world steps on one range, with the same bits.
    pub transpose_index: bool,
}

impl Capacity {
    /// Capacities that fit a dense packing of `particles` spheres touching `walls` planes:
    /// 8 pairs per particle (a dense random packing has about 3 contacts per particle as
    /// `i`, and the skin adds a few), a wall slot per particle and wall-in-reach, and about
    /// one cell per particle.
    pub const fn for_particles(particles: usize, walls: usize) -> Capacity {
        Capacity {
            particles,
            pairs: particles * 8 + 64,
            histories: particles * 8 + 64,
            cross_pairs: particles * 8 + 64,
            wall_contacts: particles * if walls < 3 { walls } else { 3 } + 64,
            cells: particles * 2 + 1024,
            bonds: false,
            loads: true,
            transpose_index: true,
        }
    }

    /// The length of every slice of a [`Storage`] with these capacities (the table
    /// above). Saturates instead of overflowing.
    pub const fn lengths(&self) -> Lengths {
        const fn held(yes: bool, len: usize) -> usize {
            if yes {
                len
            } else {
                0
            }
        }
        Lengths {
            particles: self.particles,
            moments: held(self.bonds, self.particles),
            loads: held(self.loads, self.particles),
            pairs: self.pairs,
            bonds: held(self.bonds, self.pairs),
            history: self.histories,
            history_bonds: held(self.bonds, self.histories),
            pair_out: self.cross_pairs,
            pairs_by_j: held(self.transpose_index, self.pairs),
            columns: held(self.transpose_index, self.particles),
            walls: self.wall_contacts.saturating_mul(2),
            cells: self.cells.saturating_add(1),
        }
    }

    /// Bytes of every array of a [`Storage`] with these capacities (the table above), so a
    /// host can refuse a scene that would not fit in memory before allocating. Saturates at
    /// `u64::MAX` instead of overflowing.
    pub const fn storage_bytes(&self) -> u64 {
        const fn times(count: usize, size: usize) -> u64 {
            (count as u64).saturating_mul(size as u64)
        }
        use core::mem::size_of;
        let l = self.lengths();
        // `bodies`, `aux`, `listed` and the two indices `sorted` and `index`.
        let records =
            size_of::<Body>() + size_of::<Aux>() + size_of::<Listed>() + 2 * size_of::<u32>();
        let parts = [
            times(l.particles, records),
            times(l.moments, size_of::<Moment>()),
            times(l.loads, size_of::<Load>()),
            times(l.pairs, size_of::<PairSlot>()),
            times(l.bonds, size_of::<BondSlot>()),
            times(l.history, size_of::<HistorySlot>()),
            times(l.history_bonds, size_of::<BondSlot>()),
            times(l.pair_out, size_of::<PairOut>()),
            times(l.pairs_by_j, size_of::<u32>()),
            times(l.columns, size_of::<Column>()),
            times(l.walls, size_of::<WallSlot>()),
            times(l.cells, size_of::<u32>()),
        ];
        let mut total = 0u64;
        let mut k = 0;
        while k < parts.len() {
            total = total.saturating_add(parts[k]);
            k += 1;
        }
        total
    }
}

/// The length of every slice of a [`Storage`] ([`Capacity::lengths`]): what a host
/// allocates, and grows to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Lengths {
    /// `bodies`, `aux`, `listed`, `sorted` and `index`.
    pub particles: usize,
    /// `moments`.
    pub moments: usize,
    /// `loads`.
    pub loads: usize,
    /// `pairs`.
    pub pairs: usize,
    /// `bonds`.
    pub bonds: usize,
    /// `history`.
    pub history: usize,
    /// `history_bonds`.
    pub history_bonds: usize,
    /// `pair_out`.
    pub pair_out: usize,
    /// `pairs_by_j`.
    pub pairs_by_j: usize,
    /// `columns`.
    pub columns: usize,
    /// `walls` (both halves).
    pub walls: usize,
    /// `cells`.
    pub cells: usize,
}

/// Inline storage for a compile-time capacity, all-zero and `const`-constructible, so it
/// can live in a `static` (in `.bss`, not a copied image) on a target without a heap.
pub struct InlineStorage<
    const N: usize,
    const P: usize,
    const H: usize,
    const X: usize,
    const W2: usize,
    const C1: usize,
> {
    bodies: [Body; N],
    aux: [Aux; N],
    listed: [Listed; N],
    moments: [Moment; N],
    loads: [Load; N],
    pairs: [PairSlot; P],
    bonds: [BondSlot; P],
    history: [HistorySlot; H],
    history_bonds: [BondSlot; H],
    pair_out: [PairOut; X],
    pairs_by_j: [u32; P],
    columns: [Column; N],
    walls: [WallSlot; W2],
    cells: [u32; C1],
    sorted: [u32; N],
    index: [u32; N],
}

impl<
        const N: usize,
        const P: usize,
        const H: usize,
        const X: usize,
        const W2: usize,
        const C1: usize,
    > InlineStorage<N, P, H, X, W2, C1>
{
    /// All-zero storage: `P` pairs, `H` histories, `X` cross-pair outputs (0 for one
    /// thread), `W2` twice the wall capacity, `C1` cells + 1.
    pub const fn new() -> Self {
        InlineStorage {
            bodies: [Body::ZERO; N],
            aux: [Aux::ZERO; N],
            listed: [Listed::ZERO; N],
            moments: [Moment::ZERO; N],
            loads: [Load::ZERO; N],
            pairs: [PairSlot::ZERO; P],
            bonds: [BondSlot::ZERO; P],
            history: [HistorySlot::ZERO; H],
            history_bonds: [BondSlot::ZERO; H],
            pair_out: [PairOut::ZERO; X],
            pairs_by_j: [0; P],
            columns: [Column::ZERO; N],
            walls: [WallSlot::ZERO; W2],
            cells: [0; C1],
            sorted: [0; N],
            index: [0; N],
        }
    }

    /// Borrow every array as the world's [`Storage`].
    pub fn view(&mut self) -> Storage<'_> {
        Storage {
            bodies: &mut self.bodies,
            aux: &mut self.aux,
            listed: &mut self.listed,
            moments: &mut self.moments,
            loads: &mut self.loads,
            pairs: &mut self.pairs,
            bonds: &mut self.bonds,
            history: &mut self.history,
            history_bonds: &mut self.history_bonds,
            pair_out: &mut self.pair_out,
            pairs_by_j: &mut self.pairs_by_j,
            columns: &mut self.columns,
            walls: &mut self.walls,
            cells: &mut self.cells,
            sorted: &mut self.sorted,
            index: &mut self.index,
        }
    }
}

impl<
        const N: usize,
        const P: usize,
        const H: usize,
        const X: usize,
        const W2: usize,
        const C1: usize,
    > Default for InlineStorage<N, P, H, X, W2, C1>
{
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Domain, Serial, Sphere, World};

    #[test]
    fn inline_storage_runs_a_world_without_a_heap() {
        let mut storage: InlineStorage<8, 32, 32, 0, 32, 513> = InlineStorage::new();
        let mut world = World::new(storage.view()).unwrap();
        assert_eq!(world.capacity().particles, 8);
        for k in 0..8u8 {
            let x = 0.1 + 0.079 * f32::from(k) as Real;
            world
                .spawn(Sphere::at_rest([x, 0.5, 0.5], 0.04, 500.0))
                .unwrap();
        }
        let domain = Domain {
            lo: [0.0; 3],
            hi: [1.0; 3],
            periodic: [false; 3],
        };
        let params = crate::params::test_params(domain, (0.0, 0.0), 0.01);
        let stats = world.step(&params, &Serial).unwrap();
        assert_eq!(stats.contacts, 7, "a touching chain of 8 spheres");
    }

    #[test]
    fn a_pair_slot_keeps_every_partner_and_image_apart() {
        for j in [0, 1, 12_345, MAX_PARTICLES as u32 - 1] {
            for image in 0..27u8 {
                let slot = PairSlot::new(j, image);
                assert_eq!((slot.j(), slot.image()), (j, usize::from(image)));
                let other = (j ^ 0x555_5555) & (MAX_PARTICLES as u32 - 1);
                let moved = slot.with_j(other);
                assert_eq!((moved.j(), moved.image()), (other, usize::from(image)));
                assert_eq!(moved.shear, [0.0; 3]);
            }
        }
    }
}
