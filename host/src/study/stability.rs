//! Time step against imposed velocity (`kind = "stability"`): each point classified.
//!
//! A **point** is a case that is not a replica, with its **replicas**: cases labelled
//! `replica` at the same cohesion and dt/dt_crit whose imposed velocity lies within
//! [`REPLICA_VELOCITY`] of the case's (the shipped map changes it by 0.05–0.2 %, which
//! neither the pressure nor the overlap can resolve, but which sends the chaotic flow down
//! another path), and everything else the case sets the same, on the same build. A
//! point is judged by the mean of its runs that ended; their spread is its noise. Replicas
//! that join no case are points of their own, after the cases.
//!
//! - **refused**: a run of the point was refused before stepping (e.g. dt above the
//!   stability bound);
//! - **implausible** (counted as *wrong but not caught*): a run ended `ok` but a sensor
//!   value was non-finite or missing, the bulk density exceeds the particle density, or
//!   the largest overlap seen exceeds 1 (a centre past its partner's surface);
//! - **stopped by guard**: a run-time guard stopped a run of the point (the reason is the
//!   summary's `error`, with how many of the point's runs it stopped), and the runs that
//!   ended, if any, agree as below — if they do not, the point is *wrong but not caught*:
//!   the guard missed those;
//! - **baseline**: of the points at the same velocity and cohesion whose runs all ended
//!   with plausible numbers, the one with the smallest dt/dt_crit (then the first listed);
//! - **stable**: every run ended with plausible numbers, and the point's means agree with
//!   the baseline's: in the depth-averaged pressure p̄, |p̄ − p̄_b| ≤ max(0.25·|p̄_b|,
//!   3·√(v + v_b)), v the variance of a side's mean: s²/n over its n runs (s their sample
//!   standard deviation of p̄) when it has replicas, else the square of its case's
//!   standard error SE (see [`super::analysis`]; conservative, the replicas measure
//!   0.08–0.55 × SE); and in the largest overlap seen, |δ − δ_b| ≤ max(0.10,
//!   3·√(r²/n + r_b²/n_b))·δ_b, r the relative sample standard deviation of δ over a
//!   side's runs (a side of one run borrows the other side's);
//! - **wrong but not caught**: implausible, or outside either agreement.
//!
//! The pressure test alone has little power: p̄'s standard error is tens of percent in a
//! short window. The largest overlap is the step's own error made visible (a contact that
//! overshoots). Where the start impact sets it (cohesionless runs) it is a low-noise number
//! (`recordings/study/stability-plug`: under 1 % over dt 0.05–1.0 dt_crit at each
//! velocity). Where the flow sets it (cohesive runs, bonds breaking and re-forming) it is
//! the peak of one sharp collision at a chaotic moment (at 2 m/s and 15.6 kPa, t =
//! 0.05–0.066 s): one run differs from the next by 2.5 % (dt 0.05) to 9 % (dt 1.0 dt_crit),
//! as much as the step's own effect, so a single run cannot be judged — hence replicas.
//! Replicas at a slightly different step do not measure that noise: at dt 0.052–0.065 the
//! runs stay on the 0.05 run's path through that collision (spread 1.9 %, against 2.5 %
//! from the velocity), and neither does another neighbour skin (the settled packing
//! depends on it, and another packing moves even the start impact's overlap by 15–25 %).

use super::analysis::{fmt_num, fmt_sig, Run};
use super::facts::VELOCITY_PARAM;
use super::load::Status;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Relative agreement of p̄ always accepted between a point and its baseline.
pub const AGREEMENT: f64 = 0.25;
/// Standard errors of the difference always accepted.
pub const SIGMAS: f64 = 3.0;
/// Relative agreement of the largest overlap seen with the baseline's.
pub const OVERLAP_AGREEMENT: f64 = 0.10;

/// The class of a stability case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    /// Ran, and its runs' means agree with the baseline point's.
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

/// One classified point of the map: a case that is not a replica, with its replicas.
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
    /// Runs of the point: the case and the replicas that joined it.
    pub runs: usize,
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

/// The label that makes a case a replica of the case at the same cohesion and step.
pub const REPLICA_LABEL: &str = "replica";

/// How far (relative) a replica's imposed velocity may lie from its case's.
pub const REPLICA_VELOCITY: f64 = 0.01;

/// Whether a run is a replica (labelled [`REPLICA_LABEL`]).
#[must_use]
pub fn is_replica(r: &Run) -> bool {
    r.label == REPLICA_LABEL
}

/// Velocity, cohesion and step of a case, as integers (µm/s, mPa, 1e-9 dt_crit).
type Key = (i64, i64, i64);

fn key(r: &Run) -> Option<Key> {
    Some((
        (r.facts.velocity_mps? * 1e6).round() as i64,
        (r.facts.sigma_coh_pa? * 1e3).round() as i64,
        (r.facts.dt_ratio? * 1e9).round() as i64,
    ))
}

/// Whether `r` sets everything `head` sets, with the same values, but the imposed
/// velocity, and ran on the same build.
fn same_but_velocity(r: &Run, head: &Run) -> bool {
    fn others(run: &Run) -> impl Iterator<Item = (&String, &serde_json::Value)> {
        run.params
            .iter()
            .filter(|(k, _)| k.as_str() != VELOCITY_PARAM)
    }
    r.facts.build == head.facts.build && others(r).eq(others(head))
}

/// The case (key) a replica joins: the same cohesion and step, the nearest imposed
/// velocity, within [`REPLICA_VELOCITY`] of the case's, and every other setting the same.
fn head_of<'a>(r: &Run, heads: impl Iterator<Item = (&'a Key, &'a Run)>) -> Option<Key> {
    let (u, sigma, dt) = key(r)?;
    let distance = |k: &Key| (k.0 - u).abs() as f64;
    heads
        .filter(|(k, head)| {
            k.1 == sigma
                && k.2 == dt
                && distance(k) <= REPLICA_VELOCITY * k.0.abs() as f64
                && same_but_velocity(r, head)
        })
        .map(|(k, _)| *k)
        .min_by(|a, b| distance(a).total_cmp(&distance(b)))
}

/// A point's runs: the case that is not a replica first, then its replicas.
struct Group<'a> {
    members: Vec<&'a Run>,
}

/// Mean and sample standard deviation (n − 1) of one quantity over a point's runs.
#[derive(Clone, Copy, Debug)]
struct Sample {
    /// Runs with the quantity.
    n: usize,
    /// Their mean.
    mean: f64,
    /// Their sample standard deviation (0 for one run).
    spread: f64,
}

impl Sample {
    fn of(xs: &[f64]) -> Option<Sample> {
        if xs.is_empty() {
            return None;
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let spread = if xs.len() < 2 {
            0.0
        } else {
            (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        };
        Some(Sample {
            n: xs.len(),
            mean,
            spread,
        })
    }

    /// The spread over the mean (0 for a zero mean).
    fn relative_spread(&self) -> f64 {
        if self.mean == 0.0 {
            0.0
        } else {
            self.spread / self.mean.abs()
        }
    }

    /// Three standard errors of the difference of this mean of a relative quantity from
    /// `base`'s. A side of one run borrows the other side's spread (its own noise cannot be
    /// measured); with one run on each side it is 0.
    fn relative_noise(&self, base: &Sample) -> f64 {
        let a = (self.n >= 2).then(|| self.relative_spread());
        let b = (base.n >= 2).then(|| base.relative_spread());
        let own = a.or(b).unwrap_or(0.0);
        let theirs = b.or(a).unwrap_or(0.0);
        SIGMAS * (own * own / self.n as f64 + theirs * theirs / base.n as f64).sqrt()
    }
}

impl Group<'_> {
    /// The case that is not a replica (or a replica that joined none).
    fn head(&self) -> &Run {
        self.members[0]
    }

    /// One quantity over the point's runs.
    fn sample(&self, of: impl Fn(&Run) -> Option<f64>) -> Option<Sample> {
        Sample::of(&self.ended().filter_map(of).collect::<Vec<_>>())
    }

    fn pressure(&self) -> Option<Sample> {
        self.sample(|r| r.pressure_pa)
    }

    fn overlap(&self) -> Option<Sample> {
        self.sample(|r| r.max_overlap_ratio)
    }

    /// The runs that ran to the end.
    fn ended(&self) -> impl Iterator<Item = &Run> {
        self.members
            .iter()
            .copied()
            .filter(|r| r.status == Status::Ok)
    }

    /// " (k of n runs)" for a point of more than one run.
    fn of(&self, k: usize) -> String {
        if self.members.len() > 1 {
            format!(" ({k} of {} runs)", self.members.len())
        } else {
            String::new()
        }
    }

    /// The first message of the runs with `status`, with how many they are; None when
    /// there are none.
    fn first_with(&self, status: Status) -> Option<String> {
        let hit: Vec<&&Run> = self.members.iter().filter(|r| r.status == status).collect();
        let first = hit.first()?;
        Some(format!(
            "{}{}",
            first.error.clone().unwrap_or_default(),
            self.of(hit.len())
        ))
    }

    /// The class when the runs' own outcomes decide it: any refused; any that ended with
    /// implausible numbers; every one stopped by a guard. None when runs ended with
    /// plausible numbers and are to be compared (some may have been stopped).
    fn outcome(&self) -> Option<(Class, String)> {
        if let Some(why) = self.first_with(Status::Refused) {
            return Some((Class::Refused, why));
        }
        let wrong: Vec<String> = self.ended().filter_map(implausible).collect();
        if let Some(why) = wrong.first() {
            return Some((
                Class::WrongNotCaught,
                format!("{why}{}", self.of(wrong.len())),
            ));
        }
        if self.ended().next().is_none() {
            let why = self.first_with(Status::Stopped).unwrap_or_default();
            return Some((Class::StoppedByGuard, why));
        }
        None
    }
}

fn groups(runs: &[Run]) -> Vec<Group<'_>> {
    let mut heads: BTreeMap<Key, usize> = BTreeMap::new();
    let mut out: Vec<Group<'_>> = Vec::new();
    let mut orphans = Vec::new();
    for r in runs {
        if is_replica(r) {
            orphans.push(r);
            continue;
        }
        if let Some(k) = key(r) {
            heads.entry(k).or_insert(out.len());
        }
        out.push(Group { members: vec![r] });
    }
    for r in orphans {
        let candidates = heads.iter().map(|(k, &g)| (k, out[g].head()));
        match head_of(r, candidates) {
            Some(k) => out[heads[&k]].members.push(r),
            // A replica with no case to join is a point of its own.
            None => out.push(Group { members: vec![r] }),
        }
    }
    out
}

/// Classify every point: each case that is not a replica, judged with its replicas.
#[must_use]
pub fn classify(runs: &[Run]) -> Vec<Point> {
    let groups = groups(runs);
    // What the runs' own outcomes decide, and the guard's message when some were stopped.
    let decided: Vec<_> = groups
        .iter()
        .map(|g| (g.outcome(), g.first_with(Status::Stopped)))
        .collect();
    // The baseline of each velocity and cohesion: the point with the smallest step whose
    // runs all ended with plausible numbers (the first listed on a tie).
    let dt = |g: &Group<'_>| g.head().facts.dt_ratio.unwrap_or(f64::INFINITY);
    let mut baseline: BTreeMap<(i64, i64), usize> = BTreeMap::new();
    for (i, (g, d)) in groups.iter().zip(&decided).enumerate() {
        let Some((u, sigma, _)) = key(g.head()) else {
            continue;
        };
        if d.0.is_some() || d.1.is_some() {
            continue;
        }
        match baseline.get(&(u, sigma)) {
            Some(&b) if dt(&groups[b]) <= dt(g) => {}
            _ => {
                baseline.insert((u, sigma), i);
            }
        }
    }
    groups
        .iter()
        .zip(decided)
        .map(|(g, (outcome, stopped))| {
            let base = key(g.head())
                .and_then(|(u, sigma, _)| baseline.get(&(u, sigma)))
                .map(|&b| &groups[b]);
            let (class, reason) = outcome.unwrap_or_else(|| {
                let (class, text) = agreement(g, base);
                match stopped {
                    None => (class, text),
                    // The guard caught some runs; the others are judged as they ended.
                    Some(why) => (
                        if class == Class::WrongNotCaught {
                            class
                        } else {
                            Class::StoppedByGuard
                        },
                        format!("{why}; the runs that ended: {text}"),
                    ),
                }
            });
            let r = g.head();
            Point {
                id: r.id.clone(),
                velocity_mps: r.facts.velocity_mps,
                sigma_coh_pa: r.facts.sigma_coh_pa,
                dt_ratio: r.facts.dt_ratio,
                runs: g.members.len(),
                class,
                reason: super::report::strip_dirs(&reason),
            }
        })
        .collect()
}

fn agreement(g: &Group<'_>, base: Option<&Group<'_>>) -> (Class, String) {
    let Some(base) = base else {
        return (
            Class::Stable,
            "no velocity or cohesion to compare at".to_owned(),
        );
    };
    let runs = |g: &Group<'_>| match g.ended().count() {
        1 => String::new(),
        n => format!(", mean of {n} runs"),
    };
    if std::ptr::eq(g.head(), base.head()) {
        return (
            Class::Stable,
            format!("the smallest-dt point here (baseline{})", runs(g)),
        );
    }
    let (Some(p), Some(pb)) = (g.pressure(), base.pressure()) else {
        return (Class::WrongNotCaught, "no pressure".to_owned());
    };
    // The variance of each side's mean p̄: from its runs' spread when it has replicas,
    // else its standard error (conservative: the measured spread is 0.08–0.55 × SE).
    let variance = |g: &Group<'_>, s: &Sample| {
        if s.n >= 2 {
            s.spread * s.spread / s.n as f64
        } else {
            g.ended()
                .find_map(|r| r.pressure_se_pa)
                .unwrap_or(0.0)
                .powi(2)
        }
    };
    let tol =
        (SIGMAS * (variance(g, &p) + variance(base, &pb)).sqrt()).max(AGREEMENT * pb.mean.abs());
    let diff = p.mean - pb.mean;
    let mut text = format!(
        "p̄ = {} Pa{} vs {} Pa at baseline {}{} ({} %, tolerance {} Pa)",
        fmt_num(p.mean),
        runs(g),
        fmt_num(pb.mean),
        base.head().id,
        runs(base),
        signed_percent(diff / pb.mean),
        fmt_num(tol)
    );
    let mut agrees = diff.abs() <= tol;
    if let (Some(o), Some(ob)) = (g.overlap(), base.overlap().filter(|o| o.mean > 0.0)) {
        let rel = (o.mean - ob.mean) / ob.mean;
        let tol = OVERLAP_AGREEMENT.max(o.relative_noise(&ob));
        let _ = write!(
            text,
            "; largest overlap {} R vs {} R ({} %, tolerance {} %",
            fmt_sig(o.mean, 3),
            fmt_sig(ob.mean, 3),
            signed_percent(rel),
            fmt_sig(100.0 * tol, 3)
        );
        if o.n > 1 {
            let _ = write!(
                text,
                ", run-to-run spread {} % here, {} % at the baseline",
                fmt_sig(100.0 * o.relative_spread(), 3),
                fmt_sig(100.0 * ob.relative_spread(), 3)
            );
        } else if ob.n > 1 {
            let _ = write!(
                text,
                ", one run here: the baseline's run-to-run spread {} % for both",
                fmt_sig(100.0 * ob.relative_spread(), 3)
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
    if !ratio.is_finite() {
        return "n/a".to_owned();
    }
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

    /// Replicas (same step and cohesion, the velocity changed by 0.1 %) make a point the
    /// mean of its runs and measure its noise. The baseline's overlaps 0.50, 0.44, 0.56
    /// have a relative sample standard deviation of 12 %: a single run is judged within
    /// 3·12 %·√(1 + 1/3) = 41.6 %; a point with replicas of its own within three standard
    /// errors of the difference of the two means.
    #[test]
    fn replicas_make_a_point_a_mean_with_its_own_noise() {
        let cases = [
            ("base", 2.0, 0.05, 0.50, ""),
            ("base-r1", 2.002, 0.05, 0.44, REPLICA_LABEL),
            ("base-r2", 1.998, 0.05, 0.56, REPLICA_LABEL),
            ("within", 2.0, 0.2, 0.40, ""),
            ("beyond", 2.0, 0.4, 0.28, ""),
            ("tight", 2.0, 0.1, 0.38, ""),
            ("tight-r1", 2.001, 0.1, 0.38, REPLICA_LABEL),
            ("tight-r2", 1.999, 0.1, 0.38, REPLICA_LABEL),
            ("mixed", 2.0, 0.7, 0.50, ""),
            ("mixed-r1", 2.002, 0.7, 0.50, REPLICA_LABEL),
            ("mixed-wrong", 2.0, 1.0, 0.20, ""),
            ("mixed-wrong-r1", 2.002, 1.0, 0.50, REPLICA_LABEL),
            ("far-r", 2.1, 0.2, 0.50, REPLICA_LABEL),
            ("other-r", 2.001, 0.05, 0.90, REPLICA_LABEL),
        ];
        let mut runs: Vec<Run> = cases
            .iter()
            .map(|(id, u, dt, overlap, label)| {
                let mut r = run(id, Profile::Plug, *u, 15600.0, &[(0.5, 1000.0)]);
                r.facts.dt_ratio = Some(*dt);
                r.max_overlap_ratio = Some(*overlap);
                r.label = (*label).into();
                r
            })
            .collect();
        // It sets another friction coefficient: not a replica of "base".
        runs[13].params.insert("contact.mu".into(), 0.3.into());
        for k in [9, 11] {
            runs[k].status = Status::Stopped;
            runs[k].error = Some("overlap 1.0 R".into());
        }
        let c = classify(&runs);
        let got: Vec<(&str, usize, Class)> =
            c.iter().map(|p| (p.id.as_str(), p.runs, p.class)).collect();
        assert_eq!(
            got,
            vec![
                ("base", 3, Class::Stable),
                ("within", 1, Class::Stable),
                ("beyond", 1, Class::WrongNotCaught),
                ("tight", 3, Class::WrongNotCaught),
                // one run stopped, the other agrees
                ("mixed", 2, Class::StoppedByGuard),
                // one run stopped, the other ended wrong: not caught
                ("mixed-wrong", 2, Class::WrongNotCaught),
                // 5 % from the nearest case: a point of its own
                ("far-r", 1, Class::Stable),
                // another setting besides the velocity: a point of its own
                ("other-r", 1, Class::Stable),
            ]
        );
        assert!(c[0].reason.contains("mean of 3 runs"), "{}", c[0].reason);
        assert!(
            c[1].reason.contains(
                "-20 %, tolerance 41.6 %, one run here: the baseline's run-to-run spread 12 % for both"
            ),
            "{}",
            c[1].reason
        );
        // Its own three runs agree exactly, so the difference's noise is the baseline's
        // alone: 3·12 %/√3 = 20.8 %, and −24 % is outside.
        assert!(
            c[3].reason.contains("-24 %, tolerance 20.8 %"),
            "{}",
            c[3].reason
        );
        assert!(
            c[4].reason
                .starts_with("overlap 1.0 R (1 of 2 runs); the runs that ended: p̄ = 1000 Pa"),
            "{}",
            c[4].reason
        );
        // Without its own replicas "tight" is one run, judged within the baseline's
        // borrowed spread (41.6 %): −24 % passes.
        let untight: Vec<Run> = runs
            .iter()
            .filter(|r| !r.id.starts_with("tight-"))
            .cloned()
            .collect();
        assert_eq!(classify(&untight)[3].class, Class::Stable);
        // Without any replicas the single runs are judged against the 10 % floor.
        let alone: Vec<Run> = runs
            .iter()
            .filter(|r| r.label.is_empty())
            .cloned()
            .collect();
        assert_eq!(classify(&alone)[1].class, Class::WrongNotCaught);
    }
}
