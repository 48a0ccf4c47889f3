//! The charts of a reference sweep (velocity × cohesion).
//!
//! Which runs a chart shows, when it cannot show all:
//! - the contact-force profile, the pressure profiles and the force-chain section are of
//!   one velocity per profile, U*: the velocity with the most usable runs (ties: the
//!   highest); the section is of the run at U* with the largest cohesion that has a
//!   `force_chains.csv` (else the first run that has one); the plan views are of every run
//!   at U* that has a `plan_view.csv` or a `plan_chains.csv`.

use super::ChartError;
use super::{
    axes, builder, colour, err, frame, linear_range, log_range, polyline, Chart, Figure, Mark,
    Writer,
};
use crate::study::analysis::{self, fmt_num, Decomposition, GridKey, Run};
use crate::study::facts::Profile;
use crate::study::{load, Findings, Notes};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;

const KPA: f64 = 1e-3;

/// Data points (x, y).
type Points = Vec<(f64, f64)>;
/// Points with a ± error each: (x, y, e).
type ErrorPoints = Vec<(f64, f64, f64)>;
/// Per height: (z m, mean kPa, std kPa, std/mean).
type HeightRow = (f64, f64, f64, f64);

/// "σ = 5 kPa" for a cohesion in Pa.
fn sigma_label(s: f64) -> String {
    format!("σ_coh = {} kPa", fmt_num(s * 1e-3))
}

/// Draw every reference chart that has data.
pub fn all(f: &Findings, w: &mut Writer, notes: &mut Notes) -> Result<Vec<Figure>, ChartError> {
    let grid = analysis::grid(&f.merged, &mut Notes::default());
    let profiles: Vec<Profile> = {
        let mut p: Vec<Profile> = grid.keys().map(|k| k.0).collect();
        p.dedup();
        p
    };
    if profiles.is_empty() {
        notes.push(
            "no usable run has a profile, a velocity and a cohesion: no reference charts".into(),
        );
        return Ok(Vec::new());
    }
    let mut figures = Vec::new();
    for &p in &profiles {
        figures.extend(pressure_velocity(f, &grid, p, w, notes)?);
    }
    figures.extend(super::loglog::figure(f, w, notes)?);
    figures.extend(pressure_bond(f, w, notes)?);
    figures.extend(amplification(f, w, notes)?);
    figures.extend(standoff_froude(f, w, notes)?);
    figures.extend(standoff_threshold(f, w, notes)?);
    for &p in &profiles {
        let at = u_star(&grid, p);
        figures.extend(force_profile(f, &grid, p, at, w, notes)?);
        figures.extend(pressure_profiles(&grid, p, at, w)?);
    }
    figures.extend(super::section::chains_figure(
        f,
        &grid,
        profiles[0],
        u_star(&grid, profiles[0]),
        w,
        notes,
    )?);
    for &p in &profiles {
        let runs = at_velocity(&grid, p, u_star(&grid, p));
        figures.extend(super::plan::figures(f, &runs, w, notes)?);
    }
    Ok(figures)
}

/// U* of a profile (µm/s key): the velocity with the most usable runs, ties the highest.
#[must_use]
pub fn u_star(grid: &BTreeMap<GridKey, &Run>, p: Profile) -> i64 {
    let mut count: BTreeMap<i64, usize> = BTreeMap::new();
    for k in grid.keys().filter(|k| k.0 == p) {
        *count.entry(k.1).or_default() += 1;
    }
    count
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(a.0.cmp(&b.0)))
        .map_or(0, |(u, _)| u)
}

/// The runs of a profile at velocity key `u`, by increasing cohesion.
pub(super) fn at_velocity<'a>(
    grid: &BTreeMap<GridKey, &'a Run>,
    p: Profile,
    u: i64,
) -> Vec<&'a Run> {
    grid.iter()
        .filter(|(k, _)| k.0 == p && k.1 == u)
        .map(|(_, r)| *r)
        .collect()
}

// --- pressure against velocity, with the decomposition bands ----------------------------

struct PressureVelocity {
    title: String,
    /// Per cohesion: (σ, [(U, p̄ kPa)]).
    series: Vec<(f64, Vec<(f64, f64)>)>,
    /// Per velocity with a decomposition: (U, inertial, p0, p at the largest σ) in kPa.
    bands: Vec<(f64, f64, f64, f64)>,
    density: String,
}

impl Chart for PressureVelocity {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let band = [
            RGBColor(70, 130, 220),
            RGBColor(240, 150, 40),
            RGBColor(60, 170, 80),
        ];
        let mut entries: Vec<(String, Mark)> = Vec::new();
        if !self.bands.is_empty() {
            entries.push((
                format!("inertial ρu²/2 ({})", self.density),
                Mark::Band(band[0]),
            ));
            entries.push(("frictional p(0) − inertial".into(), Mark::Band(band[1])));
            entries.push(("cohesive p(σ) − p(0)".into(), Mark::Band(band[2])));
        }
        for (k, (s, _)) in self.series.iter().enumerate() {
            entries.push((sigma_label(*s), Mark::Line(colour(k))));
        }
        let plot = frame(root, &self.title, 300, &entries)?;
        let xs = self.series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.1.iter().map(|p| p.1))
            .chain(self.bands.iter().flat_map(|b| [b.1, b.2, b.3]));
        let mut chart = builder(&plot)
            .build_cartesian_2d(linear_range(xs, false), linear_range(ys, true))
            .map_err(err)?;
        axes(
            &mut chart,
            "depth-averaged imposed velocity v (m/s)",
            "p̄ over cells, depth-averaged (kPa)",
            [false, false],
        )?;
        let layers = [
            (
                band[0],
                self.bands
                    .iter()
                    .map(|b| (b.0, 0.0, b.1))
                    .collect::<Vec<_>>(),
            ),
            (
                band[1],
                self.bands.iter().map(|b| (b.0, b.1, b.2)).collect(),
            ),
            (
                band[2],
                self.bands.iter().map(|b| (b.0, b.2, b.3)).collect(),
            ),
        ];
        for (c, pts) in layers {
            if pts.len() < 2 {
                continue;
            }
            let mut poly: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.2)).collect();
            poly.extend(pts.iter().rev().map(|p| (p.0, p.1)));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.3).filled())))
                .map_err(err)?;
        }
        for (k, (_, pts)) in self.series.iter().enumerate() {
            polyline(&mut chart, pts, colour(k), 5)?;
        }
        Ok(())
    }
}

fn pressure_velocity(
    f: &Findings,
    grid: &BTreeMap<GridKey, &Run>,
    p: Profile,
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    let mut by_sigma: BTreeMap<i64, Vec<(f64, f64)>> = BTreeMap::new();
    for (k, r) in grid.iter().filter(|(k, _)| k.0 == p) {
        if let Some(pr) = r.pressure_pa {
            by_sigma
                .entry(k.2)
                .or_default()
                .push((k.1 as f64 * 1e-6, pr * KPA));
        }
    }
    let series: Vec<(f64, Vec<(f64, f64)>)> = by_sigma
        .into_iter()
        .map(|(s, v)| (s as f64 * 1e-3, v))
        .collect();
    let d: Vec<&Decomposition> = f.decomposition.iter().filter(|d| d.profile == p).collect();
    let mut bands = Vec::new();
    for zero in d.iter().filter(|d| d.sigma_coh_pa == 0.0) {
        let top = d
            .iter()
            .filter(|x| x.velocity_mps == zero.velocity_mps)
            .max_by(|a, b| a.sigma_coh_pa.total_cmp(&b.sigma_coh_pa))
            .map_or(zero.pressure_pa, |x| x.pressure_pa);
        bands.push((
            zero.velocity_mps,
            zero.inertial_pa * KPA,
            zero.cohesionless_pa * KPA,
            top * KPA,
        ));
    }
    bands.sort_by(|a, b| a.0.total_cmp(&b.0));
    if bands.is_empty() {
        notes.push(format!(
            "{} flow: no velocity has a decomposition, so the pressure–velocity chart has no bands",
            p.name()
        ));
    }
    let density = match f.opts.density_kg_m3 {
        Some(rho) => format!("ρ = {} kg/m³", fmt_num(rho)),
        None => "ρ measured, σ = 0".into(),
    };
    let stem = format!("pressure_velocity_{}", p.name());
    let chart = PressureVelocity {
        title: format!("Pressure against velocity, {} flow", p.name()),
        series,
        bands,
        density,
    };
    w.write(&stem, &chart)?;
    Ok(Some(Figure {
        stem,
        title: format!("Pressure against imposed velocity per cohesion ({} flow)", p.name()),
        caption: "Lines: the depth-averaged cell pressure p̄ of each cohesion. Stacked bands: inertial ρu²/2 \
                  (from 0), frictional (up to the cohesionless p̄), cohesive (up to the largest cohesion's p̄)."
            .into(),
    }))
}

// --- scatter charts: pressure against Bo, amplification against Bo/Fr, standoff against Fr

/// A scatter/line chart over named series.
struct Scatter {
    title: String,
    x_desc: String,
    y_desc: String,
    log_x: bool,
    log_y: bool,
    /// (legend, points); the points of a series are joined in x order.
    series: Vec<(String, Points)>,
    /// A dashed horizontal reference line (value, legend).
    reference: Option<(f64, String)>,
    /// Vertical error bars (x, y, ±e) per series, in the series' colour (may be empty).
    error_bars: Vec<ErrorPoints>,
}

impl Scatter {
    fn draw_on<DB: DrawingBackend, X, Y>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
        x_range: (f64, f64),
    ) -> Result<(), ChartError>
    where
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        axes(chart, &self.x_desc, &self.y_desc, [self.log_x, self.log_y])?;
        if let Some((y, _)) = &self.reference {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x_range.0, *y), (x_range.1, *y)],
                    8,
                    6,
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
        }
        for (k, bars) in self.error_bars.iter().enumerate() {
            let style = colour(k).stroke_width(1);
            chart
                .draw_series(
                    bars.iter()
                        .filter(|b| b.2.is_finite() && (!self.log_y || b.1 - b.2 > 0.0))
                        .map(|b| ErrorBar::new_vertical(b.0, b.1 - b.2, b.1, b.1 + b.2, style, 8)),
                )
                .map_err(err)?;
        }
        for (k, (_, pts)) in self.series.iter().enumerate() {
            let mut sorted = pts.clone();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            polyline(chart, &sorted, colour(k), 5)?;
        }
        Ok(())
    }
}

impl Chart for Scatter {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let mut entries: Vec<(String, Mark)> = self
            .series
            .iter()
            .enumerate()
            .map(|(k, (l, _))| (l.clone(), Mark::Line(colour(k))))
            .collect();
        if let Some((_, l)) = &self.reference {
            entries.push((l.clone(), Mark::Dashed(BLACK)));
        }
        let plot = frame(root, &self.title, 260, &entries)?;
        let xs = || self.series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
        let ys = || {
            self.series
                .iter()
                .flat_map(|s| s.1.iter().map(|p| p.1))
                .chain(self.reference.iter().map(|r| r.0))
                .chain(
                    self.error_bars
                        .iter()
                        .flatten()
                        .filter(|b| b.2.is_finite())
                        .flat_map(|b| [b.1 - b.2, b.1 + b.2])
                        .filter(|y| !self.log_y || *y > 0.0),
                )
        };
        let xr = if self.log_x {
            log_range(xs())
        } else {
            linear_range(xs(), false)
        };
        let yr = if self.log_y {
            log_range(ys())
        } else {
            linear_range(ys(), true)
        };
        let span = (xr.start, xr.end);
        match (self.log_x, self.log_y) {
            (true, true) => self.draw_on(
                &mut builder(&plot)
                    .build_cartesian_2d(xr.log_scale(), yr.log_scale())
                    .map_err(err)?,
                span,
            ),
            (true, false) => self.draw_on(
                &mut builder(&plot)
                    .build_cartesian_2d(xr.log_scale(), yr)
                    .map_err(err)?,
                span,
            ),
            (false, true) => self.draw_on(
                &mut builder(&plot)
                    .build_cartesian_2d(xr, yr.log_scale())
                    .map_err(err)?,
                span,
            ),
            (false, false) => self.draw_on(
                &mut builder(&plot).build_cartesian_2d(xr, yr).map_err(err)?,
                span,
            ),
        }
    }
}

/// Froude bins: the distinct Fr (to 2 significant digits) when at most 8, else 6 equal
/// bins over the range; returns the bin of each value and the bins' names.
fn froude_bins(values: &[f64]) -> (Vec<usize>, Vec<String>) {
    let round = |v: f64| {
        let s = format!("{v:.1e}");
        s.parse::<f64>().unwrap_or(v)
    };
    let mut distinct: Vec<f64> = values.iter().map(|v| round(*v)).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() <= 8 {
        let bin = values
            .iter()
            .map(|v| distinct.iter().position(|d| *d == round(*v)).unwrap_or(0))
            .collect();
        return (
            bin,
            distinct
                .iter()
                .map(|d| format!("Fr ≈ {}", fmt_num(*d)))
                .collect(),
        );
    }
    let (lo, hi) = (distinct[0], distinct[distinct.len() - 1]);
    let n = 6;
    let width = (hi - lo) / n as f64;
    let bin = values
        .iter()
        .map(|v| (((v - lo) / width).floor() as usize).min(n - 1))
        .collect();
    let names = (0..n)
        .map(|k| {
            format!(
                "Fr {}–{}",
                fmt_num(lo + width * k as f64),
                fmt_num(lo + width * (k + 1) as f64)
            )
        })
        .collect();
    (bin, names)
}

fn pressure_bond(
    f: &Findings,
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    let pts: Vec<(f64, f64, f64)> = f
        .merged
        .iter()
        .filter(|r| r.usable())
        .filter_map(|r| {
            let st = r.study?;
            Some((
                st.bond_number.filter(|b| *b > 0.0)?,
                st.pressure_mid_pa? * KPA,
                st.froude,
            ))
        })
        .collect();
    if pts.is_empty() {
        notes.push(
            "no usable run has a positive Bond number and a Froude number: no pressure–Bo chart"
                .into(),
        );
        return Ok(None);
    }
    let (bins, names) = froude_bins(&pts.iter().map(|p| p.2).collect::<Vec<_>>());
    let series = names
        .into_iter()
        .enumerate()
        .map(|(k, n)| {
            let v = pts
                .iter()
                .zip(&bins)
                .filter(|(_, b)| **b == k)
                .map(|(p, _)| (p.0, p.1))
                .collect();
            (n, v)
        })
        .filter(|(_, v): &(String, Vec<(f64, f64)>)| !v.is_empty())
        .collect();
    let chart = Scatter {
        title: "Pressure against Bond number, per Froude number".into(),
        x_desc: "Bo (study: σ_coh/σzz at mid-depth)".into(),
        y_desc: "p at mid-depth (cells interpolated at h/2, kPa)".into(),
        log_x: true,
        log_y: false,
        series,
        reference: None,
        error_bars: Vec::new(),
    };
    w.write("pressure_bond", &chart)?;
    Ok(Some(Figure {
        stem: "pressure_bond".into(),
        title: "Pressure against Bo per Fr".into(),
        caption: "By the study's definitions: p at mid-depth, Bo with σzz at mid-depth, one colour per bin of \
                  Fr = v/√(g·h/2) (v depth-averaged); cohesionless runs (Bo = 0) are not on the log axis."
            .into(),
    }))
}

fn amplification(
    f: &Findings,
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    // (Bo/Fr, amplification, its SE) per profile and velocity.
    let mut by_u: BTreeMap<(Profile, i64), ErrorPoints> = BTreeMap::new();
    for d in f
        .decomposition
        .iter()
        .filter(|d| d.sigma_coh_pa > 0.0 && d.amplification.is_finite())
    {
        if let Some(x) = d.study_bo_over_fr().filter(|x| *x > 0.0) {
            by_u.entry((d.profile, (d.velocity_mps * 1e6).round() as i64))
                .or_default()
                .push((x, d.amplification, d.amplification_se.unwrap_or(f64::NAN)));
        }
    }
    if by_u.is_empty() {
        notes.push("no cohesive run has a decomposition and Bo/Fr: no amplification chart".into());
        return Ok(None);
    }
    let series = by_u
        .iter()
        .map(|((p, u), v)| {
            (
                format!("{} U = {} m/s", p.name(), fmt_num(*u as f64 * 1e-6)),
                v.iter().map(|b| (b.0, b.1)).collect(),
            )
        })
        .collect();
    let chart = Scatter {
        title: "Cohesive amplification against Bo/Fr".into(),
        x_desc: "Bo/Fr (study: Fr = v/√(g h/2), Bo with σzz at mid-depth)".into(),
        y_desc: "p̄/p̄₀ (p̄ over cells)".into(),
        log_x: true,
        log_y: false,
        series,
        reference: Some((1.0, "no amplification".into())),
        error_bars: by_u.into_values().collect(),
    };
    w.write("amplification", &chart)?;
    Ok(Some(Figure {
        stem: "amplification".into(),
        title: "Cohesive amplification p̄/p̄₀ against Bo/Fr".into(),
        caption:
            "One colour per imposed velocity; Bo and Fr of the cohesive run by the study's definitions (Fr with \
                  the mid-flow depth h/2); the ratio of the depth-averaged cell pressures p̄ over the cells (lower noise \
                  than the two cells about h/2); bars: ± one standard error of the ratio (Definitions)."
                .into(),
    }))
}

/// The standoff at the first threshold against the study's Fr = v/√(g·h/2), one series
/// per profile and cohesion, each legend after `tag`: per replica group its mean over the
/// runs, with the bars ± the SE a comparison uses (run-to-run with the slab quantization;
/// none for one run).
pub(crate) fn standoff_series(f: &Findings, tag: &str) -> Vec<(String, Points, ErrorPoints)> {
    let mut by: BTreeMap<(Option<Profile>, i64), (Points, ErrorPoints)> = BTreeMap::new();
    for (r, s) in f.merged.iter().zip(&f.group_standoffs) {
        let (Some(st), Some(first), Some(sig)) = (r.study, s.first(), r.facts.sigma_coh_pa) else {
            continue;
        };
        let e = by
            .entry((r.facts.profile, (sig * 1e3).round() as i64))
            .or_default();
        e.0.push((st.froude, first.mean_m));
        e.1.push((st.froude, first.mean_m, first.se_m().unwrap_or(f64::NAN)));
    }
    by.into_iter()
        .map(|((p, s), (v, bars))| {
            let p = p.map_or("", Profile::name);
            (
                format!("{tag}{p} {}", sigma_label(s as f64 * 1e-3)),
                v,
                bars,
            )
        })
        .collect()
}

/// The chart of [`standoff_series`] at `thresholds[0]`.
pub(crate) fn standoff_chart(
    thresholds: &[f64],
    series: Vec<(String, Points, ErrorPoints)>,
) -> impl Chart {
    let (series, error_bars) = series.into_iter().map(|(l, p, b)| ((l, p), b)).unzip();
    Scatter {
        title: format!(
            "Standoff distance against Froude number (threshold {} × median)",
            fmt_num(thresholds[0])
        ),
        x_desc: "Fr (study: v/√(g h/2), v depth-averaged)".into(),
        y_desc: "standoff distance (m)".into(),
        log_x: false,
        log_y: false,
        series,
        reference: None,
        error_bars,
    }
}

fn standoff_froude(
    f: &Findings,
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    let t0 = f.opts.thresholds[0];
    let series = standoff_series(f, "");
    if series.is_empty() {
        notes.push(
            "no usable run has a force profile, a median contact force and Fr: no standoff charts"
                .into(),
        );
        return Ok(None);
    }
    w.write(
        "standoff_froude",
        &standoff_chart(&f.opts.thresholds, series),
    )?;
    Ok(Some(Figure {
        stem: "standoff_froude".into(),
        title: "Standoff distance against Fr".into(),
        caption: format!(
            "The furthest upstream extent of the mobilized domain at {} × the median contact force, per cohesion \
             (a run whose whole force profile is mobilized is drawn at the profile's length: a lower bound), \
             against the study's Fr = v/√(g·h/2) with v the depth-averaged imposed velocity; replicas: their \
             mean, bars ± √(SE_run² + w²/12) (the run-to-run SE and the slab quantization; no bar for one run).",
            fmt_num(t0)
        ),
    }))
}

fn standoff_threshold(
    f: &Findings,
    w: &mut Writer,
    _notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    let series: Vec<(String, Vec<(f64, f64)>)> = f
        .runs
        .iter()
        .zip(&f.standoffs)
        .filter(|(_, s)| !s.is_empty())
        .map(|(r, s)| {
            (
                r.label.clone(),
                s.iter().map(|x| (x.threshold, x.distance_m)).collect(),
            )
        })
        .collect();
    if series.is_empty() {
        return Ok(None);
    }
    let chart = Scatter {
        title: "Standoff distance against threshold".into(),
        x_desc: "threshold (× median contact force)".into(),
        y_desc: "standoff distance (m)".into(),
        log_x: false,
        log_y: false,
        series,
        reference: None,
        error_bars: Vec::new(),
    };
    w.write("standoff_threshold", &chart)?;
    Ok(Some(Figure {
        stem: "standoff_threshold".into(),
        title: "Sensitivity of the standoff distance to the threshold".into(),
        caption: "One line per run: how far upstream the mobilized domain reaches as the threshold rises.".into(),
    }))
}

// --- contact force against streamwise position --------------------------------------------

struct ForceProfile {
    title: String,
    /// (legend, [(x, the slab's time-averaged median force)], threshold × median).
    series: Vec<(String, Points, Option<f64>)>,
    threshold: f64,
}

impl Chart for ForceProfile {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let mut entries = super::line_entries(self.series.iter().map(|s| &s.0));
        entries.push((
            format!("dashed: {} × median force", fmt_num(self.threshold)),
            Mark::Dashed(BLACK),
        ));
        entries.push(("pylon leading edge (x = 0)".into(), Mark::Line(BLACK)));
        let plot = frame(root, &self.title, 300, &entries)?;
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.1.iter().map(|p| p.0))
            .chain([0.0]);
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.1.iter().map(|p| p.1).chain(s.2));
        let xr = linear_range(xs, false);
        let yr = linear_range(ys, true);
        let (x0, x1, ytop) = (xr.start, xr.end, yr.end);
        let mut chart = builder(&plot).build_cartesian_2d(xr, yr).map_err(err)?;
        axes(
            &mut chart,
            "streamwise position from the leading edge x (m, upstream < 0)",
            "slab median of |Fₙ|, time-averaged (N)",
            [false, false],
        )?;
        chart
            .draw_series(LineSeries::new(
                [(0.0, 0.0), (0.0, ytop)],
                BLACK.stroke_width(2),
            ))
            .map_err(err)?;
        for (k, (_, pts, level)) in self.series.iter().enumerate() {
            let c = colour(k);
            polyline(&mut chart, pts, c, 3)?;
            if let Some(l) = level {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x0, *l), (x1, *l)],
                        8,
                        6,
                        c.stroke_width(1),
                    ))
                    .map_err(err)?;
            }
        }
        Ok(())
    }
}

fn force_profile(
    f: &Findings,
    grid: &BTreeMap<GridKey, &Run>,
    p: Profile,
    u: i64,
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    let t0 = f.opts.thresholds[0];
    let mut series = Vec::new();
    for r in at_velocity(grid, p, u) {
        let Some(profile) = case(f, r).and_then(|c| c.pylon().map(|p| &p.force_profile)) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = profile.iter().map(|s| (s.x_m, s.force())).collect();
        if pts.is_empty() {
            continue;
        }
        series.push((
            sigma_label(r.facts.sigma_coh_pa.unwrap_or(0.0)),
            pts,
            r.force_median_n.map(|m| t0 * m),
        ));
    }
    let speed = fmt_num(u as f64 * 1e-6);
    if series.is_empty() {
        notes.push(format!(
            "{} flow at U = {speed} m/s: no run has a force profile, so there is no contact-force chart",
            p.name()
        ));
        return Ok(None);
    }
    let stem = format!("force_profile_{}", p.name());
    w.write(
        &stem,
        &ForceProfile {
            title: format!(
                "Contact force in front of the pylon, {} flow, U = {speed} m/s",
                p.name()
            ),
            series,
            threshold: t0,
        },
    )?;
    Ok(Some(Figure {
        stem,
        title: format!("Contact force against streamwise position ({} flow, U = {speed} m/s)", p.name()),
        caption: format!(
            "Time-averaged median normal contact force per slab, one line per cohesion; dashed: {} × each run's \
             median force (the mobilized domain is where the line stays above it, from x = 0 upstream).",
            fmt_num(t0)
        ),
    }))
}

/// The case record of a run.
pub(crate) fn case<'a>(f: &'a Findings, r: &Run) -> Option<&'a load::CaseRecord> {
    f.study.cases.iter().find(|c| c.case == r.id)
}

// --- pressure and fluctuation against height ------------------------------------------------

struct Profiles {
    title: String,
    /// (legend, [(height, mean kPa, std kPa, std/mean)]).
    series: Vec<(String, Vec<HeightRow>)>,
}

impl Chart for Profiles {
    fn size(&self) -> (u32, u32) {
        (1300, 660)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let entries: Vec<(String, Mark)> = self
            .series
            .iter()
            .enumerate()
            .map(|(k, s)| (s.0.clone(), Mark::Line(colour(k))))
            .collect();
        let plot = frame(root, &self.title, 220, &entries)?;
        let panels = plot.split_evenly((1, 2));
        let heights = || self.series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
        let spread = self
            .series
            .iter()
            .flat_map(|s| s.1.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2]));
        let mut left = height_panel(
            &panels[0],
            "mean ± std",
            spread,
            heights(),
            "cell pressure (kPa)",
        )?;
        for (k, (_, pts)) in self.series.iter().enumerate() {
            let c = colour(k);
            left.draw_series(pts.iter().filter(|p| p.2.is_finite()).map(|p| {
                ErrorBar::new_horizontal(p.0, p.1 - p.2, p.1, p.1 + p.2, c.stroke_width(2), 8)
            }))
            .map_err(err)?;
            let mean: Points = pts.iter().map(|p| (p.1, p.0)).collect();
            polyline(&mut left, &mean, c, 4)?;
        }
        let ratios = self.series.iter().flat_map(|s| s.1.iter().map(|p| p.3));
        let mut right = height_panel(
            &panels[1],
            "fluctuation",
            ratios,
            heights(),
            "pressure std / mean",
        )?;
        for (k, (_, pts)) in self.series.iter().enumerate() {
            let v: Points = pts
                .iter()
                .filter(|p| p.3.is_finite())
                .map(|p| (p.3, p.0))
                .collect();
            polyline(&mut right, &v, colour(k), 4)?;
        }
        Ok(())
    }
}

/// A panel with `x` values across and heights up (both from 0).
fn height_panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: impl IntoIterator<Item = f64>,
    heights: impl IntoIterator<Item = f64>,
    x_desc: &str,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, ChartError> {
    let mut chart = builder(area)
        .caption(caption, super::label_font())
        .build_cartesian_2d(linear_range(x, true), linear_range(heights, true))
        .map_err(err)?;
    axes(
        &mut chart,
        x_desc,
        "height above the floor (m)",
        [false, false],
    )?;
    Ok(chart)
}

fn pressure_profiles(
    grid: &BTreeMap<GridKey, &Run>,
    p: Profile,
    u: i64,
    w: &mut Writer,
) -> Result<Option<Figure>, ChartError> {
    let series: Vec<(String, Vec<HeightRow>)> = at_velocity(grid, p, u)
        .iter()
        .map(|r| {
            (
                sigma_label(r.facts.sigma_coh_pa.unwrap_or(0.0)),
                r.heights
                    .iter()
                    .map(|h| {
                        (
                            h.height_m,
                            h.pressure_mean_pa * KPA,
                            h.pressure_std_pa * KPA,
                            h.fluctuation,
                        )
                    })
                    .collect(),
            )
        })
        .collect();
    if series.is_empty() {
        return Ok(None);
    }
    let speed = fmt_num(u as f64 * 1e-6);
    let stem = format!("pressure_profiles_{}", p.name());
    w.write(
        &stem,
        &Profiles {
            title: format!("Pressure profiles, {} flow, U = {speed} m/s", p.name()),
            series,
        },
    )?;
    Ok(Some(Figure {
        stem,
        title: format!("Pressure profiles and fluctuation against height ({} flow, U = {speed} m/s)", p.name()),
        caption: "Left: each cell's mean pressure with ± one standard deviation of its samples; right: std/mean. \
                  One line per cohesion."
            .into(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn froude_bins_are_distinct_values_or_six_ranges() {
        let (b, n) = froude_bins(&[0.5, 1.0, 0.5, 1.5]);
        assert_eq!(b, vec![0, 1, 0, 2]);
        assert_eq!(n[0], "Fr ≈ 0.5");
        let many: Vec<f64> = (0..12).map(f64::from).collect();
        let (b, n) = froude_bins(&many);
        assert_eq!(n.len(), 6);
        assert_eq!(b[0], 0);
        assert_eq!(b[11], 5);
    }
}
