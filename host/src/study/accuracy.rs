//! Speed against accuracy (`kind = "accuracy"`): every case against a reference case.
//!
//! - **Reference**: the usable case labelled `reference` (case-insensitive) if there is
//!   one; else the usable case with the smallest time-step ratio (dt/dt_crit), then the
//!   most precise build (f64 before f32 before f32-approx), then the most particles, then
//!   the first listed.
//! - **Error** of a case: the relative RMS difference of its cell pressure means from the
//!   reference's, over the heights both have: √(Σ(p_k − p_ref,k)²/Σ p_ref,k²).
//!   Also reported: the relative difference of the depth-averaged probe velocity and of the
//!   bulk density.
//! - **Cost**: the stepping loop's wall time `wall_s` (s), and the particles.
//! - **Pareto front**: the cases no other case beats on both cost and error (a case
//!   dominates another when it is no worse on both and better on one).
//! - **Noise** of the reference: its own statistical error in the same measure,
//!   √(Σ SE_k²/Σ p_ref,k²) with SE_k the standard error of its cell means (see
//!   [`super::analysis`]); errors below it are not resolved.
//! - **On the face load** (when the summaries have it): error |p_face − p_face,ref| /
//!   p_face,ref with its SE √(SE² + SE_ref²)/p_face,ref, resolved when the SE is below
//!   it; the chart then draws these errors. Replicas (cases that differ only in their
//!   seed) are compared by their means ([`super::replicas`]).

use super::analysis::{fmt_num, fmt_sig, Run};
use std::fmt::Write as _;

/// One compared case.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Case id.
    pub id: String,
    /// What the case varied.
    pub label: String,
    /// Wall time, s.
    pub wall_s: f64,
    /// Particles.
    pub particles: Option<u64>,
    /// Relative RMS pressure difference from the reference.
    pub error: f64,
    /// Relative difference of the depth-averaged probe velocity (None without readings).
    pub velocity_diff: Option<f64>,
    /// Relative difference of the bulk density.
    pub density_diff: Option<f64>,
    /// Cell heights compared.
    pub heights: usize,
    /// On the Pareto front.
    pub on_front: bool,
    /// The case's contact modulus E, Pa (None when the scene does not give one).
    pub youngs_modulus_pa: Option<f64>,
    /// |p_face − p_face,ref|/p_face,ref on the face load (None when either has none).
    pub face_error: Option<f64>,
    /// Its SE, √(SE² + SE_ref²)/p_face,ref (None when an SE is missing).
    pub face_error_se: Option<f64>,
}

/// The comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Accuracy {
    /// Case id of the reference.
    pub reference: String,
    /// Why it is the reference.
    pub rule: &'static str,
    /// The reference's wall time, s.
    pub reference_wall_s: Option<f64>,
    /// The reference's relative noise (see the module doc).
    pub noise: Option<f64>,
    /// The reference's face load's relative SE (None without a face load).
    pub face_noise: Option<f64>,
    /// The other usable cases.
    pub points: Vec<Point>,
    /// Cases left out, with the reason.
    pub excluded: Vec<(String, String)>,
}

fn build_rank(build: &str) -> u8 {
    match build {
        "f64" => 0,
        "f32" => 1,
        _ => 2,
    }
}

/// The reference case (an index into `runs`) and the rule that chose it.
#[must_use]
pub fn reference(runs: &[Run]) -> Option<(usize, &'static str)> {
    let usable = || runs.iter().enumerate().filter(|(_, r)| r.usable());
    if let Some((k, _)) = usable().find(|(_, r)| r.label.eq_ignore_ascii_case("reference")) {
        return Some((k, "labelled \"reference\""));
    }
    usable()
        .min_by(|(_, a), (_, b)| {
            let dt = |r: &Run| r.facts.dt_ratio.unwrap_or(f64::INFINITY);
            dt(a)
                .total_cmp(&dt(b))
                .then(build_rank(&a.facts.build).cmp(&build_rank(&b.facts.build)))
                .then(b.particles.cmp(&a.particles))
                .then(a.index.cmp(&b.index))
        })
        .map(|(k, _)| {
            (
                k,
                "the smallest dt/dt_crit, then the most precise build, the most particles, the first listed",
            )
        })
}

/// Which of (cost, error) points are on the Pareto front (minimising both).
#[must_use]
pub fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(c, e)| {
            !points
                .iter()
                .any(|&(c2, e2)| c2 <= c && e2 <= e && (c2 < c || e2 < e))
        })
        .collect()
}

fn relative(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b != 0.0 && a.is_finite() && b.is_finite() => Some((a - b) / b),
        _ => None,
    }
}

/// Compare every usable case with the reference. `None` when no case is usable.
#[must_use]
pub fn compare(runs: &[Run]) -> Option<Accuracy> {
    let (k, rule) = reference(runs)?;
    let r = &runs[k];
    let ref2: f64 = r.heights.iter().map(|h| h.pressure_mean_pa.powi(2)).sum();
    let se2: f64 = r.heights.iter().map(|h| h.standard_error_pa.powi(2)).sum();
    let mut excluded = Vec::new();
    let mut points = Vec::new();
    for (j, c) in runs.iter().enumerate() {
        if j == k {
            continue;
        }
        if !c.usable() {
            excluded.push((
                c.id.clone(),
                format!("status {}, no pressures to compare", c.status.name()),
            ));
            continue;
        }
        let Some(wall) = c.wall_s.filter(|w| *w > 0.0) else {
            excluded.push((c.id.clone(), "no wall time in its summary".to_owned()));
            continue;
        };
        let mut d2 = 0.0;
        let mut p2 = 0.0;
        let mut n = 0;
        for h in &c.heights {
            if let Some(g) = r
                .heights
                .iter()
                .find(|g| (g.height_m - h.height_m).abs() < 1e-6)
            {
                d2 += (h.pressure_mean_pa - g.pressure_mean_pa).powi(2);
                p2 += g.pressure_mean_pa.powi(2);
                n += 1;
            }
        }
        if n == 0 || p2 <= 0.0 {
            excluded.push((
                c.id.clone(),
                "no cell height in common with the reference".to_owned(),
            ));
            continue;
        }
        points.push(Point {
            id: c.id.clone(),
            label: c.label.clone(),
            wall_s: wall,
            particles: c.particles,
            error: (d2 / p2).sqrt(),
            velocity_diff: relative(c.velocity_measured_mps, r.velocity_measured_mps),
            density_diff: relative(c.bulk_density_kg_m3, r.bulk_density_kg_m3),
            heights: n,
            on_front: false,
            youngs_modulus_pa: c.facts.youngs_modulus_pa,
            face_error: match (c.face, r.face) {
                (Some(a), Some(b)) if b.pressure_mean_pa != 0.0 => {
                    Some(((a.pressure_mean_pa - b.pressure_mean_pa) / b.pressure_mean_pa).abs())
                }
                _ => None,
            },
            face_error_se: match (c.face, r.face) {
                (Some(a), Some(b)) if b.pressure_mean_pa != 0.0 => a
                    .pressure_se_pa
                    .zip(b.pressure_se_pa)
                    .map(|(x, y)| x.hypot(y) / b.pressure_mean_pa.abs()),
                _ => None,
            },
        });
    }
    let front = pareto(
        &points
            .iter()
            .map(|p| (p.wall_s, p.error))
            .collect::<Vec<_>>(),
    );
    for (p, f) in points.iter_mut().zip(front) {
        p.on_front = f;
    }
    Some(Accuracy {
        reference: r.id.clone(),
        rule,
        reference_wall_s: r.wall_s,
        noise: (ref2 > 0.0 && se2.is_finite()).then(|| (se2 / ref2).sqrt()),
        face_noise: r.face.and_then(|f| {
            f.pressure_se_pa
                .filter(|_| f.pressure_mean_pa != 0.0)
                .map(|e| e / f.pressure_mean_pa.abs())
        }),
        points,
        excluded,
    })
}

/// The recommendation paragraph, filled from the numbers.
#[must_use]
pub fn recommendation(a: &Accuracy) -> String {
    let mut front: Vec<&Point> = a.points.iter().filter(|p| p.on_front).collect();
    front.sort_by(|x, y| x.wall_s.total_cmp(&y.wall_s));
    let pct = |e: f64| format!("{} %", fmt_sig(100.0 * e, 3));
    let speedup = |p: &Point| {
        a.reference_wall_s
            .filter(|w| *w > 0.0)
            .map_or(String::new(), |w| {
                format!(", {}× faster than the reference", fmt_sig(w / p.wall_s, 3))
            })
    };
    let mut s = String::new();
    if front.is_empty() {
        let _ = write!(s, "No case besides the reference could be compared, so there is nothing to recommend yet.");
        return s;
    }
    let _ = write!(s, "On the Pareto front, from cheapest to dearest: ");
    let items: Vec<String> = front
        .iter()
        .map(|p| {
            format!(
                "{} ({}, error {}, {} s{})",
                p.id,
                p.label,
                pct(p.error),
                fmt_num(p.wall_s),
                speedup(p)
            )
        })
        .collect();
    s.push_str(&items.join("; "));
    s.push_str(". ");
    let noise = a.noise.unwrap_or(0.0);
    if let Some(p) = front.iter().find(|p| p.error <= noise) {
        let _ = write!(
            s,
            "The cheapest setting whose error is within the reference's own noise ({}) is {} ({}): its error \
             is not resolved: at this window length it cannot be told from the reference{}.",
            pct(noise),
            p.id,
            p.label,
            speedup(p)
        );
    } else if let Some(p) = front.iter().find(|p| p.error <= 0.05) {
        let _ = write!(
            s,
            "No case is within the reference's noise ({}); the cheapest within 5 % is {} ({}, error {}{}).",
            pct(noise),
            p.id,
            p.label,
            pct(p.error),
            speedup(p)
        );
    } else {
        let _ = write!(
            s,
            "No case is within 5 % of the reference (noise {}): keep the reference's settings, or lengthen \
             the window before concluding.",
            pct(noise)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::facts::Profile;
    use crate::study::fixture::run;

    #[test]
    fn pareto_front_of_a_crafted_set() {
        // (cost, error)
        let pts = [
            (1.0, 0.30), // front: cheapest
            (2.0, 0.10), // front
            (3.0, 0.10), // dominated by (2, 0.10)
            (2.5, 0.20), // dominated by (2, 0.10)
            (5.0, 0.01), // front
            (6.0, 0.01), // dominated
            (0.5, 0.90), // front
        ];
        assert_eq!(
            pareto(&pts),
            vec![true, true, false, false, true, false, true]
        );
    }

    #[test]
    fn reference_by_label_else_smallest_dt_then_f64() {
        let mut runs = vec![
            run("a", Profile::Plug, 4.0, 0.0, &[(0.5, 100.0)]),
            run("b", Profile::Plug, 4.0, 0.0, &[(0.5, 110.0)]),
            run("c", Profile::Plug, 4.0, 0.0, &[(0.5, 120.0)]),
        ];
        runs[0].facts.dt_ratio = Some(0.2);
        runs[1].facts.dt_ratio = Some(0.05);
        runs[2].facts.dt_ratio = Some(0.05);
        runs[2].facts.build = "f64".into();
        assert_eq!(reference(&runs).unwrap().0, 2);
        runs[0].label = "Reference".into();
        assert_eq!(reference(&runs).unwrap().0, 0);
        for r in &mut runs {
            r.wall_s = Some(1.0);
        }
        let a = compare(&runs).unwrap();
        assert_eq!(a.reference, "a");
        assert!((a.points[0].error - 0.1).abs() < 1e-12);
        assert!((a.points[1].error - 0.2).abs() < 1e-12);
        assert!(recommendation(&a).contains("b ("));
    }
}
