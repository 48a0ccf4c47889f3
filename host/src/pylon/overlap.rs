//! The overlap statistics of a pylon run over the measurement window: under
//! `[run] overlap = "measure"` large overlaps do not stop the run, so they are measured.
//!
//! Every step: the kernel's largest overlap (`StepStats::max_overlap_ratio`) and its count
//! of centres inside the pylon. At each instrument sample of the window: every contact's
//! overlap ([`World::for_each_overlap`], on the run's threads: one tally each, summed
//! after the walk, so the same counts for any thread count) into fixed histograms — all
//! contacts, the particle–pylon contacts, and the particle pairs of the jam in front of
//! the pylon — from which the 99th percentile and the fractions beyond 0.5 R and 1 R are
//! read.

use super::{geometry, PylonScene};
use crate::output::summary::{OverlapReport, OverlapSet};
use crate::scene::OverlapSpec;
use crate::threads::Threads;
use sionne_kernel::{Overlap, Params, World};

/// Histogram bins per unit of overlap ratio.
const BINS_PER_RATIO: f64 = 2000.0;
/// Largest ratio binned (two radii: a centre on its partner's, or a radius behind a wall);
/// larger ones go to the last bin.
const MAX_BINNED: f64 = 2.5;

/// Overlap ratios in fixed bins.
struct Histogram {
    bins: Vec<u64>,
    count: u64,
    beyond_half: u64,
    beyond_one: u64,
    max: f64,
}

impl Histogram {
    fn new() -> Histogram {
        Histogram {
            bins: vec![0; (MAX_BINNED * BINS_PER_RATIO) as usize + 1],
            count: 0,
            beyond_half: 0,
            beyond_one: 0,
            max: 0.0,
        }
    }

    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    fn add(&mut self, ratio: f64) {
        let k = ((ratio.max(0.0) * BINS_PER_RATIO) as usize).min(self.bins.len() - 1);
        self.bins[k] += 1;
        self.count += 1;
        self.beyond_half += u64::from(ratio > 0.5);
        self.beyond_one += u64::from(ratio > 1.0);
        self.max = self.max.max(ratio);
    }

    /// Add `other`'s counts and maximum, and empty it.
    fn take_from(&mut self, other: &mut Histogram) {
        for (sum, n) in self.bins.iter_mut().zip(other.bins.iter_mut()) {
            *sum += std::mem::take(n);
        }
        self.count += std::mem::take(&mut other.count);
        self.beyond_half += std::mem::take(&mut other.beyond_half);
        self.beyond_one += std::mem::take(&mut other.beyond_one);
        self.max = self.max.max(std::mem::take(&mut other.max));
    }

    /// The `q` quantile (0..1), linear within its bin (`None` when empty).
    #[allow(clippy::cast_precision_loss)]
    fn quantile(&self, q: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let target = q * self.count as f64;
        let mut below = 0u64;
        for (k, &n) in self.bins.iter().enumerate() {
            if n > 0 && (below + n) as f64 >= target {
                let within = ((target - below as f64) / n as f64).clamp(0.0, 1.0);
                return Some(((k as f64 + within) / BINS_PER_RATIO).min(self.max));
            }
            below += n;
        }
        Some(self.max)
    }

    #[allow(clippy::cast_precision_loss)]
    fn set(&self) -> OverlapSet {
        let fraction = |n: u64| (self.count > 0).then(|| n as f64 / self.count as f64);
        OverlapSet {
            contacts_sampled: self.count,
            max_ratio: (self.count > 0).then_some(self.max),
            p99_ratio: self.quantile(0.99),
            fraction_beyond_half_radius: fraction(self.beyond_half),
            fraction_beyond_radius: fraction(self.beyond_one),
        }
    }
}

/// The three histograms of the sampled contacts.
struct Tally {
    all: Histogram,
    pylon: Histogram,
    jam_pairs: Histogram,
}

/// Which contacts go to which histogram: the pylon's wall, and the jam box (lower and
/// upper corner, m) of the particle pairs.
#[derive(Clone, Copy)]
struct Sorting {
    pylon_wall: u8,
    jam: ([f64; 3], [f64; 3]),
}

impl Tally {
    fn new() -> Tally {
        Tally {
            all: Histogram::new(),
            pylon: Histogram::new(),
            jam_pairs: Histogram::new(),
        }
    }

    fn add(&mut self, o: &Overlap, sorting: Sorting) {
        let ratio = f64::from(o.ratio);
        self.all.add(ratio);
        let (lo, hi) = sorting.jam;
        match o.wall {
            Some(w) if w == sorting.pylon_wall => self.pylon.add(ratio),
            Some(_) => {}
            None => {
                let p = o.point.map(f64::from);
                if (0..3).all(|a| p[a] >= lo[a] && p[a] < hi[a]) {
                    self.jam_pairs.add(ratio);
                }
            }
        }
    }

    /// Add `other`'s counts, and empty it.
    fn take_from(&mut self, other: &mut Tally) {
        self.all.take_from(&mut other.all);
        self.pylon.take_from(&mut other.pylon);
        self.jam_pairs.take_from(&mut other.jam_pairs);
    }
}

/// The overlaps of a flow, accumulated step by step.
pub struct OverlapMeter {
    policy: OverlapSpec,
    sorting: Sorting,
    sample_every: u64,
    start_s: f64,
    /// Every sample's contacts.
    total: Tally,
    /// One per thread, for a walk (empty between walks).
    walks: Vec<Tally>,
    window_max: Option<f64>,
    before_max: Option<f64>,
    deep: u64,
    deep_steps: u64,
    window_steps: u64,
}

impl OverlapMeter {
    /// The meter of a flow whose pylon is wall `pylon_wall`, sampled every `sample_every`
    /// steps from `[sensors] start` on.
    #[must_use]
    pub fn new(
        ps: &PylonScene,
        policy: OverlapSpec,
        pylon_wall: usize,
        sample_every: u64,
    ) -> OverlapMeter {
        let (yc, w) = (geometry::center_y(ps), ps.pylon.width);
        let nose = ps.pylon.x;
        OverlapMeter {
            policy,
            sorting: Sorting {
                pylon_wall: u8::try_from(pylon_wall).unwrap_or(u8::MAX),
                jam: (
                    [nose - w, yc - w, 0.0],
                    [nose + geometry::wedge_depth(ps), yc + w, ps.flow.height],
                ),
            },
            sample_every: sample_every.max(1),
            start_s: ps.sensors.start,
            total: Tally::new(),
            walks: Vec::new(),
            window_max: None,
            before_max: None,
            deep: 0,
            deep_steps: 0,
            window_steps: 0,
        }
    }

    /// Take the state after flow step `step` (the priming at step 0), `time_s` s after the
    /// flow start; a sample's walk over the contacts runs on `threads`.
    pub fn after_step(
        &mut self,
        world: &World<'_>,
        params: &Params,
        threads: &Threads,
        step: u64,
        time_s: f64,
    ) {
        let stats = world.last_stats();
        let max = f64::from(stats.max_overlap_ratio);
        let keep = |m: &mut Option<f64>| *m = Some(m.map_or(max, |v: f64| v.max(max)));
        if time_s < self.start_s - 1e-12 {
            keep(&mut self.before_max);
            return;
        }
        keep(&mut self.window_max);
        self.window_steps += 1;
        let inside = u64::from(stats.centres_inside_prisms);
        self.deep += inside;
        self.deep_steps += u64::from(inside > 0);
        if step % self.sample_every != 0 {
            return;
        }
        let ranges = threads.threads().min(sionne_kernel::MAX_CHUNKS);
        if self.walks.len() != ranges {
            self.walks = (0..ranges).map(|_| Tally::new()).collect();
        }
        let sorting = self.sorting;
        world.for_each_overlap(threads, params, &mut self.walks, &|t: &mut Tally, o| {
            t.add(o, sorting);
        });
        for walk in &mut self.walks {
            self.total.take_from(walk);
        }
    }

    /// The summary's `overlap` object.
    #[must_use]
    pub fn report(&self) -> OverlapReport {
        let all = self.total.all.set();
        OverlapReport {
            policy: self.policy.name().to_owned(),
            max_ratio: self.window_max,
            p99_ratio: all.p99_ratio,
            fraction_beyond_half_radius: all.fraction_beyond_half_radius,
            fraction_beyond_radius: all.fraction_beyond_radius,
            contacts_sampled: all.contacts_sampled,
            pylon_deep_penetrations: self.deep,
            steps_with_deep_penetration: self.deep_steps,
            window_steps: self.window_steps,
            pylon: self.total.pylon.set(),
            jam: self.total.jam_pairs.set(),
            before_window_max_ratio: self.before_max,
        }
    }
}

/// The run table's overlap lines.
#[must_use]
pub fn format(o: &OverlapReport) -> String {
    let r = |x: Option<f64>| x.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.3}"));
    let pc = |x: Option<f64>| x.map_or_else(|| "n/a".to_owned(), |v| format!("{:.3} %", 100.0 * v));
    let set = |name: &str, s: &OverlapSet| {
        format!(
            "{name}: p99 {} R, max {} R, beyond 0.5 R {}, beyond 1 R {} ({} contacts)",
            r(s.p99_ratio),
            r(s.max_ratio),
            pc(s.fraction_beyond_half_radius),
            pc(s.fraction_beyond_radius),
            s.contacts_sampled
        )
    };
    format!(
        "  overlap ({}), window: max {} R (every step), p99 {} R, beyond 0.5 R {}, beyond 1 R {} \
         ({} contacts sampled); before the window: max {} R\n  overlap {}\n  overlap {}\n  \
         centres inside the pylon: {} (summed over steps), in {} of {} steps\n",
        o.policy,
        r(o.max_ratio),
        r(o.p99_ratio),
        pc(o.fraction_beyond_half_radius),
        pc(o.fraction_beyond_radius),
        o.contacts_sampled,
        r(o.before_window_max_ratio),
        set("at the pylon", &o.pylon),
        set("in the jam", &o.jam),
        o.pylon_deep_penetrations,
        o.steps_with_deep_penetration,
        o.window_steps
    )
}

#[cfg(test)]
mod tests {
    use super::Histogram;
    use crate::scene::OverlapSpec;
    use crate::scene_file;

    #[test]
    fn pylon_scenes_measure_and_plain_scenes_stop_unless_told() {
        assert_eq!(
            scene_file::load("mini-plug").unwrap().scene().run.overlap,
            OverlapSpec::Measure
        );
        assert_eq!(
            scene_file::load("bed-small").unwrap().scene().run.overlap,
            OverlapSpec::Stop
        );
        let text = include_str!("../../scenes/mini-plug.toml");
        let stop = text.replace("[run]\n", "[run]\noverlap = \"stop\"\n");
        let s = scene_file::parse(&stop, "t.toml", std::path::Path::new(".")).unwrap();
        assert_eq!(s.scene().run.overlap, OverlapSpec::Stop);
        let bad = text.replace("[run]\n", "[run]\noverlap = \"ignore\"\n");
        let e = scene_file::parse(&bad, "t.toml", std::path::Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("[run] overlap") && e.contains("\"measure\""),
            "{e}"
        );
    }

    #[test]
    fn the_histogram_reads_the_percentile_and_the_fractions() {
        let mut h = Histogram::new();
        // 0.001, 0.002, …, 1.000: p99 = 0.990, 500 beyond 0.5, none beyond 1.
        for k in 1..=1000 {
            h.add(f64::from(k) * 1e-3);
        }
        let s = h.set();
        let p99 = s.p99_ratio.unwrap();
        assert!((p99 - 0.990).abs() < 1e-3, "{p99}");
        assert_eq!(s.fraction_beyond_half_radius, Some(0.5));
        assert_eq!(s.fraction_beyond_radius, Some(0.0));
        assert_eq!(s.max_ratio, Some(1.0));
        h.add(3.0);
        assert_eq!(h.set().max_ratio, Some(3.0));
        assert!(Histogram::new().set().p99_ratio.is_none());
    }
}
