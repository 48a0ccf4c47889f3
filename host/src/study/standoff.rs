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

use super::load::Slab;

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
}
