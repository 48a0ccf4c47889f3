//! How phases are spread over threads without the kernel knowing about threads.
//!
//! The kernel cuts each parallel phase into disjoint chunks (mutable sub-slices of its
//! storage, fixed by the chunk count alone) and hands them to an [`Executor`], which may run
//! them on any threads in any order. Every chunk writes only its own data and the results
//! are combined in chunk order with order-independent operations (max, integer sums), so the
//! state is bit-identical for every chunk count and schedule.

/// Largest number of chunks a phase is cut into.
pub const MAX_CHUNKS: usize = 64;

/// Runs the chunks of one phase.
pub trait Executor: Sync {
    /// How many chunks to cut each phase into (clamped to `1..=MAX_CHUNKS`).
    fn chunks(&self) -> usize;

    /// Run `work` once on every chunk and return when all are done.
    fn run<C: Send>(&self, chunks: &mut [C], work: &(dyn Fn(&mut C) + Sync));
}

/// Runs every chunk on the calling thread, in order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Executor for Serial {
    fn chunks(&self) -> usize {
        1
    }

    fn run<C: Send>(&self, chunks: &mut [C], work: &(dyn Fn(&mut C) + Sync)) {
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
}
