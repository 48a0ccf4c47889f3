//! Which headline numbers resolve the effect they are compared with.
//!
//! Every headline number of a report is compared with an effect, and each comparison gets
//! one verdict in the same words ([`Verdict::text`]): **resolved at k SE** when the SE of
//! the compared difference is below the effect, k = |effect|/SE; **not resolved
//! (SE ≥ |effect|)** otherwise; **not resolved (no SE)** when the number has no SE (one
//! run where the SE is run-to-run). The comparisons:
//! - p̄ over the cells, the face load and p at mid-depth: the cohesive ratio
//!   X(σ_coh)/X(0) at the same profile and velocity against 1, SE from both runs' SE
//!   ([`super::analysis::ratio_standard_error`]);
//! - p at mid-depth against the inertial pressure ρv²/2 of its profile (ρ as on the
//!   log–log chart, [`super::charts::loglog::inertial_density`]; its SE the SE of p, ρ
//!   taken as exact);
//! - the slopes of ln p̄ and ln p_face on ln v against 2 (purely inertial);
//! - the standoff: its change from σ_coh = 0 and from the next lower velocity
//!   ([`super::standoff::changes`]).

use super::analysis::{grid, ratio_standard_error, slopes, GridKey, Run, Slope};
use super::facts::Profile;
use super::{Findings, Notes};
use crate::study::analysis::fmt_sig;
use std::collections::BTreeMap;

/// An effect and the SE of the number compared with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// The effect (a difference, in the number's unit).
    pub effect: f64,
    /// The SE of that difference (None: no SE).
    pub se: Option<f64>,
}

impl Verdict {
    /// Whether the SE is below |effect|.
    #[must_use]
    pub fn resolved(&self) -> bool {
        matches!(self.se, Some(se) if se.is_finite() && self.effect.is_finite() && se < self.effect.abs())
    }

    /// The verdict's words (module docs).
    #[must_use]
    pub fn text(&self) -> String {
        match self
            .se
            .filter(|se| se.is_finite() && self.effect.is_finite())
        {
            None => "not resolved (no SE)".to_owned(),
            Some(se) if self.resolved() => {
                format!("resolved at {} SE", fmt_sig(self.effect.abs() / se, 2))
            }
            Some(_) => "not resolved (SE ≥ |effect|)".to_owned(),
        }
    }
}

/// The verdict's words for `effect` with SE `se`.
#[must_use]
pub fn verdict(effect: f64, se: Option<f64>) -> String {
    Verdict { effect, se }.text()
}

/// A cohesive ratio X(σ_coh)/X(0) at one profile and velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ratio {
    /// Profile.
    pub profile: Profile,
    /// Depth-averaged imposed velocity, m/s.
    pub velocity_mps: f64,
    /// Cohesion, Pa.
    pub sigma_coh_pa: f64,
    /// X(σ_coh)/X(0).
    pub ratio: f64,
    /// Its SE.
    pub se: Option<f64>,
}

impl Ratio {
    /// Against 1 (no amplification).
    #[must_use]
    pub fn verdict(&self) -> Verdict {
        Verdict {
            effect: self.ratio - 1.0,
            se: self.se,
        }
    }
}

/// A run's value of a quantity with its SE.
pub type Reading = Option<(f64, Option<f64>)>;

/// The cohesive ratios of quantity `q` over `grid`, at every cohesive point with a
/// cohesionless partner and both values.
pub fn cohesive_ratios(grid: &BTreeMap<GridKey, &Run>, q: impl Fn(&Run) -> Reading) -> Vec<Ratio> {
    let mut out = Vec::new();
    for (&(profile, uk, sk), r) in grid {
        let Some(zero) = grid.get(&(profile, uk, 0)).filter(|_| sk != 0) else {
            continue;
        };
        let (Some((p, se)), Some((p0, se0))) = (q(r), q(zero)) else {
            continue;
        };
        out.push(Ratio {
            profile,
            velocity_mps: uk as f64 * 1e-6,
            sigma_coh_pa: sk as f64 * 1e-3,
            ratio: p / p0,
            se: ratio_standard_error(p, se.unwrap_or(f64::NAN), p0, se0.unwrap_or(f64::NAN)),
        });
    }
    out
}

/// The face load of a run as a reading.
#[must_use]
pub fn face(r: &Run) -> Reading {
    r.face.map(|f| (f.pressure_mean_pa, f.pressure_se_pa))
}

/// p at mid-depth (the study's) of a run as a reading.
#[must_use]
pub fn mid_depth(r: &Run) -> Reading {
    let s = r.study?;
    s.pressure_mid_pa.map(|p| (p, s.pressure_mid_se_pa))
}

/// The runs among `runs` with a face load, each with the face load standing for p̄ (so
/// that the slopes are fitted on it).
#[must_use]
pub fn on_face(runs: &[Run]) -> Vec<Run> {
    runs.iter()
        .filter(|r| r.usable())
        .filter_map(|r| {
            let f = r.face?;
            let mut r = r.clone();
            r.pressure_pa = Some(f.pressure_mean_pa);
            r.pressure_se_pa = f.pressure_se_pa;
            Some(r)
        })
        .collect()
}

/// p at mid-depth against the inertial pressure at one grid point.
#[derive(Clone, Debug, PartialEq)]
pub struct AgainstInertial {
    /// The group's (first) case.
    pub id: String,
    /// Profile.
    pub profile: Profile,
    /// Depth-averaged imposed velocity, m/s.
    pub velocity_mps: f64,
    /// Cohesion, Pa.
    pub sigma_coh_pa: f64,
    /// p at mid-depth, Pa.
    pub pressure_pa: f64,
    /// Its SE, Pa.
    pub se_pa: Option<f64>,
    /// ρv²/2, Pa.
    pub inertial_pa: f64,
}

impl AgainstInertial {
    /// p − ρv²/2 against its SE.
    #[must_use]
    pub fn verdict(&self) -> Verdict {
        Verdict {
            effect: self.pressure_pa - self.inertial_pa,
            se: self.se_pa,
        }
    }
}

/// p at mid-depth against ρv²/2 at every grid point of `runs` that has both.
#[must_use]
pub fn against_inertial(runs: &[Run], density: Option<f64>) -> Vec<AgainstInertial> {
    let g = grid(runs, &mut Notes::default());
    let rho = super::charts::loglog::inertial_density(&g, density);
    g.iter()
        .filter_map(|(&(profile, _, sk), r)| {
            let (p, se) = mid_depth(r)?;
            let v = r.study?.velocity_mps;
            let rho = *rho.get(&profile)?;
            Some(AgainstInertial {
                id: r.id.clone(),
                profile,
                velocity_mps: v,
                sigma_coh_pa: sk as f64 * 1e-3,
                pressure_pa: p,
                se_pa: se,
                inertial_pa: 0.5 * rho * v * v,
            })
        })
        .collect()
}

/// The headline comparisons made from the replica groups' runs, made once in
/// [`super::analyse`]: the report's tables and [`tallies`] both read these (the
/// decomposition, the slopes of p̄ and the standoff's changes are in [`Findings`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Comparisons {
    /// p at mid-depth against ρv²/2 at every grid point with both.
    pub against_inertial: Vec<AgainstInertial>,
    /// The cohesive ratios of p at mid-depth.
    pub mid_ratios: Vec<Ratio>,
    /// The cohesive ratios of the face load.
    pub face_ratios: Vec<Ratio>,
    /// The slopes of ln p_face on ln v.
    pub face_slopes: Vec<Slope>,
}

impl Comparisons {
    /// The comparisons of the groups' runs `merged`, with ρ from `density` (kg/m³) when
    /// given (as on the log–log chart otherwise).
    #[must_use]
    pub fn of(merged: &[Run], density: Option<f64>) -> Self {
        let g = grid(merged, &mut Notes::default());
        let faces = on_face(merged);
        let fg = grid(&faces, &mut Notes::default());
        Self {
            against_inertial: against_inertial(merged, density),
            mid_ratios: cohesive_ratios(&g, mid_depth),
            face_ratios: cohesive_ratios(&fg, face),
            face_slopes: slopes(&fg),
        }
    }
}

/// One line of the tally: a headline number, what it is compared with, and how many of
/// its comparisons are resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Tally {
    /// The number.
    pub number: &'static str,
    /// What it is compared with.
    pub against: &'static str,
    /// Comparisons resolved.
    pub resolved: usize,
    /// Comparisons.
    pub total: usize,
    /// The smallest and the largest multiple of the SE among the resolved (None when none
    /// is resolved).
    pub range: Option<(f64, f64)>,
}

fn tally(number: &'static str, against: &'static str, verdicts: &[Verdict]) -> Tally {
    let ks: Vec<f64> = verdicts
        .iter()
        .filter(|v| v.resolved())
        .filter_map(|v| v.se.map(|se| v.effect.abs() / se))
        .collect();
    Tally {
        number,
        against,
        resolved: ks.len(),
        total: verdicts.len(),
        range: (!ks.is_empty()).then(|| {
            (
                ks.iter().copied().fold(f64::INFINITY, f64::min),
                ks.iter().copied().fold(0.0, f64::max),
            )
        }),
    }
}

/// The tally of every headline comparison of a reference sweep (module docs), in the
/// order of the report.
#[must_use]
pub fn tallies(f: &Findings) -> Vec<Tally> {
    let made = &f.comparisons;
    let cells: Vec<Verdict> = f
        .decomposition
        .iter()
        .filter_map(super::analysis::Decomposition::verdict)
        .collect();
    let mid: Vec<Verdict> = made.mid_ratios.iter().map(Ratio::verdict).collect();
    let inertial: Vec<Verdict> = made
        .against_inertial
        .iter()
        .map(AgainstInertial::verdict)
        .collect();
    let face_ratios: Vec<Verdict> = made.face_ratios.iter().map(Ratio::verdict).collect();
    let slope = |s: &[Slope]| -> Vec<Verdict> { s.iter().map(Slope::verdict).collect() };
    let changes = |cohesion: bool| -> Vec<Verdict> {
        f.standoff_changes
            .iter()
            .filter(|c| (c.from == super::standoff::From::Cohesionless) == cohesion)
            .map(super::standoff::Change::verdict)
            .collect()
    };
    vec![
        tally("p̄ over cells", "its cohesive ratio against 1", &cells),
        tally(
            "p at mid-depth (study)",
            "its cohesive ratio against 1",
            &mid,
        ),
        tally(
            "p at mid-depth (study)",
            "ρv²/2 (the inertial line)",
            &inertial,
        ),
        tally("face load", "its cohesive ratio against 1", &face_ratios),
        tally("slope of ln p̄ (cells)", "2 (inertial)", &slope(&f.slopes)),
        tally(
            "slope of ln p_face",
            "2 (inertial)",
            &slope(&made.face_slopes),
        ),
        tally(
            "standoff (first threshold)",
            "its change from σ_coh = 0",
            &changes(true),
        ),
        tally(
            "standoff (first threshold)",
            "its change from the next lower velocity",
            &changes(false),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_wording_for_every_verdict() {
        assert_eq!(verdict(0.5, Some(0.1)), "resolved at 5 SE");
        assert_eq!(verdict(-0.5, Some(0.2)), "resolved at 2.5 SE");
        assert_eq!(verdict(0.1, Some(0.1)), "not resolved (SE ≥ |effect|)");
        assert_eq!(verdict(0.1, None), "not resolved (no SE)");
        assert_eq!(verdict(0.1, Some(f64::NAN)), "not resolved (no SE)");
        let t = tally(
            "x",
            "y",
            &[
                Verdict {
                    effect: 1.0,
                    se: Some(0.5),
                },
                Verdict {
                    effect: 1.0,
                    se: Some(0.1),
                },
                Verdict {
                    effect: 1.0,
                    se: None,
                },
            ],
        );
        assert_eq!((t.resolved, t.total), (2, 3));
        assert_eq!(t.range, Some((2.0, 10.0)));
    }
}
