//! The stability chart: dt/dt_crit against the imposed velocity, one panel per cohesion,
//! one marker per class.

use super::ChartError;
use super::{axes, builder, colour, err, frame, linear_range, Chart, Figure, Mark, Writer};
use crate::study::analysis::fmt_num;
use crate::study::stability::{Class, Point};
use crate::study::{Findings, Notes};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;

const CLASSES: [Class; 4] = [
    Class::Stable,
    Class::StoppedByGuard,
    Class::Refused,
    Class::WrongNotCaught,
];

fn mark(c: Class) -> Mark {
    match c {
        Class::Stable => Mark::Dot(colour(2)),
        Class::StoppedByGuard => Mark::Triangle(colour(1)),
        Class::Refused => Mark::Cross(RGBColor(110, 110, 110)),
        Class::WrongNotCaught => Mark::Square(colour(3)),
    }
}

/// One panel: the cohesion (Pa) and its points (velocity, dt ratio, class).
type Panel = (f64, Vec<(f64, f64, Class)>);

struct Stability {
    /// Per cohesion (Pa): (velocity, dt ratio, class).
    panels: Vec<Panel>,
}

impl Chart for Stability {
    fn size(&self) -> (u32, u32) {
        let cols = self.panels.len().clamp(1, 3) as u32;
        let rows = self.panels.len().div_ceil(3).max(1) as u32;
        (300 + 420 * cols, 80 + 480 * rows)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let entries: Vec<(String, Mark)> = CLASSES
            .iter()
            .map(|c| (c.name().to_owned(), mark(*c)))
            .collect();
        let plot = frame(
            root,
            "Stability: time step against imposed velocity",
            260,
            &entries,
        )?;
        let cols = self.panels.len().clamp(1, 3);
        let rows = self.panels.len().div_ceil(3).max(1);
        let areas = plot.split_evenly((rows, cols));
        let xr = linear_range(
            self.panels.iter().flat_map(|p| p.1.iter().map(|q| q.0)),
            true,
        );
        let yr = linear_range(
            self.panels.iter().flat_map(|p| p.1.iter().map(|q| q.1)),
            true,
        );
        for ((sigma, pts), area) in self.panels.iter().zip(&areas) {
            let mut chart = builder(area)
                .caption(
                    format!("σ_coh = {} kPa", fmt_num(sigma * 1e-3)),
                    super::label_font(),
                )
                .build_cartesian_2d(xr.clone(), yr.clone())
                .map_err(err)?;
            axes(
                &mut chart,
                "imposed velocity U (m/s)",
                "dt / dt_crit",
                [false, false],
            )?;
            for class in CLASSES {
                let at = pts.iter().filter(|p| p.2 == class).map(|p| (p.0, p.1));
                match mark(class) {
                    Mark::Triangle(c) => chart
                        .draw_series(at.map(|p| TriangleMarker::new(p, 8, c.filled())))
                        .map(|_| ()),
                    Mark::Cross(c) => chart
                        .draw_series(at.map(|p| Cross::new(p, 7, c.stroke_width(3))))
                        .map(|_| ()),
                    Mark::Square(c) => chart
                        .draw_series(at.map(|p| {
                            EmptyElement::at(p)
                                + Rectangle::new([(-8, -8), (8, 8)], c.stroke_width(3))
                        }))
                        .map(|_| ()),
                    Mark::Dot(c) | Mark::Line(c) | Mark::Dashed(c) | Mark::Band(c) => chart
                        .draw_series(at.map(|p| Circle::new(p, 6, c.filled())))
                        .map(|_| ()),
                }
                .map_err(err)?;
            }
        }
        Ok(())
    }
}

/// The stability chart of the classified points that have a velocity, cohesion and dt ratio.
pub fn all(f: &Findings, w: &mut Writer, notes: &mut Notes) -> Result<Vec<Figure>, ChartError> {
    let Some(points) = f.stability.as_ref() else {
        return Ok(Vec::new());
    };
    let mut by: BTreeMap<i64, Vec<(f64, f64, Class)>> = BTreeMap::new();
    let mut missing = Vec::new();
    for Point {
        id,
        velocity_mps,
        sigma_coh_pa,
        dt_ratio,
        class,
        ..
    } in points
    {
        match (velocity_mps, sigma_coh_pa, dt_ratio) {
            (Some(u), Some(s), Some(r)) => by
                .entry((s * 1e3).round() as i64)
                .or_default()
                .push((*u, *r, *class)),
            _ => missing.push(id.as_str()),
        }
    }
    if !missing.is_empty() {
        notes.push(format!(
            "not on the stability chart (no velocity, cohesion or dt/dt_crit known): {}",
            missing.join(", ")
        ));
    }
    if by.is_empty() {
        return Ok(Vec::new());
    }
    let panels = by.into_iter().map(|(s, v)| (s as f64 * 1e-3, v)).collect();
    w.write("stability", &Stability { panels })?;
    Ok(vec![Figure {
        stem: "stability".into(),
        title: "Time step against imposed velocity".into(),
        caption: "One panel per cohesion; the classes are defined below (Definitions).".into(),
    }])
}
