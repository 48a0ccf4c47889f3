//! Pressure against velocity on log–log axes with ± SE bars, by the study's definitions
//! (p at mid-depth, the cells' profile interpolated at h/2, against the depth-averaged
//! imposed velocity v), one series per profile and cohesion, with the inertial line
//! ρ·v²/2 of each profile drawn dashed (ρ the mean measured bulk density of its
//! cohesionless runs, or `--density`). A sweep's report draws its own profile; the
//! study-level page ([`crate::study::across`]) draws plug and shear together.

use super::ChartError;
use super::{axes, builder, colour, err, frame, log_range, Chart, Figure, Mark, Writer};
use crate::study::analysis::{fmt_num, fmt_sig, grid, GridKey, Run};
use crate::study::facts::Profile;
use crate::study::{Findings, Notes};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;

/// A point: v (m/s), p (kPa), SE (kPa).
pub type Point = (f64, f64, f64);
/// One series: a legend and its points.
pub type Series = (String, Vec<Point>);

/// The chart.
pub struct LogLog {
    /// Title.
    pub title: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Inertial lines: (legend, ρ kg/m³).
    pub inertial: Vec<(String, f64)>,
}

impl Chart for LogLog {
    fn size(&self) -> (u32, u32) {
        let rows = (self.series.len() + self.inertial.len() + 1) as u32;
        (1200, (120 + 26 * rows).max(660))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let mut entries = super::line_entries(self.series.iter().map(|s| &s.0));
        let dark = |k: usize| {
            let g = (40 + 70 * k.min(2)) as u8;
            RGBColor(g, g, g)
        };
        for (k, (l, _)) in self.inertial.iter().enumerate() {
            entries.push((l.clone(), Mark::Dashed(dark(k))));
        }
        entries.push(("bars: ± 1 SE".to_owned(), Mark::Cross(BLACK)));
        let plot = frame(root, &self.title, 400, &entries)?;
        let pts = || self.series.iter().flat_map(|s| s.1.iter());
        let xr = log_range(pts().map(|p| p.0));
        let line = |rho: f64, v: f64| 0.5 * rho * v * v * 1e-3;
        let yr = log_range(pts().flat_map(|p| [p.1, p.1 + p.2, p.1 - p.2]).chain(
            self.inertial.iter().flat_map(|(_, rho)| {
                let lo = pts().map(|p| p.0).fold(f64::INFINITY, f64::min);
                let hi = pts().map(|p| p.0).fold(0.0, f64::max);
                [line(*rho, lo), line(*rho, hi)]
            }),
        ));
        let (x0, x1) = (xr.start, xr.end);
        let mut chart = builder(&plot)
            .build_cartesian_2d(xr.log_scale(), yr.log_scale())
            .map_err(err)?;
        axes(
            &mut chart,
            "depth-averaged imposed velocity v (m/s; study's definition)",
            "p at mid-depth (cells interpolated at h/2, kPa)",
            [true, true],
        )?;
        for (k, (_, rho)) in self.inertial.iter().enumerate() {
            let xs: Vec<(f64, f64)> = (0..=40)
                .map(|i| {
                    let v = x0 * (x1 / x0).powf(f64::from(i) / 40.0);
                    (v, line(*rho, v))
                })
                .collect();
            chart
                .draw_series(DashedLineSeries::new(xs, 8, 6, dark(k).stroke_width(2)))
                .map_err(err)?;
        }
        for (k, (_, pts)) in self.series.iter().enumerate() {
            let c = colour(k);
            chart
                .draw_series(
                    pts.iter()
                        .filter(|p| p.2.is_finite() && p.1 - p.2 > 0.0)
                        .map(|p| {
                            ErrorBar::new_vertical(
                                p.0,
                                p.1 - p.2,
                                p.1,
                                p.1 + p.2,
                                c.stroke_width(1),
                                8,
                            )
                        }),
                )
                .map_err(err)?;
            let mut sorted: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            super::polyline(&mut chart, &sorted, c, 5)?;
        }
        Ok(())
    }
}

/// The series and inertial lines of one sweep's runs: per profile and cohesion, the
/// first usable run at each velocity with a positive p at mid-depth; ρ per profile (see
/// the module docs). `tag` goes before each legend (a sweep's name on the study page).
#[must_use]
pub fn series_of(
    runs: &[Run],
    density: Option<f64>,
    tag: &str,
) -> (Vec<Series>, Vec<(String, f64)>) {
    let g = grid(runs, &mut Notes::default());
    let mut by: BTreeMap<(Profile, i64), Vec<Point>> = BTreeMap::new();
    for (&(profile, _, sk), r) in &g {
        let Some(st) = r.study else { continue };
        if let Some(p) = st.pressure_mid_pa.filter(|p| *p > 0.0) {
            by.entry((profile, sk)).or_default().push((
                st.velocity_mps,
                p * 1e-3,
                st.pressure_mid_se_pa.map_or(f64::NAN, |e| e * 1e-3),
            ));
        }
    }
    let series = by
        .into_iter()
        .map(|((p, sk), pts)| {
            (
                format!(
                    "{tag}{} σ_coh = {} kPa",
                    p.name(),
                    fmt_num(sk as f64 * 1e-6)
                ),
                pts,
            )
        })
        .collect();
    let lines = inertial_density(&g, density)
        .into_iter()
        .map(|(p, r)| {
            (
                format!("{tag}{} ρv²/2, ρ = {} kg/m³", p.name(), fmt_sig(r, 3)),
                r,
            )
        })
        .collect();
    (series, lines)
}

/// The density of each profile's inertial line, kg/m³: `density` when given, else the
/// mean measured bulk density of the cohesionless runs of `grid` of that profile
/// (profiles without one are left out).
#[must_use]
pub fn inertial_density(
    grid: &BTreeMap<GridKey, &Run>,
    density: Option<f64>,
) -> BTreeMap<Profile, f64> {
    let mut rho: BTreeMap<Profile, Vec<f64>> = BTreeMap::new();
    for (&(profile, _, sk), r) in grid {
        if sk == 0 {
            if let Some(d) = r.bulk_density_kg_m3 {
                rho.entry(profile).or_default().push(d);
            }
        }
    }
    rho.into_iter()
        .filter(|(_, ds)| !ds.is_empty())
        .map(|(p, ds)| {
            (
                p,
                density.unwrap_or(ds.iter().sum::<f64>() / ds.len() as f64),
            )
        })
        .collect()
}

/// The log–log chart of a sweep (`loglog_pressure_velocity`), when it has points.
///
/// # Errors
///
/// One line when the chart cannot be written.
pub fn figure(
    f: &Findings,
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    let (series, inertial) = series_of(&f.merged, f.opts.density_kg_m3, "");
    if series.is_empty() {
        notes.push("no usable run has a positive pressure at mid-depth: no log–log chart".into());
        return Ok(None);
    }
    let chart = LogLog {
        title: "Pressure against velocity (log–log, the study's definitions)".into(),
        series,
        inertial,
    };
    w.write("loglog_pressure_velocity", &chart)?;
    Ok(Some(Figure {
        stem: "loglog_pressure_velocity".into(),
        title: "Pressure at mid-depth against depth-averaged velocity, log–log".into(),
        caption: caption(),
    }))
}

/// How to read the chart.
#[must_use]
pub fn caption() -> String {
    "By the study's definitions: p at mid-depth (the cells' window means interpolated linearly at h/2) \
     against the depth-averaged imposed velocity v (plug: U; shear: half the surface velocity); bars ± one \
     SE of the interpolated value (from the two cells' SE). Dashed: the inertial pressure ρv²/2 with ρ the mean \
     measured bulk density of the cohesionless runs of that profile (the control spheres at mid-depth \
     upstream) unless --density gives one; a slope of 2 on these axes is purely inertial."
        .into()
}
