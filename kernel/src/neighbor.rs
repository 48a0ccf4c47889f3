//! The neighbour phase: a Verlet list with a skin. Every pair closer than R₁+R₂+skin (and,
//! with cohesion, every pair with a bond state up to the bond's breaking stretch beyond
//! that), and every particle–wall pair closer than R+skin, is listed; the lists are rebuilt
//! only when some particle (or wall) may have moved more than the skin allows.
//!
//! A rebuild first plans, touching nothing the step depends on, so a particle out of the
//! domain or a history table too small is reported with the state intact. It then sets
//! the old pairs with a history aside in the history table, searches the new pairs into
//! the pair table and carries the history over row by row (each particle's row sorted by
//! `j`; the wall table, double-buffered, by `(particle, wall)`), and rebuilds the
//! transpose index the gather reads — all in fixed orders. A pair slot does not name its
//! `i`: the rows (`Aux::pairs`) do.

use crate::bond::NONE as NO_BOND;
use crate::error::{Cause, Error};
use crate::exec::{even_bounds, split_at_bounds, Executor, Phase, MAX_CHUNKS};
use crate::grid::Grid;
use crate::math::{self, Real, Vec3};
use crate::params::Domain;
use crate::storage::{Aux, Body, BondSlot, Column, HistorySlot, Listed, Load, PairSlot, WallSlot};
use crate::wall::WallNow;

/// How full the tables are, and which half of the double-buffered wall table is active.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Lists {
    /// Pairs in the pair table.
    pub pair_count: usize,
    /// Active half of the wall table (0 or 1).
    pub wall_half: usize,
    /// Wall contacts in the active half.
    pub wall_count: usize,
    /// Whether the transpose index is held and matches the pair table.
    pub indexed: bool,
    /// How the last pair search's finds fell to its ranges.
    pub search_split: SearchSplit,
}

/// How far the particles have moved since the list build, as the rebuild test reads it.
///
/// Two listed particles can have closed by at most |dᵢ − dⱼ|, with d a particle's
/// displacement since the build. The standard test bounds that by twice the largest |d|.
/// The per-axis box of all the displacements bounds it too, by the box's diagonal: in a
/// flow that carries the grains one way (a plug, a shear) the diagonal is about the
/// largest |d|, half the standard bound, so the lists last about twice as many steps.
///
/// The box is taken of the displacements the particles will have after the next drift,
/// which the assembly knows, and holds the origin, so that it also bounds the pairs with
/// particles that do not move. The test uses whichever bound is less.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Moved {
    /// Largest squared displacement of a particle since the list build, m².
    pub max2: Real,
    /// Largest squared displacement of a particle in the next drift alone, m².
    pub step2: Real,
    /// Least displacement along each axis after the next drift (at most 0), m.
    pub lo: Vec3,
    /// Greatest displacement along each axis after the next drift (at least 0), m.
    pub hi: Vec3,
}

impl Moved {
    /// The same next drifts, just after a list build (nothing has moved since).
    pub(crate) fn at_build(&self) -> Moved {
        let next_step = self.next_step();
        Moved {
            max2: 0.0,
            step2: self.step2,
            lo: Vec3::splat(-next_step),
            hi: Vec3::splat(next_step),
        }
    }

    /// Count a particle displaced by `now` (m) since the list build, whose next drift is
    /// `step` (m) long, `step2` (m²) its squared length.
    #[inline(always)]
    pub(crate) fn note(&mut self, now: Vec3, step: Vec3, step2: Real) {
        let ahead = now + step;
        self.max2 = self.max2.max(now.length_squared());
        self.step2 = self.step2.max(step2);
        self.lo = self.lo.min(ahead);
        self.hi = self.hi.max(ahead);
    }

    /// Take in another range's displacements.
    pub(crate) fn merge(&mut self, o: &Moved) {
        self.max2 = self.max2.max(o.max2);
        self.step2 = self.step2.max(o.step2);
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }

    /// Longest next drift of a particle, m.
    pub(crate) fn next_step(&self) -> Real {
        math::sqrt(self.step2)
    }

    /// Bound on how much closer any two particles will have come after the next drift, m.
    pub(crate) fn pair_bound(&self) -> Real {
        let diagonal = math::length(self.hi - self.lo);
        diagonal.min(2.0 * (math::sqrt(self.max2) + self.next_step()))
    }

    /// Bound on how much closer any particle will have come after the next drift to a wall
    /// that has moved by `shift` (m) since the build, m: the box's corner farthest from the
    /// shift, or the largest |d| plus the longest next drift plus |shift|.
    pub(crate) fn wall_bound(&self, shift: Vec3) -> Real {
        let corner = math::length((self.hi - shift).abs().max((self.lo - shift).abs()));
        corner.min(math::sqrt(self.max2) + self.next_step() + math::length(shift))
    }
}

/// How many pairs each range of the last pair search found, so that the next search gives
/// a denser range a larger slab of the table (they change little between list builds).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SearchSplit {
    ranges: usize,
    counts: [u64; MAX_CHUNKS],
}

impl Default for SearchSplit {
    fn default() -> SearchSplit {
        SearchSplit {
            ranges: 0,
            counts: [0; MAX_CHUNKS],
        }
    }
}

impl SearchSplit {
    /// Keep what a search over `counts.len()` ranges found.
    fn note(&mut self, counts: &[u64]) {
        self.ranges = counts.len().min(MAX_CHUNKS);
        self.counts[..self.ranges].copy_from_slice(&counts[..self.ranges]);
    }

    /// The counts of the last search if it had `ranges` ranges (empty otherwise).
    fn counts(&self, ranges: usize) -> &[u64] {
        if self.ranges == ranges {
            &self.counts[..ranges]
        } else {
            &[]
        }
    }
}

/// Bounds cutting a table of `cap` slots into `ranges` slabs: in proportion to `counts`
/// (one per range, not all zero), evenly otherwise. Slab k then holds at least
/// ⌊cap·counts[k]/Σcounts⌋ slots, so when `counts` are what each range finds and their sum
/// is at most `cap`, every range's finds fit.
fn slab_bounds(
    cap: usize,
    counts: &[u64],
    ranges: usize,
) -> heapless::Vec<usize, { MAX_CHUNKS + 1 }> {
    let total: u128 = counts.iter().map(|&c| u128::from(c)).sum();
    if counts.len() != ranges || total == 0 {
        return even_bounds(cap, ranges);
    }
    let mut out = heapless::Vec::new();
    let mut below = 0u128;
    let _ = out.push(0);
    for &c in counts {
        below += u128::from(c);
        // cap·below/total ≤ cap.
        let _ = out.push((cap as u128 * below / total) as usize);
    }
    out
}

/// The storage a rebuild works on.
pub(crate) struct Tables<'w> {
    pub bodies: &'w mut [Body],
    pub aux: &'w mut [Aux],
    pub listed: &'w mut [Listed],
    /// The external loads (empty when none is held), renumbered with the particles.
    pub loads: &'w mut [Load],
    pub pairs: &'w mut [PairSlot],
    pub bonds: &'w mut [BondSlot],
    pub history: &'w mut [HistorySlot],
    pub history_bonds: &'w mut [BondSlot],
    pub pairs_by_j: &'w mut [u32],
    pub columns: &'w mut [Column],
    pub walls: &'w mut [WallSlot],
    pub cells: &'w mut [u32],
    pub sorted: &'w mut [u32],
    pub index: &'w mut [u32],
}

/// The two bodies of the listed pair `slot` in the row of particle `i`, and their branch
/// vector x_i − (x_j + image shift), m; `None` when the pair names a body or an image that
/// is not there.
#[inline]
pub(crate) fn pair_branch<'b>(
    bodies: &'b [Body],
    images: &[Vec3; 27],
    i: usize,
    slot: &PairSlot,
) -> Option<(&'b Body, &'b Body, Vec3)> {
    let a = bodies.get(i)?;
    let b = bodies.get(slot.j() as usize)?;
    let shift = images.get(slot.image())?;
    Some((a, b, a.x - (b.x + *shift)))
}

/// Every pair of a table of pairs (the pair or the history table) with the first particle
/// `i` of its row (the rows of `aux` cover the table in order, so the pairs come in table
/// order).
pub(crate) fn pairs_with_rows<'p, T>(
    pairs: &'p [T],
    aux: &'p [Aux],
) -> impl Iterator<Item = (usize, &'p T)> + 'p {
    aux.iter().enumerate().flat_map(move |(i, a)| {
        pairs[a.pairs.0 as usize..a.pairs.1 as usize]
            .iter()
            .map(move |slot| (i, slot))
    })
}

/// The particle whose row of the pair table holds pair `k` (rows in order in `aux`).
pub(crate) fn row_of(aux: &[Aux], k: usize) -> usize {
    aux.partition_point(|a| (a.pairs.1 as usize) <= k)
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

/// A position brought into the periodic box `[lo, hi)` on the periodic axes.
#[inline(always)]
pub(crate) fn wrap(domain: &Domain, x: Vec3) -> Vec3 {
    let mut p = [x.x, x.y, x.z];
    for a in 0..3 {
        if domain.periodic[a] && !(p[a] >= domain.lo[a] && p[a] < domain.hi[a]) {
            let len = domain.hi[a] - domain.lo[a];
            p[a] -= len * crate::math::floor((p[a] - domain.lo[a]) / len);
            // Rounding can land exactly on hi (or a hair below lo): fold those in.
            if p[a] >= domain.hi[a] || p[a] < domain.lo[a] {
                p[a] = domain.lo[a];
            }
        }
    }
    Vec3::new(p[0], p[1], p[2])
}

/// Rebuild both lists for the first `n` particles, renumbering them in cell order.
///
/// Steps: plan the grid (read-only; errors leave everything untouched); counting-sort the
/// particles by cell; check that the old pairs with a history fit in the history table
/// (else refuse, untouched); carry the old tables over to the new numbering (the pairs
/// with a history sorted by `(i, j)` into the history table, the wall table into its
/// inactive half); permute the particle records into cell order and wrap them into the
/// periodic box — a renumbering of the same physical state; search the pairs into the
/// pair table; merge the histories. If a table overflows, the renumbered old tables become
/// the active ones again (the pair table as its pairs with a history: the others carry
/// nothing and the next build finds them again) and the lists stay stale.
pub(crate) fn rebuild<E: Executor>(
    exec: &E,
    t: Tables<'_>,
    lists: &mut Lists,
    n: usize,
    domain: &Domain,
    walls_now: &[WallNow],
    skin: Real,
    bond_reach: Real,
    step: u64,
) -> Result<(), Error> {
    // Plan: the domain check, bounding box, largest radius, grid.
    let mut min = [Real::MAX; 3];
    let mut max = [Real::MIN; 3];
    let mut r_max: Real = 0.0;
    for (i, b) in t.bodies[..n].iter().enumerate() {
        let x = wrap(domain, b.x);
        let p = [x.x, x.y, x.z];
        for a in 0..3 {
            let inside = p[a] >= domain.lo[a] && p[a] <= domain.hi[a];
            if !(domain.periodic[a] || inside) {
                return Err(out_of_domain(walls_now, x, step, t.aux[i].id));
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
    // Bonded pairs can be apart by up to `bond_reach` (they break beyond it): list them too.
    let pair_skin = skin + bond_reach;
    let cutoff = 2.0 * r_max + pair_skin;
    let grid = Grid::new(domain, min, max, cutoff, t.cells.len())?;
    grid.bin(
        t.bodies[..n].iter().map(|b| wrap(domain, b.x)),
        t.cells,
        t.sorted,
    );

    // Renumber: slot of each id in cell order; old tables to the new numbering.
    let sorted = &mut t.sorted[..n];
    for (k, &old) in sorted.iter().enumerate() {
        t.index[t.aux[old as usize].id as usize] = k as u32;
    }
    // The old pairs with a history are set aside while the search fills the pair table:
    // refuse, with the old numbering back, before anything else changes if they do not
    // fit. A pair renumbered the other way round has its shear negated (a zero then
    // becomes a negative zero, which is carried as it is).
    let bonded = t.bonds.len() >= t.pairs.len() && !t.pairs.is_empty();
    let old_pair_count = lists.pair_count;
    let bond_count = if bonded { old_pair_count } else { 0 };
    let (index, aux) = (&*t.index, &*t.aux);
    let new = |p: usize| index[aux[p].id as usize];
    let with_history = pairs_with_rows(&t.pairs[..old_pair_count], &aux[..n])
        .enumerate()
        .filter(|&(k, (i, slot))| {
            let flip = new(i) > new(slot.j() as usize);
            let shear = slot.shear.map(|c| if flip { -c } else { c });
            has_history(&shear, t.bonds.get(k).filter(|_| bonded))
        })
        .count();
    if with_history > t.history.len() || (bonded && t.history_bonds.len() < with_history) {
        for (p, a) in t.aux[..n].iter().enumerate() {
            t.index[a.id as usize] = p as u32;
        }
        return Err(Error::HistoryFull {
            needed: with_history,
            capacity: t.history.len(),
        });
    }
    let pair_cap = t.pairs.len();
    let wall_cap = t.walls.len() / 2;
    let (walls_a, walls_b) = t.walls.split_at_mut(wall_cap);
    let (active_walls, spare_walls) = if lists.wall_half == 0 {
        (walls_a, walls_b)
    } else {
        (walls_b, walls_a)
    };
    let (pairs, bonds) = (&mut *t.pairs, &t.bonds[..bond_count]);
    let old_pairs = &mut pairs[..old_pair_count];
    let (index, aux) = (&*t.index, &*t.aux);
    in_chunks(exec, Phase::RenumberPairs, old_pairs, &|pairs| {
        for slot in pairs {
            *slot = slot.with_j(index[aux[slot.j() as usize].id as usize]);
        }
    });
    let old_walls = &mut active_walls[..lists.wall_count];
    for slot in old_walls.iter_mut() {
        slot.particle = t.index[t.aux[slot.particle as usize].id as usize];
    }
    permute(t.bodies, t.aux, t.loads, sorted);
    for (b, l) in t.bodies[..n].iter_mut().zip(t.listed[..n].iter_mut()) {
        b.x = wrap(domain, b.x);
        l.x_ref = b.x.to_array();
    }
    let bodies = &*t.bodies;
    let old_wall_count = lists.wall_count;
    // The old pairs with a history (the rows moved with their particles), renumbered and
    // sorted by `(i, j)`, into the history table: all the new table takes over from the
    // old one.
    let history_count = sort_histories(
        (&*old_pairs, bonds),
        (&mut *t.history, &mut *t.history_bonds),
        &mut t.aux[..n],
    );
    let history = &t.history[..history_count];
    let history_bonds = &t.history_bonds[..if bonded { history_count } else { 0 }];
    sort_walls(
        old_walls,
        &mut spare_walls[..old_wall_count],
        &mut t.aux[..n],
    );
    // The sorted old wall table now lives in the spare half: make it the active one until
    // the new tables are complete.
    lists.wall_half ^= 1;
    let new_pairs = pairs;
    let new_walls = active_walls;
    let new_bonds = &mut *t.bonds;

    // Search, in parallel over ranges of cells, each into its own slab of the new table;
    // then the slabs are closed up. The result does not depend on the ranges.
    let images = image_shifts(domain);
    let cells = &*t.cells;
    let ranges = exec.chunks().clamp(1, MAX_CHUNKS);
    let cell_bounds = balanced_cell_bounds(&cells[..=grid.len()], n, ranges);
    // Each particle's count of pairs as `i`, in the scratch the permutation is done with.
    let particle_bounds: heapless::Vec<usize, { MAX_CHUNKS + 1 }> =
        cell_bounds.iter().map(|&c| cells[c] as usize).collect();
    let row_lengths = &mut t.sorted[..n];
    // Beyond the contact reach, within the bond reach: only the pairs the old table holds
    // with a bond state (`aux[..].pairs` are the history table's rows now).
    let bond_states = (bonded && bond_reach > 0.0).then(|| BondStates {
        pairs: history,
        bonds: history_bonds,
        aux: &t.aux[..n],
        contact_skin: skin,
    });
    let search = Search {
        grid: &grid,
        cells,
        bodies,
        images: &images,
        skin: pair_skin,
        bond_states,
    };
    let ranges_of = SearchRanges {
        cells: &cell_bounds,
        particles: &particle_bounds,
    };
    let table = &mut new_pairs[..pair_cap];
    let mut slabs = slab_bounds(pair_cap, lists.search_split.counts(ranges), ranges);
    let mut found = ranges_of.search(exec, &search, &slabs, table, row_lengths);
    let total = |found: &Found| found.counts.iter().sum::<u64>() as usize;
    if !found.fits && total(&found) <= pair_cap {
        // A slab overflowed although the table holds everything: again, with each range's
        // slab in proportion to what it found, which then fits (see `slab_bounds`). So a
        // search that does not fit below found more pairs than the table holds.
        slabs = slab_bounds(pair_cap, &found.counts, ranges);
        found = ranges_of.search(exec, &search, &slabs, table, row_lengths);
    }
    lists.search_split.note(&found.counts);
    let new_pair_count = total(&found);
    if found.fits {
        let mut dest = 0;
        for (&from, &c) in slabs.iter().zip(&found.counts) {
            new_pairs.copy_within(from..from + c as usize, dest);
            dest += c as usize;
        }
    }
    let mut count = 0usize;
    for (p, b) in bodies[..n].iter().enumerate() {
        if b.inv_mass == 0.0 {
            continue;
        }
        for (w, wall) in walls_now.iter().enumerate() {
            if wall.within(b.x, b.radius + pair_skin, pair_skin) {
                if count < wall_cap {
                    new_walls[count] = WallSlot {
                        particle: p as u32,
                        wall: w as u8,
                        ..WallSlot::ZERO
                    };
                }
                count += 1;
            }
        }
    }
    let new_wall_count = count;
    if new_pair_count > pair_cap || new_wall_count > wall_cap {
        // The renumbered old tables become the active ones again: the old wall table as it
        // was, the pair table as the old pairs with a history (the others carry nothing; a
        // list build is due, and finds them again). Their rows are the history table's.
        let count = history.len();
        for (slot, (i, old)) in new_pairs
            .iter_mut()
            .zip(pairs_with_rows(history, &t.aux[..n]))
        {
            let image = nearest_image(&bodies[i], &bodies[old.j as usize], domain);
            *slot = PairSlot {
                shear: old.shear,
                ..PairSlot::new(old.j, image)
            };
        }
        new_bonds[..history_bonds.len()].copy_from_slice(history_bonds);
        lists.pair_count = count;
        lists.wall_count = old_wall_count;
        let old_walls = &spare_walls[..old_wall_count];
        let index = (&mut *t.pairs_by_j, &mut *t.columns);
        lists.indexed = index_pairs(exec, &new_pairs[..count], &t.aux[..n], index);
        index_walls(old_walls, &mut t.aux[..n]);
        return Err(if new_pair_count > pair_cap {
            Error::PairTableFull {
                needed: new_pair_count,
                capacity: pair_cap,
            }
        } else {
            Error::WallTableFull {
                needed: new_wall_count,
                capacity: wall_cap,
            }
        });
    }

    // Commit: histories carried over, the new rows, indices rebuilt, new tables active.
    // Bonds of pairs found again carry over; new pairs start unbonded.
    let row_starts = row_lengths;
    let mut start = 0;
    for s in row_starts.iter_mut() {
        let len = *s;
        *s = start;
        start += len;
    }
    let new_bond_count = if bonded { new_pair_count } else { 0 };
    carry_pair_histories(
        exec,
        (history, history_bonds, &t.aux[..n]),
        (
            &mut new_pairs[..new_pair_count],
            &mut new_bonds[..new_bond_count],
            row_starts,
        ),
    );
    for (i, a) in t.aux[..n].iter_mut().enumerate() {
        let end = row_starts.get(i + 1).map_or(new_pair_count as u32, |&s| s);
        a.pairs = (row_starts[i], end);
    }
    carry_wall_histories(
        exec,
        &spare_walls[..old_wall_count],
        &mut new_walls[..new_wall_count],
    );
    lists.indexed = index_pairs(
        exec,
        &new_pairs[..new_pair_count],
        &t.aux[..n],
        (t.pairs_by_j, t.columns),
    );
    index_walls(&new_walls[..new_wall_count], &mut t.aux[..n]);
    lists.pair_count = new_pair_count;
    lists.wall_half ^= 1;
    lists.wall_count = new_wall_count;
    Ok(())
}

/// Why the centre `x` of particle `id` is out of the domain: through a full plane wall when
/// it lies behind one (a floor on the domain's bottom is crossed before its centre is a
/// radius below it, so the wall contact has not seen the crossing yet), else out of the
/// domain.
fn out_of_domain(walls_now: &[WallNow], x: Vec3, step: u64, id: u32) -> Error {
    let behind = walls_now
        .iter()
        .position(|w| w.is_full_plane() && w.closest(x).is_some_and(|c| c.distance < 0.0));
    match behind {
        Some(wall) => Error::Unstable {
            step,
            particle: id,
            cause: Cause::ThroughWall { wall: wall as u8 },
        },
        None => Error::LeftDomain { step, particle: id },
    }
}

/// Apply the permutation `new[k] = old[perm[k]]` to the particle records and the loads
/// (when held) in place, following its cycles (marking visited entries of `perm` with the
/// top bit).
fn permute(bodies: &mut [Body], aux: &mut [Aux], loads: &mut [Load], perm: &mut [u32]) {
    const DONE: u32 = 1 << 31;
    let with_loads = !loads.is_empty();
    for start in 0..perm.len() {
        if perm[start] & DONE != 0 {
            continue;
        }
        let (body, extra) = (bodies[start], aux[start]);
        let load = loads.get(start).copied();
        let mut k = start;
        loop {
            let next = perm[k] as usize;
            perm[k] |= DONE;
            if next == start {
                bodies[k] = body;
                aux[k] = extra;
                if let Some(load) = load {
                    loads[k] = load;
                }
                break;
            }
            bodies[k] = bodies[next];
            aux[k] = aux[next];
            if with_loads {
                loads[k] = loads[next];
            }
            k = next;
        }
    }
}

/// The periodic image code under which `b` is nearest to `a` (interacting pairs are much
/// closer than half a box, so the nearest image is the interacting one).
fn nearest_image(a: &Body, b: &Body, domain: &Domain) -> u8 {
    let d = a.x - b.x;
    let d = [d.x, d.y, d.z];
    let mut code = 0u8;
    let mut weight = 1u8;
    for axis in 0..3 {
        let mut shift = 1u8;
        if domain.periodic[axis] {
            let half = 0.5 * (domain.hi[axis] - domain.lo[axis]);
            if d[axis] > half {
                shift = 2;
            } else if d[axis] < -half {
                shift = 0;
            }
        }
        code += shift * weight;
        weight *= 3;
    }
    code
}

/// Whether a listed pair has a state the next list build must carry: a shear displacement
/// (any bit set, so that a negated zero is carried as it was) or a bond state.
fn has_history(shear: &[Real; 3], bond: Option<&BondSlot>) -> bool {
    shear.iter().any(|c| c.to_bits() != 0) || bond.is_some_and(|b| *b != BondSlot::ZERO)
}

/// The pairs of `src` with a history ([`has_history`]; their bonds, when `src_bonds`
/// holds any), in the new numbering, sorted by `i` and then by `j` within each `i`, into
/// `dst`; returns how many. `src` is the old table with its partners renumbered, and
/// `aux[p].pairs` the old row of the particle now numbered `p`; a pair renumbered the
/// other way round (`p > j`) is turned round, its shear negated and its bond flipped.
/// `aux[..].pairs` is left holding the rows in `dst` (`aux[..].walls` is scratch).
fn sort_histories(
    (src, src_bonds): (&[PairSlot], &[BondSlot]),
    (dst, dst_bonds): (&mut [HistorySlot], &mut [BondSlot]),
    aux: &mut [Aux],
) -> usize {
    let with_bonds = !src_bonds.is_empty();
    // Pair `k` of the old row of particle `p`, renumbered: `(i, j, turned round)` when it
    // has a history.
    let entry = |p: usize, k: usize| {
        let j = src[k].j() as usize;
        let flip = p > j;
        let shear = src[k].shear.map(|c| if flip { -c } else { c });
        let bond = src_bonds
            .get(k)
            .map(|b| if flip { b.flipped() } else { *b });
        has_history(&shear, bond.as_ref()).then_some((p.min(j), p.max(j), shear, bond))
    };
    let rows = |aux: &[Aux], p: usize| aux[p].pairs.0 as usize..aux[p].pairs.1 as usize;
    // A counting sort by the new `i`: the rows of `dst` in `walls` first.
    for a in aux.iter_mut() {
        a.walls = (0, 0);
    }
    for p in 0..aux.len() {
        for k in rows(aux, p) {
            if let Some((i, ..)) = entry(p, k) {
                aux[i].walls.1 += 1;
            }
        }
    }
    let mut count = 0u32;
    for a in aux.iter_mut() {
        let len = a.walls.1;
        a.walls = (count, count);
        count += len;
    }
    for p in 0..aux.len() {
        for k in rows(aux, p) {
            if let Some((i, j, shear, bond)) = entry(p, k) {
                let d = aux[i].walls.1 as usize;
                dst[d] = HistorySlot { j: j as u32, shear };
                if let (true, Some(bond)) = (with_bonds, bond) {
                    dst_bonds[d] = bond;
                }
                aux[i].walls.1 += 1;
            }
        }
    }
    for a in aux.iter_mut() {
        a.pairs = a.walls;
        let row = a.pairs.0 as usize..a.pairs.1 as usize;
        if with_bonds {
            sort_by_j(&mut dst[row.clone()], &mut dst_bonds[row]);
        } else {
            sort_by_j(&mut dst[row], &mut []);
        }
    }
    count as usize
}

/// Counting sort of wall contacts by particle (stable, so walls stay ascending), from `src`
/// to `dst`; `aux[..].walls` is used as scratch.
fn sort_walls(src: &[WallSlot], dst: &mut [WallSlot], aux: &mut [Aux]) {
    counting_sort(
        src.len(),
        aux,
        |k| Some(src[k].particle as usize),
        |a| &mut a.walls,
        |k, d| {
            dst[d] = src[k];
        },
    );
}

/// Stable counting sort of `len` entries by a particle index (`None`: left out):
/// `place(k, d)` moves entry k to position d; leaves in `range(aux[p])` the range of
/// particle p's entries.
fn counting_sort(
    len: usize,
    aux: &mut [Aux],
    particle: impl Fn(usize) -> Option<usize>,
    range: impl Fn(&mut Aux) -> &mut (u32, u32),
    mut place: impl FnMut(usize, usize),
) {
    for a in aux.iter_mut() {
        *range(a) = (0, 0);
    }
    for p in (0..len).filter_map(&particle) {
        range(&mut aux[p]).1 += 1;
    }
    let mut start = 0u32;
    for a in aux.iter_mut() {
        let r = range(a);
        let count = r.1;
        *r = (start, start);
        start += count;
    }
    for k in 0..len {
        if let Some(p) = particle(k) {
            let r = range(&mut aux[p]);
            place(k, r.1 as usize);
            r.1 += 1;
        }
    }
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

/// The ranges a pair search is cut into: of cells, and the particles they hold (one more
/// bound than ranges each).
struct SearchRanges<'a> {
    cells: &'a [usize],
    particles: &'a [usize],
}

/// What a parallel pair search found.
struct Found {
    /// Whether every range's pairs fit its slab.
    fits: bool,
    /// Pairs found by each range.
    counts: heapless::Vec<u64, MAX_CHUNKS>,
}

impl SearchRanges<'_> {
    /// `search` over each range in parallel, into its slab `slabs[k]..slabs[k + 1]` of
    /// `table`, the particles' row lengths into `rows`.
    fn search<E: Executor>(
        &self,
        exec: &E,
        search: &Search<'_>,
        slabs: &[usize],
        table: &mut [PairSlot],
        rows: &mut [u32],
    ) -> Found {
        let mut jobs: heapless::Vec<SearchJob<'_>, MAX_CHUNKS> = split_at_bounds(table, slabs)
            .into_iter()
            .zip(split_at_bounds(rows, self.particles))
            .enumerate()
            .map(|(k, (out, rows))| SearchJob {
                cells: self.cells[k]..self.cells[k + 1],
                out,
                rows,
                count: 0,
            })
            .collect();
        exec.run(Phase::PairSearch, &mut jobs, &|job| {
            job.count = search.run(job.cells.clone(), job.out, job.rows);
        });
        Found {
            fits: jobs.iter().all(|j| j.count <= j.out.len()),
            counts: jobs.iter().map(|j| j.count as u64).collect(),
        }
    }
}

/// One range of cells for the pair search.
struct SearchJob<'a> {
    cells: core::ops::Range<usize>,
    out: &'a mut [PairSlot],
    /// The length of each of the cells' particles' rows.
    rows: &'a mut [u32],
    count: usize,
}

/// The read-only inputs of the pair search.
struct Search<'a> {
    grid: &'a Grid,
    cells: &'a [u32],
    bodies: &'a [Body],
    images: &'a [Vec3; 27],
    /// The listing skin, m: the contact skin plus, with cohesion, the bond reach.
    skin: Real,
    /// With cohesion: which pairs beyond the contact reach to list.
    bond_states: Option<BondStates<'a>>,
}

/// The pairs a list build keeps beyond the contact reach Rᵢ+Rⱼ+`contact_skin`: those the
/// old table holds with a bond state (bonded, or broken and waiting to separate). Any
/// other pair that far can neither touch nor bond before the next build, so listing it
/// would add no force; leaving it out keeps a cohesive run's list as short as a
/// cohesionless one's (the bond reach alone lists about twice the pairs).
struct BondStates<'a> {
    /// The old pairs with a history, renumbered and sorted by `(i, j)`.
    pairs: &'a [HistorySlot],
    /// Its bonds.
    bonds: &'a [BondSlot],
    /// Each particle's row of `pairs` (`aux[i].pairs`).
    aux: &'a [Aux],
    /// The contact skin, m.
    contact_skin: Real,
}

impl BondStates<'_> {
    /// Whether to list the pair `(i, j)` at squared distance `d2` (m²) of radii `ri`, `rj`.
    #[inline]
    fn lists(&self, i: usize, j: u32, d2: Real, ri: Real, rj: Real) -> bool {
        let reach = ri + rj + self.contact_skin;
        if d2 < reach * reach {
            return true;
        }
        let (lo, hi) = self.aux[i].pairs;
        let (lo, hi) = (lo as usize, hi as usize);
        // Rows are sorted by `j`.
        self.pairs[lo..hi]
            .binary_search_by(|s| s.j.cmp(&j))
            .is_ok_and(|k| self.bonds[lo + k].state != NO_BOND)
    }
}

impl Search<'_> {
    /// Every pair `(i, j)`, `i < j`, with `i` in the given cells and closer than
    /// Rᵢ+Rⱼ+skin, sorted by `(i, j)`, into `out`, and the length of each `i`'s row into
    /// `rows` (from the cells' first particle on); returns how many pairs there are
    /// (writing only those that fit).
    fn run(
        &self,
        cell_range: core::ops::Range<usize>,
        out: &mut [PairSlot],
        rows: &mut [u32],
    ) -> usize {
        let (grid, cells, bodies, images, skin) =
            (self.grid, self.cells, self.bodies, self.images, self.skin);
        let first_particle = cells[cell_range.start] as usize;
        let cap = out.len();
        let mut count = 0usize;
        let (nx, ny) = (grid.dims[0], grid.dims[1]);
        for cell in cell_range {
            let first = cells[cell] as usize;
            let end = cells[cell + 1] as usize;
            if first == end {
                continue;
            }
            let (cx, cy, cz) = (cell % nx, (cell / nx) % ny, cell / (nx * ny));
            // The slot ranges of the 27 neighbour cells that can hold a partner j > first.
            let mut ranges = [(0usize, 0usize, 0u8); 27];
            let mut k = 0;
            for d in STENCIL {
                let Some((nc, image)) = neighbour_cell(grid, [cx, cy, cz], d) else {
                    continue;
                };
                let hi = cells[nc + 1] as usize;
                if hi > first + 1 {
                    ranges[k] = (cells[nc] as usize, hi, image);
                    k += 1;
                }
            }
            let ranges = &ranges[..k];
            for i in first..end {
                let bi = &bodies[i];
                let xi = bi.x;
                let start = count;
                for &(lo, hi, image) in ranges {
                    let lo = if lo > i { lo } else { i + 1 };
                    if lo >= hi {
                        continue;
                    }
                    let shift = images[image as usize];
                    for (j, bj) in bodies[lo..hi].iter().enumerate() {
                        let cut = bi.radius + bj.radius + skin;
                        let d2 = (xi - (bj.x + shift)).length_squared();
                        if d2 < cut * cut
                            && (bi.inv_mass != 0.0 || bj.inv_mass != 0.0)
                            && self.bond_states.as_ref().is_none_or(|b| {
                                b.lists(i, (lo + j) as u32, d2, bi.radius, bj.radius)
                            })
                        {
                            if count < cap {
                                out[count] = PairSlot::new((lo + j) as u32, image);
                            }
                            count += 1;
                        }
                    }
                }
                rows[i - first_particle] = (count - start) as u32;
                if count <= cap {
                    sort_by_j(&mut out[start..count], &mut []);
                }
            }
        }
        count
    }
}

/// Cell boundaries cutting the cells into `k` ranges of about equal particle counts.
fn balanced_cell_bounds(
    cells: &[u32],
    n: usize,
    k: usize,
) -> heapless::Vec<usize, { MAX_CHUNKS + 1 }> {
    let n_cells = cells.len() - 1;
    let mut out = heapless::Vec::new();
    for t in 0..=k {
        let target = (n * t / k) as u32;
        // First cell whose start is at or past the target (cells[] is non-decreasing).
        let c = cells[..n_cells].partition_point(|&s| s < target);
        let _ = out.push(if t == k { n_cells } else { c });
    }
    out
}

/// The 27 stencil offsets (each component shifted by one: 0, 1, 2 = −1, 0, +1).
const STENCIL: [[usize; 3]; 27] = {
    let mut out = [[0usize; 3]; 27];
    let mut k = 0;
    while k < 27 {
        out[k] = [k % 3, (k / 3) % 3, k / 9];
        k += 1;
    }
    out
};

/// Insertion sort of one particle's pairs by partner (short runs, already nearly sorted).
fn sort_by_j<T: Partner>(pairs: &mut [T], bonds: &mut [BondSlot]) {
    for k in 1..pairs.len() {
        let mut m = k;
        while m > 0 && pairs[m - 1].partner() > pairs[m].partner() {
            pairs.swap(m - 1, m);
            if !bonds.is_empty() {
                bonds.swap(m - 1, m);
            }
            m -= 1;
        }
    }
}

/// An entry of a particle's row of pairs: its partner `j`.
trait Partner {
    fn partner(&self) -> u32;
}

impl Partner for PairSlot {
    fn partner(&self) -> u32 {
        self.j()
    }
}

impl Partner for HistorySlot {
    fn partner(&self) -> u32 {
        self.j
    }
}

/// A wall-table entry's merge key: `(particle, wall)`.
fn wall_key(w: &WallSlot) -> (u32, u32) {
    (w.particle, u32::from(w.wall))
}

/// `work` on the executor's chunks of `items`.
fn in_chunks<E: Executor, T: Send>(
    exec: &E,
    phase: Phase,
    items: &mut [T],
    work: &(dyn Fn(&mut [T]) + Sync),
) {
    let bounds = even_bounds(items.len(), exec.chunks());
    let mut jobs: heapless::Vec<&mut [T], MAX_CHUNKS> =
        split_at_bounds(items, &bounds).into_iter().collect();
    exec.run(phase, &mut jobs, &|items| work(items));
}

/// The new pair table takes over the history of the old pairs `old`, row by row (both
/// tables' rows are sorted by `j`): a pair also in `old` takes its shear, and its bond
/// (`new_bonds[d]` from `old_bonds[k]`, both empty without bonds) is carried; the others
/// start unbonded. `old_rows[i].pairs` is particle `i`'s row of `old`, `new_starts[i]` the
/// first pair of its row of `new`. In parallel over ranges of particles; the result does
/// not depend on the ranges.
fn carry_pair_histories<E: Executor>(
    exec: &E,
    (old, old_bonds, old_rows): (&[HistorySlot], &[BondSlot], &[Aux]),
    (new, new_bonds, new_starts): (&mut [PairSlot], &mut [BondSlot], &[u32]),
) {
    let n = new_starts.len();
    let bounds = even_bounds(n, exec.chunks());
    let total = new.len();
    let start_of = |i: usize| new_starts.get(i).map_or(total, |&s| s as usize);
    let pair_bounds: heapless::Vec<usize, { MAX_CHUNKS + 1 }> =
        bounds.iter().map(|&p| start_of(p)).collect();
    let bond_bounds = if new_bonds.is_empty() {
        even_bounds(0, exec.chunks())
    } else {
        pair_bounds.clone()
    };
    let mut jobs: heapless::Vec<(usize, &mut [PairSlot], &mut [BondSlot]), MAX_CHUNKS> =
        split_at_bounds(new, &pair_bounds)
            .into_iter()
            .zip(split_at_bounds(new_bonds, &bond_bounds))
            .enumerate()
            .map(|(t, (pairs, bonds))| (t, pairs, bonds))
            .collect();
    exec.run(Phase::CarryPairHistories, &mut jobs, &|(
        t,
        pairs,
        bonds,
    )| {
        bonds.fill(BondSlot::ZERO);
        let base = pair_bounds[*t];
        for i in bounds[*t]..bounds[*t + 1] {
            let (mut k, old_end) = (old_rows[i].pairs.0 as usize, old_rows[i].pairs.1 as usize);
            for d in start_of(i) - base..start_of(i + 1) - base {
                let j = pairs[d].j();
                while k < old_end && old[k].j < j {
                    k += 1;
                }
                if k < old_end && old[k].j == j {
                    pairs[d].shear = old[k].shear;
                    if let Some(bond) = bonds.get_mut(d) {
                        *bond = old_bonds[k];
                    }
                }
            }
        }
    });
}

/// Merge two wall tables sorted by `(particle, wall)`, in parallel over ranges of `new`:
/// entries of `new` whose key is in `old` take its history. Each range starts its merge at
/// the first old entry not below its first key, where the serial merge would be, so the
/// result is the serial merge's.
fn carry_wall_histories<E: Executor>(exec: &E, old: &[WallSlot], new: &mut [WallSlot]) {
    in_chunks(exec, Phase::CarryWallHistories, new, &|new| {
        let Some(first) = new.first() else {
            return;
        };
        let start = old.partition_point(|o| wall_key(o) < wall_key(first));
        let mut k = start;
        for slot in new.iter_mut() {
            let want = wall_key(slot);
            while k < old.len() && wall_key(&old[k]) < want {
                k += 1;
            }
            if k < old.len() && wall_key(&old[k]) == want {
                slot.shear = old[k].shear;
                slot.side = old[k].side;
                slot.bond = old[k].bond;
            }
        }
    });
}

/// The transpose index of the pair table (rows in `aux`) grouped by `j` (ascending pair
/// number, hence ascending `i`, within each group), built in parallel over ranges of `j`:
/// the index is the same for any cut. Whether the index was built: not when `by_j` is
/// empty (the storage holds none).
fn index_pairs<E: Executor>(
    exec: &E,
    pairs: &[PairSlot],
    aux: &[Aux],
    (by_j, columns): (&mut [u32], &mut [Column]),
) -> bool {
    if by_j.is_empty() {
        return false;
    }
    let columns = &mut columns[..aux.len()];
    let n = aux.len();
    let bounds = even_bounds(n, exec.chunks());
    let ranges = bounds.len() - 1;
    // The first row with a partner in each range of `j` (rows are sorted by `j`, so a row's
    // last partner is its largest): the pairs of range t's groups are in rows
    // `first[t] .. bounds[t + 1]`.
    let mut first: heapless::Vec<usize, MAX_CHUNKS> = bounds[..ranges].iter().copied().collect();
    let mut owner = 0;
    for (i, a) in aux.iter().enumerate() {
        if a.pairs.1 == a.pairs.0 {
            continue;
        }
        while owner + 1 < ranges && i >= bounds[owner + 1] {
            owner += 1;
        }
        let last_j = pairs[a.pairs.1 as usize - 1].j() as usize;
        for (r, f) in first.iter_mut().enumerate().skip(owner + 1) {
            if bounds[r] > last_j {
                break;
            }
            *f = (*f).min(i);
        }
    }
    let row_start = |i: usize| {
        if i < n {
            aux[i].pairs.0 as usize
        } else {
            pairs.len()
        }
    };
    let spans: heapless::Vec<(usize, usize), MAX_CHUNKS> = (0..ranges)
        .map(|t| (row_start(first[t]), row_start(bounds[t + 1])))
        .collect();
    // Count each group's pairs, then place them, each range in its own part of the index.
    let mut jobs: heapless::Vec<IndexJob<'_>, MAX_CHUNKS> = split_at_bounds(columns, &bounds)
        .into_iter()
        .enumerate()
        .map(|(t, columns)| IndexJob {
            start: bounds[t],
            pair_base: spans[t].0,
            pairs: &pairs[spans[t].0..spans[t].1],
            columns,
            count: 0,
            index_base: 0,
            by_j: &mut [],
        })
        .collect();
    exec.run(Phase::TransposeIndex, &mut jobs, &|job| job.count_groups());
    let mut index_bounds: heapless::Vec<usize, { MAX_CHUNKS + 1 }> = heapless::Vec::new();
    let _ = index_bounds.push(0);
    for job in &jobs {
        let _ = index_bounds.push(index_bounds[index_bounds.len() - 1] + job.count);
    }
    let total = index_bounds[ranges];
    for ((job, part), &base) in jobs
        .iter_mut()
        .zip(split_at_bounds(&mut by_j[..total], &index_bounds))
        .zip(index_bounds.iter())
    {
        job.index_base = base;
        job.by_j = part;
    }
    exec.run(Phase::TransposeIndex, &mut jobs, &|job| job.place());
    true
}

/// The transpose index of one range of `j`.
struct IndexJob<'a> {
    /// First particle of the range.
    start: usize,
    /// Pair number of `pairs[0]`.
    pair_base: usize,
    /// Every row that can hold a pair of the range's groups.
    pairs: &'a [PairSlot],
    /// The range's particles' columns (set here).
    columns: &'a mut [Column],
    /// Pairs of the range's groups.
    count: usize,
    /// Position of the range's part in the whole index.
    index_base: usize,
    /// The range's part of the index.
    by_j: &'a mut [u32],
}

impl IndexJob<'_> {
    /// The group sizes, in `range.1` of the columns, and their sum.
    fn count_groups(&mut self) {
        for a in self.columns.iter_mut() {
            a.range = (0, 0);
        }
        let end = self.start + self.columns.len();
        let mut count = 0;
        for p in self.pairs {
            let j = p.j() as usize;
            if j >= self.start && j < end {
                self.columns[j - self.start].range.1 += 1;
                count += 1;
            }
        }
        self.count = count;
    }

    /// The groups' ranges (offset by the earlier ranges' pairs) and their pair numbers.
    fn place(&mut self) {
        let end = self.start + self.columns.len();
        let mut at = self.index_base as u32;
        for a in self.columns.iter_mut() {
            let len = a.range.1;
            a.range = (at, at);
            at += len;
        }
        for (k, p) in self.pairs.iter().enumerate() {
            let j = p.j() as usize;
            if j >= self.start && j < end {
                let a = &mut self.columns[j - self.start];
                self.by_j[a.range.1 as usize - self.index_base] = (self.pair_base + k) as u32;
                a.range.1 += 1;
            }
        }
    }
}

/// Per-particle ranges of the wall table.
fn index_walls(walls: &[WallSlot], aux: &mut [Aux]) {
    rows(walls, aux, |w| w.particle as usize, |a| &mut a.walls);
}

/// Per-particle ranges of a table sorted by particle: every particle gets its range, empty
/// ones at the position where theirs would be, so that a range of particles maps to one
/// contiguous range of entries (the chunk boundaries of the parallel phases).
fn rows<T>(
    entries: &[T],
    aux: &mut [Aux],
    particle: impl Fn(&T) -> usize,
    range: impl Fn(&mut Aux) -> &mut (u32, u32),
) {
    let mut k = 0usize;
    for (p, a) in aux.iter_mut().enumerate() {
        let start = k;
        while k < entries.len() && particle(&entries[k]) == p {
            k += 1;
        }
        *range(a) = (start as u32, k as u32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rebuild test's bounds hold for every pair of a random set of displacements
    /// (and a particle that stays put) and for walls shifted any way, and the box bound is
    /// about half the standard one when the grains move one way.
    #[test]
    fn moved_bounds_every_pair_and_wall() {
        let mut seed = 0x2545_f491_u32;
        let mut unit = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed >> 8) as Real / (1u32 << 24) as Real
        };
        for drift in [0.0, 1.0] {
            let mut moved = Moved::default();
            let mut ahead = [Vec3::ZERO; 64];
            for a in &mut ahead[1..] {
                let now =
                    Vec3::new(drift * unit(), 0.1 * (unit() - 0.5), 0.1 * (unit() - 0.5)) * 0.01;
                let step = Vec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5) * 0.001;
                *a = now + step;
                moved.note(now, step, step.length_squared());
            }
            let bound = moved.pair_bound();
            for a in &ahead {
                for b in &ahead {
                    assert!(math::length(*a - *b) <= bound, "{a} {b} {bound}");
                }
            }
            for k in 0..16 {
                let shift =
                    Vec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5) * (0.002 * k as Real);
                let wall = moved.wall_bound(shift);
                for a in &ahead {
                    assert!(math::length(*a - shift) <= wall, "{a} {shift} {wall}");
                }
            }
            let standard = 2.0 * (math::sqrt(moved.max2) + moved.next_step());
            if drift > 0.0 {
                assert!(bound < 0.7 * standard, "{bound} against {standard}");
            }
        }
    }

    /// Cuts every phase into a fixed number of chunks, run in reverse order.
    struct Reversed(usize);

    impl Executor for Reversed {
        fn chunks(&self) -> usize {
            self.0
        }
        fn run<C: Send>(&self, _: Phase, chunks: &mut [C], work: &(dyn Fn(&mut C) + Sync)) {
            for c in chunks.iter_mut().rev() {
                work(c);
            }
        }
    }

    #[test]
    fn slabs_in_proportion_to_the_finds_hold_them_all() {
        // Without counts, or with as many zeros: even slabs.
        assert_eq!(&slab_bounds(10, &[], 3)[..], &even_bounds(10, 3)[..]);
        assert_eq!(&slab_bounds(10, &[0, 0, 0], 3)[..], &even_bounds(10, 3)[..]);
        // Counts for another number of ranges are not used.
        assert_eq!(&slab_bounds(10, &[5, 5], 3)[..], &even_bounds(10, 3)[..]);
        // Any finds that the table holds fit their slabs, to the last slot.
        for counts in [
            &[7u64, 3][..],
            &[1, 1, 1, 97],
            &[0, 13, 0, 2, 9],
            &[33, 34, 33],
            &[1],
        ] {
            let total: u64 = counts.iter().sum();
            for cap in [total, total + 1, total + 7, 3 * total + 1] {
                let b = slab_bounds(cap as usize, counts, counts.len());
                assert_eq!((b[0], b[counts.len()]), (0, cap as usize));
                for (k, &c) in counts.iter().enumerate() {
                    assert!((b[k + 1] - b[k]) as u64 >= c, "{counts:?} in {cap}: {b:?}");
                }
            }
        }
    }

    #[test]
    fn histories_carry_alike_for_one_to_five_ranges() {
        // Old pairs (i, i+1) and (i, i+3) for even i; new pairs (i, i+1) and (i, i+2) for
        // every i: a new pair takes the history and bond of the old pair with its key.
        let mut old = heapless::Vec::<HistorySlot, 64>::new();
        let mut old_bonds = heapless::Vec::<BondSlot, 64>::new();
        let mut keys = heapless::Vec::<(usize, u32), 64>::new();
        let mut old_rows = [Aux::ZERO; 30];
        for i in 0..30u32 {
            let start = old.len() as u32;
            for d in [1, 3].into_iter().filter(|_| i % 2 == 0) {
                let tag = Real::from(u8::try_from(i * 4 + d).unwrap());
                let j = i + d;
                old.push(HistorySlot {
                    j,
                    shear: [tag, 0.0, 0.0],
                })
                .unwrap();
                keys.push((i as usize, j)).unwrap();
                let bond = BondSlot {
                    state: crate::bond::BONDED,
                    normal: tag,
                    ..BondSlot::ZERO
                };
                old_bonds.push(bond).unwrap();
            }
            old_rows[i as usize].pairs = (start, old.len() as u32);
        }
        let fresh: heapless::Vec<PairSlot, 64> = (0..30)
            .flat_map(|i| [PairSlot::new(i + 1, 13), PairSlot::new(i + 2, 13)])
            .collect();
        let new_starts: [u32; 30] = core::array::from_fn(|i| 2 * i as u32);
        for ranges in 1..=5 {
            let mut new = fresh.clone();
            let mut bonds = [BondSlot {
                state: crate::bond::BROKEN,
                ..BondSlot::ZERO
            }; 60];
            carry_pair_histories(
                &Reversed(ranges),
                (&old, &old_bonds, &old_rows),
                (&mut new, &mut bonds, &new_starts),
            );
            for (d, s) in new.iter().enumerate() {
                let key = (d / 2, s.j());
                let found = keys.iter().position(|&o| o == key);
                let (shear, bond) = match found {
                    Some(k) => (old[k].shear, old_bonds[k]),
                    None => ([0.0; 3], BondSlot::ZERO),
                };
                assert_eq!(s.shear, shear, "{ranges} ranges, pair {d}");
                assert_eq!(bonds[d].state, bond.state, "{ranges} ranges, pair {d}");
                assert_eq!(bonds[d].normal, bond.normal, "{ranges} ranges, pair {d}");
            }
        }
    }

    #[test]
    fn the_transpose_index_is_the_same_for_one_to_five_ranges() {
        // 40 particles; particle i pairs with some of the next 12 (rows sorted by j), so
        // groups of j gather pairs from rows of earlier ranges.
        const N: usize = 40;
        let mut pairs = [PairSlot::ZERO; 400];
        let mut rows = [Aux::ZERO; N];
        let mut count = 0;
        for (i, row) in rows.iter_mut().enumerate() {
            let start = count;
            for d in 1..13 {
                let j = i + d;
                if j < N && (i * 7 + d * 3) % 5 < 2 {
                    pairs[count] = PairSlot::new(j as u32, 13);
                    count += 1;
                }
            }
            row.pairs = (start as u32, count as u32);
        }
        let pairs = &pairs[..count];
        // The index by definition: each group's pair numbers, ascending.
        let mut expected = [0u32; 400];
        let mut at = 0;
        for j in 0..N {
            for (k, p) in pairs.iter().enumerate() {
                if p.j() as usize == j {
                    expected[at] = k as u32;
                    at += 1;
                }
            }
        }
        assert_eq!(at, count);
        for ranges in 1..=5 {
            let mut columns = [Column::ZERO; N];
            let mut by_j = [u32::MAX; 400];
            let index = (&mut by_j[..], &mut columns[..]);
            assert!(index_pairs(&Reversed(ranges), pairs, &rows, index));
            assert_eq!(&by_j[..count], &expected[..count], "{ranges} ranges");
            for (j, c) in columns.iter().enumerate() {
                let (lo, hi) = (c.range.0 as usize, c.range.1 as usize);
                assert!(
                    by_j[lo..hi]
                        .iter()
                        .all(|&q| pairs[q as usize].j() as usize == j),
                    "{ranges} ranges, group {j}"
                );
            }
        }
    }
}
