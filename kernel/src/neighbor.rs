//! The neighbour phase: a Verlet list with a skin. Every pair closer than R₁+R₂+skin, and
//! every particle–wall pair closer than R+skin, is listed; the lists are rebuilt only when
//! some particle (or wall) may have moved more than the skin allows.
//!
//! A rebuild first plans into the inactive halves of the double-buffered tables, touching
//! nothing the step depends on, so a full table or a particle out of the domain is
//! reported with the state intact. Only then it commits: positions are wrapped into the
//! periodic box, the contact history is carried over by merging the old and new tables
//! (both sorted by `(i, j)`, resp. `(particle, wall)`), and the transpose index the gather
//! reads is rebuilt — all in fixed orders.

use crate::error::Error;
use crate::grid::Grid;
use crate::math::{Real, Vec3};
use crate::params::Domain;
use crate::storage::{Aux, Body, PairSlot, WallSlot};
use crate::wall::WallNow;

/// Which halves of the double-buffered tables are active, and how full they are.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Lists {
    /// Active half of the pair table (0 or 1).
    pub pair_half: usize,
    /// Pairs in the active half.
    pub pair_count: usize,
    /// Active half of the wall table (0 or 1).
    pub wall_half: usize,
    /// Wall contacts in the active half.
    pub wall_count: usize,
}

/// The storage a rebuild works on.
pub(crate) struct Tables<'w> {
    pub bodies: &'w mut [Body],
    pub aux: &'w mut [Aux],
    pub pairs: &'w mut [PairSlot],
    pub pairs_by_j: &'w mut [u32],
    pub walls: &'w mut [WallSlot],
    pub cells: &'w mut [u32],
    pub sorted: &'w mut [u32],
}

/// The 27 periodic image shifts, indexed `(sx+1) + 3(sy+1) + 9(sz+1)`; 13 is no shift.
pub(crate) fn image_shifts(domain: &Domain) -> [Vec3; 27] {
    let mut out = [Vec3::ZERO; 27];
    let len = [
        domain.hi[0] - domain.lo[0],
        domain.hi[1] - domain.lo[1],
        domain.hi[2] - domain.lo[2],
    ];
    for (code, shift) in out.iter_mut().enumerate() {
        let s = [
            (code % 3) as Real - 1.0,
            ((code / 3) % 3) as Real - 1.0,
            (code / 9) as Real - 1.0,
        ];
        *shift = Vec3::new(s[0] * len[0], s[1] * len[1], s[2] * len[2]);
    }
    out
}

/// A position brought into the periodic box (particles never travel a box length between
/// rebuilds; the step guards that).
#[inline(always)]
pub(crate) fn wrap(domain: &Domain, x: Vec3) -> Vec3 {
    let mut p = [x.x, x.y, x.z];
    for a in 0..3 {
        if domain.periodic[a] {
            let len = domain.hi[a] - domain.lo[a];
            if p[a] < domain.lo[a] {
                p[a] += len;
                if p[a] >= domain.hi[a] {
                    p[a] = domain.lo[a];
                }
            } else if p[a] >= domain.hi[a] {
                p[a] -= len;
            }
        }
    }
    Vec3::new(p[0], p[1], p[2])
}

/// Rebuild both lists for the first `n` particles.
pub(crate) fn rebuild(
    t: Tables<'_>,
    lists: &mut Lists,
    n: usize,
    domain: &Domain,
    walls_now: &[WallNow],
    skin: Real,
    step: u64,
) -> Result<(), Error> {
    let bodies = &*t.bodies;

    // Plan 1: the domain check, bounding box and largest radius.
    let mut min = [Real::MAX; 3];
    let mut max = [Real::MIN; 3];
    let mut r_max: Real = 0.0;
    for (i, b) in bodies[..n].iter().enumerate() {
        let x = wrap(domain, b.x);
        let p = [x.x, x.y, x.z];
        for a in 0..3 {
            if !domain.periodic[a] && !(p[a] >= domain.lo[a] && p[a] <= domain.hi[a]) {
                return Err(Error::LeftDomain {
                    step,
                    particle: t.aux[i].id,
                });
            }
            min[a] = if p[a] < min[a] { p[a] } else { min[a] };
            max[a] = if p[a] > max[a] { p[a] } else { max[a] };
        }
        r_max = if b.radius > r_max { b.radius } else { r_max };
    }
    if n == 0 {
        min = domain.lo;
        max = domain.lo;
    }
    let cutoff = 2.0 * r_max + skin;
    let grid = Grid::new(domain, min, max, cutoff, t.cells.len())?;
    grid.bin(
        bodies[..n].iter().map(|b| wrap(domain, b.x)),
        t.cells,
        t.sorted,
    );

    // Plan 2: the new pair table, into the inactive half.
    let pair_cap = t.pairs.len() / 2;
    let (first, second) = t.pairs.split_at_mut(pair_cap);
    let (old_pairs, new_pairs) = if lists.pair_half == 0 {
        (&*first, second)
    } else {
        (&*second, first)
    };
    let images = image_shifts(domain);
    let mut count = 0usize;
    for i in 0..n {
        let bi = &bodies[i];
        let xi = wrap(domain, bi.x);
        let ci = grid.coords(xi);
        let start = count;
        for dz in 0..3usize {
            for dy in 0..3usize {
                for dx in 0..3usize {
                    let Some((cell, image)) = neighbour_cell(&grid, ci, [dx, dy, dz]) else {
                        continue;
                    };
                    let range = t.cells[cell] as usize..t.cells[cell + 1] as usize;
                    for &j in &t.sorted[range] {
                        let bj = &bodies[j as usize];
                        if j as usize <= i || (bi.inv_mass == 0.0 && bj.inv_mass == 0.0) {
                            continue;
                        }
                        let xj = wrap(domain, bj.x) + images[image as usize];
                        let cut = bi.radius + bj.radius + skin;
                        if (xi - xj).length_squared() < cut * cut {
                            if count < pair_cap {
                                new_pairs[count] = PairSlot {
                                    i: i as u32,
                                    j,
                                    image,
                                    shear: Vec3::ZERO,
                                };
                            }
                            count += 1;
                        }
                    }
                }
            }
        }
        if count <= pair_cap {
            sort_by_j(&mut new_pairs[start..count]);
        }
    }
    if count > pair_cap {
        return Err(Error::PairTableFull {
            needed: count,
            capacity: pair_cap,
        });
    }
    let new_pair_count = count;

    // Plan 3: the new wall table.
    let wall_cap = t.walls.len() / 2;
    let (first, second) = t.walls.split_at_mut(wall_cap);
    let (old_walls, new_walls) = if lists.wall_half == 0 {
        (&*first, second)
    } else {
        (&*second, first)
    };
    let mut count = 0usize;
    for (p, b) in bodies[..n].iter().enumerate() {
        if b.inv_mass == 0.0 {
            continue;
        }
        let x = wrap(domain, b.x);
        for (w, wall) in walls_now.iter().enumerate() {
            if wall.distance(x) < b.radius + skin {
                if count < wall_cap {
                    new_walls[count] = WallSlot {
                        particle: p as u32,
                        wall: w as u8,
                        shear: Vec3::ZERO,
                    };
                }
                count += 1;
            }
        }
    }
    if count > wall_cap {
        return Err(Error::WallTableFull {
            needed: count,
            capacity: wall_cap,
        });
    }
    let new_wall_count = count;

    // Commit: wrap, reset the reference positions, carry the history over.
    for (b, a) in t.bodies[..n].iter_mut().zip(t.aux[..n].iter_mut()) {
        b.x = wrap(domain, b.x);
        a.x_ref = b.x;
        a.pairs = (0, 0);
        a.pairs_as_j = (0, 0);
        a.walls = (0, 0);
    }
    carry_pair_history(
        &old_pairs[..lists.pair_count],
        &mut new_pairs[..new_pair_count],
    );
    carry_wall_history(
        &old_walls[..lists.wall_count],
        &mut new_walls[..new_wall_count],
    );
    index_pairs(&new_pairs[..new_pair_count], &mut t.aux[..n], t.pairs_by_j);
    index_walls(&new_walls[..new_wall_count], &mut t.aux[..n]);
    lists.pair_half ^= 1;
    lists.pair_count = new_pair_count;
    lists.wall_half ^= 1;
    lists.wall_count = new_wall_count;
    Ok(())
}

/// The neighbour of cell `c` at offset `d - 1` per axis, with its periodic image code, or
/// `None` past a non-periodic edge.
#[inline(always)]
fn neighbour_cell(grid: &Grid, c: [usize; 3], d: [usize; 3]) -> Option<(usize, u8)> {
    let mut out = [0usize; 3];
    let mut image = 0usize;
    let mut weight = 1usize;
    for a in 0..3 {
        let k = c[a] + d[a]; // c - 1 + d, shifted by one to stay unsigned
        let dim = grid.dims[a];
        let (cell, shift) = if k == 0 {
            if !grid.periodic[a] {
                return None;
            }
            (dim - 1, 0)
        } else if k > dim {
            if !grid.periodic[a] {
                return None;
            }
            (0, 2)
        } else {
            (k - 1, 1)
        };
        out[a] = cell;
        image += shift * weight;
        weight *= 3;
    }
    Some((grid.index(out), image as u8))
}

/// Insertion sort of one particle's pairs by partner (short runs, already nearly sorted).
fn sort_by_j(pairs: &mut [PairSlot]) {
    for k in 1..pairs.len() {
        let mut m = k;
        while m > 0 && pairs[m - 1].j > pairs[m].j {
            pairs.swap(m - 1, m);
            m -= 1;
        }
    }
}

/// Copy the shear history of pairs present in both tables (both sorted by `(i, j)`).
fn carry_pair_history(old: &[PairSlot], new: &mut [PairSlot]) {
    let mut k = 0;
    for slot in new.iter_mut() {
        let key = (slot.i, slot.j);
        while k < old.len() && (old[k].i, old[k].j) < key {
            k += 1;
        }
        if k < old.len() && (old[k].i, old[k].j) == key {
            slot.shear = old[k].shear;
        }
    }
}

/// Copy the shear history of wall contacts present in both tables.
fn carry_wall_history(old: &[WallSlot], new: &mut [WallSlot]) {
    let mut k = 0;
    for slot in new.iter_mut() {
        let key = (slot.particle, slot.wall);
        while k < old.len() && (old[k].particle, old[k].wall) < key {
            k += 1;
        }
        if k < old.len() && (old[k].particle, old[k].wall) == key {
            slot.shear = old[k].shear;
        }
    }
}

/// Per-particle ranges of the pair table, and the transpose index grouped by `j`
/// (ascending pair number, hence ascending `i`, within each group).
fn index_pairs(pairs: &[PairSlot], aux: &mut [Aux], by_j: &mut [u32]) {
    for (k, p) in pairs.iter().enumerate() {
        let a = &mut aux[p.i as usize];
        if a.pairs.1 == 0 {
            a.pairs.0 = k as u32;
        }
        a.pairs.1 = k as u32 + 1;
        aux[p.j as usize].pairs_as_j.1 += 1;
    }
    let mut start = 0u32;
    for a in aux.iter_mut() {
        let len = a.pairs_as_j.1;
        a.pairs_as_j = (start, start);
        start += len;
        if a.pairs.1 == 0 {
            a.pairs = (0, 0);
        }
    }
    for (k, p) in pairs.iter().enumerate() {
        let a = &mut aux[p.j as usize];
        by_j[a.pairs_as_j.1 as usize] = k as u32;
        a.pairs_as_j.1 += 1;
    }
}

/// Per-particle ranges of the wall table; particles without wall contacts get an empty
/// range at the position where theirs would be, so chunk boundaries stay monotone.
fn index_walls(walls: &[WallSlot], aux: &mut [Aux]) {
    let mut k = 0usize;
    for (p, a) in aux.iter_mut().enumerate() {
        let start = k;
        while k < walls.len() && walls[k].particle as usize == p {
            k += 1;
        }
        a.walls = (start as u32, k as u32);
    }
}
