//! Time step against imposed velocity (`kind = "stability"`): each case classified.
//!
//! - **refused**: status `refused` — the run was refused before stepping (e.g. dt above
//!   the stability bound);
//! - **stopped by guard**: status `stopped` — a run-time guard stopped it (the reason is
//!   the summary's `error`);
//! - **implausible** (counted as *wrong but not caught*): status `ok` but a sensor value
//!   was non-finite or missing, the bulk density exceeds the particle density, or the
//!   largest overlap seen exceeds 1 (a centre past its partner's surface);
//! - **baseline**: of the plausible ok runs at the same velocity and cohesion that are
//!   not replicas, the one with the smallest dt/dt_crit (then the first listed): the
//!   reference b. Cases labelled `replica` at that velocity and cohesion join it: run at
//!   a step as converged as b's but not the same (the shipped map: five of 0.052–0.065 against
//!   0.05 dt_crit), their difference from b is the flow's chaotic noise, not a step error;
//! - **stable**: ok, plausible, and agreeing with b in the depth-averaged pressure p̄,
//!   |p̄ − p̄_b| ≤ max(3·√(SE² + SE_b²), 0.25·|p̄_b|, 3·s_p), SE the standard errors of p̄
//!   (see [`super::analysis`]) and s_p the replicas' sample standard deviation of p̄, and
//!   in the largest overlap seen, |δ − δ_b| ≤ max(0.10, 3·s_δ)·δ_b, s_δ the replicas'
//!   relative sample standard deviation of δ (0 without replicas); b is stable, its
//!   replicas are judged like any other run;
//! - **wrong but not caught**: ok but implausible, or outside either agreement.
//!
//! The pressure test alone has little power: p̄'s standard error is tens of percent in a
//! short window. The largest overlap is the step's own error made visible (a contact
//! that overshoots). Where the start impact sets it (cohesionless runs), it is a
//! low-noise number: in `recordings/study/stability-plug` it varies by under 1 % over
//! dt 0.05–1.0 dt_crit at each velocity. Where the flow sets it (cohesive runs, bonds
//! breaking and re-forming) it is the peak of one sharp collision at a chaotic moment (at
//! 2 m/s and 15.6 kPa, t = 0.05–0.066 s): its replicas spread by 1.7–1.9 %. Hence 10 %,
//! widened to three times the measured replica spread where that is larger. (Replicas
//! with another neighbour skin would not do: the settled packing depends on the skin,
//! and another packing moves even the cohesionless start impact's overlap by 15–25 %.)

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

/// The baseline of one velocity and cohesion: its reference run and the spread of it
/// and its replicas.
#[derive(Clone, Copy, Debug)]
struct Baseline<'a> {
    /// The first plausible ok run at the smallest dt/dt_crit that is not a replica.
    reference: &'a Run,
    /// The reference and its plausible ok replicas.
    members: usize,
    /// Their sample standard deviation of p̄, Pa (0 for one run).
    pressure_spread_pa: f64,
    /// Their sample standard deviation of the largest overlap over its mean (0 for one).
    overlap_spread: f64,
}

/// Sample standard deviation (n − 1) and mean; (0, mean) for fewer than two values.
fn spread(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n.max(1.0);
    if xs.len() < 2 {
        return (0.0, mean);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (var.sqrt(), mean)
}

/// The label that makes a case a replica of its velocity and cohesion's baseline.
pub const REPLICA_LABEL: &str = "replica";

fn baselines(runs: &[Run]) -> BTreeMap<Key, Baseline<'_>> {
    let plausible = || {
        runs.iter()
            .filter(|r| r.status == Status::Ok && implausible(r).is_none())
            .filter_map(|r| Some((key(r)?, r)))
    };
    let dt = |r: &Run| r.facts.dt_ratio.unwrap_or(f64::INFINITY);
    let replica = |r: &Run| r.label == REPLICA_LABEL;
    let mut reference: BTreeMap<Key, &Run> = BTreeMap::new();
    for (k, r) in plausible().filter(|(_, r)| !replica(r)) {
        match reference.get(&k) {
            Some(b) if dt(b) <= dt(r) => {}
            _ => {
                reference.insert(k, r);
            }
        }
    }
    reference
        .into_iter()
        .map(|(k, b)| {
            let members: Vec<&Run> = std::iter::once(b)
                .chain(
                    plausible()
                        .filter(|(kr, r)| *kr == k && replica(r))
                        .map(|(_, r)| r),
                )
                .collect();
            let pressures: Vec<f64> = members.iter().filter_map(|r| r.pressure_pa).collect();
            let overlaps: Vec<f64> = members.iter().filter_map(|r| r.max_overlap_ratio).collect();
            let (sp, _) = spread(&pressures);
            let (so, mo) = spread(&overlaps);
            let base = Baseline {
                reference: b,
                members: members.len(),
                pressure_spread_pa: sp,
                overlap_spread: if mo > 0.0 { so / mo } else { 0.0 },
            };
            (k, base)
        })
        .collect()
}

/// Classify every run.
#[must_use]
pub fn classify(runs: &[Run]) -> Vec<Point> {
    let baseline = baselines(runs);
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

fn agreement(r: &Run, base: Option<Baseline<'_>>) -> (Class, String) {
    let Some(base) = base else {
        return (
            Class::Stable,
            "no velocity or cohesion to compare at".to_owned(),
        );
    };
    let b = base.reference;
    let replicas = base.members - 1;
    if b.id == r.id {
        return (
            Class::Stable,
            format!("the smallest-dt run here (baseline, {replicas} replica(s))"),
        );
    }
    let (Some(p), Some(pb)) = (r.pressure_pa, b.pressure_pa) else {
        return (Class::WrongNotCaught, "no pressure".to_owned());
    };
    let se =
        (r.pressure_se_pa.unwrap_or(0.0).powi(2) + b.pressure_se_pa.unwrap_or(0.0).powi(2)).sqrt();
    let tol = (SIGMAS * se)
        .max(AGREEMENT * pb.abs())
        .max(SIGMAS * base.pressure_spread_pa);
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
        let tol = OVERLAP_AGREEMENT.max(SIGMAS * base.overlap_spread);
        let _ = write!(
            text,
            "; largest overlap {} R vs {} R ({} %, tolerance {} %",
            fmt_sig(o, 3),
            fmt_sig(ob, 3),
            signed_percent(rel),
            fmt_sig(100.0 * tol, 3)
        );
        if replicas > 0 {
            let _ = write!(
                text,
                ", replica spread {} % over {} runs",
                fmt_sig(100.0 * base.overlap_spread, 3),
                base.members
            );
        }
        text.push(')');
        agrees &= rel.abs() <= tol;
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

    /// Replicas at the smallest step widen the overlap agreement to three times their
    /// spread: overlaps 0.50, 0.44, 0.56 have a relative sample standard deviation of
    /// 0.06/0.50 = 12 %, so the tolerance is 36 %.
    #[test]
    fn replicas_widen_the_agreement_to_their_noise() {
        let mut runs: Vec<Run> = ["base", "replica", "replica2", "within", "beyond"]
            .iter()
            .map(|id| run(id, Profile::Plug, 2.0, 15600.0, &[(0.5, 1000.0)]))
            .collect();
        for (r, (dt, overlap)) in runs.iter_mut().zip([
            (0.05, 0.50),
            (0.055, 0.44),
            (0.06, 0.56),
            (0.2, 0.40),
            (0.4, 0.30),
        ]) {
            r.facts.dt_ratio = Some(dt);
            r.max_overlap_ratio = Some(overlap);
        }
        runs[1].label = REPLICA_LABEL.into();
        runs[2].label = REPLICA_LABEL.into();
        let c = classify(&runs);
        let class: Vec<Class> = c.iter().map(|p| p.class).collect();
        assert_eq!(
            class,
            vec![
                Class::Stable,
                Class::Stable,
                Class::Stable,
                Class::Stable,
                Class::WrongNotCaught,
            ]
        );
        assert!(c[0].reason.contains("2 replica(s)"), "{}", c[0].reason);
        assert!(
            c[3].reason
                .contains("-20 %, tolerance 36 %, replica spread 12 % over 3 runs"),
            "{}",
            c[3].reason
        );
        // Without the replicas the same run is outside the 10 %.
        let alone = [runs[0].clone(), runs[3].clone()];
        assert_eq!(classify(&alone)[1].class, Class::WrongNotCaught);
    }
}
