//! Replicas: cases that differ only in their packing seed (a sweep's `replicas = N`, or
//! any param whose key ends in `seed` or `replica`) are one *group*, and a group's numbers
//! are the mean over its usable runs.
//!
//! For each quantity X of a group of N usable runs (p̄ over the cells, p at mid-depth, the
//! face load):
//! - **mean** X̄ = (1/N)·Σ X_i;
//! - **run-to-run SE** = s/√N, s the standard deviation over the runs (N − 1 in the
//!   denominator; None for N < 2);
//! - **within-run SE** of the mean = √(Σ SE_i²)/N from each run's own SE (the summary's
//!   SE of p̄, [`super::analysis::Run::pressure_within_se_pa`], where it has one, else the
//!   report's n_eff rule; the face load's SE — batch means alone in summaries without
//!   `se_rule`);
//! - **ratio** run-to-run / within-run: near 1 when each run's SE holds the run-to-run
//!   noise; well above 1 when the runs differ by more than their own noise (another packing
//!   is another flow), below 1 when the within-run SE is conservative. With N runs the
//!   run-to-run SE itself is uncertain by about 1/√(2(N − 1)) (50 % at N = 3).
//!
//! The group's run (for the decomposition, the slopes and the charts over velocity) has
//! each cell's mean over the runs, with the SE of the mean: the run-to-run SE from
//! [`RUN_TO_RUN_MIN`] runs on, else the within-run SE.

use super::analysis::{depth_average, Run};
use std::collections::BTreeMap;

/// From how many runs a group's SE is the run-to-run one.
pub const RUN_TO_RUN_MIN: usize = 3;

/// Whether a param key is a replica's own (its packing seed, its replica number).
#[must_use]
pub fn is_replica_key(key: &str) -> bool {
    let last = key.rsplit('.').next().unwrap_or(key);
    last.ends_with("seed") || last == "replica"
}

/// One quantity over a group.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// Mean over the runs.
    pub mean: f64,
    /// std over the runs / √N (None for N < 2).
    pub run_to_run_se: Option<f64>,
    /// √(Σ SE_i²)/N (None when a run has no SE).
    pub within_se: Option<f64>,
    /// Runs.
    pub n: usize,
}

impl Spread {
    /// Of (value, SE) per run; None without runs.
    #[must_use]
    pub fn of(values: &[(f64, Option<f64>)]) -> Option<Spread> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let k = n as f64;
        let mean = values.iter().map(|v| v.0).sum::<f64>() / k;
        let run_to_run_se = (n >= 2).then(|| {
            let var = values.iter().map(|v| (v.0 - mean).powi(2)).sum::<f64>() / (k - 1.0);
            (var / k).sqrt()
        });
        let within_se = values
            .iter()
            .map(|v| v.1)
            .collect::<Option<Vec<f64>>>()
            .map(|e| e.iter().map(|e| e * e).sum::<f64>().sqrt() / k);
        Some(Spread {
            mean,
            run_to_run_se,
            within_se,
            n,
        })
    }

    /// Run-to-run SE over within-run SE.
    #[must_use]
    pub fn ratio(&self) -> Option<f64> {
        match (self.run_to_run_se, self.within_se) {
            (Some(a), Some(b)) if b > 0.0 => Some(a / b),
            _ => None,
        }
    }

    /// The SE the group's mean carries: run-to-run from [`RUN_TO_RUN_MIN`] runs, else
    /// within-run.
    #[must_use]
    pub fn se(&self) -> Option<f64> {
        if self.n >= RUN_TO_RUN_MIN {
            self.run_to_run_se
        } else {
            self.within_se
        }
    }
}

/// A group of replicas.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Case ids, in case order.
    pub ids: Vec<String>,
    /// Usable runs of it.
    pub usable: usize,
    /// p̄ over the cells, Pa.
    pub pressure: Option<Spread>,
    /// p at mid-depth (the study's), Pa.
    pub pressure_mid: Option<Spread>,
    /// The face load, Pa.
    pub face: Option<Spread>,
    /// The group's run: the first run with each cell's mean over the usable runs (see
    /// the module docs); the first run itself when no run is usable.
    pub run: Run,
}

/// A group key: the params without the replica keys (key, value as JSON), and the build.
type Key = (Vec<(String, String)>, String);

/// A run's value of a quantity with its own SE.
type Reading = Option<(f64, Option<f64>)>;

/// The group key of a run: its params without the replica keys, and its build.
fn key(r: &Run) -> Key {
    let params = r
        .params
        .iter()
        .filter(|(k, _)| !is_replica_key(k))
        .map(|(k, v)| (k.clone(), v.to_string()))
        .collect();
    (params, r.facts.build.clone())
}

/// `label` without its replica parts (`velocity=2, seed=7` → `velocity=2`).
fn base_label(label: &str) -> String {
    let parts: Vec<&str> = label
        .split(", ")
        .filter(|p| !p.split('=').next().is_some_and(is_replica_key))
        .collect();
    if parts.is_empty() {
        label.to_owned()
    } else {
        parts.join(", ")
    }
}

/// The replica groups of `runs`, in the order of each group's first case.
#[must_use]
pub fn groups(runs: &[Run]) -> Vec<Group> {
    let mut order: Vec<Key> = Vec::new();
    let mut members: BTreeMap<Key, Vec<&Run>> = BTreeMap::new();
    for r in runs {
        let k = key(r);
        if !members.contains_key(&k) {
            order.push(k.clone());
        }
        members.entry(k).or_default().push(r);
    }
    order.into_iter().map(|k| group(&members[&k])).collect()
}

fn group(runs: &[&Run]) -> Group {
    let usable: Vec<&Run> = runs.iter().copied().filter(|r| r.usable()).collect();
    let spread = |f: &dyn Fn(&Run) -> Reading| {
        let v: Option<Vec<_>> = usable.iter().map(|r| f(r)).collect();
        v.and_then(|v| Spread::of(&v))
    };
    let pressure = spread(&|r| {
        r.pressure_pa
            .map(|p| (p, r.pressure_within_se_pa.or(r.pressure_se_pa)))
    });
    let pressure_mid = spread(&|r| {
        let s = r.study?;
        s.pressure_mid_pa.map(|p| (p, s.pressure_mid_se_pa))
    });
    let face = spread(&|r| r.face.map(|f| (f.pressure_mean_pa, f.pressure_se_pa)));
    let first = usable.first().copied().unwrap_or(runs[0]);
    let mut run = first.clone();
    if usable.len() > 1 {
        run.label = format!(
            "{} (mean of {} replicas)",
            base_label(&first.label),
            usable.len()
        );
        run.params.retain(|k, _| !is_replica_key(k));
        // each cell height the first run has and every other run has too
        run.heights.retain(|h| {
            usable.iter().all(|r| {
                r.heights
                    .iter()
                    .any(|g| (g.height_m - h.height_m).abs() < 1e-6)
            })
        });
        for h in &mut run.heights {
            let cells: Vec<(f64, Option<f64>)> = usable
                .iter()
                .filter_map(|r| {
                    r.heights
                        .iter()
                        .find(|g| (g.height_m - h.height_m).abs() < 1e-6)
                        .map(|g| {
                            (
                                g.pressure_mean_pa,
                                Some(g.standard_error_pa).filter(|e| e.is_finite()),
                            )
                        })
                })
                .collect();
            if let Some(s) = Spread::of(&cells) {
                h.pressure_mean_pa = s.mean;
                h.standard_error_pa = s.se().unwrap_or(f64::NAN);
                h.halves = None;
            }
        }
        let (mean, se) = depth_average(
            run.heights
                .iter()
                .map(|h| (h.pressure_mean_pa, h.standard_error_pa)),
        );
        run.pressure_pa = (!run.heights.is_empty()).then_some(mean);
        run.pressure_se_pa = run.pressure_pa.and(Some(se).filter(|e| e.is_finite()));
        let mean_of = |f: &dyn Fn(&Run) -> Option<f64>| {
            let v: Option<Vec<f64>> = usable.iter().map(|r| f(r)).collect();
            v.map(|v| v.iter().sum::<f64>() / v.len() as f64)
        };
        run.bulk_density_kg_m3 = mean_of(&|r| r.bulk_density_kg_m3);
        run.sigma_zz_pa = mean_of(&|r| r.sigma_zz_pa);
        run.bond_number = mean_of(&|r| r.bond_number);
        run.force_median_n = mean_of(&|r| r.force_median_n);
        if let (Some(st), Some(pm)) = (run.study.as_mut(), pressure_mid) {
            st.pressure_mid_pa = Some(pm.mean);
            st.pressure_mid_se_pa = pm.se();
            st.bond_number = mean_of(&|r| r.study.and_then(|s| s.bond_number));
        }
        if let (Some(fl), Some(fs)) = (run.face.as_mut(), face) {
            fl.pressure_mean_pa = fs.mean;
            fl.pressure_se_pa = fs.se();
        }
    }
    Group {
        ids: runs.iter().map(|r| r.id.clone()).collect(),
        usable: usable.len(),
        pressure,
        pressure_mid,
        face,
        run,
    }
}

/// Whether any group has more than one run.
#[must_use]
pub fn any(groups: &[Group]) -> bool {
    groups.iter().any(|g| g.ids.len() > 1)
}

/// The group runs, standing for the runs in the decomposition, the slopes and the charts
/// over velocity.
#[must_use]
pub fn runs(groups: &[Group]) -> Vec<Run> {
    groups.iter().map(|g| g.run.clone()).collect()
}
