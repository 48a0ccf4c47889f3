//! The numbers of a sweep: per run, the pressure decomposition per velocity, the
//! log–log slope of pressure against velocity, the cohesive amplification, the bulk
//! density ranges.
//!
//! Definitions (units in the field docs; the report repeats them):
//! - **cell pressure** p_k: the window mean of pressure cell k (height z_k), Pa;
//! - **depth-averaged pressure** p̄ = (1/K)·Σ_k p_k over the K cells with a finite mean
//!   (the cells are evenly spaced over the flow depth, so this is the depth average
//!   sampled at the cell heights), Pa;
//! - **fluctuation** at a height: std/mean of that cell's pressure samples;
//! - **standard error** of a cell mean: SE_k = std_k/√n_eff, n_eff = clamp(T/τ, 1, n)
//!   with n the samples, T = n/rate the window length and τ = 2·r̄/|u_k| the time a
//!   grain takes to pass its own diameter (the correlation time of the contact forces),
//!   u_k the mean probe velocity at the cell height (the flow slows in front of the
//!   pylon), or the imposed velocity there when the probe has none; SE(p̄) = √(Σ SE_k²)/K;
//! - **decomposition** at velocity U (cells matched by height between a run and the
//!   cohesionless run at the same profile and U): inertial_k = ρ·u(z_k)²/2 with u(z) the
//!   imposed profile (plug: v; shear: 2v·z/h at the cell height) and ρ the measured bulk
//!   density of that cohesionless run (or `--density`); frictional_k = p_k(σ=0) −
//!   inertial_k; cohesive_k = p_k(σ) − p_k(σ=0); each depth-averaged like p̄;
//! - **amplification** p̄(σ)/p̄(σ=0), plotted against Bo/Fr of the cohesive run;
//! - **slope**: the least-squares slope of ln p̄ against ln U over the [`SLOPE_POINTS`]
//!   highest velocities of each profile and cohesion.
//!
//! Several runs at the same profile, U and σ: the one listed first stands for them.

use super::definitions::{self, StudyValues};
use super::facts::{Facts, Profile};
use super::load::{CaseRecord, HalfWindow, Status};
use super::resolution::Verdict;
use super::Notes;
use std::collections::BTreeMap;

/// How many of the highest velocities the log–log slope is fitted over.
pub const SLOPE_POINTS: usize = 3;

/// One sensor height of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Height {
    /// Height above the floor, m.
    pub height_m: f64,
    /// Window mean of the cell pressure, Pa.
    pub pressure_mean_pa: f64,
    /// Standard deviation of the cell pressure samples, Pa (NaN if not reported).
    pub pressure_std_pa: f64,
    /// std/mean of the cell pressure (NaN when the mean is 0 or the std unknown).
    pub fluctuation: f64,
    /// Standard error of the mean, Pa (NaN when unknown).
    pub standard_error_pa: f64,
    /// Effective independent samples behind the mean.
    pub n_eff: f64,
    /// Mean streamwise probe velocity, m/s (NaN when not reported).
    pub velocity_mean_mps: f64,
    /// The imposed profile's velocity at this height, m/s (NaN when unknown).
    pub imposed_velocity_mps: f64,
    /// Mean streamwise velocity of the approach flow at this height, m/s (NaN when not
    /// reported).
    pub approach_velocity_mps: f64,
    /// The cell's mean and its standard error over the window's first and second halves
    /// in time (None in summaries from before they were recorded, or when a half has no
    /// samples).
    pub halves: Option<[HalfCell; 2]>,
}

/// A cell's mean over one half of the window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfCell {
    /// Mean cell pressure over the half, Pa.
    pub pressure_mean_pa: f64,
    /// Its standard error (the rule of the whole window's, with the half's samples), Pa.
    pub standard_error_pa: f64,
}

/// The streamwise load on the pylon's whole upstream face per unit projected area: the
/// low-noise load beside the cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Window mean, Pa.
    pub pressure_mean_pa: f64,
    /// Its batch-means standard error, Pa (None when not reported).
    pub pressure_se_pa: Option<f64>,
}

/// One case, as the tables and charts need it.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Case id.
    pub id: String,
    /// Position in the sweep.
    pub index: usize,
    /// The case's label, or what it varied (`velocity=6 sigma_coh=5000`).
    pub label: String,
    /// How it ended.
    pub status: Status,
    /// The one-line error of a stopped or refused case.
    pub error: Option<String>,
    /// The case's coordinates and scene facts.
    pub facts: Facts,
    /// Froude number U/√(g·h).
    pub froude: Option<f64>,
    /// Bond number σ_coh/σzz.
    pub bond_number: Option<f64>,
    /// Bulk density at mid-depth upstream, kg/m³.
    pub bulk_density_kg_m3: Option<f64>,
    /// σzz at mid-depth upstream, Pa.
    pub sigma_zz_pa: Option<f64>,
    /// Per sensor height with a finite pressure mean, bottom up.
    pub heights: Vec<Height>,
    /// Depth-averaged pressure p̄, Pa (None without cells).
    pub pressure_pa: Option<f64>,
    /// Standard error of p̄, Pa.
    pub pressure_se_pa: Option<f64>,
    /// Depth-averaged probe velocity, m/s.
    pub velocity_measured_mps: Option<f64>,
    /// Median normal contact force in the control volume, N.
    pub force_median_n: Option<f64>,
    /// Peak normal contact force in the control volume, N.
    pub force_peak_n: Option<f64>,
    /// Wall time of the stepping loop, s.
    pub wall_s: Option<f64>,
    /// Particles.
    pub particles: Option<u64>,
    /// Largest overlap over the radius during the flow.
    pub max_overlap_ratio: Option<f64>,
    /// The run's numbers by the reference study's definitions.
    pub study: Option<StudyValues>,
    /// The load on the pylon's whole upstream face (None in summaries without it).
    pub face: Option<Face>,
    /// The summary's within-run SE(p̄), Pa: `pressure_depth_average_se_pa` where the
    /// summary has it, else from the cells' own SEs `pressure_se_pa`, √(Σ SE_k²)/K (None
    /// when a cell has none). Each is the summary's estimate by its `se_rule`: the larger
    /// of the batch-means SE and the autocorrelation one, or batch means alone in
    /// summaries without `se_rule`.
    pub pressure_within_se_pa: Option<f64>,
    /// How the summary's SEs were estimated (`se_rule`; None: batch means alone, in
    /// summaries from before it).
    pub se_rule: Option<String>,
    /// Whether a summary reported non-finite numbers (written as `null`) for sensor values.
    pub non_finite: bool,
    /// What the case sets: dotted scene keys to values (the sweep's `params`).
    pub params: BTreeMap<String, serde_json::Value>,
}

impl Run {
    /// Peak over median contact force.
    #[must_use]
    pub fn peak_over_median(&self) -> Option<f64> {
        match (self.force_peak_n, self.force_median_n) {
            (Some(p), Some(m)) if m > 0.0 => Some(p / m),
            _ => None,
        }
    }

    /// Whether the run ended normally and reported pressures.
    #[must_use]
    pub fn usable(&self) -> bool {
        self.status == Status::Ok && self.pressure_pa.is_some()
    }
}

/// The runs of a sweep, in case order. `labels[k]` says what case k varied.
pub fn runs(
    cases: &[CaseRecord],
    facts: &[Facts],
    labels: &[String],
    notes: &mut Notes,
) -> Vec<Run> {
    let mut missing: BTreeMap<&'static str, usize> = BTreeMap::new();
    let runs = cases
        .iter()
        .zip(facts)
        .zip(labels)
        .map(|((c, f), label)| {
            let s = c.summary.as_ref();
            let p = c.pylon();
            if s.is_some() {
                for (name, absent) in [
                    (
                        "contact_force_median_n",
                        p.and_then(|p| p.contact_force_median_n).is_none(),
                    ),
                    (
                        "contact_force_peak_n",
                        p.and_then(|p| p.contact_force_peak_n).is_none(),
                    ),
                    (
                        "force_profile",
                        p.is_none_or(|p| p.force_profile.is_empty()),
                    ),
                    (
                        "bulk_density_kg_m3",
                        p.and_then(|p| p.bulk_density_kg_m3).is_none(),
                    ),
                    ("bond_number", p.and_then(|p| p.bond_number).is_none()),
                ] {
                    if absent && c.status == Status::Ok {
                        *missing.entry(name).or_default() += 1;
                    }
                }
            }
            let mut non_finite = false;
            let heights: Vec<Height> = p
                .map_or(&[][..], |p| p.sensors.as_slice())
                .iter()
                .filter_map(|sensor| {
                    let (z, Some(p)) = (sensor.height_m, sensor.pressure_mean_pa) else {
                        non_finite = true;
                        return None;
                    };
                    let std = sensor.pressure_std_pa.unwrap_or(f64::NAN);
                    let n = sensor.samples as f64;
                    // the grains' speed at the cell: the probe's (the flow slows in front of
                    // the pylon), else the imposed profile's
                    let imposed = match (f.profile, f.velocity_mps, f.flow_height_m) {
                        (Some(pr), Some(u), Some(h)) => pr.velocity_at(u, h, z),
                        (_, Some(u), _) => u,
                        _ => f64::NAN,
                    };
                    let u = sensor
                        .velocity_mean_mps
                        .filter(|v| v.is_finite() && v.abs() > 0.0)
                        .unwrap_or(imposed);
                    let n_eff = effective_samples(n, f.rate_hz, f.radius_mean_m, u);
                    let half = |w: Option<&HalfWindow>| {
                        let w = w?;
                        let (Some(p), Some(std), n) =
                            (w.pressure_mean_pa, w.pressure_std_pa, w.samples)
                        else {
                            return None;
                        };
                        let n_eff = effective_samples(n as f64, f.rate_hz, f.radius_mean_m, u);
                        (n > 0).then(|| HalfCell {
                            pressure_mean_pa: p,
                            standard_error_pa: std / n_eff.sqrt(),
                        })
                    };
                    let halves = half(sensor.first_half.as_ref())
                        .zip(half(sensor.second_half.as_ref()))
                        .map(|(a, b)| [a, b]);
                    Some(Height {
                        height_m: z,
                        pressure_mean_pa: p,
                        pressure_std_pa: std,
                        fluctuation: if p == 0.0 { f64::NAN } else { std / p.abs() },
                        standard_error_pa: std / n_eff.sqrt(),
                        n_eff,
                        velocity_mean_mps: sensor.velocity_mean_mps.unwrap_or(f64::NAN),
                        imposed_velocity_mps: imposed,
                        approach_velocity_mps: sensor.approach_velocity_mps.unwrap_or(f64::NAN),
                        halves,
                    })
                })
                .collect();
            let (mean, se) = depth_average(
                heights
                    .iter()
                    .map(|h| (h.pressure_mean_pa, h.standard_error_pa)),
            );
            let pressure_pa = (!heights.is_empty()).then_some(mean);
            let velocities: Vec<f64> = heights
                .iter()
                .map(|h| h.velocity_mean_mps)
                .filter(|v| v.is_finite())
                .collect();
            let study = definitions::derive(
                f,
                p.and_then(|p| p.reference.as_ref()),
                &heights,
                p.and_then(|p| p.sigma_zz_pa),
                p.and_then(|p| {
                    p.force_profile
                        .iter()
                        .map(|s| s.mean_force_n)
                        .filter(|x| x.is_finite())
                        .reduce(f64::max)
                }),
                p.and_then(|p| p.contact_force_median_n),
            );
            Run {
                id: c.case.clone(),
                index: c.index,
                label: label.clone(),
                status: c.status,
                error: c.error.clone().or(s.and_then(|s| s.error.clone())),
                facts: f.clone(),
                froude: p.map(|p| p.froude),
                bond_number: p.and_then(|p| p.bond_number),
                bulk_density_kg_m3: p.and_then(|p| p.bulk_density_kg_m3),
                sigma_zz_pa: p.and_then(|p| p.sigma_zz_pa),
                pressure_pa,
                pressure_se_pa: (pressure_pa.is_some() && se.is_finite()).then_some(se),
                velocity_measured_mps: (!velocities.is_empty())
                    .then(|| velocities.iter().sum::<f64>() / velocities.len() as f64),
                heights,
                force_median_n: p.and_then(|p| p.contact_force_median_n),
                force_peak_n: p.and_then(|p| p.contact_force_peak_n),
                wall_s: s.map(|s| s.wall_s),
                particles: s.map(|s| s.particles as u64),
                max_overlap_ratio: p.map(|p| p.max_overlap_ratio_seen),
                study,
                face: p.and_then(|p| p.face_load.as_ref()).and_then(|l| {
                    Some(Face {
                        pressure_mean_pa: l.pressure_mean_pa?,
                        pressure_se_pa: l.pressure_se_pa,
                    })
                }),
                pressure_within_se_pa: p.and_then(|p| p.pressure_depth_average_se_pa).or_else(
                    || {
                        let se: Option<Vec<f64>> = p
                            .map_or(&[][..], |p| p.sensors.as_slice())
                            .iter()
                            .filter(|s| s.pressure_mean_pa.is_some())
                            .map(|s| s.pressure_se_pa)
                            .collect();
                        se.filter(|e| !e.is_empty())
                            .map(|e| e.iter().map(|x| x * x).sum::<f64>().sqrt() / e.len() as f64)
                    },
                ),
                se_rule: p.and_then(|p| p.se_rule.clone()),
                non_finite,
                params: c.params.clone(),
            }
        })
        .collect();
    for (name, n) in missing {
        notes.push(format!(
            "{n} ok run(s) have no `{name}` in their summary (older runs, or no reading — an empty \
             force profile counts as none): what needs it is left out for them"
        ));
    }
    runs
}

/// The depth average of cell means and its standard error, from (mean, SE) per cell:
/// p̄ = Σ p_k / K and SE(p̄) = √(Σ SE_k²) / K (NaN, NaN without cells), Pa.
pub fn depth_average(cells: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let (mut sum, mut se2, mut k) = (0.0, 0.0, 0.0);
    for (p, se) in cells {
        sum += p;
        se2 += se * se;
        k += 1.0;
    }
    (sum / k, se2.sqrt() / k)
}

/// n_eff = clamp(T/τ, 1, n): T = n/rate (s), τ = 2·r̄/u (s).
#[must_use]
pub fn effective_samples(n: f64, rate_hz: f64, radius_m: f64, u_mps: f64) -> f64 {
    if n < 1.0 {
        return 1.0;
    }
    let window = n / rate_hz;
    let tau = 2.0 * radius_m / u_mps.abs();
    let k = window / tau;
    if k.is_finite() {
        k.clamp(1.0, n)
    } else {
        1.0
    }
}

/// Key of a run's place in a velocity × cohesion grid: profile, U (µm/s), σ (mPa).
pub type GridKey = (Profile, i64, i64);

/// The grid key of a usable run with a profile, a velocity and a cohesion.
#[must_use]
pub fn grid_key(r: &Run) -> Option<GridKey> {
    let f = &r.facts;
    match (r.usable(), f.profile, f.velocity_mps, f.sigma_coh_pa) {
        (true, Some(p), Some(u), Some(s)) => {
            Some((p, (u * 1e6).round() as i64, (s * 1e3).round() as i64))
        }
        _ => None,
    }
}

/// The first usable run at each grid point; runs after it at the same point are noted.
pub fn grid<'a>(runs: &'a [Run], notes: &mut Notes) -> BTreeMap<GridKey, &'a Run> {
    let mut out: BTreeMap<GridKey, &Run> = BTreeMap::new();
    for r in runs {
        if let Some(k) = grid_key(r) {
            if let Some(first) = out.get(&k) {
                notes.push(format!(
                    "case {} has the same profile, velocity and cohesion as case {}: the decomposition, \
                     slopes and charts over velocity use {}",
                    r.id, first.id, first.id
                ));
            } else {
                out.insert(k, r);
            }
        }
    }
    out
}

/// The decomposition at one height.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightParts {
    /// Height above the floor, m.
    pub height_m: f64,
    /// Imposed velocity at that height, m/s.
    pub u_mps: f64,
    /// Cell pressure of the run, Pa.
    pub pressure_pa: f64,
    /// ρ·u²/2, Pa.
    pub inertial_pa: f64,
    /// p(σ=0) − inertial, Pa.
    pub frictional_pa: f64,
    /// p(σ) − p(σ=0), Pa.
    pub cohesive_pa: f64,
    /// The cohesionless run's measured approach velocity at that height, m/s (NaN when
    /// not measured).
    pub approach_u_mps: f64,
    /// ρ·u_a²/2 with that approach velocity, Pa (NaN when not measured).
    pub inertial_approach_pa: f64,
}

/// The decomposition of one run's pressure.
#[derive(Clone, Debug, PartialEq)]
pub struct Decomposition {
    /// Case id of the run.
    pub id: String,
    /// Case id of the cohesionless run at the same profile and velocity.
    pub cohesionless_id: String,
    /// Profile.
    pub profile: Profile,
    /// Imposed velocity U, m/s.
    pub velocity_mps: f64,
    /// Cohesion σ_coh, Pa.
    pub sigma_coh_pa: f64,
    /// Density ρ in the inertial part, kg/m³.
    pub density_kg_m3: f64,
    /// Depth-averaged pressure of the run over the matched cells, Pa.
    pub pressure_pa: f64,
    /// Depth-averaged pressure of the cohesionless run over the matched cells, Pa.
    pub cohesionless_pa: f64,
    /// Depth-averaged inertial part, Pa.
    pub inertial_pa: f64,
    /// The inertial part again with the measured approach velocity of the cohesionless
    /// run instead of the imposed one, depth-averaged, Pa (NaN when not measured).
    pub inertial_approach_pa: f64,
    /// Depth-averaged frictional part, Pa.
    pub frictional_pa: f64,
    /// Depth-averaged cohesive part, Pa.
    pub cohesive_pa: f64,
    /// p̄(σ)/p̄(σ=0) (NaN when p̄(σ=0) = 0).
    pub amplification: f64,
    /// Standard error of the amplification from both runs' SE(p̄) over the matched cells
    /// (0 for the cohesionless run itself; None when a matched cell has no SE).
    pub amplification_se: Option<f64>,
    /// SE of the run's p̄ over the matched cells, Pa (None when a cell has none).
    pub pressure_se_pa: Option<f64>,
    /// SE of the cohesionless run's p̄ over the matched cells, Pa: the frictional part's
    /// SE (the inertial part is computed, not measured) (None when a cell has none).
    pub cohesionless_se_pa: Option<f64>,
    /// Bond number of the run.
    pub bond_number: Option<f64>,
    /// Froude number of the run.
    pub froude: Option<f64>,
    /// The run's Fr and Bo by the study's definitions (v/√(g·h/2); σ_coh/σzz_mid).
    pub study_froude_bond: Option<(f64, Option<f64>)>,
    /// Per matched height, bottom up.
    pub heights: Vec<HeightParts>,
}

impl Decomposition {
    /// Bo/Fr of the run by the study's definitions.
    #[must_use]
    pub fn study_bo_over_fr(&self) -> Option<f64> {
        match self.study_froude_bond {
            Some((f, Some(b))) if f > 0.0 => Some(b / f),
            _ => None,
        }
    }

    /// SE of the cohesive part p̄ − p̄₀, Pa: √(SE² + SE₀²) for a cohesive run (the two runs
    /// independent), 0 for the cohesionless run itself.
    #[must_use]
    pub fn cohesive_se_pa(&self) -> Option<f64> {
        if self.id == self.cohesionless_id {
            return Some(0.0);
        }
        Some(self.pressure_se_pa?.hypot(self.cohesionless_se_pa?))
    }

    /// Bo/Fr of the run.
    #[must_use]
    pub fn bo_over_fr(&self) -> Option<f64> {
        match (self.bond_number, self.froude) {
            (Some(b), Some(f)) if f > 0.0 => Some(b / f),
            _ => None,
        }
    }

    /// The amplification against 1 (no amplification); None for the cohesionless run
    /// itself, which has nothing to compare.
    #[must_use]
    pub fn verdict(&self) -> Option<Verdict> {
        (self.id != self.cohesionless_id).then_some(Verdict {
            effect: self.amplification - 1.0,
            se: self.amplification_se,
        })
    }
}

/// The decomposition of every grid run that has a cohesionless partner (itself included
/// when σ = 0); `density` overrides the measured bulk density.
pub fn decompose(
    grid: &BTreeMap<GridKey, &Run>,
    density: Option<f64>,
    notes: &mut Notes,
) -> Vec<Decomposition> {
    let mut out = Vec::new();
    for (&(profile, uk, sk), run) in grid {
        let Some(zero) = grid.get(&(profile, uk, 0)) else {
            if sk != 0 {
                notes.push(format!(
                    "{} flow at U = {} m/s has no cohesionless run: no decomposition there",
                    profile.name(),
                    fmt_num(uk as f64 * 1e-6)
                ));
            }
            continue;
        };
        let Some(rho) = density.or(zero.bulk_density_kg_m3) else {
            notes.push(format!(
                "case {} (cohesionless) has no bulk density and no --density was given: no \
                 decomposition at its velocity",
                zero.id
            ));
            continue;
        };
        let u = uk as f64 * 1e-6;
        let h = run.facts.flow_height_m.unwrap_or(f64::NAN);
        // The matched heights, with the two cells' standard errors.
        let (heights, errors): (Vec<HeightParts>, Vec<(f64, f64)>) = run
            .heights
            .iter()
            .filter_map(|a| {
                let b = zero
                    .heights
                    .iter()
                    .find(|b| (b.height_m - a.height_m).abs() < 1e-6)?;
                let uz = profile.velocity_at(u, h, a.height_m);
                let inertial = 0.5 * rho * uz * uz;
                let ua = b.approach_velocity_mps;
                let parts = HeightParts {
                    height_m: a.height_m,
                    u_mps: uz,
                    pressure_pa: a.pressure_mean_pa,
                    inertial_pa: inertial,
                    frictional_pa: b.pressure_mean_pa - inertial,
                    cohesive_pa: a.pressure_mean_pa - b.pressure_mean_pa,
                    approach_u_mps: ua,
                    inertial_approach_pa: 0.5 * rho * ua * ua,
                };
                Some((parts, (a.standard_error_pa, b.standard_error_pa)))
            })
            .unzip();
        if heights.is_empty() {
            notes.push(format!(
                "case {} and its cohesionless partner {} share no cell height: no decomposition",
                run.id, zero.id
            ));
            continue;
        }
        let mean =
            |f: fn(&HeightParts) -> f64| heights.iter().map(f).sum::<f64>() / heights.len() as f64;
        let p = mean(|x| x.pressure_pa);
        let inertial = mean(|x| x.inertial_pa);
        let inertial_approach = mean(|x| x.inertial_approach_pa);
        let frictional = mean(|x| x.frictional_pa);
        let cohesive = mean(|x| x.cohesive_pa);
        let p0 = inertial + frictional;
        let amplification = if p0 == 0.0 { f64::NAN } else { p / p0 };
        let (_, se) = depth_average(
            heights
                .iter()
                .zip(&errors)
                .map(|(x, e)| (x.pressure_pa, e.0)),
        );
        let (_, se0) = depth_average(
            heights
                .iter()
                .zip(&errors)
                .map(|(x, e)| (x.pressure_pa - x.cohesive_pa, e.1)),
        );
        let amplification_se = if run.id == zero.id {
            Some(0.0)
        } else {
            ratio_standard_error(p, se, p0, se0)
        };
        let finite = |x: f64| x.is_finite().then_some(x);
        out.push(Decomposition {
            id: run.id.clone(),
            cohesionless_id: zero.id.clone(),
            profile,
            velocity_mps: u,
            sigma_coh_pa: sk as f64 * 1e-3,
            density_kg_m3: rho,
            pressure_pa: p,
            cohesionless_pa: p0,
            inertial_pa: inertial,
            inertial_approach_pa: inertial_approach,
            frictional_pa: frictional,
            cohesive_pa: cohesive,
            amplification,
            amplification_se,
            pressure_se_pa: finite(se),
            cohesionless_se_pa: finite(se0),
            bond_number: run.bond_number,
            froude: run.froude,
            study_froude_bond: run.study.map(|s| (s.froude, s.bond_number)),
            heights,
        });
    }
    out
}

/// Standard error of the ratio a/b of two independent estimates, to first order:
/// |a/b|·√((SE_a/a)² + (SE_b/b)²) (None when an input is not finite or a or b is 0).
#[must_use]
pub fn ratio_standard_error(a: f64, se_a: f64, b: f64, se_b: f64) -> Option<f64> {
    let se = (a / b).abs() * ((se_a / a).powi(2) + (se_b / b).powi(2)).sqrt();
    (se.is_finite() && a != 0.0 && b != 0.0).then_some(se)
}

/// The log–log slope of p̄ against U for one profile and cohesion.
#[derive(Clone, Debug, PartialEq)]
pub struct Slope {
    /// Profile.
    pub profile: Profile,
    /// Cohesion, Pa.
    pub sigma_coh_pa: f64,
    /// The velocities fitted over, m/s, ascending.
    pub velocities_mps: Vec<f64>,
    /// d ln p̄ / d ln U.
    pub slope: f64,
    /// Standard error of the slope from the runs' SE(p̄) (None when a run has none).
    pub standard_error: Option<f64>,
}

impl Slope {
    /// The slope against 2 (purely inertial).
    #[must_use]
    pub fn verdict(&self) -> Verdict {
        Verdict {
            effect: self.slope - 2.0,
            se: self.standard_error,
        }
    }
}

/// One run in a slope fit: U (m/s), p̄ (Pa), SE(p̄) (Pa).
type SlopePoint = (f64, f64, Option<f64>);

/// The slope per profile and cohesion over the [`SLOPE_POINTS`] highest velocities with
/// a positive p̄ (at least two).
pub fn slopes(grid: &BTreeMap<GridKey, &Run>) -> Vec<Slope> {
    let mut series: BTreeMap<(Profile, i64), Vec<SlopePoint>> = BTreeMap::new();
    for (&(profile, uk, sk), r) in grid {
        if let Some(p) = r.pressure_pa.filter(|p| *p > 0.0) {
            if uk > 0 {
                series.entry((profile, sk)).or_default().push((
                    uk as f64 * 1e-6,
                    p,
                    r.pressure_se_pa,
                ));
            }
        }
    }
    series
        .into_iter()
        .filter_map(|((profile, sk), mut pts)| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let top = &pts[pts.len().saturating_sub(SLOPE_POINTS)..];
            let logs: Vec<(f64, f64)> = top.iter().map(|(u, p, _)| (u.ln(), p.ln())).collect();
            let slope = fit_slope(&logs)?;
            // SE(ln p̄) = SE(p̄)/p̄ to first order.
            let errors: Option<Vec<f64>> = top.iter().map(|(_, p, se)| se.map(|e| e / p)).collect();
            let xs: Vec<f64> = logs.iter().map(|l| l.0).collect();
            Some(Slope {
                profile,
                sigma_coh_pa: sk as f64 * 1e-3,
                velocities_mps: top.iter().map(|(u, _, _)| *u).collect(),
                slope,
                standard_error: errors.and_then(|e| slope_standard_error(&xs, &e)),
            })
        })
        .collect()
}

/// Standard error of the least-squares slope of y against x when each y_i carries an
/// independent error σ_i: √(Σ ((x_i − x̄)/Sxx)² σ_i²), Sxx = Σ (x_i − x̄)² (None for fewer
/// than two distinct x).
#[must_use]
pub fn slope_standard_error(xs: &[f64], sigmas: &[f64]) -> Option<f64> {
    if xs.len() != sigmas.len() {
        return None;
    }
    let (mx, sxx) = centred(xs.iter().copied())?;
    Some(
        xs.iter()
            .zip(sigmas)
            .map(|(x, s)| ((x - mx) / sxx * s).powi(2))
            .sum::<f64>()
            .sqrt(),
    )
}

/// Least-squares slope of y against x (None for fewer than two distinct x).
#[must_use]
pub fn fit_slope(pts: &[(f64, f64)]) -> Option<f64> {
    let (mx, sxx) = centred(pts.iter().map(|p| p.0))?;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    Some(sxy / sxx)
}

/// The mean x̄ and Sxx = Σ (x_i − x̄)² of a fit's abscissae (None for fewer than two
/// distinct x).
fn centred(xs: impl Iterator<Item = f64> + Clone) -> Option<(f64, f64)> {
    let n = xs.clone().count();
    if n < 2 {
        return None;
    }
    let mx = xs.clone().sum::<f64>() / n as f64;
    let sxx: f64 = xs.map(|x| (x - mx).powi(2)).sum();
    (sxx > 1e-300).then_some((mx, sxx))
}

/// The amplification at the lowest velocity of each profile and cohesion > 0.
#[must_use]
pub fn lowest_velocity_amplification(d: &[Decomposition]) -> Vec<&Decomposition> {
    let mut best: BTreeMap<(Profile, i64), &Decomposition> = BTreeMap::new();
    for x in d.iter().filter(|x| x.sigma_coh_pa > 0.0) {
        let k = (x.profile, (x.sigma_coh_pa * 1e3).round() as i64);
        match best.get(&k) {
            Some(b) if b.velocity_mps <= x.velocity_mps => {}
            _ => {
                best.insert(k, x);
            }
        }
    }
    best.into_values().collect()
}

/// The bulk density range of one flow type.
#[derive(Clone, Debug, PartialEq)]
pub struct DensityRange {
    /// Profile.
    pub profile: Profile,
    /// Whether the runs are cohesive (σ_coh > 0).
    pub cohesive: bool,
    /// Smallest bulk density, kg/m³.
    pub min_kg_m3: f64,
    /// Largest bulk density, kg/m³.
    pub max_kg_m3: f64,
    /// Runs with a bulk density.
    pub runs: usize,
}

/// Bulk density ranges over the usable runs, per profile and cohesionless/cohesive.
#[must_use]
pub fn density_ranges(runs: &[Run]) -> Vec<DensityRange> {
    let mut m: BTreeMap<(Profile, bool), DensityRange> = BTreeMap::new();
    for r in runs.iter().filter(|r| r.usable()) {
        let (Some(p), Some(rho), Some(s)) =
            (r.facts.profile, r.bulk_density_kg_m3, r.facts.sigma_coh_pa)
        else {
            continue;
        };
        let e = m.entry((p, s > 0.0)).or_insert(DensityRange {
            profile: p,
            cohesive: s > 0.0,
            min_kg_m3: rho,
            max_kg_m3: rho,
            runs: 0,
        });
        e.min_kg_m3 = e.min_kg_m3.min(rho);
        e.max_kg_m3 = e.max_kg_m3.max(rho);
        e.runs += 1;
    }
    m.into_values().collect()
}

/// A number in a short form: up to 4 significant digits, no trailing zeros.
#[must_use]
pub fn fmt_num(x: f64) -> String {
    fmt_sig(x, 4)
}

/// A number to `digits` significant digits (at least 1), no trailing zeros; scientific
/// notation below 1e-3 and from 1e6 on.
#[must_use]
pub fn fmt_sig(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !x.is_finite() {
        return "n/a".to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        let d = digits - 1;
        return format!("{x:.d$e}");
    }
    let digits = (digits as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::fixture::run;

    /// A cohesionless plug run "a" and a cohesive one "b" at 4 m/s, two cells each.
    fn plug_pair() -> [Run; 2] {
        [
            run(
                "a",
                Profile::Plug,
                4.0,
                0.0,
                &[(0.5, 5000.0), (1.5, 3000.0)],
            ),
            run(
                "b",
                Profile::Plug,
                4.0,
                1000.0,
                &[(0.5, 8000.0), (1.5, 6000.0)],
            ),
        ]
    }

    #[test]
    fn decomposition_arithmetic_plug_and_shear() {
        let [a, b] = plug_pair();
        let runs = [a, b, run("c", Profile::Shear, 10.0, 0.0, &[(1.0, 9000.0)])];
        let mut notes = Notes::default();
        let g = grid(&runs, &mut notes);
        let d = decompose(&g, None, &mut notes);
        assert_eq!(d.len(), 3);
        let b = d.iter().find(|x| x.id == "b").unwrap();
        // ρ = 300 (the cohesionless run's), U = 4: inertial 2400 at every height.
        assert!((b.inertial_pa - 2400.0).abs() < 1e-9);
        // the same from the cohesionless run's approach velocity, 0.75 U in the fixture
        assert!((b.inertial_approach_pa - 0.75f64.powi(2) * 2400.0).abs() < 1e-9);
        assert!((b.frictional_pa - (4000.0 - 2400.0)).abs() < 1e-9);
        assert!((b.cohesive_pa - 3000.0).abs() < 1e-9);
        assert!((b.amplification - 7000.0 / 4000.0).abs() < 1e-12);
        assert_eq!(b.cohesionless_id, "a");
        // the fixture's cells carry SE 0: the ratio has no error, the cohesionless run's own is 0
        assert_eq!(b.amplification_se, Some(0.0));
        assert_eq!(
            d.iter().find(|x| x.id == "a").unwrap().amplification_se,
            Some(0.0)
        );
        // shear, v = 10 m/s depth-averaged: u(1 m) = 2·10·1/2 = 10 m/s → 0.5·300·100 = 15000.
        let c = d.iter().find(|x| x.id == "c").unwrap();
        assert!((c.inertial_pa - 15000.0).abs() < 1e-9);
        assert_eq!(c.cohesive_pa, 0.0);
        // --density overrides.
        let d = decompose(&g, Some(100.0), &mut notes);
        assert!((d[0].inertial_pa - 800.0).abs() < 1e-9);
    }

    #[test]
    fn slope_of_c_v_squared_is_two_over_the_top_velocities() {
        let mut runs: Vec<Run> = [1.0, 2.0, 3.0, 4.0, 6.0]
            .iter()
            .map(|&u| {
                run(
                    &format!("u{u}"),
                    Profile::Plug,
                    u,
                    0.0,
                    &[(0.5, 7.0 * u * u)],
                )
            })
            .collect();
        // a low-velocity point off the power law does not enter the fit of the top three
        runs[0].heights[0].pressure_mean_pa = 1e6;
        runs[0].pressure_pa = Some(1e6);
        let mut notes = Notes::default();
        let g = grid(&runs, &mut notes);
        let s = slopes(&g);
        assert_eq!(s.len(), 1);
        assert!((s[0].slope - 2.0).abs() < 1e-12, "{}", s[0].slope);
        assert_eq!(s[0].velocities_mps, vec![3.0, 4.0, 6.0]);
        // the fixture's runs carry SE(p̄) = 0: an exact power law, no error
        assert_eq!(s[0].standard_error, Some(0.0));
    }

    #[test]
    fn the_amplification_error_combines_both_runs_relative_errors() {
        let mut runs = plug_pair();
        for (r, se) in runs.iter_mut().zip([[500.0, 300.0], [800.0, 600.0]]) {
            for (h, e) in r.heights.iter_mut().zip(se) {
                h.standard_error_pa = e;
            }
        }
        let mut notes = Notes::default();
        let d = decompose(&grid(&runs, &mut notes), None, &mut notes);
        let b = d.iter().find(|x| x.id == "b").unwrap();
        // p̄ = 7000 with SE √(800² + 600²)/2 = 500; p̄₀ = 4000 with SE √(500² + 300²)/2
        let se0 = (500.0f64.powi(2) + 300.0f64.powi(2)).sqrt() / 2.0;
        let want = 1.75 * ((500.0f64 / 7000.0).powi(2) + (se0 / 4000.0).powi(2)).sqrt();
        let got = b.amplification_se.unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        assert_eq!(
            d.iter().find(|x| x.id == "a").unwrap().amplification_se,
            Some(0.0)
        );
        // a cell without an SE leaves the ratio without one
        runs[0].heights[1].standard_error_pa = f64::NAN;
        let d = decompose(&grid(&runs, &mut notes), None, &mut notes);
        assert_eq!(
            d.iter().find(|x| x.id == "b").unwrap().amplification_se,
            None
        );
        assert_eq!(ratio_standard_error(0.0, 1.0, 2.0, 1.0), None);
    }

    #[test]
    fn the_slope_error_propagates_each_runs_relative_error() {
        // p̄ = 7u² at 3, 4, 6 m/s, each with SE(p̄) = 10 % of p̄: σ(ln p̄) = 0.1 for all,
        // so SE(slope) = 0.1/√Sxx over x = ln u.
        let mut runs: Vec<Run> = [3.0, 4.0, 6.0]
            .iter()
            .map(|&u| {
                run(
                    &format!("u{u}"),
                    Profile::Plug,
                    u,
                    0.0,
                    &[(0.5, 7.0 * u * u)],
                )
            })
            .collect();
        for r in &mut runs {
            r.pressure_se_pa = r.pressure_pa.map(|p| 0.1 * p);
        }
        let mut notes = Notes::default();
        let s = slopes(&grid(&runs, &mut notes));
        let xs = [3.0f64.ln(), 4.0f64.ln(), 6.0f64.ln()];
        let mx = xs.iter().sum::<f64>() / 3.0;
        let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
        let se = s[0].standard_error.unwrap();
        assert!((se - 0.1 / sxx.sqrt()).abs() < 1e-12, "{se}");
        // one point's error alone: its lever arm (x_i − x̄)/Sxx times σ_i
        let one = slope_standard_error(&xs, &[0.0, 0.0, 0.2]).unwrap();
        assert!((one - (xs[2] - mx) / sxx * 0.2).abs() < 1e-12, "{one}");
        // a run without SE(p̄) leaves the slope without an error, not with a wrong one
        runs[1].pressure_se_pa = None;
        let s = slopes(&grid(&runs, &mut notes));
        assert!((s[0].slope - 2.0).abs() < 1e-12);
        assert_eq!(s[0].standard_error, None);
        assert_eq!(slope_standard_error(&[1.0, 1.0], &[0.1, 0.1]), None);
    }

    #[test]
    fn effective_samples_follow_the_correlation_time() {
        // 1000 samples at 1 kHz = 1 s; τ = 2·0.04/4 = 0.02 s → 50.
        assert!((effective_samples(1000.0, 1000.0, 0.04, 4.0) - 50.0).abs() < 1e-9);
        assert_eq!(effective_samples(10.0, 1000.0, 0.04, 0.0), 1.0);
        assert_eq!(effective_samples(3.0, 1.0, 0.04, 100.0), 3.0);
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(fmt_num(2.0), "2");
        assert_eq!(fmt_num(1234.5678), "1235");
        assert_eq!(fmt_num(0.012_345), "0.01235");
        assert_eq!(fmt_num(f64::NAN), "n/a");
        assert_eq!(fmt_num(1.5e7), "1.500e7");
        assert_eq!(fmt_sig(9.4868, 3), "9.49");
        assert_eq!(fmt_sig(123.0, 2), "123");
    }
}
