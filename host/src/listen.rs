//! `sionne listen`: a live terminal view of the streams — the pressure and velocity profile
//! by height, the load on the pylon's upstream face and the run status — redrawn in place ten times a second on a terminal. When
//! stdout is not a terminal, every received sample is printed as one line instead (for
//! scripts and tests); with `--once`, the first sample of each stream only, then the
//! profile view. It waits for a publisher that is not there yet and keeps listening
//! when one goes away (a new run or replay is picked up); Ctrl-C exits cleanly.

use crate::live_error::LiveError;
use crate::telemetry::publish::{Received, Subscribers};
use crate::telemetry::FaceLoadSample;
use sionne_kernel::{PressureSample, RunStatus, VelocitySample};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Options of `sionne listen`.
#[derive(Clone, Debug, PartialEq)]
pub struct ListenOptions {
    /// Service prefix.
    pub service_prefix: String,
    /// Exit after this many samples (pressure, velocity, face load and status together).
    pub count: Option<u64>,
    /// Exit once a pressure, a velocity and a status sample have been shown.
    pub once: bool,
}

/// The latest sample of each stream.
#[derive(Clone, Debug, Default)]
pub struct View {
    /// Latest pressure sample.
    pub pressure: Option<PressureSample>,
    /// Latest velocity sample.
    pub velocity: Option<VelocitySample>,
    /// Latest face-load sample.
    pub face_load: Option<FaceLoadSample>,
    /// Latest status.
    pub status: Option<RunStatus>,
    /// Samples received.
    pub received: u64,
}

/// One line per sample (the non-terminal output).
pub fn line(r: &Received) -> String {
    match r {
        Received::Pressure(s) => format!(
            "pressure step={} time_s={} cells={}",
            s.step,
            s.time_s,
            cells(s.count, &s.height_m, &s.pressure_pa)
        ),
        Received::Velocity(s) => format!(
            "velocity step={} time_s={} cells={}",
            s.step,
            s.time_s,
            cells(s.count, &s.height_m, &s.velocity_mps)
        ),
        Received::FaceLoad(s) => format!(
            "face_load step={} time_s={} pressure_pa={} bands={}",
            s.step,
            s.time_s,
            s.pressure_pa,
            bands(s)
        ),
        Received::Status(s) => format!(
            "status step={} time_s={} steps_per_s={:.1} kinetic_energy_j={} contacts={} bonds={} bonds_broken={} particles={}",
            s.step, s.time_s, s.steps_per_s, s.kinetic_energy_j, s.contacts, s.bonds, s.bonds_broken, s.particles
        ),
        Received::Particles(t, step, p) => {
            format!("particles step={step} time_s={t} count={}", p.len())
        }
    }
}

/// `z_lo-z_hi:pressure` per band.
fn bands(s: &FaceLoadSample) -> String {
    let n = (s.count as usize).min(s.band_pa.len());
    let parts: Vec<String> = (0..n)
        .map(|i| format!("{}-{}:{}", s.z_lo_m[i], s.z_hi_m[i], s.band_pa[i]))
        .collect();
    parts.join(",")
}

fn cells(count: u32, h: &[f64], v: &[f64]) -> String {
    let n = (count as usize).min(h.len());
    let parts: Vec<String> = (0..n).map(|i| format!("{}:{}", h[i], v[i])).collect();
    parts.join(",")
}

/// The in-place view: a status line, then one row per height (highest first) with the
/// pressure and the velocity there, each with a bar scaled to the largest value shown.
pub fn render(view: &View, prefix: &str, idle: Option<Duration>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "sionne listen  {prefix}/…   (Ctrl-C to quit)");
    match &view.status {
        Some(st) => {
            let _ = writeln!(
                s,
                "step {}  t = {:.4} s  {:.0} steps/s  KE = {:.4e} J  contacts {}  bonds {} (broken {})  particles {}",
                st.step, st.time_s, st.steps_per_s, st.kinetic_energy_j, st.contacts, st.bonds, st.bonds_broken, st.particles
            );
        }
        None => {
            let _ = writeln!(s, "no status yet");
        }
    }
    match idle {
        Some(d) if view.received == 0 => {
            let _ = writeln!(s, "waiting for a publisher… ({:.0} s)", d.as_secs_f64());
        }
        Some(d) => {
            let _ = writeln!(
                s,
                "no samples for {:.0} s (publisher gone?)",
                d.as_secs_f64()
            );
        }
        None => {
            let _ = writeln!(s);
        }
    }
    if let Some(f) = &view.face_load {
        let _ = writeln!(
            s,
            "upstream face: {:.4e} Pa (bands bottom up: {})",
            f.pressure_pa,
            (0..(f.count as usize).min(f.band_pa.len()))
                .map(|i| format!("{:.3e}", f.band_pa[i]))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    let p = view.pressure.as_ref();
    let u = view.velocity.as_ref();
    let n = p.map_or(0, |p| p.count).max(u.map_or(0, |u| u.count)) as usize;
    let n = n.min(sionne_kernel::MAX_CELLS);
    let pmax = p.map_or(0.0, |p| {
        p.pressure_pa[..(p.count as usize).min(n)]
            .iter()
            .fold(0.0f64, |a, &b| a.max(b.abs()))
    });
    let umax = u.map_or(0.0, |u| {
        u.velocity_mps[..(u.count as usize).min(n)]
            .iter()
            .fold(0.0f64, |a, &b| a.max(b.abs()))
    });
    let bar = |x: f64, max: f64| {
        let k = if max > 0.0 {
            ((x.abs() / max) * 20.0).round() as usize
        } else {
            0
        };
        format!("{:<20}", "#".repeat(k.min(20)))
    };
    let _ = writeln!(
        s,
        "{:>9}  {:>12} {:<20}  {:>10} {:<20}",
        "height m", "pressure Pa", "", "speed m/s", ""
    );
    for i in (0..n).rev() {
        let h = p
            .filter(|p| (i as u32) < p.count)
            .map(|p| p.height_m[i])
            .or(u.filter(|u| (i as u32) < u.count).map(|u| u.height_m[i]))
            .unwrap_or(0.0);
        let pv = p.filter(|p| (i as u32) < p.count).map(|p| p.pressure_pa[i]);
        let uv = u
            .filter(|u| (i as u32) < u.count)
            .map(|u| u.velocity_mps[i]);
        let _ = writeln!(
            s,
            "{h:>9.3}  {:>12} {}  {:>10} {}",
            pv.map_or("-".to_owned(), |x| format!("{x:.4e}")),
            bar(pv.unwrap_or(0.0), pmax),
            uv.map_or("-".to_owned(), |x| format!("{x:.3}")),
            bar(uv.unwrap_or(0.0), umax),
        );
    }
    s
}

/// Listen until Ctrl-C (or `count`/`once`).
///
/// # Errors
///
/// [`LiveError`]: `--count 0`, a failure of the live services or of stdout.
pub fn listen(opts: &ListenOptions) -> Result<(), LiveError> {
    if opts.count == Some(0) {
        return Err(LiveError::CountZero);
    }
    crate::interrupt::install()?;
    let subs = Subscribers::open(&opts.service_prefix, false).map_err(LiveError::telemetry)?;
    let tty = std::io::stdout().is_terminal();
    if !tty {
        eprintln!(
            "sionne listen: subscribed to {}/… (Ctrl-C to quit)",
            opts.service_prefix
        );
    }
    let mut out = std::io::stdout().lock();
    let mut view = View::default();
    // Whether a line was printed for the pressure, velocity, status and face-load stream
    // (`--once` waits for the first three: a scene without a pylon has no face load).
    let mut shown = [false; 4];
    let mut last_sample = Instant::now();
    let mut last_draw: Option<Instant> = None;
    let io = LiveError::Stdout;
    while !crate::interrupt::requested() {
        let batch = subs.drain().map_err(LiveError::telemetry)?;
        let mut done = false;
        for r in &batch {
            let stream = match r {
                Received::Pressure(s) => {
                    view.pressure = Some(*s);
                    0
                }
                Received::Velocity(s) => {
                    view.velocity = Some(*s);
                    1
                }
                Received::Status(s) => {
                    view.status = Some(*s);
                    2
                }
                Received::FaceLoad(s) => {
                    view.face_load = Some(**s);
                    3
                }
                Received::Particles(..) => continue,
            };
            let repeat = opts.once && shown[stream];
            if !(tty || repeat) {
                writeln!(out, "{}", line(r)).map_err(io)?;
            }
            shown[stream] = true;
            view.received += 1;
            if opts.count.is_some_and(|n| view.received >= n)
                || (opts.once && shown[..3] == [true; 3])
            {
                done = true;
                break;
            }
        }
        if !batch.is_empty() {
            last_sample = Instant::now();
        }
        let idle = last_sample.elapsed();
        let idle = (idle > Duration::from_secs(1)).then_some(idle);
        if tty && (done || last_draw.is_none_or(|t| t.elapsed() >= Duration::from_millis(100))) {
            write!(
                out,
                "\x1b[H\x1b[2J{}",
                render(&view, &opts.service_prefix, idle)
            )
            .map_err(io)?;
            last_draw = Some(Instant::now());
        }
        out.flush().map_err(io)?;
        if done {
            if !tty && opts.once {
                write!(out, "{}", render(&view, &opts.service_prefix, None)).map_err(io)?;
            }
            return Ok(());
        }
        subs.sleep(Duration::from_millis(20));
    }
    Ok(())
}
