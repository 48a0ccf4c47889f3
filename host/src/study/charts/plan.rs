//! The plan-view chart at mid-height (the reference study's Figs 5a, 6b–c, 7b–c): two
//! panels over the same plan, x from the leading edge and y from the pylon's centre
//! line, equal scales. Top: the force chains of the mid-height slab at the end of the run
//! (`plan_chains.csv`; line width 1–6 px ∝ force and colour from yellow to dark red by
//! √force, weakest drawn first). Bottom: the window-averaged velocity field
//! (`plan_view.csv`) as arrows, one per plan cell (every k-th along each axis when the grid
//! is fine), length ∝ speed with the scale in the legend, colour by speed. Both: the
//! pylon's plan in grey and the mobilized domain's outline in plan at the first threshold
//! ([`crate::study::plan`]), black.

use super::ChartError;
use super::{axes, builder, err, frame, Chart, Figure, Mark, Writer};
use crate::study::analysis::{fmt_num, Run};
use crate::study::facts::Outline;
use crate::study::load::{self, Chain};
use crate::study::plan::{self, PlanDomain, VelocityCell};
use crate::study::{Findings, Notes};
use plotters::coord::Shift;
use plotters::prelude::*;

/// At most this many contacts are drawn (the strongest).
pub const MAX_SEGMENTS: usize = 30_000;
/// At most this many arrows along x.
pub const MAX_ARROWS_X: usize = 45;

/// Chart width, px; the legend panel's width, px.
const WIDTH: u32 = 1300;
const LEGEND: u32 = 290;

/// What a plan-view chart draws, in chart coordinates (x from the leading edge, y from
/// the centre line, m).
pub struct PlanChart {
    /// Title.
    pub title: String,
    /// Contacts (x0, y0, x1, y1, force N), weakest first.
    pub segments: Vec<(f64, f64, f64, f64, f64)>,
    /// Largest force drawn, N.
    pub max_force: f64,
    /// Arrows (x, y, u, v), m and m/s.
    pub arrows: Vec<(f64, f64, f64, f64)>,
    /// Largest speed of an arrow, m/s.
    pub max_speed: f64,
    /// Arrow length of `max_speed`, m.
    pub arrow_m: f64,
    /// One arrow every this many plan cells along each axis.
    pub every: i64,
    /// The pylon's plan polygon.
    pub pylon: Vec<(f64, f64)>,
    /// The mobilized domain's outline edges.
    pub outline: Vec<((f64, f64), (f64, f64))>,
    /// Threshold of the outline, × median.
    pub threshold: f64,
    /// Plan extent: x and y ranges.
    pub x: (f64, f64),
    /// Plan extent across, m.
    pub y: (f64, f64),
}

/// Colour from light yellow (0) to dark red (1).
fn heat(s: f64) -> RGBColor {
    let s = s.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * s) as u8;
    RGBColor(mix(250.0, 140.0), mix(210.0, 0.0), mix(90.0, 20.0))
}

/// Colour from light blue (0) to dark blue (1).
fn cold(s: f64) -> RGBColor {
    let s = s.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * s) as u8;
    RGBColor(mix(120.0, 10.0), mix(180.0, 30.0), mix(230.0, 120.0))
}

impl PlanChart {
    fn panel_px(&self) -> u32 {
        let plot_w = f64::from(WIDTH - LEGEND) - 84.0 - 28.0;
        let h = plot_w * (self.y.1 - self.y.0) / (self.x.1 - self.x.0);
        (h + 56.0 + 28.0).clamp(220.0, 700.0) as u32
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        chains: bool,
    ) -> Result<(), ChartError> {
        let mut chart = builder(area)
            .build_cartesian_2d(self.x.0..self.x.1, self.y.0..self.y.1)
            .map_err(err)?;
        axes(
            &mut chart,
            "streamwise position from the leading edge x (m)",
            "across, from the centre line y (m)",
            [false, false],
        )?;
        if chains {
            chart
                .draw_series(self.segments.iter().map(|&(x0, y0, x1, y1, f)| {
                    let s = (f / self.max_force).clamp(0.0, 1.0);
                    let w = 1 + (5.0 * s).round() as u32;
                    PathElement::new(vec![(x0, y0), (x1, y1)], heat(s.sqrt()).stroke_width(w))
                }))
                .map_err(err)?;
        } else {
            for &(x, y, u, v) in &self.arrows {
                let speed = u.hypot(v);
                let k = self.arrow_m / self.max_speed.max(1e-30);
                let (tx, ty) = (x + k * u, y + k * v);
                let c = cold(speed / self.max_speed.max(1e-30)).stroke_width(2);
                chart
                    .draw_series(std::iter::once(PathElement::new(vec![(x, y), (tx, ty)], c)))
                    .map_err(err)?;
                if speed > 0.0 {
                    // a small head: two strokes back from the tip at ±25°
                    let (dx, dy) = (tx - x, ty - y);
                    let head = 0.3;
                    for a in [0.436f64, -0.436] {
                        let (ca, sa) = (a.cos(), a.sin());
                        let hx = tx - head * (ca * dx - sa * dy);
                        let hy = ty - head * (sa * dx + ca * dy);
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![(tx, ty), (hx, hy)],
                                c,
                            )))
                            .map_err(err)?;
                    }
                }
            }
        }
        if !self.pylon.is_empty() {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    self.pylon.clone(),
                    RGBColor(90, 90, 90).mix(0.6).filled(),
                )))
                .map_err(err)?;
        }
        chart
            .draw_series(
                self.outline
                    .iter()
                    .map(|&(a, b)| PathElement::new(vec![a, b], BLACK.stroke_width(3))),
            )
            .map_err(err)?;
        Ok(())
    }
}

impl Chart for PlanChart {
    fn size(&self) -> (u32, u32) {
        (WIDTH, 2 * self.panel_px() + 48)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let entries = vec![
            ("top: force chains".to_owned(), Mark::Line(heat(0.1))),
            (
                format!("strongest: {} N", fmt_num(self.max_force)),
                Mark::Line(heat(1.0)),
            ),
            ("bottom: velocity field".to_owned(), Mark::Line(cold(0.2))),
            (
                format!(
                    "arrow {} m = {} m/s",
                    fmt_num(self.arrow_m),
                    fmt_num(self.max_speed)
                ),
                Mark::Line(cold(1.0)),
            ),
            ("pylon (plan)".to_owned(), Mark::Band(RGBColor(90, 90, 90))),
            (
                format!("mobilized, {} × median", fmt_num(self.threshold)),
                Mark::Line(BLACK),
            ),
        ];
        let plot = frame(root, &self.title, LEGEND, &entries)?;
        let (top, bottom) = plot.split_vertically(self.panel_px());
        self.panel(&top, true)?;
        self.panel(&bottom, false)
    }
}

/// The plan-view chart of run `r` from its velocity field, its plan contacts and its
/// mobilized domain; None when it has neither field nor contacts.
#[must_use]
pub fn chart(
    r: &Run,
    field: &[VelocityCell],
    chains: &[Chain],
    domain: Option<&PlanDomain>,
) -> Option<PlanChart> {
    if field.is_empty() && chains.is_empty() {
        return None;
    }
    let (sx, sy) = r
        .facts
        .outline
        .map_or((0.0, 0.0), |o| (o.leading_edge_m, o.centre_y_m));
    let mut segments: Vec<(f64, f64, f64, f64, f64)> = chains
        .iter()
        .filter(|c| c.force_n.is_finite() && c.from.iter().chain(&c.to).all(|v| v.is_finite()))
        .map(|c| {
            (
                c.from[0] - sx,
                c.from[1] - sy,
                c.to[0] - sx,
                c.to[1] - sy,
                c.force_n.abs(),
            )
        })
        .collect();
    segments.sort_by(|a, b| a.4.total_cmp(&b.4));
    if segments.len() > MAX_SEGMENTS {
        segments.drain(..segments.len() - MAX_SEGMENTS);
    }
    let max_force = segments.last().map_or(1.0, |s| s.4).max(1e-30);
    // the plan's extent: the field's cells, else the contacts
    let cells: Vec<&VelocityCell> = field.iter().collect();
    let bounds = |v: &mut dyn Iterator<Item = f64>| {
        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        })
    };
    let (x, y) = if cells.is_empty() {
        (
            bounds(&mut segments.iter().flat_map(|s| [s.0, s.2])),
            bounds(&mut segments.iter().flat_map(|s| [s.1, s.3])),
        )
    } else {
        let cell = grid_step(&cells);
        let (x0, x1) = bounds(&mut cells.iter().map(|c| c.x_m - sx));
        let (y0, y1) = bounds(&mut cells.iter().map(|c| c.y_m - sy));
        (
            (x0 - 0.5 * cell, x1 + 0.5 * cell),
            (y0 - 0.5 * cell, y1 + 0.5 * cell),
        )
    };
    if !(x.0 < x.1 && y.0 < y.1) {
        return None;
    }
    let inside = |a: f64, b: f64| (x.0..=x.1).contains(&a) && (y.0..=y.1).contains(&b);
    segments.retain(|s| inside(s.0, s.1) && inside(s.2, s.3));
    // arrows: every k-th cell along each axis
    let cell = grid_step(&cells);
    let columns = ((x.1 - x.0) / cell).round().max(1.0);
    let every = (columns / MAX_ARROWS_X as f64).ceil().max(1.0) as i64;
    let arrows: Vec<(f64, f64, f64, f64)> = cells
        .iter()
        .filter_map(|c| {
            let (u, v) = (c.u_mps?, c.v_mps?);
            let i = ((c.x_m - sx - x.0) / cell).floor() as i64;
            let j = ((c.y_m - sy - y.0) / cell).floor() as i64;
            (i % every == 0 && j % every == 0).then_some((c.x_m - sx, c.y_m - sy, u, v))
        })
        .collect();
    let max_speed = arrows
        .iter()
        .map(|a| a.2.hypot(a.3))
        .fold(0.0, f64::max)
        .max(1e-30);
    let pylon = r.facts.outline.map_or_else(Vec::new, |o| pylon_plan(&o));
    Some(PlanChart {
        title: format!("Plan view at mid-height, case {} (one packing)", r.id),
        segments,
        max_force,
        arrows,
        max_speed,
        arrow_m: 0.9 * every as f64 * cell,
        every,
        pylon,
        outline: domain.map_or_else(Vec::new, |d| {
            d.outline()
                .into_iter()
                .map(|(a, b)| ((a.0 - sx, a.1 - sy), (b.0 - sx, b.1 - sy)))
                .collect()
        }),
        threshold: domain.map_or(f64::NAN, |d| d.threshold),
        x,
        y,
    })
}

/// The grid step of the field: the smallest positive spacing of the cell centres along x
/// (0.08 m, the reference radius's 2 r̄, when there is none).
fn grid_step(cells: &[&VelocityCell]) -> f64 {
    let mut xs: Vec<f64> = cells.iter().map(|c| c.x_m).collect();
    xs.sort_by(f64::total_cmp);
    let d = xs
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 1e-9)
        .fold(f64::INFINITY, f64::min);
    if d.is_finite() {
        d
    } else {
        0.08
    }
}

/// The pylon's plan in chart coordinates (tip at the origin).
fn pylon_plan(o: &Outline) -> Vec<(f64, f64)> {
    let (d, l, h) = (o.wedge_depth_m, o.length_m, 0.5 * o.width_m);
    if d <= 1e-9 {
        vec![(0.0, -h), (l, -h), (l, h), (0.0, h)]
    } else {
        vec![(0.0, 0.0), (d, -h), (l, -h), (l, h), (d, h)]
    }
}

/// The plan-view charts of the runs at U* of each profile (those with a plan file);
/// files that are there but unreadable are noted.
///
/// # Errors
///
/// One line when a chart cannot be written.
pub fn figures(
    f: &Findings,
    runs: &[&Run],
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Vec<Figure>, ChartError> {
    let t0 = f.opts.thresholds[0];
    let mut out = Vec::new();
    for r in runs {
        let dir = &f.study.dir;
        let named = |e: crate::study::error::StudyError| {
            format!(
                "{}: the plan view of case {} is not drawn",
                crate::study::report::strip_dirs(&e.to_string()),
                r.id
            )
        };
        let field = match plan::velocity_field(dir, &r.id) {
            Ok(v) => v.unwrap_or_default(),
            Err(e) => {
                notes.push(named(e));
                continue;
            }
        };
        let chains = match load::chains_in(dir, &r.id, "plan_chains.csv") {
            Ok(v) => v.unwrap_or_default(),
            Err(e) => {
                notes.push(named(e));
                continue;
            }
        };
        let domain = match (r.facts.outline, r.force_median_n) {
            (Some(o), Some(m)) => plan::mobilized(
                &chains,
                m,
                t0,
                &o,
                plan::OUTLINE_CELL_RADII * r.facts.radius_mean_m,
            ),
            _ => None,
        };
        let Some(c) = chart(r, &field, &chains, domain.as_ref()) else {
            continue;
        };
        let stem = format!("plan_view_{}", r.id);
        w.write(&stem, &c)?;
        out.push(Figure {
            stem,
            title: format!("Plan view at mid-height, case {} (one packing)", r.id),
            caption: format!(
                "A slab of ± r̄ about h/2, x from the leading edge, y from the centre line. Top: the slab's \
                 contacts at the end of the run, line width ∝ normal force, yellow to dark red by √force \
                 (strongest {} N). Bottom: the velocity (u, v) averaged over the window per plan cell of 2 r̄ \
                 (every {} cell(s) drawn). Black: the mobilized domain in plan at {} × the median contact force \
                 ({}), cells of {} r̄ whose median contact force exceeds it, connected to the wedge, the weaker \
                 cells it encloses filled; it ends at the pylon (one snapshot: its shape, not a second standoff \
                 measurement).",
                fmt_num(c.max_force),
                c.every,
                fmt_num(t0),
                domain.as_ref().map_or_else(
                    || "not drawn: no median force or no contacts".to_owned(),
                    |d| if d.cut_upstream {
                        format!(
                            "reaching ≥ {} m upstream: to where the slab's contacts end (the drive wall in walls \
                             mode, or the plan's end), so the shape upstream is the box's, a lower bound",
                            fmt_num(d.standoff_m)
                        )
                    } else {
                        format!("reaching {} m upstream", fmt_num(d.standoff_m))
                    }
                ),
                fmt_num(plan::OUTLINE_CELL_RADII),
            ),
        });
    }
    Ok(out)
}
