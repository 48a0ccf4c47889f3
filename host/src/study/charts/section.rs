//! The force-chain section: the contacts of a thin vertical slice through the pylon's
//! centre line (a case's `force_chains.csv`), drawn in the x–z plane as segments from
//! particle centre to partner centre (or to the foot point on a wall), with line width
//! proportional to the normal force and darker for stronger ones; the pylon's section (tip to back, floor
//! to flow surface) in grey. x is measured from the leading edge when the case's scene
//! gives it, else it is the scene's own x.

use super::ChartError;
use super::{axes, builder, err, frame, linear_range, Chart, Figure, Mark, Writer};
use crate::study::analysis::{fmt_num, GridKey, Run};
use crate::study::facts::{Outline, Profile};
use crate::study::load::{self, Chain};
use crate::study::{Findings, Notes};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;

/// At most this many contacts are drawn (the strongest), to keep the files small.
pub const MAX_SEGMENTS: usize = 40_000;

struct Section {
    title: String,
    /// (x0, z0, x1, z1, force), weakest first.
    segments: Vec<(f64, f64, f64, f64, f64)>,
    max_force: f64,
    /// Pylon section in chart x: (x_tip, x_back, top).
    pylon: Option<(f64, f64, f64)>,
    x: (f64, f64),
    z: (f64, f64),
    x_desc: String,
}

impl Section {
    /// Colour and width of a contact: width ∝ force (1–6 px), darkness ∝ √force (so that
    /// the many contacts near the median stay visible beside the few strong chains).
    fn shade(&self, force: f64) -> (RGBColor, u32) {
        let s = (force / self.max_force).clamp(0.0, 1.0);
        let g = (215.0 * (1.0 - s.sqrt())) as u8;
        (RGBColor(g, g, g), 1 + (5.0 * s).round() as u32)
    }
}

impl Chart for Section {
    fn size(&self) -> (u32, u32) {
        let plot_w = 1300.0 - 84.0 - 28.0 - 250.0;
        let plot_h = plot_w * (self.z.1 - self.z.0) / (self.x.1 - self.x.0);
        (
            1300,
            (plot_h + 56.0 + 28.0 + 48.0).clamp(420.0, 1000.0) as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError> {
        let (weak, _) = self.shade(0.1 * self.max_force);
        let (strong, _) = self.shade(self.max_force);
        let mut entries = vec![
            ("weak contact".to_owned(), Mark::Line(weak)),
            (
                format!("strongest: {} N", fmt_num(self.max_force)),
                Mark::Line(strong),
            ),
        ];
        if self.pylon.is_some() {
            entries.push((
                "pylon (section)".to_owned(),
                Mark::Band(RGBColor(90, 90, 90)),
            ));
        }
        let plot = frame(root, &self.title, 250, &entries)?;
        let mut chart = builder(&plot)
            .build_cartesian_2d(self.x.0..self.x.1, self.z.0..self.z.1)
            .map_err(err)?;
        axes(&mut chart, &self.x_desc, "height z (m)", [false, false])?;
        if let Some((a, b, top)) = self.pylon {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, 0.0), (b, top)],
                    RGBColor(90, 90, 90).mix(0.35).filled(),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, 0.0), (b, top)],
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
        }
        chart
            .draw_series(self.segments.iter().map(|&(x0, z0, x1, z1, f)| {
                let (c, w) = self.shade(f);
                PathElement::new(vec![(x0, z0), (x1, z1)], c.stroke_width(w))
            }))
            .map_err(err)?;
        Ok(())
    }
}

/// The section chart of the chosen case (see [`super::reference`]).
pub fn chains_figure(
    f: &Findings,
    grid: &BTreeMap<GridKey, &Run>,
    p: Profile,
    u: i64,
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Option<Figure>, ChartError> {
    let mut candidates = super::reference::at_velocity(grid, p, u);
    candidates.reverse();
    candidates.extend(f.runs.iter().filter(|r| r.usable()));
    for r in candidates {
        match load::chains(&f.study.dir, &r.id) {
            Ok(Some(chains)) if !chains.is_empty() => {
                return draw_case(r, &chains, w, notes).map(Some);
            }
            Ok(_) => {}
            Err(e) => notes.push(format!(
                "{}: the force-chain section of case {} is not drawn",
                crate::study::report::strip_dirs(&e.to_string()),
                r.id
            )),
        }
    }
    notes.push("no usable case has a force_chains.csv: no force-chain section".into());
    Ok(None)
}

fn draw_case(
    r: &Run,
    chains: &[Chain],
    w: &mut Writer,
    notes: &mut Notes,
) -> Result<Figure, ChartError> {
    let shift = r.facts.outline.map_or(0.0, |o| o.leading_edge_m);
    let h = r.facts.flow_height_m;
    let mut segments: Vec<(f64, f64, f64, f64, f64)> = chains
        .iter()
        .filter(|c| c.force_n.is_finite() && c.from.iter().chain(&c.to).all(|v| v.is_finite()))
        .map(|c| {
            (
                c.from[0] - shift,
                c.from[2],
                c.to[0] - shift,
                c.to[2],
                c.force_n.abs(),
            )
        })
        .collect();
    segments.sort_by(|a, b| a.4.total_cmp(&b.4));
    if segments.len() > MAX_SEGMENTS {
        notes.push(format!(
            "case {}: the force-chain section shows the {MAX_SEGMENTS} strongest of {} contacts",
            r.id,
            segments.len()
        ));
        segments.drain(..segments.len() - MAX_SEGMENTS);
    }
    let max_force = segments.last().map_or(1.0, |s| s.4).max(1e-30);
    let pylon = r.facts.outline.map(|Outline { length_m, .. }| {
        let top = h.unwrap_or_else(|| segments.iter().map(|s| s.1.max(s.3)).fold(0.0, f64::max));
        (0.0, length_m, top)
    });
    let data_x = segments.iter().flat_map(|s| [s.0, s.2]);
    let data_z = segments.iter().flat_map(|s| [s.1, s.3]);
    let x = if let (Some((_, back, _)), Some(h)) = (pylon, h) {
        // in front of the pylon: the data, but at most 2 flow depths (at least 1.5 m) upstream
        let first = data_x.fold(0.0, f64::min);
        ((first - 0.1).max(-(2.0 * h).max(1.5)), back + 0.3)
    } else {
        let r = linear_range(data_x, false);
        (r.start, r.end)
    };
    let z = if let Some(h) = h {
        (0.0, 1.08 * h)
    } else {
        let r = linear_range(data_z, true);
        (r.start, r.end)
    };
    let inside = |a: f64, b: f64| (x.0..=x.1).contains(&a) && (z.0..=z.1).contains(&b);
    segments.retain(|s| inside(s.0, s.1) && inside(s.2, s.3));
    let stem = "force_chains".to_owned();
    let x_desc = if r.facts.outline.is_some() {
        "streamwise position from the leading edge x (m)"
    } else {
        "streamwise position x (m, scene coordinates)"
    };
    w.write(
        &stem,
        &Section {
            // the case's own section: one packing, even where r stands for its replicas
            title: format!(
                "Force chains in front of the pylon, case {} (one packing)",
                r.id
            ),
            segments,
            max_force,
            pylon,
            x,
            z,
            x_desc: x_desc.to_owned(),
        },
    )?;
    Ok(Figure {
        stem,
        title: format!("Force chains in the centre-line section, case {}", r.id),
        caption: format!(
            "Contacts of a thin vertical slice through the pylon's centre line at the end of the run; line width \
             ∝ normal force, darker for stronger (strongest {} N).{}",
            fmt_num(max_force),
            if r.facts.outline.is_some() {
                " Grey: the pylon's section."
            } else {
                " The scene could not be read, so the pylon is not outlined."
            }
        ),
    })
}
