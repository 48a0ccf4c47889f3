//! Telemetry: the run's samples, live on iceoryx2 ([`publish`]) and recorded to MCAP
//! ([`record`]), behind one façade, [`Telemetry`].
//!
//! The run loop calls [`Telemetry::open`] once, then one method per sample, then
//! [`Telemetry::finish`]. Publishing never blocks (safe overflow: a slow subscriber loses
//! its oldest samples); recording hands each sample to a writer thread through a bounded
//! queue that never blocks either ([`record`]), which writes JSON messages with JSON
//! Schemas ([`schema`]) on simulated-time stamps, so the same run gives the same messages. [`read`] decodes a
//! recording back into the exact samples (replay, inspect, tests).

pub mod payload;
pub mod publish;
pub mod read;
pub mod record;
pub mod schema;

pub use payload::{FaceLoadSample, MAX_FACE_BANDS};

use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample};
use std::path::PathBuf;

/// What to do with the samples.
#[derive(Clone, Debug, PartialEq)]
pub struct TelemetryOptions {
    /// Publish on iceoryx2 services `{service_prefix}/…`.
    pub publish: bool,
    /// First component of the service names (default `sionne`).
    pub service_prefix: String,
    /// Record to this MCAP file.
    pub record: Option<PathBuf>,
    /// Steps between particle frames (None: no particle frames).
    pub particles_every: Option<u64>,
}

impl Default for TelemetryOptions {
    fn default() -> Self {
        TelemetryOptions {
            publish: false,
            service_prefix: DEFAULT_PREFIX.to_owned(),
            record: None,
            particles_every: None,
        }
    }
}

impl TelemetryOptions {
    /// Whether anything is to be done at all.
    pub fn active(&self) -> bool {
        self.publish || self.record.is_some()
    }
}

/// How long a run's services stay up after its last sample, so that subscribers polling
/// at 10 Hz or faster take the last samples.
pub const LINGER: std::time::Duration = std::time::Duration::from_millis(250);

/// Default service prefix.
pub const DEFAULT_PREFIX: &str = "sionne";

/// What the recording says about the run (attachment, metadata, 3D scene).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunInfo {
    /// Where the scene came from (a path or a preset name).
    pub scene_origin: String,
    /// The scene file's text (attached to the recording as `scene.toml`).
    pub scene_text: String,
    /// Scene parameters as key–value pairs (the recording's `scene` metadata).
    pub metadata: Vec<(String, String)>,
    /// The pylon and its cells, for the 3D view (None: no `/pylon/geometry` message).
    pub geometry: Option<PylonGeometry>,
}

/// The pylon: a vertical prism over a polygon, with its sensor cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PylonGeometry {
    /// Counter-clockwise convex polygon of the prism, m (x, y).
    pub footprint_xy: Vec<[f64; 2]>,
    /// Bottom and top of the prism, m.
    pub z_range: [f64; 2],
    /// Sensor cells, in sample index order.
    pub cells: Vec<CellGeometry>,
}

/// A round sensor cell on the pylon's face.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellGeometry {
    /// Centre, m.
    pub center: [f64; 3],
    /// Outward unit normal.
    pub normal: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

/// The run's telemetry sinks.
pub struct Telemetry {
    live: Option<publish::Publishers>,
    recorder: Option<record::Recorder>,
}

impl Telemetry {
    /// Open the sinks the options ask for (none: every call is a no-op).
    pub fn open(opts: &TelemetryOptions, info: &RunInfo) -> Result<Telemetry, String> {
        let live = if opts.publish {
            Some(publish::Publishers::open(&opts.service_prefix)?)
        } else {
            None
        };
        let recorder = match &opts.record {
            Some(path) => Some(record::Recorder::create(path, info)?),
            None => None,
        };
        Ok(Telemetry { live, recorder })
    }

    /// A pressure sample.
    pub fn pressure(&mut self, s: &PressureSample) -> Result<(), String> {
        if let Some(p) = self.live.as_mut() {
            p.pressure(s)?;
        }
        if let Some(r) = self.recorder.as_mut() {
            r.pressure(s)?;
        }
        Ok(())
    }

    /// A velocity sample.
    pub fn velocity(&mut self, s: &VelocitySample) -> Result<(), String> {
        if let Some(p) = self.live.as_mut() {
            p.velocity(s)?;
        }
        if let Some(r) = self.recorder.as_mut() {
            r.velocity(s)?;
        }
        Ok(())
    }

    /// A face-load sample.
    pub fn face_load(&mut self, s: &FaceLoadSample) -> Result<(), String> {
        if let Some(p) = self.live.as_mut() {
            p.face_load(s)?;
        }
        if let Some(r) = self.recorder.as_mut() {
            r.face_load(s)?;
        }
        Ok(())
    }

    /// A run status (the recorder also ends its chunk here, so that a hard kill loses at
    /// most the samples since the previous status written).
    pub fn status(&mut self, s: &RunStatus) -> Result<(), String> {
        if let Some(p) = self.live.as_mut() {
            p.status(s)?;
        }
        if let Some(r) = self.recorder.as_mut() {
            r.status(s)?;
        }
        Ok(())
    }

    /// A particle frame.
    pub fn particles(
        &mut self,
        time_s: f64,
        step: u64,
        p: &[ParticleRecord],
    ) -> Result<(), String> {
        if let Some(l) = self.live.as_mut() {
            l.particles(time_s, step, p)?;
        }
        if let Some(r) = self.recorder.as_mut() {
            r.particles(time_s, step, p)?;
        }
        Ok(())
    }

    /// Bonds broken during one step (recorded only; the live status carries the total).
    pub fn bond_breaks(&mut self, time_s: f64, step: u64, count: u64) -> Result<(), String> {
        if let Some(r) = self.recorder.as_mut() {
            r.bond_breaks(time_s, step, count)?;
        }
        Ok(())
    }

    /// Close the sinks: the recording gets its summary section; while a subscriber is
    /// connected the live services stay up for [`LINGER`] more (a subscriber maps a
    /// publisher's memory only when it polls, and the samples a subscriber has not mapped
    /// go with the publisher).
    pub fn finish(self) -> Result<(), String> {
        if let Some(live) = self.live {
            if live.subscribers() > 0 {
                std::thread::sleep(LINGER);
            }
            drop(live);
        }
        match self.recorder {
            Some(r) => r.finish(),
            None => Ok(()),
        }
    }
}
