//! `sionne replay`: a recording published back on the live services with its original
//! timing (scaled by `speed`), so that a subscriber sees what it would have seen live.
//!
//! It first waits for a subscriber (a `sionne listen`, a `sionne bridge`, any iceoryx2
//! subscriber of one of the services), so that a replay started before its viewer is not
//! over before anyone sees it (it starts [`SETTLE`] after the first subscriber connects);
//! `wait_for_subscriber: false` (`--no-wait`) starts at once.
//! Each message is sent when `(log_time − first log_time) / speed` of wall time has passed
//! since the start. Pressure, velocity, status and particle frames are published; bond
//! events and the 3D scene have no live service and are skipped. A recording cut short is
//! replayed up to the cut, then the command fails with the reason; Ctrl-C stops it.

use crate::live_error::LiveError;
use crate::telemetry::publish::Publishers;
use crate::telemetry::read::{self, Event, Recording};
use std::path::Path;
use std::time::{Duration, Instant};

/// Options of `sionne replay`.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayOptions {
    /// Time scale: 2 plays twice as fast as the run's simulated time.
    pub speed: f64,
    /// Start over at the end until Ctrl-C.
    pub looped: bool,
    /// Service prefix.
    pub service_prefix: String,
    /// Wall time to keep the services up after the last message (so that subscribers can
    /// take the last samples before the publisher leaves).
    pub linger: Duration,
    /// Wait until a subscriber is connected before the first message.
    pub wait_for_subscriber: bool,
}

/// How long a replay that waited for a subscriber waits more before its first message.
pub const SETTLE: Duration = Duration::from_millis(100);

/// What a replay sent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReplayReport {
    /// Messages published.
    pub published: u64,
    /// Messages skipped (no live service).
    pub skipped: u64,
}

/// Replay the recording at `path`.
///
/// # Errors
///
/// [`LiveError`]: a bad `--speed`, a recording without messages or cut short, a failure
/// of the live services.
pub fn replay(path: &Path, opts: &ReplayOptions) -> Result<ReplayReport, LiveError> {
    if !(opts.speed.is_finite() && opts.speed > 0.0) {
        return Err(LiveError::Speed(opts.speed));
    }
    let rec = read::read_file(path).map_err(LiveError::telemetry)?;
    if rec.messages.is_empty() {
        return Err(LiveError::NothingToReplay {
            path: path.to_owned(),
            problem: rec.problem.clone(),
        });
    }
    crate::interrupt::install()?;
    let mut live = Publishers::open(&opts.service_prefix).map_err(LiveError::telemetry)?;
    let mut report = ReplayReport::default();
    if opts.wait_for_subscriber && live.subscribers() == 0 {
        eprintln!(
            "sionne replay: waiting for a subscriber on {}/… (Ctrl-C to quit; --no-wait starts at once)",
            opts.service_prefix
        );
        while live.subscribers() == 0 {
            if crate::interrupt::requested() {
                return Ok(report);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        // A client opens its services one after the other: let it open them all.
        std::thread::sleep(SETTLE);
    }
    loop {
        if !play(&rec, &mut live, opts.speed, &mut report)? || !opts.looped {
            break;
        }
    }
    let until = Instant::now() + opts.linger;
    while Instant::now() < until && !crate::interrupt::requested() {
        std::thread::sleep(Duration::from_millis(10));
    }
    drop(live);
    match &rec.problem {
        Some(p) => Err(LiveError::CutShort {
            path: path.to_owned(),
            published: report.published,
            problem: p.clone(),
        }),
        None => Ok(report),
    }
}

/// One pass over the messages; false when interrupted.
fn play(
    rec: &Recording,
    live: &mut Publishers,
    speed: f64,
    report: &mut ReplayReport,
) -> Result<bool, LiveError> {
    let first = rec.messages.first().map_or(0, |m| m.log_time_ns);
    let start = Instant::now();
    for m in &rec.messages {
        let due = start
            + Duration::from_secs_f64(m.log_time_ns.saturating_sub(first) as f64 / 1e9 / speed);
        loop {
            if crate::interrupt::requested() {
                return Ok(false);
            }
            let now = Instant::now();
            if now >= due {
                break;
            }
            std::thread::sleep((due - now).min(Duration::from_millis(50)));
        }
        match &m.event {
            Event::Pressure(s) => live.pressure(s),
            Event::Velocity(s) => live.velocity(s),
            Event::FaceLoad(s) => live.face_load(s),
            Event::Status(s) => live.status(s),
            Event::Particles(t, step, p) => live.particles(*t, *step, p),
            Event::BondBreaks(..) | Event::Other(_) => {
                report.skipped += 1;
                continue;
            }
        }
        .map_err(LiveError::telemetry)?;
        report.published += 1;
    }
    Ok(true)
}
