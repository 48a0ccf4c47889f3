//! The reference study's own definitions of a run's numbers, beside the project's (see
//! `SCENES.md`, "How the study defines its numbers"): representative values at mid-flow
//! depth and its Froude number with the mid-flow depth.
//!
//! - **v**: the depth-averaged imposed velocity (plug: U; linear shear u(z) = 2v·z/h: v,
//!   half the surface velocity), m/s (the summary's, which reads an older shear
//!   summary's surface value as its half);
//! - **Fr** = v/√(g·h/2);
//! - **p at mid-depth**: the cells' window-mean pressure profile interpolated linearly at
//!   h/2 (the nearest cell's value when h/2 is outside the cells), Pa, with its SE from
//!   the two cells' SE (√(w₁²·SE₁² + w₂²·SE₂²), w the interpolation weights);
//! - **velocity at the pylon at mid-depth**: the probes' profile interpolated the same way;
//! - **σzz at mid-depth** and **Bo** = σ_coh/σzz_mid;
//! - **peak to median** of the contact force: the peak of the streamwise profile of the
//!   slab-mean force over the window-mean median.
//!
//! Where the summary has the study's values (its `reference` object; an older summary is
//! given one when it is read) they are taken from there; otherwise they are computed here
//! from the summary's cells, probes and force profile by the same rules ([`Source`] says
//! which). The SE of p at mid-depth is always computed here (the summary has none).

use super::analysis::Height;
use super::facts::Facts;
use super::load::StudyReference;

/// Where a run's study-defined numbers come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The summary's `reference` object.
    Summary,
    /// Computed by the report from the summary's cells, probes and force profile (a
    /// summary from before `reference` existed).
    Report,
}

/// A run's numbers by the study's definitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyValues {
    /// Depth-averaged imposed velocity v, m/s.
    pub velocity_mps: f64,
    /// Fr = v/√(g·h/2).
    pub froude: f64,
    /// Cell pressure interpolated at h/2, Pa (None without cells).
    pub pressure_mid_pa: Option<f64>,
    /// Its standard error, Pa (None when a cell has none).
    pub pressure_mid_se_pa: Option<f64>,
    /// Probe velocity interpolated at h/2, m/s.
    pub velocity_mid_mps: Option<f64>,
    /// Bo = σ_coh/σzz_mid.
    pub bond_number: Option<f64>,
    /// Peak of the slab-mean force profile over the window-mean median force.
    pub peak_to_median: Option<f64>,
    /// Where they come from.
    pub source: Source,
}

/// The linear interpolation of `(z, value, se)` points (ascending z) at `z`: the value and
/// the SE from the two neighbours' SE; the nearest point outside their range. None without
/// points.
#[must_use]
pub fn interpolate(points: &[(f64, f64, f64)], z: f64) -> Option<(f64, f64)> {
    let first = points.first()?;
    let last = points.last()?;
    if z <= first.0 {
        return Some((first.1, first.2));
    }
    if z >= last.0 {
        return Some((last.1, last.2));
    }
    let k = points.windows(2).position(|w| w[0].0 <= z && z <= w[1].0)?;
    let (a, b) = (points[k], points[k + 1]);
    let span = b.0 - a.0;
    let wb = if span > 0.0 { (z - a.0) / span } else { 0.0 };
    let wa = 1.0 - wb;
    Some((wa * a.1 + wb * b.1, (wa * a.2).hypot(wb * b.2)))
}

/// The study's numbers of a run with `facts`, the summary's `reference` (if any), cells
/// `heights`, σzz at mid-depth `sigma_zz_pa` (Pa), peak of the slab-mean force profile
/// `slab_peak_n` and median `median_n` (N); None without a velocity or a flow height.
#[must_use]
pub fn derive(
    facts: &Facts,
    reference: Option<&StudyReference>,
    heights: &[Height],
    sigma_zz_pa: Option<f64>,
    slab_peak_n: Option<f64>,
    median_n: Option<f64>,
) -> Option<StudyValues> {
    let (v, h) = (facts.velocity_mps?, facts.flow_height_m?);
    let mid = 0.5 * h;
    let cells: Vec<(f64, f64, f64)> = heights
        .iter()
        .map(|c| (c.height_m, c.pressure_mean_pa, c.standard_error_pa))
        .collect();
    let probes: Vec<(f64, f64, f64)> = heights
        .iter()
        .filter(|c| c.velocity_mean_mps.is_finite())
        .map(|c| (c.height_m, c.velocity_mean_mps, 0.0))
        .collect();
    let p = interpolate(&cells, mid);
    let mine = StudyValues {
        velocity_mps: v,
        froude: v / (facts.gravity_mps2 * mid).sqrt(),
        pressure_mid_pa: p.map(|p| p.0),
        pressure_mid_se_pa: p.map(|p| p.1).filter(|e| e.is_finite()),
        velocity_mid_mps: interpolate(&probes, mid).map(|p| p.0),
        bond_number: match (facts.sigma_coh_pa, sigma_zz_pa) {
            (Some(s), Some(zz)) if zz > 0.0 => Some(s / zz),
            _ => None,
        },
        peak_to_median: match (slab_peak_n, median_n) {
            (Some(p), Some(m)) if m > 0.0 => Some(p / m),
            _ => None,
        },
        source: Source::Report,
    };
    Some(match reference {
        Some(r) => StudyValues {
            froude: r.froude,
            pressure_mid_pa: r.pressure_mid_pa,
            // the SE of the summary's value, when it is this rule's value
            pressure_mid_se_pa: mine
                .pressure_mid_se_pa
                .filter(|_| r.pressure_mid_pa.is_some()),
            velocity_mid_mps: r.velocity_mid_mps,
            bond_number: r.bond_number,
            peak_to_median: r.contact_force_peak_to_median,
            source: Source::Summary,
            ..mine
        },
        None => mine,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::facts::Profile;
    use crate::study::fixture::run;

    #[test]
    fn the_studys_froude_numbers_of_scenes_md() {
        // plug 2, 3, 4 m/s at h = 4 m: 0.45, 0.68, 0.90; shear 40 m/s depth-averaged at h = 2.5 m: 11.4
        let mut r = run("a", Profile::Plug, 2.0, 0.0, &[(0.5, 1.0)]);
        r.facts.flow_height_m = Some(4.0);
        let fr = |r: &crate::study::analysis::Run, reference: Option<&StudyReference>| {
            derive(&r.facts, reference, &r.heights, None, None, None)
                .unwrap()
                .froude
        };
        for (u, want) in [(2.0, 0.4515), (3.0, 0.6773), (4.0, 0.9031)] {
            r.facts.velocity_mps = Some(u);
            assert!((fr(&r, None) - want).abs() < 1e-3, "{u}: {}", fr(&r, None));
        }
        let mut s = run("s", Profile::Shear, 40.0, 0.0, &[(0.5, 1.0)]);
        s.facts.flow_height_m = Some(2.5);
        assert!((fr(&s, None) - 11.42).abs() < 1e-2, "{}", fr(&s, None));
    }

    #[test]
    fn mid_depth_pressure_is_interpolated_with_its_error() {
        // cells at 0.5, 1.5 m of a 2 m flow: h/2 = 1 m midway, p = (1000 + 3000)/2
        let mut r = run(
            "a",
            Profile::Plug,
            2.0,
            0.0,
            &[(0.5, 1000.0), (1.5, 3000.0)],
        );
        r.heights[0].standard_error_pa = 30.0;
        r.heights[1].standard_error_pa = 40.0;
        let v = derive(
            &r.facts,
            None,
            &r.heights,
            Some(5000.0),
            Some(9.0),
            Some(3.0),
        )
        .unwrap();
        assert_eq!(v.pressure_mid_pa, Some(2000.0));
        assert!((v.pressure_mid_se_pa.unwrap() - 25.0).abs() < 1e-12);
        assert_eq!(v.peak_to_median, Some(3.0));
        assert_eq!(v.bond_number, Some(0.0));
        assert_eq!(interpolate(&[(1.0, 5.0, 1.0)], 3.0), Some((5.0, 1.0)));
        assert_eq!(interpolate(&[], 3.0), None);
    }
}
