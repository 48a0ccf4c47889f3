//! Time step against imposed velocity (`kind = "stability"`): each case classified.
//!
//! - **refused**: status `refused` — the run was refused before stepping (e.g. dt above
//!   the stability bound);
//! - **stopped by guard**: status `stopped` — a run-time guard stopped it (the reason is
//!   the summary's `error`);
//! - **implausible** (counted as *wrong but not caught*): status `ok` but a sensor value
//!   was non-finite or missing, the bulk density exceeds the particle density, or the
//!   largest overlap seen exceeds 1 (a centre past its partner's surface);
//! - **baseline**: of the plausible ok runs at the same velocity and cohesion, the one
//!   with the smallest dt/dt_crit (then the first listed);
//! - **stable**: ok, plausible, and agreeing with the baseline in the depth-averaged
//!   pressure p̄, |p̄ − p̄_b| ≤ max(3·√(SE² + SE_b²), 0.25·|p̄_b|), SE the standard errors
//!   of p̄ (see [`super::analysis`]), and in the largest overlap seen,
//!   |δ − δ_b| ≤ 0.10·δ_b; the baseline itself is stable;
//! - **wrong but not caught**: ok but implausible, or outside either agreement.
//!
//! The pressure test alone has little power: p̄'s standard error is tens of percent in a
//! short window. The largest overlap is the step's own error made visible (a contact
//! that overshoots), and it is a low-noise number: in the stability map run here
//! (`recordings/study/stability-plug`, 0.4 s windows) the runs within the default bound
//! (dt ≤ 0.2 dt_crit) differ from their baseline by at most 2.9 %, those up to 1.0 dt_crit
//! by at most 8 %; hence 10 %.

use super::analysis::{fmt_num, fmt_sig, Run};
use super::load::Status;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Relative agreement always accepted between a run and its baseline.
pub const AGREEMENT: f64 = 0.25;
/// Standard errors of the difference always accepted.
pub const SIGMAS: f64 = 3.0;
/// Relative agreement of the largest overlap seen with the baseline's.
pub const OVERLAP_AGREEMENT: f64 = 0.10;

/// The class of a stability case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    /// Ran and agrees with the smallest-dt run.
    Stable,
    /// Stopped by a run-time guard.
    StoppedByGuard,
    /// Refused before stepping.
    Refused,
    /// Ran to the end with numbers that are wrong, and nothing stopped it.
    WrongNotCaught,
}

impl Class {
    /// How the report writes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Class::Stable => "stable",
            Class::StoppedByGuard => "stopped by guard",
            Class::Refused => "refused",
            Class::WrongNotCaught => "wrong but not caught",
        }
    }
}

/// One classified case.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Case id.
    pub id: String,
    /// Imposed velocity, m/s.
    pub velocity_mps: Option<f64>,
    /// Cohesion, Pa.
    pub sigma_coh_pa: Option<f64>,
    /// dt/dt_crit.
    pub dt_ratio: Option<f64>,
    /// The class.
    pub class: Class,
    /// Why (for every class but a plain stable point, which names its baseline).
    pub reason: String,
}

/// Why an ok run's numbers cannot be right, if they cannot.
#[must_use]
pub fn implausible(r: &Run) -> Option<String> {
    if r.non_finite || r.pressure_pa.is_none_or(|p| !p.is_finite()) {
        return Some("non-finite or missing cell pressure".to_owned());
    }
    if let Some(rho) = r.bulk_density_kg_m3 {
        if !rho.is_finite() || rho > r.facts.particle_density_kg_m3 {
            return Some(format!(
                "bulk density {} kg/m³ above the particle density {} kg/m³",
                fmt_num(rho),
                fmt_num(r.facts.particle_density_kg_m3)
            ));
        }
    }
    if let Some(o) = r.max_overlap_ratio {
        if !o.is_finite() || o > 1.0 {
            return Some(format!("largest overlap {} radii (beyond 1)", fmt_num(o)));
        }
    }
    None
}

type Key = (i64, i64);

fn key(r: &Run) -> Option<Key> {
    Some((
        (r.facts.velocity_mps? * 1e6).round() as i64,
        (r.facts.sigma_coh_pa? * 1e3).round() as i64,
    ))
}

/// Classify every run.
#[must_use]
pub fn classify(runs: &[Run]) -> Vec<Point> {
    let mut baseline: BTreeMap<Key, &Run> = BTreeMap::new();
    for r in runs {
        if r.status != Status::Ok || implausible(r).is_some() {
            continue;
        }
        let Some(k) = key(r) else { continue };
        let dt = |r: &Run| r.facts.dt_ratio.unwrap_or(f64::INFINITY);
        match baseline.get(&k) {
            Some(b) if dt(b) <= dt(r) => {}
            _ => {
                baseline.insert(k, r);
            }
        }
    }
    runs.iter()
        .map(|r| {
            let (class, reason) = match r.status {
                Status::Refused => (Class::Refused, r.error.clone().unwrap_or_default()),
                Status::Stopped => (Class::StoppedByGuard, r.error.clone().unwrap_or_default()),
                Status::Ok => match implausible(r) {
                    Some(why) => (Class::WrongNotCaught, why),
                    None => agreement(r, key(r).and_then(|k| baseline.get(&k).copied())),
                },
            };
            Point {
                id: r.id.clone(),
                velocity_mps: r.facts.velocity_mps,
                sigma_coh_pa: r.facts.sigma_coh_pa,
                dt_ratio: r.facts.dt_ratio,
                class,
                reason: super::report::strip_dirs(&reason),
            }
        })
        .collect()
}

fn agreement(r: &Run, base: Option<&Run>) -> (Class, String) {
    let Some(b) = base else {
        return (
            Class::Stable,
            "no velocity or cohesion to compare at".to_owned(),
        );
    };
    if b.id == r.id {
        return (
            Class::Stable,
            "the smallest-dt run here (baseline)".to_owned(),
        );
    }
    let (Some(p), Some(pb)) = (r.pressure_pa, b.pressure_pa) else {
        return (Class::WrongNotCaught, "no pressure".to_owned());
    };
    let se =
        (r.pressure_se_pa.unwrap_or(0.0).powi(2) + b.pressure_se_pa.unwrap_or(0.0).powi(2)).sqrt();
    let tol = (SIGMAS * se).max(AGREEMENT * pb.abs());
    let diff = p - pb;
    let mut text = format!(
        "p̄ = {} Pa vs {} Pa at baseline {} ({} %, tolerance {} Pa)",
        fmt_num(p),
        fmt_num(pb),
        b.id,
        signed_percent(diff / pb),
        fmt_num(tol)
    );
    let mut agrees = diff.abs() <= tol;
    if let (Some(o), Some(ob)) = (r.max_overlap_ratio, b.max_overlap_ratio) {
        let rel = (o - ob) / ob;
        let _ = write!(
            text,
            "; largest overlap {} R vs {} R ({} %, tolerance {} %)",
            fmt_sig(o, 3),
            fmt_sig(ob, 3),
            signed_percent(rel),
            fmt_num(100.0 * OVERLAP_AGREEMENT)
        );
        agrees &= rel.abs() <= OVERLAP_AGREEMENT;
    }
    if agrees {
        (Class::Stable, text)
    } else {
        (Class::WrongNotCaught, text)
    }
}

/// A ratio as a signed percentage, 3 significant digits.
fn signed_percent(ratio: f64) -> String {
    format!(
        "{}{}",
        if ratio > 0.0 { "+" } else { "" },
        fmt_sig(100.0 * ratio, 3)
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::facts::Profile;
    use crate::study::fixture::run;

    #[test]
    fn classification_of_crafted_cases() {
        let mut runs = vec![
            run("base", Profile::Plug, 4.0, 0.0, &[(0.5, 1000.0)]),
            run("near", Profile::Plug, 4.0, 0.0, &[(0.5, 1200.0)]),
            run("far", Profile::Plug, 4.0, 0.0, &[(0.5, 1400.0)]),
            run("dense", Profile::Plug, 4.0, 0.0, &[(0.5, 1000.0)]),
            run("stop", Profile::Plug, 4.0, 0.0, &[]),
            run("refuse", Profile::Plug, 4.0, 0.0, &[]),
            run("noisy", Profile::Plug, 8.0, 0.0, &[(0.5, 1000.0)]),
            run("noisy2", Profile::Plug, 8.0, 0.0, &[(0.5, 1400.0)]),
            run("overshoot", Profile::Plug, 4.0, 0.0, &[(0.5, 1000.0)]),
        ];
        for (r, dt) in runs
            .iter_mut()
            .zip([0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.05, 0.2, 1.5])
        {
            r.facts.dt_ratio = Some(dt);
        }
        runs[3].bulk_density_kg_m3 = Some(650.0);
        runs[4].status = Status::Stopped;
        runs[4].pressure_pa = None;
        runs[4].error = Some("/tmp/a/scene.toml: overlap 1.2 R".into());
        runs[5].status = Status::Refused;
        runs[5].pressure_pa = None;
        runs[5].error = Some("dt above the bound".into());
        // large standard errors widen the agreement beyond 25 %: 3·√(100² + 100²) = 424 Pa
        runs[6].pressure_se_pa = Some(100.0);
        runs[7].pressure_se_pa = Some(100.0);
        // the largest overlap: within 10 % of the baseline's passes, beyond fails even
        // with the pressure in agreement
        runs[0].max_overlap_ratio = Some(0.30);
        runs[1].max_overlap_ratio = Some(0.32);
        runs[8].max_overlap_ratio = Some(0.34);
        let c = classify(&runs);
        let class: Vec<Class> = c.iter().map(|p| p.class).collect();
        assert_eq!(
            class,
            vec![
                Class::Stable,
                Class::Stable,
                Class::WrongNotCaught,
                Class::WrongNotCaught,
                Class::StoppedByGuard,
                Class::Refused,
                Class::Stable,
                Class::Stable,
                Class::WrongNotCaught,
            ]
        );
        assert!(c[3].reason.contains("bulk density"), "{}", c[3].reason);
        assert!(
            c[8].reason.contains("+13.3 %, tolerance 10 %"),
            "{}",
            c[8].reason
        );
        assert_eq!(c[4].reason, "scene.toml: overlap 1.2 R");
        // an overlap beyond 1 is caught as implausible
        runs[1].max_overlap_ratio = Some(1.3);
        assert_eq!(classify(&runs)[1].class, Class::WrongNotCaught);
    }
}
