//! The speed-against-accuracy chart: error against cost (log–log), the Pareto front
//! joined and labelled, the reference's own noise as a band (errors inside it are not
//! resolved), the reference's cost as a dashed line.

use super::{axes, builder, colour, err, frame, log_range, Chart, Figure, Mark, Writer};
use crate::study::accuracy::Accuracy;
use crate::study::analysis::fmt_sig;
use crate::study::{Findings, Notes};
use plotters::coord::Shift;
use plotters::prelude::*;

struct ErrorCost<'a> {
    a: &'a Accuracy,
}

impl Chart for ErrorCost<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let a = self.a;
        let front_c = colour(3);
        let other_c = RGBColor(130, 130, 130);
        let band_c = colour(0);
        let mut entries = vec![
            ("Pareto front".to_owned(), Mark::Line(front_c)),
            ("dominated case".to_owned(), Mark::Dot(other_c)),
        ];
        if let Some(n) = a.noise {
            entries.push((
                format!("reference noise ({} %)", fmt_sig(100.0 * n, 3)),
                Mark::Band(band_c),
            ));
        }
        if a.reference_wall_s.is_some() {
            entries.push((
                format!("reference {} (cost)", a.reference),
                Mark::Dashed(BLACK),
            ));
        }
        let plot = frame(root, "Speed against accuracy", 300, &entries)?;
        let positive: Vec<f64> = a
            .points
            .iter()
            .map(|p| p.error)
            .filter(|e| *e > 0.0)
            .collect();
        let floor = positive
            .iter()
            .copied()
            .chain(a.noise.filter(|n| *n > 0.0))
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
                .map(|p| shown(p.error))
                .chain(a.noise)
                .chain([floor]),
        );
        let (x0, x1, y0, y1) = (xr.start, xr.end, yr.start, yr.end);
        let mut chart = builder(&plot)
            .build_cartesian_2d(xr.log_scale(), yr.log_scale())
            .map_err(err)?;
        axes(
            &mut chart,
            "cost: wall time of the stepping loop (s)",
            "error: relative RMS of the cell pressures vs the reference",
            [true, true],
        )?;
        if let Some(n) = a.noise.filter(|n| *n > y0) {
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
            .map(|p| (p.wall_s, shown(p.error)))
            .collect();
        front.sort_by(|p, q| p.0.total_cmp(&q.0));
        chart
            .draw_series(LineSeries::new(
                front.iter().copied(),
                front_c.stroke_width(2),
            ))
            .map_err(err)?;
        for p in &a.points {
            let at = (p.wall_s, shown(p.error));
            let c = if p.on_front { front_c } else { other_c };
            chart
                .draw_series(std::iter::once(Circle::new(at, 6, c.filled())))
                .map_err(err)?;
            let label = if p.error > 0.0 {
                p.label.clone()
            } else {
                format!("{} (identical)", p.label)
            };
            // front labels above their point, the others below, so neighbours do not collide
            let offset = if p.on_front { (8, -20) } else { (8, 6) };
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(at) + Text::new(label, offset, super::tick_font()),
                ))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// The accuracy chart, if there is anything to compare.
pub fn all(f: &Findings, w: &mut Writer, notes: &mut Notes) -> Result<Vec<Figure>, String> {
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
            "Each case against the reference {} ({}); red: the Pareto front (no case is both cheaper and more \
             accurate); shaded: the reference's own statistical error — errors inside it are not resolved.",
            a.reference, a.rule
        ),
    }])
}
