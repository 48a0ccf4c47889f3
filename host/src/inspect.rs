//! `sionne inspect`: what a recording holds — channels and schemas, message counts, the
//! time span, attachments, metadata, per-cell statistics of pressure and velocity and
//! those of the load on the pylon's upstream face, whole and per height band;
//! with a window, the cell pressures' means over consecutive windows of simulated time
//! (whether a run's load is steady, or how it drifts).

use crate::telemetry::read::{self, Event, Recording};
use crate::telemetry::schema::EPOCH_NS;
use sionne_kernel::MAX_CELLS;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Running mean, standard deviation (population), minimum and maximum.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Values seen.
    pub n: u64,
    /// Mean.
    pub mean: f64,
    m2: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

impl Stats {
    /// Add a value (Welford's update).
    pub fn add(&mut self, x: f64) {
        if self.n == 0 {
            self.min = x;
            self.max = x;
        }
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Population standard deviation.
    pub fn std(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.m2 / self.n as f64).sqrt()
        }
    }
}

/// Per-cell statistics of the pressure (or velocity) samples: (height of the last sample,
/// statistics), by cell index.
pub fn cell_stats(rec: &Recording, pressure: bool) -> Vec<(f64, Stats)> {
    let mut out = Vec::new();
    for m in &rec.messages {
        let (count, values, heights) = match (&m.event, pressure) {
            (Event::Pressure(s), true) => (s.count, &s.pressure_pa, &s.height_m),
            (Event::Velocity(s), false) => (s.count, &s.velocity_mps, &s.height_m),
            _ => continue,
        };
        add_sample(&mut out, count, values, heights);
    }
    out
}

/// Add one sample's cells (`count` of them, at most [`MAX_CELLS`]) to `cells`, growing it
/// to the cells the sample has: each cell's height becomes the sample's.
fn add_sample(
    cells: &mut Vec<(f64, Stats)>,
    count: u32,
    values: &[f64; MAX_CELLS],
    heights: &[f64; MAX_CELLS],
) {
    let n = (count as usize).min(MAX_CELLS);
    if cells.len() < n {
        cells.resize(n, (0.0, Stats::default()));
    }
    for (i, cell) in cells.iter_mut().enumerate().take(n) {
        cell.0 = heights[i];
        cell.1.add(values[i]);
    }
}

/// Statistics of the upstream face's load in a recording, Pa.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaceLoadStats {
    /// The whole face.
    pub whole: Stats,
    /// Per band from the floor up: its bottom and top in the last sample (m), statistics.
    pub bands: Vec<([f64; 2], Stats)>,
}

/// The upstream face's load over every `/pylon/face_load` sample (`None` without
/// face-load samples).
#[must_use]
pub fn face_load_stats(rec: &Recording) -> Option<FaceLoadStats> {
    let mut out: Option<FaceLoadStats> = None;
    for m in &rec.messages {
        let Event::FaceLoad(s) = &m.event else {
            continue;
        };
        let FaceLoadStats { whole, bands } = out.get_or_insert_with(Default::default);
        whole.add(s.pressure_pa);
        let n = (s.count as usize).min(s.band_pa.len());
        if bands.len() < n {
            bands.resize(n, ([0.0; 2], Stats::default()));
        }
        for (i, band) in bands.iter_mut().enumerate().take(n) {
            band.0 = [s.z_lo_m[i], s.z_hi_m[i]];
            band.1.add(s.band_pa[i]);
        }
    }
    out
}

/// Whether `window` is a usable window length: a positive number of seconds.
fn is_window(window: f64) -> bool {
    window.is_finite() && window > 0.0
}

/// The pressure cells over consecutive windows of `window` s of simulated time, from
/// t = 0: per window that holds samples, its index k (it spans k·window to
/// (k+1)·window), and each cell's (height of its last sample, m; statistics of its
/// samples, Pa). Samples with a non-finite or negative time are left out.
#[must_use]
pub fn pressure_windows(rec: &Recording, window: f64) -> Vec<(u64, Vec<(f64, Stats)>)> {
    let mut windows: BTreeMap<u64, Vec<(f64, Stats)>> = BTreeMap::new();
    if !is_window(window) {
        return Vec::new();
    }
    for m in &rec.messages {
        let Event::Pressure(s) = &m.event else {
            continue;
        };
        if !(s.time_s.is_finite() && s.time_s >= 0.0) {
            continue;
        }
        let k = (s.time_s / window).floor() as u64;
        add_sample(
            windows.entry(k).or_default(),
            s.count,
            &s.pressure_pa,
            &s.height_m,
        );
    }
    windows.into_iter().collect()
}

/// The table `sionne inspect --window` adds: per window, its span (s), its samples, the
/// mean of the cell means (the depth average at the cell heights) and each cell's mean
/// (Pa).
#[must_use]
pub fn window_report(rec: &Recording, window: f64) -> String {
    let mut s = String::new();
    let windows = pressure_windows(rec, window);
    let Some(cells) = windows.iter().map(|(_, c)| c.len()).max() else {
        let _ = writeln!(s, "pressure by window of {window} s: no pressure samples");
        return s;
    };
    let heights: Vec<String> = (0..cells)
        .map(|i| {
            let h = windows
                .iter()
                .rev()
                .find_map(|(_, c)| c.get(i).map(|(h, _)| *h));
            format!("{:>11}", format!("z={:.2}", h.unwrap_or(0.0)))
        })
        .collect();
    let _ = writeln!(s, "pressure by window of {window} s (Pa):");
    let _ = writeln!(
        s,
        "  {:>10} {:>9} {:>8} {:>12} {}",
        "from_s",
        "to_s",
        "samples",
        "depth_mean",
        heights.join(" ")
    );
    for (k, c) in &windows {
        let from = *k as f64 * window;
        let samples = c.iter().map(|(_, st)| st.n).max().unwrap_or(0);
        let depth = c.iter().map(|(_, st)| st.mean).sum::<f64>() / c.len().max(1) as f64;
        let means: Vec<String> = c
            .iter()
            .map(|(_, st)| format!("{:>11.4e}", st.mean))
            .collect();
        let _ = writeln!(
            s,
            "  {from:>10.4} {:>9.4} {samples:>8} {depth:>12.4e} {}",
            from + window,
            means.join(" ")
        );
    }
    s
}

fn seconds(ns: u64) -> f64 {
    ns.saturating_sub(EPOCH_NS) as f64 / 1e9
}

/// The report `sionne inspect` prints.
pub fn report(name: &str, rec: &Recording) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{name}: {}, {} messages",
        if rec.finished {
            "finished (summary present)"
        } else {
            "NOT finished (no summary)"
        },
        rec.messages.len()
    );
    let mut counts: BTreeMap<&str, (u64, u64)> = BTreeMap::new();
    for m in &rec.messages {
        let c = counts.entry(m.topic.as_str()).or_default();
        c.0 += 1;
        c.1 += m.bytes as u64;
    }
    let _ = writeln!(s, "channels:");
    for (id, c) in &rec.channels {
        let (n, bytes) = counts.get(c.topic.as_str()).copied().unwrap_or_default();
        let _ = writeln!(
            s,
            "  {id:>2} {:<18} {:<22} schema {} ({}), {n} messages, {bytes} bytes",
            c.topic, c.encoding, c.schema.0, c.schema.1
        );
    }
    if rec.messages.is_empty() {
        let _ = writeln!(s, "time span: no messages");
    } else {
        let (lo, hi) = rec.messages.iter().fold((u64::MAX, 0), |(lo, hi), m| {
            (lo.min(m.log_time_ns), hi.max(m.log_time_ns))
        });
        let _ = writeln!(
            s,
            "time span: {:.6} s to {:.6} s of simulated time ({:.6} s)",
            seconds(lo),
            seconds(hi),
            (hi - lo) as f64 / 1e9
        );
    }
    for (name, media, bytes) in &rec.attachments {
        let _ = writeln!(s, "attachment: {name} ({media}, {bytes} bytes)");
    }
    for (name, kv) in &rec.metadata {
        let keys: Vec<String> = kv
            .iter()
            .map(|(k, v)| {
                if v.len() > 40 {
                    format!("{k}=…")
                } else {
                    format!("{k}={v}")
                }
            })
            .collect();
        let _ = writeln!(s, "metadata {name}: {}", keys.join(", "));
    }
    for (what, pressure, unit) in [("pressure", true, "Pa"), ("velocity", false, "m/s")] {
        let cells = cell_stats(rec, pressure);
        if cells.is_empty() {
            continue;
        }
        let _ = writeln!(
            s,
            "{what} per cell ({unit}):  cell  height_m        mean         std         min         max  samples"
        );
        for (i, (h, st)) in cells.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {:>4} {:>9.3} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>8}",
                i,
                h,
                st.mean,
                st.std(),
                st.min,
                st.max,
                st.n
            );
        }
    }
    if let Some(FaceLoadStats { whole, bands }) = face_load_stats(rec) {
        let row = |s: &mut String, label: String, st: &Stats| {
            let _ = writeln!(
                s,
                "  {label:>14} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>8}",
                st.mean,
                st.std(),
                st.min,
                st.max,
                st.n
            );
        };
        let _ = writeln!(
            s,
            "upstream face load (Pa):       z_m        mean         std         min         max  samples"
        );
        row(&mut s, "whole".to_owned(), &whole);
        for ([lo, hi], st) in &bands {
            row(&mut s, format!("{lo:.2}-{hi:.2}"), st);
        }
    }
    s
}

/// Why a recording cannot be inspected whole; one line naming the option or file.
#[derive(Debug)]
pub enum InspectError {
    /// `--window` not a positive number of seconds.
    Window(f64),
    /// The file cannot be read as a recording (the telemetry layer's line).
    Read(Box<dyn std::error::Error + Send + Sync>),
    /// The recording is cut short or damaged: the report of what could be read, and why
    /// reading stopped.
    Damaged {
        /// The recording.
        path: std::path::PathBuf,
        /// The report of the messages read before the damage.
        report: String,
        /// Why reading stopped.
        problem: String,
    },
}

impl InspectError {
    /// The report of what could be read, to print before the error line.
    #[must_use]
    pub fn report(&self) -> Option<&str> {
        match self {
            InspectError::Damaged { report, .. } => Some(report),
            _ => None,
        }
    }
}

impl std::fmt::Display for InspectError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InspectError::Window(w) => {
                write!(f, "--window {w}: must be a positive number of seconds")
            }
            InspectError::Read(e) => e.fmt(f),
            InspectError::Damaged { path, problem, .. } => {
                write!(f, "{}: {problem}", path.display())
            }
        }
    }
}

impl std::error::Error for InspectError {}

impl From<InspectError> for crate::error::Error {
    fn from(e: InspectError) -> Self {
        crate::error::Error::Layer(Box::new(e))
    }
}

/// Inspect the recording at `path`: the report (with the pressure by window of `window` s
/// when given).
///
/// # Errors
///
/// [`InspectError`] (holding the report of what could be read, to print first) when the
/// file is cut short, damaged or not MCAP, or the window is not a positive number of
/// seconds.
pub fn inspect(path: &Path, window: Option<f64>) -> Result<String, InspectError> {
    if let Some(w) = window {
        if !is_window(w) {
            return Err(InspectError::Window(w));
        }
    }
    let rec = read::read_file(path).map_err(|e| InspectError::Read(e.into()))?;
    let mut text = report(&path.display().to_string(), &rec);
    if let Some(w) = window {
        text.push_str(&window_report(&rec, w));
    }
    match rec.problem {
        Some(problem) => Err(InspectError::Damaged {
            path: path.to_owned(),
            report: text,
            problem,
        }),
        None => Ok(text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::read::Timed;

    #[test]
    fn stats_match_the_closed_form() {
        let mut s = Stats::default();
        for x in [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0] {
            s.add(x);
        }
        assert_eq!(s.n, 8);
        assert!((s.mean - 5.0).abs() < 1e-12);
        assert!((s.std() - 2.0).abs() < 1e-12);
        assert_eq!((s.min, s.max), (2.0, 9.0));
    }

    fn pressure_at(time_s: f64, values: &[f64]) -> Timed {
        let mut s = sionne_kernel::PressureSample {
            time_s,
            step: 0,
            count: values.len() as u32,
            pad: 0,
            pressure_pa: [0.0; MAX_CELLS],
            height_m: [0.0; MAX_CELLS],
        };
        for (i, &v) in values.iter().enumerate() {
            s.pressure_pa[i] = v;
            s.height_m[i] = 0.5 + i as f64;
        }
        Timed {
            log_time_ns: EPOCH_NS,
            topic: "/pylon/pressure".into(),
            schema: String::new(),
            bytes: 0,
            event: Event::Pressure(s),
        }
    }

    #[test]
    fn windows_hold_their_own_samples_and_add_up_to_the_whole() {
        let rec = Recording {
            messages: vec![
                pressure_at(0.00, &[1.0, 10.0]),
                pressure_at(0.05, &[3.0, 30.0]),
                pressure_at(0.10, &[5.0, 50.0]),
                pressure_at(0.15, &[7.0, 70.0]),
                pressure_at(0.19, &[9.0, 90.0]),
                pressure_at(0.35, &[2.0, 20.0]),
                pressure_at(f64::NAN, &[1e9, 1e9]),
            ],
            ..Recording::default()
        };
        let w = pressure_windows(&rec, 0.1);
        let got: Vec<(u64, u64, f64, f64)> = w
            .iter()
            .map(|(k, c)| (*k, c[0].1.n, c[0].1.mean, c[1].1.mean))
            .collect();
        // 0.1 / 0.1 is 1 in binary floating point; the empty window 0.2-0.3 is left out.
        assert_eq!(
            got,
            vec![(0, 2, 2.0, 20.0), (1, 3, 7.0, 70.0), (3, 1, 2.0, 20.0)]
        );
        let whole = cell_stats(&rec, true);
        let n: u64 = w.iter().map(|(_, c)| c[1].1.n).sum();
        let weighted = w
            .iter()
            .map(|(_, c)| c[1].1.mean * c[1].1.n as f64)
            .sum::<f64>()
            / n as f64;
        // The NaN-time sample counts in the whole but in no window.
        assert_eq!(whole[1].1.n, n + 1);
        assert!((weighted - 45.0).abs() < 1e-12, "{weighted}");
        assert_eq!(w[0].1[1].0, 1.5, "the cell's height");
        let text = window_report(&rec, 0.1);
        assert_eq!(text.lines().count(), 5, "{text}");
        assert!(
            text.lines()
                .nth(3)
                .is_some_and(|l| l.contains("3.8500e1") && l.contains("7.0000e1")),
            "{text}"
        );
        assert!(pressure_windows(&rec, 0.0).is_empty());
        assert!(window_report(&Recording::default(), 0.1).contains("no pressure samples"));
    }
}
