//! How phases are spread over threads without the kernel knowing about threads.
//!
//! The kernel cuts each parallel phase into disjoint chunks (mutable sub-slices of its
//! storage, fixed by the chunk count alone) and hands them to an [`Executor`], which may run
//! them on any threads in any order. Every chunk writes only its own data and the results
//! are combined in chunk order with order-independent operations (max, integer sums), so the
//! state is bit-identical for every chunk count and schedule.

/// Largest number of chunks a phase is cut into.
pub const MAX_CHUNKS: usize = 64;

/// The kernel's parallel phases, named for an executor that times them (what runs
/// between them is serial).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum Phase {
    /// A list build's pair search.
    PairSearch,
    /// A list build renumbering the old pairs' partners to the new particle order.
    RenumberPairs,
    /// A list build carrying the shear and bond histories over to the new pair table.
    CarryPairHistories,
    /// A list build carrying the wall contacts' histories over.
    CarryWallHistories,
    /// A list build's transpose index (each particle's pairs as the partner).
    TransposeIndex,
    /// The kick-drift, on a step that does not fuse it into the assembly.
    Drift,
    /// The kick-drift of the particles the cross pairs read, before them.
    PreDrift,
    /// The pairs whose partners lie in a later range.
    CrossPairs,
    /// The per-particle assembly: pair and wall forces, closing kick.
    Assembly,
    /// A walk over the current contacts' overlaps for the caller's statistics
    /// ([`crate::World::for_each_overlap`]), outside the step.
    Overlaps,
}

impl Phase {
    /// Every phase, in the order of [`Phase::index`].
    pub const ALL: [Phase; 10] = [
        Phase::PairSearch,
        Phase::RenumberPairs,
        Phase::CarryPairHistories,
        Phase::CarryWallHistories,
        Phase::TransposeIndex,
        Phase::Drift,
        Phase::PreDrift,
        Phase::CrossPairs,
        Phase::Assembly,
        Phase::Overlaps,
    ];

    /// The phase's place in [`Phase::ALL`].
    #[must_use]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The phase's name in reports (`snake_case`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Phase::PairSearch => "pair_search",
            Phase::RenumberPairs => "renumber_pairs",
            Phase::CarryPairHistories => "carry_pair_histories",
            Phase::CarryWallHistories => "carry_wall_histories",
            Phase::TransposeIndex => "transpose_index",
            Phase::Drift => "drift",
            Phase::PreDrift => "pre_drift",
            Phase::CrossPairs => "cross_pairs",
            Phase::Assembly => "assembly",
            Phase::Overlaps => "overlaps",
        }
    }
}

/// Runs the chunks of one phase.
pub trait Executor: Sync {
    /// How many chunks to cut each phase into (clamped to `1..=MAX_CHUNKS`).
    fn chunks(&self) -> usize;

    /// Run `work` once on every chunk of `phase` and return when all are done.
    fn run<C: Send>(&self, phase: Phase, chunks: &mut [C], work: &(dyn Fn(&mut C) + Sync));

    /// How long each chunk of the last call of `phase` was busy, ns, into `out` (one per
    /// chunk, in chunk order); `false` when this executor does not time its chunks. The
    /// kernel then cuts its ranges by its own model of their work; with the times it
    /// follows them. Either way the state is the same: the cut only sets the speed.
    fn busy_ns(&self, phase: Phase, out: &mut [u64]) -> bool {
        let _ = (phase, out);
        false
    }
}

/// Runs every chunk on the calling thread, in order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Executor for Serial {
    fn chunks(&self) -> usize {
        1
    }

    fn run<C: Send>(&self, _: Phase, chunks: &mut [C], work: &(dyn Fn(&mut C) + Sync)) {
        for c in chunks {
            work(c);
        }
    }
}

/// Boundaries `0 = b₀ ≤ b₁ ≤ … ≤ b_k = n` cutting `n` items into `k` near-equal ranges.
pub(crate) fn even_bounds(n: usize, k: usize) -> heapless::Vec<usize, { MAX_CHUNKS + 1 }> {
    let k = k.clamp(1, MAX_CHUNKS);
    let mut b = heapless::Vec::new();
    for t in 0..=k {
        // Cannot overflow: k + 1 <= MAX_CHUNKS + 1 entries.
        let _ = b.push(n * t / k);
    }
    b
}

/// Cut `s` at the given boundaries (relative to the start of `s`).
pub(crate) fn split_at_bounds<'a, T>(
    mut s: &'a mut [T],
    bounds: &[usize],
) -> heapless::Vec<&'a mut [T], MAX_CHUNKS> {
    let mut out = heapless::Vec::new();
    let mut done = bounds.first().copied().unwrap_or(0);
    for &b in bounds.iter().skip(1) {
        let (head, tail) = core::mem::take(&mut s).split_at_mut(b - done);
        let _ = out.push(head);
        s = tail;
        done = b;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_cover_everything() {
        let b = even_bounds(10, 3);
        assert_eq!(&b[..], &[0, 3, 6, 10]);
        let mut data = [0u8; 10];
        let parts = split_at_bounds(&mut data, &b);
        let lens: heapless::Vec<usize, 4> = parts.iter().map(|p| p.len()).collect();
        assert_eq!(&lens[..], &[3, 3, 4]);
    }

    #[test]
    fn every_phase_has_its_place_and_a_name_of_its_own() {
        for (k, phase) in Phase::ALL.iter().enumerate() {
            assert_eq!(phase.index(), k);
            assert!(Phase::ALL[..k].iter().all(|p| p.name() != phase.name()));
        }
    }
}
