//! `sionne inspect`: what a recording holds — channels and schemas, message counts, the
//! time span, attachments, metadata, and per-cell statistics of pressure and velocity.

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
    let mut out = vec![(0.0, Stats::default()); MAX_CELLS];
    let mut used = 0;
    for m in &rec.messages {
        let (count, values, heights) = match (&m.event, pressure) {
            (Event::Pressure(s), true) => (s.count, s.pressure_pa, s.height_m),
            (Event::Velocity(s), false) => (s.count, s.velocity_mps, s.height_m),
            _ => continue,
        };
        let n = (count as usize).min(MAX_CELLS);
        used = used.max(n);
        for i in 0..n {
            out[i].0 = heights[i];
            out[i].1.add(values[i]);
        }
    }
    out.truncate(used);
    out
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
    s
}

/// Inspect the recording at `path`: the report, or `Err` (after printing the report of what
/// could be read) when the file is cut short, damaged or not MCAP.
pub fn inspect(path: &Path) -> Result<String, (Option<String>, String)> {
    let rec = read::read_file(path).map_err(|e| (None, e))?;
    let text = report(&path.display().to_string(), &rec);
    match rec.problem {
        Some(p) => Err((Some(text), format!("{}: {p}", path.display()))),
        None => Ok(text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
