//! The cut of the assembly into particle ranges of about equal work, one range per
//! chunk of the executor.
//!
//! The state does not depend on the cut (see [`crate::assemble`]), so the cut is free to
//! follow the work. A range's work is its listed pairs, its particles (each is closed:
//! walls, kick, guards) and, weighted by [`TOUCH_WEIGHT`], its pairs that touch or hold a
//! live bond: those run the force law, the others only a distance test. Listed pairs are
//! known per particle from the pair table; touches are known per range from the last
//! assembled step, and are spread evenly over a range's particles. The cut is set once
//! per list build (the cross-pair spans are computed for it), from the touches the previous
//! cut measured, so that it follows a flow whose contacts gather in one part of the
//! packing (a bed falling onto the floor, the jam in front of the pylon).

use crate::exec::MAX_CHUNKS;
use crate::storage::Aux;

/// Work of a touching pair or live bond, in units of the work of a listed pair that is
/// apart (the force law with its friction, history and dashpots against one squared
/// distance and a compare). Measured on the peer bed on 2 threads, whose falling top half
/// holds most of the contacts (docs/performance.md, round 3): the two ranges' assembly
/// took 1.4 and 4.6 ms a step with the cut on listed pairs alone, 3.4 and 2.8 ms with 3,
/// 5.2 and 3.9 ms with 4.
pub(crate) const TOUCH_WEIGHT: u64 = 3;

/// Particle boundaries of a cut: `0 = b₀ ≤ … ≤ b_k = n`.
pub(crate) type Bounds = heapless::Vec<usize, { MAX_CHUNKS + 1 }>;

/// The current cut and what it measured.
#[derive(Clone, Debug, Default)]
pub(crate) struct Cut {
    bounds: Bounds,
    /// The list build and chunk count the bounds were set for.
    key: Option<(u64, usize)>,
    /// Touching pairs plus live bonds each range of `bounds` evaluated in its last step.
    touches: heapless::Vec<u32, MAX_CHUNKS>,
    /// How long each range of `bounds` was busy over the steps since it was set, ns (empty
    /// when the executor does not time its chunks).
    busy: heapless::Vec<u64, MAX_CHUNKS>,
}

impl Cut {
    /// The cut of the `aux.len()` particles (with `pairs` listed pairs) into `k` ranges for
    /// list build `list_build`: kept while the list build and `k` are the same, otherwise
    /// set anew from the touches the previous cut measured.
    pub(crate) fn bounds(
        &mut self,
        aux: &[Aux],
        pairs: usize,
        k: usize,
        list_build: u64,
    ) -> Bounds {
        let k = k.clamp(1, MAX_CHUNKS);
        let same_particles = self.bounds.last() == Some(&aux.len());
        if self.key != Some((list_build, k)) || !same_particles {
            let measured = same_particles && self.touches.len() + 1 == self.bounds.len();
            let touches = if measured { &self.touches[..] } else { &[][..] };
            let timed = measured && self.busy.len() == self.touches.len();
            let busy = if timed { &self.busy[..] } else { &[][..] };
            self.bounds = weighted_bounds(aux, pairs, k, &self.bounds, touches, busy);
            self.touches.clear();
            self.busy.clear();
            self.key = Some((list_build, k));
        }
        self.bounds.clone()
    }

    /// Record what each range of the current cut evaluated this step, and how long it
    /// took, ns, when the executor timed it (in range order).
    pub(crate) fn record(&mut self, touches: impl Iterator<Item = u32>, busy: Option<&[u64]>) {
        self.touches.clear();
        for t in touches.take(MAX_CHUNKS) {
            let _ = self.touches.push(t);
        }
        match busy {
            Some(busy) if busy.len() == self.touches.len() => {
                if self.busy.len() != busy.len() {
                    self.busy.clear();
                    let _ = self.busy.resize(busy.len(), 0);
                }
                for (sum, &b) in self.busy.iter_mut().zip(busy) {
                    *sum = sum.saturating_add(b);
                }
            }
            _ => self.busy.clear(),
        }
    }
}

/// Boundaries cutting `aux` into `k` ranges of about equal work. The model of the work:
/// listed pairs (the row starts `aux[p].pairs.0`), particles, and touches spread evenly
/// over the ranges of the previous cut `old` (`touches[t]` in `old[t]..old[t + 1]`; empty
/// when not measured). When the previous cut's ranges were timed (`busy[t]`, ns, one per
/// range; empty otherwise), the work is each old range's time, spread over its particles
/// as the model spreads it: the cut then follows what the ranges cost on this machine,
/// which the model only approximates.
fn weighted_bounds(
    aux: &[Aux],
    pairs: usize,
    k: usize,
    old: &[usize],
    touches: &[u32],
    busy: &[u64],
) -> Bounds {
    let n = aux.len();
    let touched = |p: usize| -> u64 { touches_before(p, old, touches) };
    let model = |p: usize| -> u64 {
        let rows = if p >= n {
            pairs
        } else {
            aux[p].pairs.0 as usize
        };
        (rows + p) as u64 + TOUCH_WEIGHT * touched(p)
    };
    let timed =
        busy.len() + 1 == old.len() && old.last() == Some(&n) && busy.iter().any(|&b| b > 0);
    let work = |p: usize| -> u64 {
        if timed {
            timed_before(p, old, busy, &model)
        } else {
            model(p)
        }
    };
    let total = work(n);
    let mut out = Bounds::new();
    for t in 0..=k {
        let b = if t == k {
            n
        } else {
            let target = total * t as u64 / k as u64;
            // First particle whose work before it reaches the target; the row starts and
            // the touches are non-decreasing, so the work is too.
            let (mut lo, mut hi) = (0usize, n);
            while lo < hi {
                let mid = usize::midpoint(lo, hi);
                if work(mid) < target {
                    lo = mid + 1;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let _ = out.push(b);
    }
    out
}

/// Busy time of the particles before `p`, ns: the ranges of `old` before `p`'s range in
/// full (`busy`), and its own in proportion to the `model` work before `p` in it.
fn timed_before(p: usize, old: &[usize], busy: &[u64], model: &dyn Fn(usize) -> u64) -> u64 {
    let mut sum = 0u64;
    for (w, &t) in old.windows(2).zip(busy) {
        let (lo, hi) = (w[0], w[1]);
        if p >= hi {
            sum = sum.saturating_add(t);
        } else {
            if p > lo {
                let (at, span) = (model(p) - model(lo), model(hi) - model(lo));
                let part = if span > 0 {
                    u128::from(t) * u128::from(at) / u128::from(span)
                } else {
                    u128::from(t) * (p - lo) as u128 / (hi - lo) as u128
                };
                sum = sum.saturating_add(part as u64);
            }
            break;
        }
    }
    sum
}

/// Touches of the particles before `p`: the ranges before `p`'s range in full, and its own
/// range in proportion to the particles of it before `p`.
fn touches_before(p: usize, old: &[usize], touches: &[u32]) -> u64 {
    let mut sum = 0u64;
    for (w, &t) in old.windows(2).zip(touches) {
        let (lo, hi) = (w[0], w[1]);
        if p >= hi {
            sum += u64::from(t);
        } else {
            if p > lo {
                sum += u64::from(t) * (p - lo) as u64 / (hi - lo) as u64;
            }
            break;
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` particles with `rows[p]` listed pairs each.
    fn aux_with_rows(rows: &[u32]) -> heapless::Vec<Aux, 64> {
        let mut start = 0;
        rows.iter()
            .map(|&r| {
                let a = Aux {
                    pairs: (start, start + r),
                    ..Aux::ZERO
                };
                start += r;
                a
            })
            .collect()
    }

    #[test]
    fn without_touches_the_cut_balances_rows_plus_particles() {
        // 8 particles, rows 0 0 0 0 4 4 4 4: work before p is rows before p + p.
        let aux = aux_with_rows(&[0, 0, 0, 0, 4, 4, 4, 4]);
        let b = weighted_bounds(&aux, 16, 2, &[], &[], &[]);
        // Total 16 + 8 = 24; work before p = 5 is 4 + 5 = 9, before p = 6 it is 8 + 6 = 14,
        // the first to reach the half (12).
        assert_eq!(&b[..], &[0, 6, 8]);
    }

    #[test]
    fn touches_move_the_cut_towards_the_busy_range() {
        // 8 equal particles, one pair each; the second half of the old cut held all 40
        // touches. Work: 16 + 3·40 = 136; half 68 lies inside the old second range.
        let aux = aux_with_rows(&[1; 8]);
        let even = weighted_bounds(&aux, 8, 2, &[], &[], &[]);
        assert_eq!(&even[..], &[0, 4, 8]);
        let b = weighted_bounds(&aux, 8, 2, &even, &[0, 40], &[]);
        // work(p) for p ≥ 4 = 2p + 3·40·(p − 4)/4 = 2p + 30(p − 4): p = 6 gives 72 ≥ 68,
        // p = 5 gives 40.
        assert_eq!(&b[..], &[0, 6, 8]);
    }

    #[test]
    fn the_cut_is_kept_until_the_next_list_build() {
        let aux = aux_with_rows(&[1; 8]);
        let mut cut = Cut::default();
        let first = cut.bounds(&aux, 8, 2, 1);
        cut.record([0, 40].into_iter(), None);
        assert_eq!(
            cut.bounds(&aux, 8, 2, 1),
            first,
            "same list build: same cut"
        );
        assert_eq!(&cut.bounds(&aux, 8, 2, 2)[..], &[0, 6, 8]);
        // A different particle count starts from the listed pairs alone.
        let fewer = aux_with_rows(&[1; 6]);
        assert_eq!(&cut.bounds(&fewer, 6, 2, 2)[..], &[0, 3, 6]);
    }

    #[test]
    fn timed_ranges_move_the_cut_to_equal_times() {
        // 8 equal particles, one pair each, cut evenly; the second range took three times
        // as long (100 and 300 ns): half of 400 ns is reached at p = 6, as
        // 100 + 300·(p − 4)/4 = 250 ≥ 200 there and 175 at p = 5.
        let aux = aux_with_rows(&[1; 8]);
        let even = weighted_bounds(&aux, 8, 2, &[], &[], &[]);
        assert_eq!(
            &weighted_bounds(&aux, 8, 2, &even, &[0, 0], &[100, 300])[..],
            &[0, 6, 8]
        );
        // The times override the touches: equal times keep the even cut.
        assert_eq!(
            &weighted_bounds(&aux, 8, 2, &even, &[0, 40], &[200, 200])[..],
            &[0, 4, 8]
        );
        // Inside a range the time follows the model: the first range's four particles hold
        // rows 0 0 0 12 (model work 3 before particle 3, 16 in all), so of its 120 ns only
        // 22 lie before particle 3, and half of 160 ns is reached at the range's end, p = 4
        // (spread by particle count, 90 ns would lie before p = 3 and the cut be at 3).
        let aux = aux_with_rows(&[0, 0, 0, 12, 1, 1, 1, 1]);
        let even = weighted_bounds(&aux, 16, 2, &[], &[], &[]);
        assert_eq!(&even[..], &[0, 4, 8]);
        let b = weighted_bounds(&aux, 16, 2, &even, &[0, 0], &[120, 40]);
        assert_eq!(&b[..], &[0, 4, 8]);
        assert_eq!(
            timed_before(3, &even, &[120, 40], &|p| [0, 1, 2, 3, 16][p.min(4)]),
            22
        );
        // Times the cut cannot use (wrong count, all zero) leave the model.
        let model = weighted_bounds(&aux, 16, 2, &even, &[0, 40], &[]);
        assert_eq!(weighted_bounds(&aux, 16, 2, &even, &[0, 40], &[5]), model);
        assert_eq!(
            weighted_bounds(&aux, 16, 2, &even, &[0, 40], &[0, 0]),
            model
        );
    }

    #[test]
    fn a_timed_cut_is_set_from_the_time_since_the_last_one() {
        let aux = aux_with_rows(&[1; 8]);
        let mut cut = Cut::default();
        assert_eq!(&cut.bounds(&aux, 8, 2, 1)[..], &[0, 4, 8]);
        // Over three steps the second range took three times as long.
        for _ in 0..3 {
            cut.record([0, 0].into_iter(), Some(&[100, 300]));
        }
        assert_eq!(&cut.bounds(&aux, 8, 2, 2)[..], &[0, 6, 8]);
        // An untimed step drops the times: the model (no touches) cuts evenly again.
        cut.record([0, 0].into_iter(), Some(&[100, 300]));
        cut.record([0, 0].into_iter(), None);
        assert_eq!(&cut.bounds(&aux, 8, 2, 3)[..], &[0, 4, 8]);
    }

    #[test]
    fn touches_before_interpolates_inside_a_range() {
        let old = [0, 4, 10];
        let t = [8, 60];
        assert_eq!(touches_before(0, &old, &t), 0);
        assert_eq!(touches_before(2, &old, &t), 4);
        assert_eq!(touches_before(4, &old, &t), 8);
        assert_eq!(touches_before(7, &old, &t), 8 + 30);
        assert_eq!(touches_before(10, &old, &t), 68);
    }
}
