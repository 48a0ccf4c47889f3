//! Heap storage for a kernel world, sized at run time from the scene.

use sionne_kernel::{
    Aux, Body, BondSlot, Capacity, Error, PairOut, PairSlot, Storage, WallSlot, World,
};

/// Owns every array a [`World`] works in (allocated once, zeroed).
pub struct Arena {
    bodies: Vec<Body>,
    aux: Vec<Aux>,
    pairs: Vec<PairSlot>,
    bonds: Vec<BondSlot>,
    pair_out: Vec<PairOut>,
    pairs_by_j: Vec<u32>,
    walls: Vec<WallSlot>,
    cells: Vec<u32>,
    sorted: Vec<u32>,
    index: Vec<u32>,
}

impl Arena {
    /// Storage for the given capacities.
    pub fn new(cap: Capacity) -> Arena {
        Arena {
            bodies: vec![Body::ZERO; cap.particles],
            aux: vec![Aux::ZERO; cap.particles],
            pairs: vec![PairSlot::ZERO; 2 * cap.pairs],
            bonds: vec![BondSlot::ZERO; if cap.bonds { 2 * cap.pairs } else { 0 }],
            pair_out: vec![PairOut::ZERO; cap.pairs],
            pairs_by_j: vec![0; cap.pairs],
            walls: vec![WallSlot::ZERO; 2 * cap.wall_contacts],
            cells: vec![0; cap.cells + 1],
            sorted: vec![0; cap.particles],
            index: vec![0; cap.particles],
        }
    }

    /// Bytes allocated for the world's arrays.
    pub fn bytes(&self) -> u64 {
        fn of<T>(v: &[T]) -> u64 {
            std::mem::size_of_val(v) as u64
        }
        of(&self.bodies)
            + of(&self.aux)
            + of(&self.pairs)
            + of(&self.bonds)
            + of(&self.pair_out)
            + of(&self.pairs_by_j)
            + of(&self.walls)
            + of(&self.cells)
            + of(&self.sorted)
            + of(&self.index)
    }

    /// A world borrowing this storage.
    pub fn world(&mut self) -> Result<World<'_>, Error> {
        World::new(Storage {
            bodies: &mut self.bodies,
            aux: &mut self.aux,
            pairs: &mut self.pairs,
            bonds: &mut self.bonds,
            pair_out: &mut self.pair_out,
            pairs_by_j: &mut self.pairs_by_j,
            walls: &mut self.walls,
            cells: &mut self.cells,
            sorted: &mut self.sorted,
            index: &mut self.index,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_capacity_estimate_is_what_the_arena_allocates() {
        for bonds in [false, true] {
            let cap = Capacity {
                bonds,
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
            wall_contacts: usize::MAX,
            cells: usize::MAX,
            bonds: true,
        };
        assert_eq!(cap.storage_bytes(), u64::MAX);
    }
}
