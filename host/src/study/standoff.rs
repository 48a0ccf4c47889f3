//! The mobilized domain in front of the pylon and its standoff distance.
//!
//! From a run's `force_profile` (slabs of width w, upstream to downstream, the last one
//! ending at the leading edge; each with the time-averaged median normal contact force of
//! its contacts, [`Slab::force`]) and its `contact_force_median_n` (the median normal
//! contact force of the control volume, N):
//! - the **mobilized domain** at threshold t is the set of slabs contiguous from the
//!   leading edge — starting at the slab that touches it and walking upstream — whose
//!   median force exceeds t × median; it is empty when the slab at the edge does not;
//! - the **standoff distance** is its furthest upstream extent from the leading edge: the
//!   distance from the edge to the upstream face of the furthest slab of the set,
//!   w/2 − x (x the slab centre, negative upstream), m; 0 for an empty domain; when
//!   every slab is in the domain the profile ends first and the standoff is a lower
//!   bound (`whole_profile`).
//!
//! The slab width w is the median spacing of the slab centres (one slab: 2·|x|).
//!
//! Over replicas (cases that differ only in their packing seed, [`super::replicas`]) a
//! group's standoff at a threshold is the mean over its runs with a standoff, with the
//! run-to-run SE (std over the runs / √N, N − 1 in the std). A standoff is a whole number
//! of slabs, so the SE a comparison uses adds the slab quantization:
//! SE = √(SE_run² + w²/12) (w²/12 the variance of a rounding error uniform over one slab;
//! the replicas of a group round the same profile shape, so it does not shrink with N).
//! One run has no run-to-run SE, and then no SE at all. The **changes** compared, at the
//! first threshold: each cohesive group against the cohesionless one at the same profile
//! and velocity, and each group against the one at the next lower velocity at the same
//! profile and cohesion; a change is resolved when |Δ| > √(SE₁² + SE₂²).

use super::analysis::GridKey;
use super::facts::Profile;
use super::load::Slab;
use super::replicas::Spread;
use super::resolution::Verdict;
use std::collections::BTreeMap;

/// The standoff at one threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Standoff {
    /// Threshold, as a multiple of the median force.
    pub threshold: f64,
    /// Standoff distance from the leading edge, m (0: no mobilized domain).
    pub distance_m: f64,
    /// Slabs in the mobilized domain.
    pub slabs: usize,
    /// Whether every slab of the profile is in the domain: the profile ends before the
    /// domain does, so the true standoff is at least `distance_m`.
    pub whole_profile: bool,
    /// The slab width w, m: the standoff is a whole number of slabs.
    pub slab_m: f64,
}

/// The slabs with a centre, ordered upstream to downstream, as (x_m, force);
/// a slab without a force counts as no force.
fn slabs(profile: &[Slab]) -> Vec<(f64, f64)> {
    let mut s: Vec<(f64, f64)> = profile
        .iter()
        .filter_map(|s| {
            let x = Some(s.x_m).filter(|x| x.is_finite())?;
            let f = s.force();
            Some((x, if f.is_finite() { f } else { 0.0 }))
        })
        .collect();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    s
}

/// Slab width, m: the median spacing of the centres, or 2·|x| for one slab.
fn width(s: &[(f64, f64)]) -> f64 {
    let mut gaps: Vec<f64> = s
        .windows(2)
        .map(|w| w[1].0 - w[0].0)
        .filter(|g| *g > 0.0)
        .collect();
    if gaps.is_empty() {
        return s.last().map_or(0.0, |l| 2.0 * l.0.abs());
    }
    gaps.sort_by(f64::total_cmp);
    gaps[gaps.len() / 2]
}

/// The standoff of a force profile at `threshold` × `median` (N). `None` when the
/// profile has no slab or the median is not a positive number.
#[must_use]
pub fn standoff(profile: &[Slab], median_n: f64, threshold: f64) -> Option<Standoff> {
    let s = slabs(profile);
    if s.is_empty() || !(median_n.is_finite() && median_n > 0.0) {
        return None;
    }
    let w = width(&s);
    let level = threshold * median_n;
    let inside: Vec<&(f64, f64)> = s.iter().rev().take_while(|(_, f)| *f > level).collect();
    Some(Standoff {
        threshold,
        distance_m: inside.last().map_or(0.0, |(x, _)| (0.5 * w - x).max(0.0)),
        slabs: inside.len(),
        whole_profile: inside.len() == s.len(),
        slab_m: w,
    })
}

/// The standoff at each threshold (empty when [`standoff`] is `None`).
#[must_use]
pub fn standoffs(profile: &[Slab], median_n: f64, thresholds: &[f64]) -> Vec<Standoff> {
    thresholds
        .iter()
        .filter_map(|&t| standoff(profile, median_n, t))
        .collect()
}

/// A replica group's standoff at one threshold (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupStandoff {
    /// Threshold, as a multiple of the median force.
    pub threshold: f64,
    /// Mean over the runs, m.
    pub mean_m: f64,
    /// Run-to-run SE of the mean, m (None for one run).
    pub run_to_run_se_m: Option<f64>,
    /// The slab width, m (the largest of the runs').
    pub slab_m: f64,
    /// Runs with a standoff.
    pub runs: usize,
    /// Whether a run's whole profile is mobilized: the mean is then a lower bound.
    pub lower_bound: bool,
}

impl GroupStandoff {
    /// The SE a comparison uses, √(SE_run² + w²/12), m (None for one run).
    #[must_use]
    pub fn se_m(&self) -> Option<f64> {
        self.run_to_run_se_m
            .map(|s| (s * s + self.slab_m * self.slab_m / 12.0).sqrt())
    }
}

/// A group's standoff at each threshold from its runs' [`standoffs`] (runs without one
/// left out by the caller; every run at the same thresholds).
#[must_use]
pub fn over_runs(runs: &[&[Standoff]]) -> Vec<GroupStandoff> {
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    (0..first.len())
        .filter_map(|k| {
            let xs: Vec<&Standoff> = runs.iter().filter_map(|r| r.get(k)).collect();
            // to the micrometre: the slab centres are f32 positions, and their last bits are
            // not a run-to-run spread
            let values: Vec<(f64, Option<f64>)> = xs
                .iter()
                .map(|x| ((x.distance_m * 1e6).round() * 1e-6, None))
                .collect();
            let spread = Spread::of(&values)?;
            Some(GroupStandoff {
                threshold: first[k].threshold,
                mean_m: spread.mean,
                run_to_run_se_m: spread.run_to_run_se,
                slab_m: xs.iter().map(|x| x.slab_m).fold(0.0, f64::max),
                runs: xs.len(),
                lower_bound: xs.iter().any(|x| x.whole_profile),
            })
        })
        .collect()
}

/// What a standoff change is measured from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum From {
    /// The cohesionless group at the same profile and velocity.
    Cohesionless,
    /// The group at this lower velocity (m/s), the next one down at the same profile and
    /// cohesion.
    LowerVelocity(f64),
}

/// A change of a group's standoff (first threshold) from another group's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Change {
    /// The group's grid point: its profile, velocity and cohesion.
    pub key: GridKey,
    /// What it is measured from.
    pub from: From,
    /// The group's standoff, m.
    pub standoff_m: f64,
    /// The other group's, m.
    pub from_m: f64,
    /// √(SE₁² + SE₂²), m (None when either group is one run).
    pub se_m: Option<f64>,
    /// Whether either standoff is a lower bound.
    pub lower_bound: bool,
}

impl Change {
    /// Profile.
    #[must_use]
    pub fn profile(&self) -> Profile {
        self.key.0
    }

    /// Depth-averaged imposed velocity, m/s.
    #[must_use]
    pub fn velocity_mps(&self) -> f64 {
        self.key.1 as f64 * 1e-6
    }

    /// Cohesion, Pa.
    #[must_use]
    pub fn sigma_coh_pa(&self) -> f64 {
        self.key.2 as f64 * 1e-3
    }

    /// The change, m, to the micrometre (the means are of whole slabs; what is below is
    /// rounding).
    #[must_use]
    pub fn delta_m(&self) -> f64 {
        ((self.standoff_m - self.from_m) * 1e6).round() * 1e-6
    }

    /// The change against its SE.
    #[must_use]
    pub fn verdict(&self) -> Verdict {
        Verdict {
            effect: self.delta_m(),
            se: self.se_m,
        }
    }
}

/// The changes of the groups' first-threshold standoffs (module docs), keyed by each
/// group's grid point, in grid order: for each point, from σ_coh = 0 (cohesive points)
/// and from the next lower velocity.
#[must_use]
pub fn changes(groups: &BTreeMap<GridKey, GroupStandoff>) -> Vec<Change> {
    let change = |&key: &GridKey, a: &GroupStandoff, b: &GroupStandoff, from| Change {
        key,
        from,
        standoff_m: a.mean_m,
        from_m: b.mean_m,
        se_m: a.se_m().zip(b.se_m()).map(|(x, y)| x.hypot(y)),
        lower_bound: a.lower_bound || b.lower_bound,
    };
    let mut out = Vec::new();
    for (k, a) in groups {
        let (profile, uk, sk) = *k;
        if sk != 0 {
            if let Some(b) = groups.get(&(profile, uk, 0)) {
                out.push(change(k, a, b, From::Cohesionless));
            }
        }
        let lower = groups
            .iter()
            .filter(|((p, u, s), _)| *p == profile && *s == sk && *u < uk)
            .max_by_key(|((_, u, _), _)| *u);
        if let Some((&(_, ul, _), b)) = lower {
            out.push(change(k, a, b, From::LowerVelocity(ul as f64 * 1e-6)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(forces: &[f64]) -> Vec<Slab> {
        // slabs 0.08 m wide, the last ending at the leading edge: centres −0.04, −0.12, …
        let n = forces.len();
        forces
            .iter()
            .enumerate()
            .map(|(k, &f)| Slab {
                x_m: -0.04 - 0.08 * (n - 1 - k) as f64,
                // The median is what counts; a mean far above it changes nothing.
                mean_force_n: 10.0 * f,
                median_force_n: f,
                contacts: 10.0,
            })
            .collect()
    }

    #[test]
    fn standoff_of_a_crafted_profile_at_several_thresholds() {
        // upstream → edge: 1.0, 2.5, 1.2, 1.8, 2.2, 3.5 (median 1.0)
        let p = profile(&[1.0, 2.5, 1.2, 1.8, 2.2, 3.5]);
        let at = |t| standoff(&p, 1.0, t).unwrap();
        // t = 1: every slab down to the 1.0 one exceeds → 5 slabs, 0.40 m
        assert_eq!(at(1.0).slabs, 5);
        assert!(!at(1.0).whole_profile);
        assert!(at(0.5).whole_profile);
        assert!((at(1.0).distance_m - 0.40).abs() < 1e-12);
        // t = 1.5: 3.5, 2.2, 1.8 then 1.2 stops it (2.5 further up is not contiguous)
        assert_eq!(at(1.5).slabs, 3);
        assert!((at(1.5).distance_m - 0.24).abs() < 1e-12);
        // t = 3: the edge slab only
        assert!((at(3.0).distance_m - 0.08).abs() < 1e-12);
        // t = 4: nothing is mobilized
        assert_eq!(at(4.0).distance_m, 0.0);
        assert_eq!(at(4.0).slabs, 0);
        assert_eq!(standoffs(&p, 1.0, &[1.0, 1.5, 3.0, 4.0]).len(), 4);
    }

    #[test]
    fn no_profile_or_no_median_gives_none_and_order_does_not_matter() {
        assert!(standoff(&[], 1.0, 1.0).is_none());
        let mut p = profile(&[2.0, 2.0]);
        assert!(standoff(&p, 0.0, 1.0).is_none());
        p.reverse();
        assert!((standoff(&p, 1.0, 1.0).unwrap().distance_m - 0.16).abs() < 1e-12);
        let one = [Slab {
            x_m: -0.05,
            mean_force_n: 0.5,
            median_force_n: 5.0,
            contacts: 1.0,
        }];
        assert!((standoff(&one, 1.0, 1.0).unwrap().distance_m - 0.1).abs() < 1e-12);
    }

    #[test]
    fn replicas_give_a_mean_an_se_with_the_slab_and_resolved_changes() {
        // three packings at t = 1 (median 0.5): no slab, 5 slabs, the whole profile of 6
        let runs: Vec<Vec<Standoff>> = [
            [1.0, 1.0, 1.0, 1.0, 1.0, 0.1],
            [0.1, 1.0, 1.0, 1.0, 1.0, 1.0],
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        ]
        .iter()
        .map(|f| standoffs(&profile(f), 0.5, &[1.0]))
        .collect();
        let refs: Vec<&[Standoff]> = runs.iter().map(Vec::as_slice).collect();
        let g = over_runs(&refs)[0];
        // distances 0.0 (the edge slab 0.1 < 0.5), 0.40 (5 slabs), 0.48 (whole profile)
        assert_eq!(g.runs, 3);
        assert!(
            (g.mean_m - (0.0 + 0.40 + 0.48) / 3.0).abs() < 1e-12,
            "{g:?}"
        );
        assert!(g.lower_bound);
        let sd = {
            let m = g.mean_m;
            (([0.0f64, 0.40, 0.48]
                .iter()
                .map(|x| (x - m).powi(2))
                .sum::<f64>())
                / 2.0)
                .sqrt()
        };
        assert!((g.run_to_run_se_m.unwrap() - sd / 3f64.sqrt()).abs() < 1e-12);
        let want = (sd * sd / 3.0 + 0.08f64.powi(2) / 12.0).sqrt();
        assert!((g.se_m().unwrap() - want).abs() < 1e-12);
        // one run: no SE
        let one = over_runs(&refs[..1])[0];
        assert_eq!(one.se_m(), None);

        let at = |mean_m: f64, se: f64| GroupStandoff {
            threshold: 1.0,
            mean_m,
            run_to_run_se_m: Some(se),
            slab_m: 0.0,
            runs: 3,
            lower_bound: false,
        };
        let mut groups = BTreeMap::new();
        groups.insert((Profile::Plug, 2_000_000, 0), at(0.72, 0.03));
        groups.insert((Profile::Plug, 2_000_000, 5_000_000), at(0.32, 0.04));
        groups.insert((Profile::Plug, 4_000_000, 0), at(0.70, 0.03));
        groups.insert((Profile::Plug, 8_000_000, 0), at(0.16, 0.0));
        let c = changes(&groups);
        // 2 m/s σ=0: nothing below; 2 m/s 5 kPa: from σ=0; 4 m/s: from 2; 8 m/s: from 4
        assert_eq!(c.len(), 3, "{c:?}");
        assert_eq!(c[0].from, From::Cohesionless);
        assert!((c[0].delta_m() + 0.40).abs() < 1e-12);
        assert!((c[0].se_m.unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(c[1].from, From::LowerVelocity(2.0));
        assert!((c[1].delta_m() + 0.02).abs() < 1e-12);
        assert_eq!(c[2].from, From::LowerVelocity(4.0));
        assert!((c[2].velocity_mps() - 8.0).abs() < 1e-12);
        assert_eq!(c[2].key, (Profile::Plug, 8_000_000, 0));
    }
}
