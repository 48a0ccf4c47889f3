//! The neighbour grid: a uniform cell grid, periodic where the domain is, spanning on the
//! other axes only the bounding box of the particles (empty space costs nothing), filled by
//! a stable counting sort.

use crate::error::Error;
use crate::math::{self, Real, Vec3};
use crate::params::Domain;

/// Geometry of the grid for one neighbour-list build.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid {
    /// Corner of cell (0, 0, 0), m.
    pub origin: [Real; 3],
    /// 1 / cell edge per axis, 1/m.
    pub inv_cell: [Real; 3],
    /// Cells per axis.
    pub dims: [usize; 3],
    /// Periodic axes (the grid wraps there).
    pub periodic: [bool; 3],
}

impl Grid {
    /// A grid whose cells are at least `cutoff` wide, over the domain's periodic axes and
    /// the particles' bounding box `[min, max]` on the others.
    pub(crate) fn new(
        domain: &Domain,
        min: [Real; 3],
        max: [Real; 3],
        cutoff: Real,
        capacity: usize,
    ) -> Result<Grid, Error> {
        let mut origin = [0.0; 3];
        let mut inv_cell = [0.0; 3];
        let mut dims = [1usize; 3];
        for a in 0..3 {
            if domain.periodic[a] {
                let len = domain.hi[a] - domain.lo[a];
                let n = math::floor(len / cutoff) as usize;
                if n < 3 {
                    return Err(Error::PeriodicTooShort {
                        axis: a,
                        length: f64::from(len),
                        min: 3.0 * f64::from(cutoff),
                    });
                }
                origin[a] = domain.lo[a];
                dims[a] = n;
                inv_cell[a] = n as Real / len;
            } else {
                let extent = max[a] - min[a];
                let n = math::floor(extent / cutoff) as usize + 1;
                origin[a] = min[a];
                dims[a] = n;
                inv_cell[a] = 1.0 / cutoff;
            }
        }
        let needed = dims[0]
            .saturating_mul(dims[1])
            .saturating_mul(dims[2])
            .saturating_add(1);
        if needed > capacity {
            return Err(Error::GridFull { needed, capacity });
        }
        Ok(Grid {
            origin,
            inv_cell,
            dims,
            periodic: domain.periodic,
        })
    }

    /// Number of cells.
    pub(crate) fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Cell coordinates of a point (clamped into the grid).
    #[inline(always)]
    pub(crate) fn coords(&self, x: Vec3) -> [usize; 3] {
        let p = [x.x, x.y, x.z];
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = (p[a] - self.origin[a]) * self.inv_cell[a];
            let k = if f > 0.0 { f as usize } else { 0 };
            c[a] = if k >= self.dims[a] {
                self.dims[a] - 1
            } else {
                k
            };
        }
        c
    }

    /// Linear index of cell coordinates.
    #[inline(always)]
    pub(crate) fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Stable counting sort of `positions` into `cells` (start offsets, `len() + 1` entries)
    /// and `sorted` (particle indices, cell by cell, ascending within a cell).
    pub(crate) fn bin(
        &self,
        positions: impl Iterator<Item = Vec3> + Clone,
        cells: &mut [u32],
        sorted: &mut [u32],
    ) {
        let n_cells = self.len();
        let cells = &mut cells[..=n_cells];
        cells.fill(0);
        for x in positions.clone() {
            cells[self.index(self.coords(x)) + 1] += 1;
        }
        for c in 0..n_cells {
            cells[c + 1] += cells[c];
        }
        // Place, using the start offsets as cursors; afterwards cells[c] is the end of c.
        for (p, x) in positions.enumerate() {
            let c = self.index(self.coords(x));
            sorted[cells[c] as usize] = p as u32;
            cells[c] += 1;
        }
        for c in (1..=n_cells).rev() {
            cells[c] = cells[c - 1];
        }
        cells[0] = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_sort_is_stable_and_complete() {
        let domain = Domain {
            lo: [0.0; 3],
            hi: [1.0, 1.0, 1.0],
            periodic: [true, false, false],
        };
        let grid = Grid::new(&domain, [0.0; 3], [1.0; 3], 0.3, 1000).unwrap();
        assert_eq!(grid.dims, [3, 4, 4]);
        let pts = [
            Vec3::new(0.9, 0.1, 0.1),
            Vec3::new(0.1, 0.1, 0.1),
            Vec3::new(0.95, 0.1, 0.1),
            Vec3::new(0.5, 0.9, 0.9),
        ];
        let mut cells = [0u32; 49];
        let mut sorted = [0u32; 4];
        grid.bin(pts.iter().copied(), &mut cells, &mut sorted);
        assert_eq!(sorted, [1, 0, 2, 3]);
        assert_eq!(cells[grid.len()], 4);
    }

    #[test]
    fn short_periodic_axis_is_refused() {
        let domain = Domain {
            lo: [0.0; 3],
            hi: [0.5, 1.0, 1.0],
            periodic: [true, false, false],
        };
        assert!(matches!(
            Grid::new(&domain, [0.0; 3], [1.0; 3], 0.3, 1000),
            Err(Error::PeriodicTooShort { axis: 0, .. })
        ));
    }
}
