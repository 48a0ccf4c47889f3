//! The speed-against-accuracy chart: error against cost (log–log), the Pareto front
//! joined and ringed, the reference's own noise as a band (errors inside it are not
//! resolved), the reference's cost as a dashed line. Each point carries a number placed
//! clear of the other labels and points; the legend gives each number's case and error,
//! so no case label runs into another, and every legend line is cut to fit its panel.
//! When the cases differ in their contact modulus E, the points are coloured by E.

use super::ChartError;
use super::{axes, builder, colour, err, frame, log_range, Chart, Figure, Mark, Writer};
use crate::study::accuracy::{Accuracy, Point};
use crate::study::analysis::fmt_sig;
use crate::study::{Findings, Notes};
use plotters::coord::Shift;
use plotters::prelude::*;

struct ErrorCost<'a> {
    a: &'a Accuracy,
}

/// Legend panel width, px.
const LEGEND_PX: u32 = 420;
/// Approximate advance of a tick-font character, px (for the label boxes).
const CHAR_PX: i32 = 9;
/// Height of a label box, px.
const LABEL_PX: i32 = 17;

/// A label's place beside its point: the first of eight offsets whose box overlaps
/// neither a placed label nor a point; the last tried when every one does.
fn place_label(
    at: (i32, i32),
    text_len: usize,
    placed: &[(i32, i32, i32, i32)],
    points: &[(i32, i32)],
) -> (i32, i32, i32, i32) {
    let w = CHAR_PX * text_len as i32;
    let candidates = [
        (9, -LABEL_PX - 2),
        (9, 3),
        (-w - 9, -LABEL_PX - 2),
        (-w - 9, 3),
        (-w / 2, -LABEL_PX - 10),
        (-w / 2, 10),
        (14, -LABEL_PX / 2),
        (-w - 14, -LABEL_PX / 2),
    ];
    let overlaps = |b: (i32, i32, i32, i32)| {
        placed
            .iter()
            .any(|p| b.0 < p.2 && p.0 < b.2 && b.1 < p.3 && p.1 < b.3)
            || points
                .iter()
                .any(|q| q.0 + 6 > b.0 && q.0 - 6 < b.2 && q.1 + 6 > b.1 && q.1 - 6 < b.3)
    };
    let boxed = |(dx, dy): (i32, i32)| (at.0 + dx, at.1 + dy, at.0 + dx + w, at.1 + dy + LABEL_PX);
    candidates
        .iter()
        .map(|&c| boxed(c))
        .find(|&b| !overlaps(b))
        .unwrap_or_else(|| boxed(candidates[0]))
}

/// The stiffnesses of the points, ascending (empty when none gives one).
fn moduli(a: &Accuracy) -> Vec<f64> {
    let mut e: Vec<f64> = a
        .points
        .iter()
        .filter_map(|p| p.youngs_modulus_pa)
        .collect();
    e.sort_by(f64::total_cmp);
    e.dedup();
    e
}

impl ErrorCost<'_> {
    /// Whether every point has an error on the face load (then the chart draws those).
    fn on_face(&self) -> bool {
        !self.a.points.is_empty() && self.a.points.iter().all(|p| p.face_error.is_some())
    }

    /// The error drawn for `p`.
    fn error_of(&self, p: &Point) -> f64 {
        if self.on_face() {
            p.face_error.unwrap_or(p.error)
        } else {
            p.error
        }
    }

    /// The reference's noise in the measure drawn.
    fn noise(&self) -> Option<f64> {
        if self.on_face() {
            self.a.face_noise
        } else {
            self.a.noise
        }
    }

    fn entries(&self) -> Vec<(String, Mark)> {
        let a = self.a;
        let front_c = colour(3);
        let mut entries = vec![("Pareto front".to_owned(), Mark::Line(front_c))];
        let e = moduli(a);
        if e.len() > 1 {
            for (k, m) in e.iter().enumerate() {
                entries.push((format!("E = {} Pa", fmt_sig(*m, 2)), Mark::Dot(e_colour(k))));
            }
            entries.push(("ringed: on the front".to_owned(), Mark::Square(front_c)));
        } else {
            entries.push((
                "dominated case".to_owned(),
                Mark::Dot(RGBColor(130, 130, 130)),
            ));
        }
        if let Some(n) = self.noise() {
            entries.push((
                format!("reference noise ({} %)", fmt_sig(100.0 * n, 3)),
                Mark::Band(colour(0)),
            ));
        }
        if a.reference_wall_s.is_some() {
            entries.push(("reference's cost".to_owned(), Mark::Dashed(BLACK)));
        }
        entries.push((
            format!("reference: {}", shorten(&a.reference, 36)),
            Mark::Cross(BLACK),
        ));
        for (k, p) in self.numbered().iter().enumerate() {
            entries.push((
                format!(
                    "{}: {} ({} %)",
                    k + 1,
                    shorten(&p.label, 30),
                    fmt_sig(100.0 * self.error_of(p), 2)
                ),
                Mark::Dot(self.point_colour(p)),
            ));
        }
        entries
    }

    /// The points in legend order: by cost.
    fn numbered(&self) -> Vec<&Point> {
        let mut pts: Vec<&Point> = self.a.points.iter().collect();
        pts.sort_by(|x, y| x.wall_s.total_cmp(&y.wall_s).then(x.id.cmp(&y.id)));
        pts
    }

    fn point_colour(&self, p: &Point) -> RGBColor {
        let e = moduli(self.a);
        if e.len() > 1 {
            let k = p
                .youngs_modulus_pa
                .and_then(|m| e.iter().position(|x| *x == m))
                .unwrap_or(0);
            e_colour(k)
        } else if p.on_front {
            colour(3)
        } else {
            RGBColor(130, 130, 130)
        }
    }
}

/// A colour per stiffness (not the front's red).
fn e_colour(k: usize) -> RGBColor {
    [colour(0), colour(2), colour(4), colour(1), colour(5)][k % 5]
}

/// `s` cut to `n` characters with an ellipsis.
fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_owned()
    } else {
        let mut t: String = s.chars().take(n.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

impl Chart for ErrorCost<'_> {
    fn size(&self) -> (u32, u32) {
        let rows = self.entries().len() as u32;
        (1300, (120 + 26 * rows).max(700))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let a = self.a;
        let front_c = colour(3);
        let band_c = colour(0);
        let entries = self.entries();
        let plot = frame(root, "Speed against accuracy", LEGEND_PX, &entries)?;
        let positive: Vec<f64> = a
            .points
            .iter()
            .map(|p| self.error_of(p))
            .filter(|e| *e > 0.0)
            .collect();
        let floor = positive
            .iter()
            .copied()
            .chain(self.noise().filter(|n| *n > 0.0))
            .fold(f64::INFINITY, f64::min);
        let floor = if floor.is_finite() {
            floor / 10.0
        } else {
            1e-6
        };
        let shown = |e: f64| if e > 0.0 { e } else { floor };
        let xr = log_range(a.points.iter().map(|p| p.wall_s).chain(a.reference_wall_s));
        let yr = log_range(
            a.points
                .iter()
                .map(|p| shown(self.error_of(p)))
                .chain(self.noise())
                .chain([floor]),
        );
        let (x0, x1, y0, y1) = (xr.start, xr.end, yr.start, yr.end);
        let mut chart = builder(&plot)
            .build_cartesian_2d(xr.log_scale(), yr.log_scale())
            .map_err(err)?;
        axes(
            &mut chart,
            "cost: wall time of the stepping loop (s)",
            if self.on_face() {
                "error: |Δ face load| / the reference's face load"
            } else {
                "error: relative RMS of the cell pressures vs the reference"
            },
            [true, true],
        )?;
        if let Some(n) = self.noise().filter(|n| *n > y0) {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y0), (x1, n)],
                    band_c.mix(0.18).filled(),
                )))
                .map_err(err)?;
        }
        if let Some(rw) = a.reference_wall_s {
            chart
                .draw_series(DashedLineSeries::new(
                    [(rw, y0), (rw, y1)],
                    8,
                    6,
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
        }
        let mut front: Vec<(f64, f64)> = a
            .points
            .iter()
            .filter(|p| p.on_front)
            .map(|p| (p.wall_s, shown(self.error_of(p))))
            .collect();
        front.sort_by(|p, q| p.0.total_cmp(&q.0));
        chart
            .draw_series(LineSeries::new(
                front.iter().copied(),
                front_c.stroke_width(2),
            ))
            .map_err(err)?;
        let numbered = self.numbered();
        let pixels: Vec<(i32, i32)> = numbered
            .iter()
            .map(|p| chart.backend_coord(&(p.wall_s, shown(self.error_of(p)))))
            .collect();
        let mut placed: Vec<(i32, i32, i32, i32)> = Vec::new();
        for (k, p) in numbered.iter().enumerate() {
            let at = (p.wall_s, shown(self.error_of(p)));
            chart
                .draw_series(std::iter::once(Circle::new(
                    at,
                    6,
                    self.point_colour(p).filled(),
                )))
                .map_err(err)?;
            if p.on_front {
                chart
                    .draw_series(std::iter::once(Circle::new(at, 9, front_c.stroke_width(2))))
                    .map_err(err)?;
            }
            let text = if self.error_of(p) > 0.0 {
                format!("{}", k + 1)
            } else {
                format!("{} (identical)", k + 1)
            };
            let b = place_label(pixels[k], text.chars().count(), &placed, &pixels);
            placed.push(b);
            let offset = (b.0 - pixels[k].0, b.1 - pixels[k].1);
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(at) + Text::new(text, offset, super::tick_font()),
                ))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// The accuracy chart, if there is anything to compare.
pub fn all(f: &Findings, w: &mut Writer, notes: &mut Notes) -> Result<Vec<Figure>, ChartError> {
    let Some(a) = f.accuracy.as_ref() else {
        return Ok(Vec::new());
    };
    if a.points.is_empty() {
        notes.push("no case besides the reference could be compared: no accuracy chart".into());
        return Ok(Vec::new());
    }
    w.write("accuracy", &ErrorCost { a })?;
    Ok(vec![Figure {
        stem: "accuracy".into(),
        title: "Error against cost".into(),
        caption: format!(
            "Each case against the reference {} ({}), numbered by cost as in the legend (with its error); red: \
             the Pareto front (no case is both cheaper and more accurate); shaded: the reference's own statistical \
             error — errors inside it are not resolved; colours by stiffness E when the cases differ in it.",
            a.reference, a.rule
        ),
    }])
}
