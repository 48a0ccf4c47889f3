//! Heap storage for a kernel world, sized at run time from the scene, and grown when a
//! list build finds a table too small.

use crate::build::{self, MAX_PAIRS_PER_PARTICLE};
use crate::scene::Scene;

use sionne_kernel::{
    Aux, Body, BondSlot, Capacity, Column, Error, HistorySlot, Lengths, Listed, Load, Moment,
    PairOut, PairSlot, Parked, Storage, WallSlot, World,
};

/// Owns every array a [`World`] works in (allocated zeroed, and grown in place).
#[derive(Default)]
pub struct Arena {
    bodies: Vec<Body>,
    aux: Vec<Aux>,
    listed: Vec<Listed>,
    moments: Vec<Moment>,
    loads: Vec<Load>,
    pairs: Vec<PairSlot>,
    bonds: Vec<BondSlot>,
    history: Vec<HistorySlot>,
    history_bonds: Vec<BondSlot>,
    pair_out: Vec<PairOut>,
    pairs_by_j: Vec<u32>,
    columns: Vec<Column>,
    walls: Vec<WallSlot>,
    cells: Vec<u32>,
    sorted: Vec<u32>,
    index: Vec<u32>,
}

impl Arena {
    /// Storage for the given capacities.
    pub fn new(cap: Capacity) -> Arena {
        let mut arena = Arena::default();
        arena.resize(cap.lengths());
        arena
    }

    /// Bytes allocated for the world's arrays.
    pub fn bytes(&self) -> u64 {
        fn of<T>(v: &[T]) -> u64 {
            std::mem::size_of_val(v) as u64
        }
        of(&self.bodies)
            + of(&self.aux)
            + of(&self.listed)
            + of(&self.moments)
            + of(&self.loads)
            + of(&self.pairs)
            + of(&self.bonds)
            + of(&self.history)
            + of(&self.history_bonds)
            + of(&self.pair_out)
            + of(&self.pairs_by_j)
            + of(&self.columns)
            + of(&self.walls)
            + of(&self.cells)
            + of(&self.sorted)
            + of(&self.index)
    }

    /// A new, empty world in this storage.
    pub fn world(&mut self) -> Result<World<'_>, Error> {
        World::new(self.storage())
    }

    /// Continue a world parked from this storage.
    pub fn resume(&mut self, parked: &Parked) -> Result<World<'_>, Error> {
        World::resume(self.storage(), parked)
    }

    /// Grow (or shrink) this storage to `capacity` for the world `parked` from it by
    /// [`World::park_to_grow`], keeping the front of every array (where that put the live
    /// tables). Each array is reallocated to its exact new length; nothing changes when
    /// `capacity` cannot hold the world.
    ///
    /// # Errors
    ///
    /// [`Parked::grow`]'s refusal.
    pub fn grow(&mut self, parked: &mut Parked, capacity: Capacity) -> Result<(), Error> {
        parked.grow(capacity)?;
        self.resize(capacity.lengths());
        Ok(())
    }

    /// Every array at its exact length `l`, its front kept.
    fn resize(&mut self, l: Lengths) {
        fn exact<T: Clone>(v: &mut Vec<T>, len: usize, zero: T) {
            if len > v.len() {
                v.reserve_exact(len - v.len());
            }
            v.resize(len, zero);
            v.shrink_to_fit();
        }
        exact(&mut self.bodies, l.particles, Body::ZERO);
        exact(&mut self.aux, l.particles, Aux::ZERO);
        exact(&mut self.listed, l.particles, Listed::ZERO);
        exact(&mut self.moments, l.moments, Moment::ZERO);
        exact(&mut self.loads, l.loads, Load::ZERO);
        exact(&mut self.pairs, l.pairs, PairSlot::ZERO);
        exact(&mut self.bonds, l.bonds, BondSlot::ZERO);
        exact(&mut self.history, l.history, HistorySlot::ZERO);
        exact(&mut self.history_bonds, l.history_bonds, BondSlot::ZERO);
        exact(&mut self.pair_out, l.pair_out, PairOut::ZERO);
        exact(&mut self.pairs_by_j, l.pairs_by_j, 0);
        exact(&mut self.columns, l.columns, Column::ZERO);
        exact(&mut self.walls, l.walls, WallSlot::ZERO);
        exact(&mut self.cells, l.cells, 0);
        exact(&mut self.sorted, l.particles, 0);
        exact(&mut self.index, l.particles, 0);
    }

    fn storage(&mut self) -> Storage<'_> {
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

/// How far a run's storage may grow when a list build finds a table too small: up to
/// [`MAX_PAIRS_PER_PARTICLE`] pair slots a particle and the memory this machine has.
pub struct Room<'s> {
    scene: &'s Scene,
    particles: usize,
}

impl<'s> Room<'s> {
    /// Room for `particles` particles of `scene`.
    #[must_use]
    pub fn new(scene: &'s Scene, particles: usize) -> Room<'s> {
        Room { scene, particles }
    }

    /// The capacities that hold what `error` found did not fit, with an eighth to spare;
    /// `None` when `error` is not a full table, `Some(Err(line))` when the grown storage
    /// would pass the limits or not fit in memory.
    #[must_use]
    pub fn grown(&self, capacity: Capacity, error: &Error) -> Option<Result<Capacity, String>> {
        let mut grown = capacity;
        match *error {
            Error::PairTableFull { needed, .. } => grown.pairs = spare(needed),
            Error::HistoryFull { needed, .. } => grown.histories = spare(needed),
            Error::WallTableFull { needed, .. } => grown.wall_contacts = spare(needed),
            Error::GridFull { needed, .. } => grown.cells = spare(needed),
            _ => return None,
        }
        let most_pairs = (self.particles as u64)
            .saturating_mul(MAX_PAIRS_PER_PARTICLE)
            .saturating_add(64);
        if grown.pairs as u64 > most_pairs.min(u64::from(u32::MAX / 2)) {
            return Some(Err(build::explain(self.scene, self.particles, error)));
        }
        Some(self.fits(grown))
    }

    /// The capacities with room for `wanted` cross-pair outputs (an eighth to spare) and
    /// the transpose index the ranges that want them need, `None` when `capacity` has
    /// them; `Some(Err(line))` when that would not fit in memory.
    #[must_use]
    pub fn with_cross_pairs(
        &self,
        capacity: Capacity,
        wanted: usize,
    ) -> Option<Result<Capacity, String>> {
        (wanted > capacity.cross_pairs).then(|| {
            self.fits(Capacity {
                cross_pairs: spare(wanted),
                transpose_index: true,
                ..capacity
            })
        })
    }

    fn fits(&self, grown: Capacity) -> Result<Capacity, String> {
        let what = "the kernel's storage, grown";
        build::check_memory(self.scene, grown, self.particles, 0, what)
            .map(|()| grown)
            .map_err(|e| e.to_string())
    }
}

/// A need and an eighth of it to spare, and 64.
fn spare(needed: usize) -> usize {
    needed.saturating_add(needed / 8).saturating_add(64)
}

/// What a refused step left ([`Stage::after_refusal`]).
pub(crate) enum Refused<'w> {
    /// The storage grew: take the step again.
    Grown(World<'w>),
    /// The run stops, with the line that says why (`None`: not a full table, the caller
    /// explains the kernel's error).
    Stopped(World<'w>, Option<String>),
}

/// A world parked beside its storage, which grows when a list build finds a table too
/// small: what [`crate::driver::drive`] steps.
pub struct Stage<'s> {
    arena: Arena,
    parked: Parked,
    room: Room<'s>,
    growths: u32,
}

impl<'s> Stage<'s> {
    /// An empty world in storage of `capacity`, allowed to grow within `room`.
    ///
    /// # Errors
    ///
    /// The kernel's refusal of the storage.
    pub fn new(capacity: Capacity, room: Room<'s>) -> Result<Stage<'s>, Error> {
        let mut arena = Arena::new(capacity);
        let parked = arena.world()?.park();
        Ok(Stage {
            arena,
            parked,
            room,
            growths: 0,
        })
    }

    /// Run `f` on the world (resumed for it, parked again after).
    ///
    /// # Errors
    ///
    /// The kernel's refusal to resume it (not expected: the storage is its own).
    pub fn with_world<R>(&mut self, f: impl FnOnce(&mut World<'_>) -> R) -> Result<R, Error> {
        let mut world = self.arena.resume(&self.parked)?;
        let out = f(&mut world);
        self.parked = world.park();
        Ok(out)
    }

    /// After the kernel refused a step (or the priming) with `error`, the world parked by
    /// [`World::park_to_grow`]: grown to hold what did not fit, or stopped with the line
    /// that says why it cannot grow (`None` when `error` is not a full table).
    ///
    /// # Errors
    ///
    /// The kernel's refusal to resume it (not expected: the storage is its own).
    pub(crate) fn after_refusal(
        &mut self,
        parked: Parked,
        error: &Error,
    ) -> Result<Refused<'_>, Error> {
        self.parked = parked;
        let grown = self.grow(error);
        let world = self.world()?;
        Ok(match grown {
            Some(Ok(())) => Refused::Grown(world),
            Some(Err(line)) => Refused::Stopped(world, Some(line)),
            None => Refused::Stopped(world, None),
        })
    }

    /// Grow the cross-pair outputs of the world parked by [`World::park_to_grow`] to the
    /// `wanted` ones, and resume it; whether memory refused them.
    ///
    /// # Errors
    ///
    /// The kernel's refusal to resume it (not expected: the storage is its own).
    pub(crate) fn with_cross_pairs(
        &mut self,
        parked: Parked,
        wanted: usize,
    ) -> Result<(World<'_>, bool), Error> {
        self.parked = parked;
        let refused = matches!(self.grow_cross_pairs(wanted), Some(Err(_)));
        Ok((self.world()?, refused))
    }

    /// The world, resumed; [`Stage::park`] it when done.
    pub(crate) fn world(&mut self) -> Result<World<'_>, Error> {
        self.arena.resume(&self.parked)
    }

    /// Keep the world's state (from [`World::park`]) for the next [`Stage::world`].
    pub(crate) fn park(&mut self, parked: Parked) {
        self.parked = parked;
    }

    /// Grow the storage of the world (parked by [`World::park_to_grow`]) to hold what
    /// `error` found did not fit: `None` when `error` is not a full table, else the line
    /// that says why it cannot grow, or `Ok` (resume it with [`Stage::world`]).
    fn grow(&mut self, error: &Error) -> Option<Result<(), String>> {
        let grown = self.room.grown(self.parked.capacity(), error)?;
        Some(grown.and_then(|c| self.grow_to(c)))
    }

    /// Grow the storage of the world (parked by [`World::park_to_grow`]) to hold the
    /// cross-pair outputs it wanted ([`World::cross_pairs_wanted`]): `None` when it has
    /// them, else as [`Stage::grow`].
    fn grow_cross_pairs(&mut self, wanted: usize) -> Option<Result<(), String>> {
        let grown = self.room.with_cross_pairs(self.parked.capacity(), wanted)?;
        Some(grown.and_then(|c| self.grow_to(c)))
    }

    fn grow_to(&mut self, capacity: Capacity) -> Result<(), String> {
        self.arena
            .grow(&mut self.parked, capacity)
            .map_err(|e| e.to_string())?;
        self.growths += 1;
        Ok(())
    }

    /// Times the storage grew.
    #[must_use]
    pub fn growths(&self) -> u32 {
        self.growths
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_capacity_estimate_is_what_the_arena_allocates() {
        for (bonds, loads, transpose_index) in [
            (false, false, false),
            (true, false, true),
            (false, true, false),
            (true, true, true),
        ] {
            let cap = Capacity {
                bonds,
                loads,
                transpose_index,
                ..Capacity::for_particles(1000, 3)
            };
            assert_eq!(Arena::new(cap).bytes(), cap.storage_bytes());
        }
    }

    #[test]
    fn the_estimate_saturates_instead_of_overflowing() {
        let cap = Capacity {
            particles: usize::MAX,
            pairs: usize::MAX,
            histories: usize::MAX,
            cross_pairs: usize::MAX,
            wall_contacts: usize::MAX,
            cells: usize::MAX,
            bonds: true,
            loads: true,
            transpose_index: true,
        };
        assert_eq!(cap.storage_bytes(), u64::MAX);
    }

    #[test]
    fn a_full_table_grows_by_an_eighth_up_to_the_limit() {
        let crate::scene_file::LoadedScene::Plain(scene) =
            crate::scene_file::load("bed-small").expect("preset")
        else {
            panic!("bed-small is a plain scene")
        };
        let room = Room::new(&scene, 100);
        let cap = Capacity::for_particles(100, 1);
        let full = |needed| Error::PairTableFull {
            needed,
            capacity: cap.pairs,
        };
        let grown = room
            .grown(cap, &full(1600))
            .expect("a full table")
            .expect("room");
        assert_eq!(grown.pairs, 1600 + 200 + 64);
        assert_eq!(
            (grown.particles, grown.wall_contacts),
            (cap.particles, cap.wall_contacts)
        );
        let walls = Error::WallTableFull {
            needed: 80,
            capacity: cap.wall_contacts,
        };
        assert_eq!(
            room.grown(cap, &walls)
                .expect("full")
                .expect("room")
                .wall_contacts,
            154
        );
        let most = 100 * MAX_PAIRS_PER_PARTICLE as usize;
        let line = room
            .grown(cap, &full(most))
            .expect("a full table")
            .expect_err("limit");
        assert!(
            line.contains("1024 a particle") && line.contains("skin_ratio"),
            "{line}"
        );
        assert!(room
            .grown(cap, &Error::PoolFull { capacity: 100 })
            .is_none());
    }
}
