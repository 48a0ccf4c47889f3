//! The assembly phase: contact forces of every listed pair summed per particle, wall
//! contacts, and the closing half kick — in parallel over particle ranges, with the same
//! bits for any number of ranges.
//!
//! Particles are numbered in cell order and pairs are sorted by `i < j`, so the pairs of a
//! range of particles ("rows") are contiguous, and a particle receives its contributions
//! in pair order: first the pairs where it is `j` (their `i` is smaller), then its own row.
//! A serial sweep over the pair table adding each force to both partners therefore fixes
//! one summation order per particle. The parallel version keeps it:
//!
//! 1. **cross pairs** — pairs whose `j` lies in a later range than `i` — are evaluated
//!    first, each by the range owning its `i`, into the pair outputs;
//! 2. each range then (a) starts every particle's sum with its cross contributions as `j`
//!    (they come from earlier ranges, i.e. earlier in pair order), (b) sweeps its rows,
//!    evaluating internal pairs and adding them to both partners and adding its cross pairs
//!    to their `i`, and (c) closes each particle as soon as its row is done (no later row
//!    involves it): walls, closing kick, guards.
//!
//! With one range there are no cross pairs and this is exactly the serial sweep.

use crate::bond::{self, BondEvents, BondLaw, BreakLog};
use crate::contact::{self, Law, PairStats};
use crate::exec::MAX_CHUNKS;
use crate::integrate;
use crate::math::{self, Real, Vec3};
use crate::neighbor::Moved;
use crate::params::{Forcing, OverlapPolicy};
use crate::storage::{
    Aux, Body, BondSlot, Column, Listed, Load, Moment, PairOut, PairSlot, WallSlot,
};
use crate::wall::{self, WallNow};

/// What one range found besides the forces.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct AssembleStats {
    /// Pair statistics.
    pub pairs: PairStats,
    /// Bond counts.
    pub bonds: BondEvents,
    /// The particles' displacements since the list build and in the next drift.
    pub moved: Moved,
    /// Touching particle–wall pairs.
    pub wall_contacts: u32,
    /// Largest wall overlap as a fraction of the radius.
    pub max_wall_overlap_ratio: Real,
    /// Storage index of that particle.
    pub worst_wall_particle: u32,
    /// First particle with a non-finite state (storage index + 1; 0 = none).
    pub non_finite: u32,
    /// Particle centres inside a prism (on or behind its surface).
    pub inside_prisms: u32,
    /// First particle that crossed a wall (storage index + 1; 0 = none), and the wall.
    pub crossed: (u32, u8),
}

/// Read-only inputs shared by every range.
pub(crate) struct Shared<'a> {
    pub images: &'a [Vec3; 27],
    pub walls_now: &'a [WallNow],
    pub law: &'a Law,
    pub gravity: Vec3,
    /// Time step, s.
    pub dt: Real,
    /// Time by which shear histories advance (0 when priming), s.
    pub history_dt: Real,
    /// Whether to take the closing half kick.
    pub kick: bool,
    /// Whether this evaluation also takes the step's kick-drift: the particles cross pairs
    /// read ([`Span`]) in a phase before the cross pairs, every other one inside the
    /// assembly just before the first pair that reads it, while its record is in cache.
    pub fused_drift: bool,
    /// The bond law, when the run has cohesion.
    pub bond: Option<BondLaw>,
    /// The forcing band, when the flow is driven by one.
    pub forcing: Option<Forcing>,
    /// What large overlaps do (see [`wall::wall_contact`]).
    pub overlap: OverlapPolicy,
}

/// Where a range of particles `[start, end)` meets the cross pairs: `[start, head)` holds
/// every particle that is `j` of a cross pair of an earlier range, `[tail, end)` every row
/// with a cross pair of its own (`head = start`, `tail = end` when there are none). Fixed
/// between list builds for a given cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Span {
    pub head: u32,
    pub tail: u32,
}

/// The [`Span`] of every range of the cut `bounds` for the pair table `pairs` (rows in
/// `aux`), into `out`.
pub(crate) fn cross_spans(
    pairs: &[PairSlot],
    aux: &[Aux],
    bounds: &[usize],
    out: &mut heapless::Vec<Span, MAX_CHUNKS>,
) {
    out.clear();
    for w in bounds.windows(2) {
        let _ = out.push(Span {
            head: w[0] as u32,
            tail: w[1] as u32,
        });
    }
    if out.len() < 2 {
        return;
    }
    let mut t = 0;
    for (i, slot) in crate::neighbor::pairs_with_rows(pairs, aux) {
        let j = slot.j() as usize;
        while t + 1 < out.len() && i >= bounds[t + 1] {
            t += 1;
        }
        if j >= bounds[t + 1] {
            // The range holding `j`: the last one starting at or before it.
            let u = (bounds.partition_point(|&b| b <= j) - 1).min(out.len() - 1);
            out[t].tail = out[t].tail.min(i as u32);
            out[u].head = out[u].head.max(j as u32 + 1);
        }
    }
}

/// Where the outputs of each range's cross pairs go: range `t`'s rows from its span's tail
/// on (pairs `lo[t]..hi[t]`, the only rows with cross pairs) map to the outputs from
/// `at[t]`, so the outputs need room for the pairs of those rows only (none with one
/// range).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CrossWindows {
    lo: [u32; MAX_CHUNKS],
    hi: [u32; MAX_CHUNKS],
    at: [u32; MAX_CHUNKS],
    ranges: usize,
    /// Outputs the windows need, in all.
    pub total: usize,
}

impl CrossWindows {
    /// The windows of the ranges with spans `spans` and first rows `row_bounds` (pair
    /// numbers; one more than the ranges), the rows of each particle in `aux`.
    pub(crate) fn new(spans: &[Span], row_bounds: &[usize], aux: &[Aux]) -> CrossWindows {
        let mut w = CrossWindows {
            lo: [0; MAX_CHUNKS],
            hi: [0; MAX_CHUNKS],
            at: [0; MAX_CHUNKS],
            ranges: spans.len().min(MAX_CHUNKS),
            total: 0,
        };
        for (t, span) in spans.iter().enumerate().take(w.ranges) {
            let end = row_bounds[t + 1];
            let lo = aux
                .get(span.tail as usize)
                .map_or(end, |a| (a.pairs.0 as usize).min(end));
            w.lo[t] = lo as u32;
            w.hi[t] = end as u32;
            w.at[t] = w.total as u32;
            w.total += end - lo;
        }
        w
    }

    /// The output of cross pair `k` (a pair number) of range `t`.
    #[inline(always)]
    pub(crate) fn slot(&self, t: usize, k: usize) -> usize {
        k - self.lo[t] as usize + self.at[t] as usize
    }

    /// The outputs of range `t`'s window, within the outputs of every window.
    pub(crate) fn window(&self, t: usize) -> core::ops::Range<usize> {
        let at = self.at[t] as usize;
        at..at + (self.hi[t] - self.lo[t]) as usize
    }

    /// The first pair of range `t`'s window.
    pub(crate) fn first(&self, t: usize) -> usize {
        self.lo[t] as usize
    }

    /// The output of cross pair `q` of whichever range holds it, searching from range
    /// `*from` on (pairs are looked up in ascending order; `*from` advances).
    #[inline(always)]
    fn slot_of(&self, q: usize, from: &mut usize) -> usize {
        while *from + 1 < self.ranges && q >= self.hi[*from] as usize {
            *from += 1;
        }
        self.slot(*from, q)
    }
}

/// The particles of one range that drift before the cross pairs: its head (their sums are
/// then set from the cross contributions) and its tail (sums zeroed here).
pub(crate) struct PreDrift<'a> {
    pub head_bodies: &'a mut [Body],
    pub head_aux: &'a mut [Aux],
    pub tail_bodies: &'a mut [Body],
    pub tail_aux: &'a mut [Aux],
    /// The tail's bond moments (empty without cohesion).
    pub tail_moments: &'a mut [Moment],
}

/// Kick-drift the head and tail of a range; zero the tail's sums.
pub(crate) fn pre_drift(job: &mut PreDrift<'_>, gravity: Vec3, dt: Real) {
    for (b, a) in job.head_bodies.iter_mut().zip(job.head_aux.iter_mut()) {
        integrate::kick_drift_one(b, a, gravity, dt);
    }
    for (k, (b, a)) in job
        .tail_bodies
        .iter_mut()
        .zip(job.tail_aux.iter_mut())
        .enumerate()
    {
        integrate::kick_drift_one(b, a, gravity, dt);
        zero_sums(a, job.tail_moments.get_mut(k));
    }
}

/// Start a particle's sums at zero, its bond moment `m` with them where it is held.
#[inline(always)]
fn zero_sums(a: &mut Aux, m: Option<&mut Moment>) {
    a.force = Vec3::ZERO;
    a.torque = Vec3::ZERO;
    if let Some(m) = m {
        *m = Moment::ZERO;
    }
}

/// One range for the cross-pair pass: its rows, and every particle (read-only).
pub(crate) struct CrossJob<'a> {
    /// The first row with cross pairs (the range's span's tail).
    pub tail: u32,
    /// End (exclusive) of the range's particles; pairs with `j >= end` are cross pairs.
    pub end: u32,
    /// Pair number of the range's first row.
    pub pair_base: u32,
    /// The first pair of the rows with cross pairs, counted from the range's first row.
    pub first: usize,
    /// The bonds this pass broke.
    pub breaks: BreakLog,
    pub slots: &'a mut [PairSlot],
    /// The rows' bonds (empty without cohesion).
    pub bonds: &'a mut [BondSlot],
    /// The outputs of the pairs from `first` on ([`CrossWindows::window`]).
    pub out: &'a mut [PairOut],
    pub stats: PairStats,
    pub events: BondEvents,
}

/// Contact plus bond of one pair of particle `i`'s row (storage index): force on `i`,
/// torque lever, bond moment on `i`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair_total(
    slot: &mut PairSlot,
    i: u32,
    bond: Option<&mut BondSlot>,
    a: &Body,
    b: &Body,
    shared: &Shared<'_>,
    stats: &mut PairStats,
    events: &mut BondEvents,
) -> Option<(Vec3, Vec3, Vec3)> {
    let del = a.x - (b.x + shared.images[slot.image()]);
    let contact = contact::pair_contact(slot, i, a, b, del, shared.law, shared.history_dt, stats);
    let (Some(bond), Some(law)) = (bond, shared.bond.as_ref()) else {
        return contact.map(|(f, l)| (f, l, Vec3::ZERO));
    };
    let bonded = bond::update(
        bond,
        a,
        b,
        del,
        contact.is_some(),
        law,
        shared.history_dt,
        events,
    );
    match (contact, bonded) {
        (None, None) => None,
        (Some((f, l)), None) => Some((f, l, Vec3::ZERO)),
        (None, Some(bonded)) => Some(bonded),
        (Some((f, l)), Some((bf, bl, bm))) => Some((f + bf, l + bl, bm)),
    }
}

/// Evaluate the range's cross pairs into their outputs (the rows of every particle in
/// `aux`).
pub(crate) fn cross_pairs(
    job: &mut CrossJob<'_>,
    bodies: &[Body],
    aux: &[Aux],
    shared: &Shared<'_>,
) {
    let mut stats = PairStats::default();
    let mut events = BondEvents::default();
    let with_bonds = !job.bonds.is_empty();
    let (first, base) = (job.first, job.pair_base as usize);
    for i in job.tail..job.end {
        let (lo, hi) = aux[i as usize].pairs;
        for k in lo as usize - base..hi as usize - base {
            let slot = &mut job.slots[k];
            if slot.j() < job.end {
                continue;
            }
            let (a, b) = (&bodies[i as usize], &bodies[slot.j() as usize]);
            let bond = if with_bonds {
                Some(&mut job.bonds[k])
            } else {
                None
            };
            let before = events.broken;
            let total = pair_total(slot, i, bond, a, b, shared, &mut stats, &mut events);
            job.breaks.note(base + k, before, &events);
            job.out[k - first] = match total {
                Some((force, lever, moment)) => PairOut {
                    force,
                    lever,
                    moment,
                },
                None => PairOut::ZERO,
            };
        }
    }
    job.stats = stats;
    job.events = events;
}

/// The particles of one range: their records, and the per-particle slices only some runs
/// hold (empty when not held).
pub(crate) struct Particles<'a> {
    pub bodies: &'a mut [Body],
    pub aux: &'a mut [Aux],
    pub listed: &'a [Listed],
    /// Their columns of the pair table (empty without the transpose index: one range).
    pub columns: &'a [Column],
    /// Bond moment sums (empty without cohesion).
    pub moments: &'a mut [Moment],
    /// External loads (empty when no particle has one).
    pub loads: &'a [Load],
}

/// One range for the assembly: its particles, rows and wall slots.
pub(crate) struct AssembleJob<'a> {
    /// The range's number in the cut.
    pub range: usize,
    /// First particle (storage index).
    pub start: u32,
    /// Where the range meets the cross pairs (used with the fused drift).
    pub span: Span,
    /// First pair of the range's rows.
    pub pair_base: u32,
    /// First wall slot of the range.
    pub wall_base: u32,
    pub p: Particles<'a>,
    pub slots: &'a mut [PairSlot],
    /// The rows' bonds (empty without cohesion).
    pub bonds: &'a mut [BondSlot],
    pub walls: &'a mut [WallSlot],
    pub stats: AssembleStats,
    /// The bonds this range's internal pairs broke.
    pub breaks: BreakLog,
}

/// Sum, close and kick every particle of the range.
pub(crate) fn assemble(
    job: &mut AssembleJob<'_>,
    cross_out: &[PairOut],
    windows: &CrossWindows,
    pairs_by_j: &[u32],
    shared: &Shared<'_>,
) {
    let mut stats = AssembleStats::default();
    let start = job.start as usize;
    let end = (job.start as usize + job.p.bodies.len()) as u32;
    let pair_base = job.pair_base as usize;

    // (a) Sums start with the cross contributions as j, in pair order. The first range has
    // none (every pair of its particles has its `i` in it too), so its sums start at zero
    // without reading the transpose index.
    // With the fused drift only the head can have cross contributions: the tail's sums
    // were zeroed by the pre-drift, the rest are zeroed as each particle drifts.
    let n = job.p.bodies.len();
    let head = (job.span.head as usize).saturating_sub(start).min(n);
    let front_end = (job.span.tail as usize)
        .saturating_sub(start)
        .clamp(head, n);
    let summed = if shared.fused_drift { head } else { n };
    let with_bonds = !job.bonds.is_empty();
    for (p, a) in job.p.aux[..summed].iter_mut().enumerate() {
        let mut force = Vec3::ZERO;
        let mut lever = Vec3::ZERO;
        let mut moment = Vec3::ZERO;
        let as_j = match job.p.columns.get(p) {
            Some(c) if pair_base != 0 => &pairs_by_j[c.range.0 as usize..c.range.1 as usize],
            _ => &[][..],
        };
        let mut from = 0;
        for &q in as_j {
            if (q as usize) >= pair_base {
                break;
            }
            let out = &cross_out[windows.slot_of(q as usize, &mut from)];
            force -= out.force;
            lever += out.lever;
            moment -= out.moment;
        }
        a.force = force;
        a.torque = lever;
        if let Some(m) = job.p.moments.get_mut(p) {
            m.sum = moment;
        }
    }

    // With the fused drift: particles `head..drifted` have moved (and their sums are
    // zeroed); the head and `front_end..` moved in the pre-drift.
    let mut drifted = head;

    // (b) Rows in order; (c) each particle closed right after its own row.
    for p in 0..n {
        let (lo, hi) = job.p.aux[p].pairs;
        if shared.fused_drift {
            // Row `p` reads particles up to its last partner (rows are sorted by `j`).
            let last = if hi > lo {
                (job.slots[hi as usize - 1 - pair_base].j() as usize + 1).saturating_sub(start)
            } else {
                0
            };
            let upto = last.max(p + 1).min(front_end);
            while drifted < upto {
                let (b, a) = (&mut job.p.bodies[drifted], &mut job.p.aux[drifted]);
                integrate::kick_drift_one(b, a, shared.gravity, shared.dt);
                zero_sums(a, job.p.moments.get_mut(drifted));
                drifted += 1;
            }
        }
        let i = job.start + p as u32;
        for k in lo as usize..hi as usize {
            let slot = &mut job.slots[k - pair_base];
            if slot.j() >= end {
                let out = &cross_out[windows.slot(job.range, k)];
                let ai = &mut job.p.aux[p];
                ai.force += out.force;
                ai.torque += out.lever;
                if with_bonds {
                    job.p.moments[p].sum += out.moment;
                }
                continue;
            }
            let j = slot.j() as usize - start;
            let (a, b) = (&job.p.bodies[p], &job.p.bodies[j]);
            let bond = if with_bonds {
                Some(&mut job.bonds[k - pair_base])
            } else {
                None
            };
            let before = stats.bonds.broken;
            let total = pair_total(
                slot,
                i,
                bond,
                a,
                b,
                shared,
                &mut stats.pairs,
                &mut stats.bonds,
            );
            job.breaks.note(k, before, &stats.bonds);
            if let Some((force, lever, moment)) = total {
                // Without cohesion the moment is zero and its sums stay +0: skip them.
                let ai = &mut job.p.aux[p];
                ai.force += force;
                ai.torque += lever;
                let aj = &mut job.p.aux[j];
                aj.force -= force;
                aj.torque += lever;
                if with_bonds {
                    job.p.moments[p].sum += moment;
                    job.p.moments[j].sum -= moment;
                }
            }
        }
        close(job, p, shared, &mut stats);
    }
    job.stats = stats;
}

/// Finish particle `p` of the range: torque from the lever sum, wall contacts, closing
/// kick, guards.
#[inline(always)]
fn close(job: &mut AssembleJob<'_>, p: usize, shared: &Shared<'_>, stats: &mut AssembleStats) {
    let b = &mut job.p.bodies[p];
    let a = &mut job.p.aux[p];
    // An absent load or moment adds +0, as the zero fields it replaces did: the same bits
    // (a −0 sum turns into +0 either way).
    let load = job.p.loads.get(p).map_or(Vec3::ZERO, |l| l.force);
    let moment = job.p.moments.get(p).map_or(Vec3::ZERO, |m| m.sum);
    let mut force = a.force + load;
    let mut torque = a.torque * -b.radius + moment;
    let lo = (a.walls.0 - job.wall_base) as usize;
    let hi = (a.walls.1 - job.wall_base) as usize;
    let wall_bonds = shared.bond.as_ref().filter(|l| l.bond.walls);
    for slot in &mut job.walls[lo..hi] {
        let w = &shared.walls_now[slot.wall as usize];
        let mut shear = math::vec3(slot.shear);
        let hit = wall::wall_contact(
            b,
            w,
            shared.law,
            shared.history_dt,
            shared.overlap,
            &mut shear,
            &mut slot.side,
        );
        slot.shear = shear.to_array();
        if slot.side == wall::side::CROSSED && stats.crossed.0 == 0 {
            stats.crossed = (job.start + p as u32 + 1, slot.wall);
        }
        if let Some(hit) = &hit {
            force += hit.force;
            torque += hit.torque;
            stats.wall_contacts += 1;
            stats.inside_prisms += u32::from(hit.closest.face.is_some());
            if hit.overlap_ratio > stats.max_wall_overlap_ratio {
                stats.max_wall_overlap_ratio = hit.overlap_ratio;
                stats.worst_wall_particle = job.start + p as u32;
            }
        }
        let closest = hit.as_ref().map(|h| h.closest).or_else(|| w.closest(b.x));
        if let (Some(law), Some(closest)) = (wall_bonds, closest) {
            // The wall as a partner: its foot point, its velocity, no spin, radius 0.
            let del = closest.normal * closest.distance;
            let foot = Body {
                x: b.x - del,
                v: w.velocity,
                w: Vec3::ZERO,
                radius: 0.0,
                ..*b
            };
            let bonded = bond::update(
                &mut slot.bond,
                b,
                &foot,
                del,
                hit.is_some(),
                law,
                shared.history_dt,
                &mut stats.bonds,
            );
            if let Some((f, lever, moment)) = bonded {
                force += f;
                torque += lever * -b.radius + moment;
            }
        }
    }
    if let Some(band) = &shared.forcing {
        if b.inv_mass != 0.0 && b.x.x >= band.x_range[0] && b.x.x < band.x_range[1] {
            let u = band.profile.at(b.x.z);
            let vz = if band.vertical { -b.v.z } else { 0.0 };
            let dv = math::vec3([u - b.v.x, -b.v.y, vz]);
            force += dv * (b.mass / band.relaxation_time);
        }
    }
    a.force = force;
    a.torque = torque;
    let dt = shared.dt;
    if shared.kick {
        integrate::closing_kick(b, force, torque, shared.gravity, dt);
    }
    if !(b.x.is_finite() && b.v.is_finite() && b.w.is_finite() && force.is_finite()) {
        if stats.non_finite == 0 {
            stats.non_finite = job.start + p as u32 + 1;
        }
        return;
    }
    if b.inv_mass != 0.0 {
        let next = b.v + (force * b.inv_mass + shared.gravity) * (0.5 * dt);
        let step2 = next.length_squared() * dt * dt;
        let moved = b.x - math::vec3(job.p.listed[p].x_ref);
        stats.moved.note(moved, next * dt, step2);
    }
}
