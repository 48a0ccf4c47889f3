//! The study's report: `sionne report DIR` reads a sweep folder (`sweep.toml`,
//! `results.jsonl`, `cases/<id>/force_chains.csv`), computes the study's numbers, draws
//! the charts into `DIR/charts/` (SVG and PNG) and writes `DIR/report.md`.
//!
//! One phase per file:
//! - [`load`]: the folder's files into typed records (lenient summaries, strict lines);
//! - [`facts`]: each case's scene facts (mean radius, particle density, sampling rate,
//!   the pylon's outline) and sweep coordinates;
//! - [`analysis`]: per run, the pressure decomposition, slopes, density ranges;
//! - [`definitions`]: the reference study's own definitions (Fr with h/2, values at
//!   mid-depth);
//! - [`standoff`]: the mobilized domain and standoff distance per threshold;
//! - [`mod@plan`]: the plan view at mid-height (velocity field, plan contacts, the
//!   mobilized domain in plan);
//! - [`replicas`]: cases that differ only in their seed, grouped; means and both SEs;
//! - [`resolution`]: which headline numbers resolve the effect they are compared with;
//! - [`accuracy`]: speed against accuracy, the Pareto front;
//! - [`across`]: the study-level page over several sweep folders;
//! - [`stability`]: the classification of a time-step sweep;
//! - [`charts`]: the plotting;
//! - [`mod@report`]: the report, `report.md`.
//!
//! Every definition is in the module docs (with units) and repeated in the report.

pub mod accuracy;
pub mod across;
pub mod analysis;
pub mod charts;
pub mod definitions;
pub mod error;
pub mod facts;
pub mod load;
pub mod plan;
pub mod replicas;
pub mod report;
pub mod resolution;
pub mod stability;
pub mod standoff;
pub mod steadiness;

use analysis::{Decomposition, DensityRange, Run, Slope};
use error::StudyError;
use load::{Kind, Study};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The default thresholds of the mobilized domain, multiples of the median force.
pub const DEFAULT_THRESHOLDS: [f64; 4] = [1.0, 1.5, 2.0, 3.0];

/// Options of [`report()`].
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// Thresholds of the mobilized domain, multiples of the median contact force; the
    /// first is the one charted against Fr (default 1.0, 1.5, 2.0, 3.0).
    pub thresholds: Vec<f64>,
    /// Density of the inertial part ρ·u²/2, kg/m³ (default: the measured bulk density of
    /// the cohesionless run at the same velocity).
    pub density_kg_m3: Option<f64>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            thresholds: DEFAULT_THRESHOLDS.to_vec(),
            density_kg_m3: None,
        }
    }
}

/// What [`report()`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOutcome {
    /// The report, `DIR/report.md`.
    pub report: PathBuf,
    /// The charts written, relative to `DIR` (`charts/NAME.svg` and `charts/NAME.png`).
    pub charts: Vec<String>,
    /// What the analysis left out or assumed, one line each (also in the report).
    pub notes: Vec<String>,
    /// Stability sweeps: the cases that ran to the end with wrong numbers.
    pub wrong_not_caught: usize,
}

/// Notes for the report: what was skipped and why, each once.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Notes(pub Vec<String>);

impl Notes {
    /// Add a note unless it is already there.
    pub fn push(&mut self, note: String) {
        if !self.0.contains(&note) {
            self.0.push(note);
        }
    }
}

/// Everything the charts and the report are made from.
#[derive(Debug)]
pub struct Findings {
    /// The folder's records.
    pub study: Study,
    /// The options.
    pub opts: ReportOptions,
    /// One per case, in case order.
    pub runs: Vec<Run>,
    /// The replica groups (one per case when no two cases differ only in their seed).
    pub groups: Vec<replicas::Group>,
    /// One run per group: the mean over its replicas (the runs themselves without
    /// replicas); the decomposition, the slopes and the charts over velocity use these.
    pub merged: Vec<Run>,
    /// Reference sweeps: the decomposition of every run with a cohesionless partner.
    pub decomposition: Vec<Decomposition>,
    /// Reference sweeps: the log–log slopes.
    pub slopes: Vec<Slope>,
    /// Bulk density ranges.
    pub densities: Vec<DensityRange>,
    /// Per run (same order as `runs`): the standoff at each threshold (empty without a
    /// force profile or a median force).
    pub standoffs: Vec<Vec<standoff::Standoff>>,
    /// Per group (same order as `groups`): the standoff over its runs at each threshold.
    pub group_standoffs: Vec<Vec<standoff::GroupStandoff>>,
    /// The changes of the groups' first-threshold standoffs across cohesion and velocity.
    pub standoff_changes: Vec<standoff::Change>,
    /// The other headline comparisons of the groups (p at mid-depth, the face load), made
    /// once for the report's tables and its tally.
    pub comparisons: resolution::Comparisons,
    /// Per run (same order as `runs`): p̄ over the window's halves (None for runs without
    /// them).
    pub steadiness: Vec<Option<steadiness::Steadiness>>,
    /// Accuracy sweeps: the comparison.
    pub accuracy: Option<accuracy::Accuracy>,
    /// Stability sweeps: the classification.
    pub stability: Option<Vec<stability::Point>>,
    /// What was left out or assumed.
    pub notes: Notes,
}

/// Analyse the sweep folder `dir`, write its charts into `dir/charts/` and its report
/// to `dir/report.md`.
///
/// # Errors
///
/// One line: bad options, a missing or malformed `sweep.toml` or `results.jsonl`
/// (naming the file and line), an unknown `kind`, the chart font missing, or a file that
/// cannot be written.
pub fn report(dir: &Path, opts: &ReportOptions) -> Result<ReportOutcome, StudyError> {
    check(opts)?;
    let findings = analyse(load::study(dir)?, opts.clone());
    let mut writer = charts::Writer::new(dir)?;
    let mut notes = findings.notes.clone();
    let figures = charts::draw(&findings, &mut writer, &mut notes)?;
    let text = report::markdown(&findings, &figures, &notes);
    let path = dir.join("report.md");
    std::fs::write(&path, text).map_err(|source| StudyError::File {
        path: path.clone(),
        doing: "cannot write",
        source,
    })?;
    let charts = writer
        .written
        .iter()
        .flat_map(|s| [format!("charts/{s}.svg"), format!("charts/{s}.png")])
        .collect();
    let wrong_not_caught = findings.stability.as_ref().map_or(0, |p| {
        p.iter()
            .filter(|p| p.class == stability::Class::WrongNotCaught)
            .count()
    });
    Ok(ReportOutcome {
        report: path,
        charts,
        notes: notes.0,
        wrong_not_caught,
    })
}

pub(crate) fn check(opts: &ReportOptions) -> Result<(), StudyError> {
    if opts.thresholds.is_empty() {
        return Err(StudyError::NoThresholds);
    }
    if let Some(t) = opts
        .thresholds
        .iter()
        .find(|t| !(t.is_finite() && **t > 0.0))
    {
        return Err(StudyError::Threshold(*t));
    }
    if let Some(d) = opts.density_kg_m3 {
        if !(d.is_finite() && d > 0.0) {
            return Err(StudyError::Density(d));
        }
    }
    Ok(())
}

/// The numbers of a loaded sweep.
#[must_use]
pub fn analyse(study: Study, opts: ReportOptions) -> Findings {
    let mut notes = Notes::default();
    let facts = facts::facts(&study, &mut notes);
    let labels = labels(&study.cases);
    let runs = analysis::runs(&study.cases, &facts, &labels, &mut notes);
    let standoffs: Vec<Vec<standoff::Standoff>> = runs
        .iter()
        .zip(&study.cases)
        .map(|(r, c)| {
            let profile = c.pylon().map(|p| p.force_profile.as_slice());
            match (r.usable(), profile, r.force_median_n) {
                (true, Some(p), Some(m)) => standoff::standoffs(p, m, &opts.thresholds),
                _ => Vec::new(),
            }
        })
        .collect();
    let groups = replicas::groups(&runs);
    let merged = replicas::runs(&groups);
    let group_standoffs: Vec<Vec<standoff::GroupStandoff>> = groups
        .iter()
        .map(|g| {
            let members: Vec<&[standoff::Standoff]> = g
                .ids
                .iter()
                .filter_map(|id| runs.iter().position(|r| &r.id == id))
                .map(|k| standoffs[k].as_slice())
                .filter(|s: &&[standoff::Standoff]| !s.is_empty())
                .collect();
            standoff::over_runs(&members)
        })
        .collect();
    let mut by_point = std::collections::BTreeMap::new();
    for (r, g) in merged.iter().zip(&group_standoffs) {
        if let (Some(k), Some(first)) = (analysis::grid_key(r), g.first()) {
            by_point.entry(k).or_insert(*first);
        }
    }
    let standoff_changes = standoff::changes(&by_point);
    let (decomposition, slopes) = if study.sweep.kind == Kind::Reference {
        let grid = analysis::grid(&merged, &mut notes);
        (
            analysis::decompose(&grid, opts.density_kg_m3, &mut notes),
            analysis::slopes(&grid),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    let densities = analysis::density_ranges(&runs);
    let accuracy = (study.sweep.kind == Kind::Accuracy)
        .then(|| accuracy::compare(&merged))
        .flatten();
    if study.sweep.kind == Kind::Accuracy && accuracy.is_none() {
        notes.push("no case ran to the end with pressures: nothing to compare".into());
    }
    let stability = (study.sweep.kind == Kind::Stability).then(|| stability::classify(&runs));
    let comparisons = resolution::Comparisons::of(&merged, opts.density_kg_m3);
    let steadiness = runs.iter().map(steadiness::of).collect();
    Findings {
        study,
        opts,
        runs,
        groups,
        merged,
        decomposition,
        slopes,
        densities,
        standoffs,
        group_standoffs,
        standoff_changes,
        comparisons,
        steadiness,
        accuracy,
        stability,
        notes,
    }
}

/// What each case varied: its label if it has one, else the params whose value is not
/// the same for every case (`velocity=6, sigma_coh=5000`, the last part of each key),
/// and the build when builds differ; the case id when nothing varies.
#[must_use]
pub fn labels(cases: &[load::CaseRecord]) -> Vec<String> {
    let varies = |key: &str| {
        let first = cases[0].params.get(key);
        cases.iter().any(|c| c.params.get(key) != first)
    };
    let builds_differ = cases.iter().any(|c| c.build != cases[0].build);
    cases
        .iter()
        .map(|c| {
            if let Some(l) = c.label.as_ref().filter(|l| !l.is_empty()) {
                return l.clone();
            }
            let mut parts: Vec<String> = c
                .params
                .iter()
                .filter(|(k, _)| varies(k))
                .map(|(k, v)| {
                    let short = k.rsplit('.').next().unwrap_or(k);
                    let v = match v {
                        Value::Number(n) => {
                            n.as_f64().map_or_else(|| n.to_string(), analysis::fmt_num)
                        }
                        Value::String(s) => s.clone(),
                        other => other.to_string(),
                    };
                    format!("{short}={v}")
                })
                .collect();
            if builds_differ {
                if let Some(b) = &c.build {
                    parts.push(b.clone());
                }
            }
            if parts.is_empty() {
                c.case.clone()
            } else {
                parts.join(", ")
            }
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod fixture {
    //! A run for the unit tests.
    use super::analysis::{Height, Run};
    use super::facts::{Facts, Profile};
    use super::load::Status;

    pub(crate) fn run(id: &str, profile: Profile, u: f64, sigma: f64, cells: &[(f64, f64)]) -> Run {
        Run {
            id: id.to_owned(),
            index: 0,
            label: id.to_owned(),
            status: Status::Ok,
            error: None,
            facts: Facts {
                profile: Some(profile),
                velocity_mps: Some(u),
                sigma_coh_pa: Some(sigma),
                flow_height_m: Some(2.0),
                dt_ratio: Some(0.1),
                radius_mean_m: 0.04,
                particle_density_kg_m3: 500.0,
                rate_hz: 1000.0,
                gravity_mps2: 9.81,
                youngs_modulus_pa: None,
                outline: None,
                build: "f32".into(),
            },
            froude: Some(1.0),
            bond_number: Some(2.0),
            bulk_density_kg_m3: Some(300.0),
            sigma_zz_pa: None,
            pressure_pa: Some(cells.iter().map(|c| c.1).sum::<f64>() / cells.len() as f64),
            pressure_se_pa: Some(0.0),
            velocity_measured_mps: None,
            heights: cells
                .iter()
                .map(|&(z, p)| Height {
                    height_m: z,
                    pressure_mean_pa: p,
                    pressure_std_pa: 0.0,
                    fluctuation: 0.0,
                    standard_error_pa: 0.0,
                    n_eff: 1.0,
                    velocity_mean_mps: u,
                    imposed_velocity_mps: u,
                    // the approach flow at three quarters of the imposed velocity
                    approach_velocity_mps: 0.75 * u,
                    halves: None,
                })
                .collect(),
            force_median_n: None,
            force_peak_n: None,
            wall_s: None,
            particles: None,
            max_overlap_ratio: None,
            study: None,
            face: None,
            pressure_within_se_pa: None,
            se_rule: None,
            non_finite: false,
            params: [
                ("contact.sigma_coh".to_owned(), sigma.into()),
                ("flow.velocity".to_owned(), u.into()),
            ]
            .into(),
        }
    }
}
