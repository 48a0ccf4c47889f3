//! Charts, written with `plotters` as SVG and PNG into `DIR/charts/`.
//!
//! Text is laid out with `ab_glyph` (pure Rust) from the DejaVu Sans font loaded at run
//! time from [`FONT`] (Debian package `fonts-dejavu-core`); no font is compiled in and
//! no system font is searched. Each chart is a value implementing [`Chart`], drawn once
//! per backend, with a legend panel of its own on the right so that no legend covers
//! data.

pub mod accuracy;
pub mod error;
pub mod loglog;
pub mod plan;
pub mod reference;
pub mod section;
pub mod stability;

use super::analysis::fmt_num;
pub use error::ChartError;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// The font file the charts' text is laid out and rasterised with.
pub const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Register [`FONT`] as plotters' "sans-serif" once per process.
fn font() -> Result<(), ChartError> {
    static DONE: OnceLock<Result<(), ChartError>> = OnceLock::new();
    DONE.get_or_init(|| {
        let bytes = read_font(FONT)?;
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| ChartError::NotTrueType { path: FONT })
    })
    .clone()
}

/// The font file's bytes, kept for the life of the process (plotters wants `'static`).
fn read_font(path: &'static str) -> Result<&'static [u8], ChartError> {
    let bytes = std::fs::read(path).map_err(|e| ChartError::FontMissing {
        path,
        source: Arc::new(e),
    })?;
    Ok(Box::leak(bytes.into_boxed_slice()))
}

/// A chart: its pixel size and how to draw it on any backend.
pub trait Chart {
    /// Width and height, px.
    fn size(&self) -> (u32, u32) {
        (1100, 660)
    }
    /// Draw on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ChartError>;
}

/// Writes charts into `DIR/charts/` and remembers their stems.
#[derive(Debug)]
pub struct Writer {
    dir: PathBuf,
    /// Stems written so far (`pressure_velocity_plug` for `charts/pressure_velocity_plug.{svg,png}`).
    pub written: Vec<String>,
}

impl Writer {
    /// Create `report_dir/charts/` and load the font.
    ///
    /// # Errors
    ///
    /// One line when the folder cannot be made or the font is missing.
    pub fn new(report_dir: &Path) -> Result<Writer, ChartError> {
        font()?;
        let dir = report_dir.join("charts");
        std::fs::create_dir_all(&dir).map_err(|e| ChartError::CreateDir {
            dir: dir.clone(),
            source: Arc::new(e),
        })?;
        Ok(Writer {
            dir,
            written: Vec::new(),
        })
    }

    /// Write `chart` as `charts/STEM.svg` and `charts/STEM.png`; returns the PNG's path
    /// relative to the report folder.
    ///
    /// # Errors
    ///
    /// One line naming the file when drawing or writing fails.
    pub fn write(&mut self, stem: &str, chart: &impl Chart) -> Result<String, ChartError> {
        let size = chart.size();
        let svg = self.dir.join(format!("{stem}.svg"));
        render(SVGBackend::new(&svg, size).into_drawing_area(), chart, &svg)?;
        let png = self.dir.join(format!("{stem}.png"));
        render(
            BitMapBackend::new(&png, size).into_drawing_area(),
            chart,
            &png,
        )?;
        self.written.push(stem.to_owned());
        Ok(format!("charts/{stem}.png"))
    }
}

/// Any plotters error, as its text.
pub fn err<E: std::fmt::Display>(e: E) -> ChartError {
    ChartError::Draw(e.to_string())
}

/// Fill `root` white, draw `chart` on it and write it out to `path` (for the messages).
fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    chart: &impl Chart,
    path: &Path,
) -> Result<(), ChartError> {
    let named = |why: ChartError| ChartError::File {
        path: path.to_owned(),
        why: Box::new(why),
    };
    root.fill(&WHITE).map_err(err)?;
    chart.draw(&root).map_err(named)?;
    root.present().map_err(|e| named(err(e)))
}

/// A categorical colour by index: Tableau 10, then the same ten darker (20 distinct).
#[must_use]
pub fn colour(k: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    let c = P[k % P.len()];
    if (k / P.len()) % 2 == 1 {
        let d = |v: u8| (f64::from(v) * 0.55) as u8;
        RGBColor(d(c.0), d(c.1), d(c.2))
    } else {
        c
    }
}

/// Title font.
pub fn title_font() -> TextStyle<'static> {
    ("sans-serif", 24).into_font().color(&BLACK)
}

/// The title font at the largest size from 24 px down to 12 px at which `title` fits
/// the width of `root` with 12 px to spare at each end (a long title is not cut).
pub fn fitted_title_font<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> TextStyle<'static> {
    let (w, _) = root.dim_in_pixel();
    let fits = |size: u32| {
        let style: TextStyle = ("sans-serif", size).into_font().into();
        root.estimate_text_size(title, &style)
            .is_ok_and(|(tw, _)| tw + 24 <= w)
    };
    let size = (12..=24).rev().find(|&s| fits(s)).unwrap_or(12);
    ("sans-serif", size).into_font().color(&BLACK)
}

/// Axis description font.
pub fn label_font() -> TextStyle<'static> {
    ("sans-serif", 18).into_font().color(&BLACK)
}

/// Tick label and legend font.
pub fn tick_font() -> TextStyle<'static> {
    ("sans-serif", 15).into_font().color(&BLACK)
}

/// A linear axis range over `values` padded by 6 % (a unit-wide range around a single
/// value; `include_zero` stretches it to 0).
#[must_use]
pub fn linear_range(values: impl IntoIterator<Item = f64>, include_zero: bool) -> Range<f64> {
    let (mut lo, mut hi) = bounds(values);
    if include_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        let d = 0.5 * lo.abs().max(1.0);
        return (lo - d)..(hi + d);
    }
    let pad = 0.06 * (hi - lo);
    let lo = if include_zero && lo == 0.0 {
        0.0
    } else {
        lo - pad
    };
    lo..(hi + pad)
}

/// A logarithmic axis range over the positive `values`, padded by a factor 1.3 and
/// reaching down to a power of ten (plotters labels a log axis from its first power of
/// ten on, so a range inside one decade would have no tick labels).
#[must_use]
pub fn log_range(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = bounds(values.into_iter().filter(|v| *v > 0.0));
    if !lo.is_finite() {
        return 0.1..10.0;
    }
    let decade = 10f64.powf((lo / 1.3).log10().floor());
    decade..(hi * 1.3).max(decade * 3.0)
}

fn bounds(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

/// Tick labels: short numbers.
#[allow(clippy::trivially_copy_pass_by_ref)] // plotters passes ticks by reference
pub fn tick(v: &f64) -> String {
    // a tick at 0 computed as a sum of steps may come out as 1e-16
    if v.abs() < 1e-9 {
        "0".to_owned()
    } else {
        fmt_num(*v)
    }
}

/// How a legend entry is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    /// A line with a dot.
    Line(RGBColor),
    /// A dashed line.
    Dashed(RGBColor),
    /// A filled dot.
    Dot(RGBColor),
    /// A hollow square.
    Square(RGBColor),
    /// A filled triangle.
    Triangle(RGBColor),
    /// A cross.
    Cross(RGBColor),
    /// A filled band (drawn translucent).
    Band(RGBColor),
}

/// Legend entries of line series in the categorical colours, in order.
pub fn line_entries<'a>(labels: impl Iterator<Item = &'a String>) -> Vec<(String, Mark)> {
    labels
        .enumerate()
        .map(|(k, l)| (l.clone(), Mark::Line(colour(k))))
        .collect()
}

/// Split `root` (below a title of `title`) into the plot area and a legend panel of
/// `legend_px` on the right; the legend's entries are drawn there.
pub fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend_px: u32,
    entries: &[(String, Mark)],
) -> Result<DrawingArea<DB, Shift>, ChartError> {
    let area = root
        .titled(title, fitted_title_font(root, title))
        .map_err(err)?;
    let (w, _) = area.dim_in_pixel();
    let (plot, side) = area.split_horizontally(w.saturating_sub(legend_px));
    legend(&side, entries)?;
    Ok(plot)
}

/// Draw legend entries top-down in `area`.
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Mark)],
) -> Result<(), ChartError> {
    let x0 = 8;
    for (k, (text, mark)) in entries.iter().enumerate() {
        let y = 40 + 26 * k as i32;
        let c = (x0 + 14, y);
        match *mark {
            Mark::Line(col) => {
                area.draw(&PathElement::new(
                    vec![(x0, y), (x0 + 28, y)],
                    col.stroke_width(3),
                ))
                .map_err(err)?;
                area.draw(&Circle::new(c, 4, col.filled())).map_err(err)?;
            }
            Mark::Dashed(col) => {
                for s in 0..3 {
                    let a = x0 + 10 * s;
                    area.draw(&PathElement::new(
                        vec![(a, y), (a + 6, y)],
                        col.stroke_width(2),
                    ))
                    .map_err(err)?;
                }
            }
            Mark::Dot(col) => area.draw(&Circle::new(c, 5, col.filled())).map_err(err)?,
            Mark::Square(col) => area
                .draw(&Rectangle::new(
                    [(c.0 - 6, c.1 - 6), (c.0 + 6, c.1 + 6)],
                    col.stroke_width(2),
                ))
                .map_err(err)?,
            Mark::Triangle(col) => area
                .draw(&TriangleMarker::new(c, 7, col.filled()))
                .map_err(err)?,
            Mark::Cross(col) => area
                .draw(&Cross::new(c, 6, col.stroke_width(2)))
                .map_err(err)?,
            Mark::Band(col) => area
                .draw(&Rectangle::new(
                    [(x0, y - 8), (x0 + 28, y + 8)],
                    col.mix(0.35).filled(),
                ))
                .map_err(err)?,
        }
        area.draw(&Text::new(text.clone(), (x0 + 38, y - 9), tick_font()))
            .map_err(err)?;
    }
    Ok(())
}

/// Tick labels of a log axis: only at 1, 2 and 5 × a power of ten (plotters puts a tick
/// at every integer multiple, whose labels would run into each other).
#[allow(clippy::trivially_copy_pass_by_ref)] // plotters passes ticks by reference
pub fn log_tick(v: &f64) -> String {
    let mantissa = *v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6) {
        fmt_num(*v)
    } else {
        String::new()
    }
}

/// Draw the axes, grid and labels of a chart over f64 coordinates; `log` says which
/// axes (x, y) are logarithmic.
pub fn axes<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_desc: &str,
    y_desc: &str,
    log: [bool; 2],
) -> Result<(), ChartError>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let pick = |is_log: bool| -> &'static dyn Fn(&f64) -> String {
        if is_log {
            &log_tick
        } else {
            &tick
        }
    };
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(10)
        .y_labels(10)
        .x_label_formatter(pick(log[0]))
        .y_label_formatter(pick(log[1]))
        .label_style(tick_font())
        .axis_desc_style(label_font())
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)
}

/// Draw `pts` as a line of `colour` (when there are two or more) with a dot of `dot` px
/// at each point.
pub fn polyline<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    pts: &[(f64, f64)],
    colour: RGBColor,
    dot: u32,
) -> Result<(), ChartError>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    if pts.len() > 1 {
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
            .map_err(err)?;
    }
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, dot, colour.filled())))
        .map_err(err)?;
    Ok(())
}

/// A chart builder on `area` with room for tick labels and axis descriptions.
pub fn builder<'b, DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> ChartBuilder<'_, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(14).x_label_area_size(56).y_label_area_size(84);
    b
}

/// A chart the report shows: its stem under `charts/`, a title and a caption.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File stem (`charts/STEM.png`, `charts/STEM.svg`).
    pub stem: String,
    /// What it shows.
    pub title: String,
    /// How to read it (which runs, which rule).
    pub caption: String,
}

/// Draw every chart of the sweep's kind; charts whose data are missing are noted.
///
/// # Errors
///
/// One line when a chart cannot be drawn or written.
pub fn draw(
    f: &super::Findings,
    w: &mut Writer,
    notes: &mut super::Notes,
) -> Result<Vec<Figure>, ChartError> {
    match f.study.sweep.kind {
        super::load::Kind::Reference => reference::all(f, w, notes),
        super::load::Kind::Accuracy => accuracy::all(f, w, notes),
        super::load::Kind::Stability => stability::all(f, w, notes),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_font_names_the_package() {
        let e = read_font("/nonexistent/DejaVuSans.ttf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("fonts-dejavu-core") && !e.contains('\n'), "{e}");
    }

    #[test]
    fn log_ticks_only_at_one_two_five() {
        assert_eq!(log_tick(&20.0), "20");
        assert_eq!(log_tick(&0.5), "0.5");
        assert_eq!(log_tick(&30.0), "");
        assert_eq!(tick(&-2.2e-16), "0");
        let r = log_range([3.0, 7.0]);
        assert_eq!(r.start, 1.0);
        assert!(r.end >= 9.0);
    }
}
