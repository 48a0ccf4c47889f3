//! The MCAP recorder: the run's samples as JSON messages with JSON Schemas
//! ([`super::schema`]), the scene file as an attachment, the program and scene parameters as
//! metadata.
//!
//! Every timestamp (`log_time` = `publish_time`) is the sample's simulated time on the fixed
//! epoch [`EPOCH_NS`], so a rerun of the same scene writes the same messages (only
//! `/run/status.steps_per_s`, a wall-clock rate, differs). Chunks are small and uncompressed,
//! and each status ends the current chunk and flushes the file, so that a hard-killed run
//! leaves a file that readers stream up to its last status; [`Recorder::finish`] (also run
//! on Ctrl-C by the run loop) writes the summary section.

use super::schema::{self, EPOCH_NS};
use super::RunInfo;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};
use serde_json::Value;
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Target size of a chunk before it is closed, bytes.
pub const CHUNK_SIZE: u64 = 64 * 1024;

/// A channel and its message counter.
#[derive(Clone, Copy, Debug)]
struct Channel {
    id: u16,
    sequence: u32,
}

/// An open recording.
pub struct Recorder {
    out: Writer<BufWriter<File>>,
    path: String,
    pressure: Channel,
    velocity: Channel,
    status: Channel,
    particles: Channel,
    bonds: Channel,
}

impl Recorder {
    /// Create the file and write the header, schemas, channels, metadata, the scene
    /// attachment and (when given) the pylon's 3D scene.
    pub fn create(path: &Path, info: &RunInfo) -> Result<Recorder, String> {
        let name = format!("--record {}", path.display());
        let file = File::create(path)
            .map_err(|e| format!("{name}: {}", crate::error::cause_message(&e)))?;
        let opts = WriteOptions::new()
            .compression(None)
            .profile("")
            .chunk_size(Some(CHUNK_SIZE));
        let mut out = opts
            .create(BufWriter::new(file))
            .map_err(|e| format!("{name}: {}", crate::error::cause_message(&e)))?;
        let io = |e: mcap::McapError| format!("{name}: {}", crate::error::cause_message(&e));
        let channel = |out: &mut Writer<_>, topic: &str, schema_name: &str, schema: &Value| {
            let data = serde_json::to_vec(schema)
                .map_err(|e| format!("{name}: {}", crate::error::cause_message(&e)))?;
            let sid = out
                .add_schema(schema_name, "jsonschema", &data)
                .map_err(io)?;
            let id = out
                .add_channel(sid, topic, "json", &BTreeMap::new())
                .map_err(io)?;
            Ok::<_, String>(Channel { id, sequence: 0 })
        };
        let pressure = channel(
            &mut out,
            schema::PRESSURE_TOPIC,
            schema::PRESSURE_SCHEMA,
            &schema::pressure_schema(),
        )?;
        let velocity = channel(
            &mut out,
            schema::VELOCITY_TOPIC,
            schema::VELOCITY_SCHEMA,
            &schema::velocity_schema(),
        )?;
        let status = channel(
            &mut out,
            schema::STATUS_TOPIC,
            schema::STATUS_SCHEMA,
            &schema::status_schema(),
        )?;
        let particles = channel(
            &mut out,
            schema::PARTICLES_TOPIC,
            schema::POINT_CLOUD_SCHEMA,
            &schema::point_cloud_schema(),
        )?;
        let bonds = channel(
            &mut out,
            schema::BONDS_TOPIC,
            schema::BONDS_SCHEMA,
            &schema::bonds_schema(),
        )?;
        let geometry = match &info.geometry {
            Some(_) => Some(channel(
                &mut out,
                schema::GEOMETRY_TOPIC,
                schema::SCENE_UPDATE_SCHEMA,
                &schema::scene_update_schema(),
            )?),
            None => None,
        };

        let program = BTreeMap::from([
            ("name".to_owned(), "sionne".to_owned()),
            ("version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
            ("precision".to_owned(), crate::run::precision().to_owned()),
            ("scene".to_owned(), info.scene_origin.clone()),
            ("epoch_ns".to_owned(), EPOCH_NS.to_string()),
        ]);
        out.write_metadata(&Metadata {
            name: "sionne".to_owned(),
            metadata: program,
        })
        .map_err(io)?;
        out.write_metadata(&Metadata {
            name: "scene".to_owned(),
            metadata: info.metadata.iter().cloned().collect(),
        })
        .map_err(io)?;
        out.attach(&Attachment {
            log_time: EPOCH_NS,
            create_time: EPOCH_NS,
            name: "scene.toml".to_owned(),
            media_type: "application/toml".to_owned(),
            data: Cow::Borrowed(info.scene_text.as_bytes()),
        })
        .map_err(io)?;

        let mut r = Recorder {
            out,
            path: name,
            pressure,
            velocity,
            status,
            particles,
            bonds,
        };
        if let (Some(g), Some(mut ch)) = (&info.geometry, geometry) {
            r.write(&mut ch, 0.0, &schema::scene_update_json(g))?;
        }
        r.out
            .flush()
            .map_err(|e| format!("{}: {}", r.path, crate::error::cause_message(&e)))?;
        Ok(r)
    }

    fn write(&mut self, ch: &mut Channel, time_s: f64, v: &Value) -> Result<(), String> {
        let data = serde_json::to_vec(v)
            .map_err(|e| format!("{}: {}", self.path, crate::error::cause_message(&e)))?;
        let t = schema::stamp_ns(time_s);
        let header = MessageHeader {
            channel_id: ch.id,
            sequence: ch.sequence,
            log_time: t,
            publish_time: t,
        };
        ch.sequence = ch.sequence.wrapping_add(1);
        self.out
            .write_to_known_channel(&header, &data)
            .map_err(|e| format!("{}: {}", self.path, crate::error::cause_message(&e)))
    }

    /// Record a pressure sample.
    pub fn pressure(&mut self, s: &PressureSample) -> Result<(), String> {
        let mut ch = self.pressure;
        let r = self.write(&mut ch, s.time_s, &schema::pressure_json(s));
        self.pressure = ch;
        r
    }

    /// Record a velocity sample.
    pub fn velocity(&mut self, s: &VelocitySample) -> Result<(), String> {
        let mut ch = self.velocity;
        let r = self.write(&mut ch, s.time_s, &schema::velocity_json(s));
        self.velocity = ch;
        r
    }

    /// Record a run status, then end the chunk and flush the file.
    pub fn status(&mut self, s: &RunStatus) -> Result<(), String> {
        let mut ch = self.status;
        let r = self.write(&mut ch, s.time_s, &schema::status_json(s));
        self.status = ch;
        r?;
        self.out
            .flush()
            .map_err(|e| format!("{}: {}", self.path, crate::error::cause_message(&e)))
    }

    /// Record a particle frame.
    pub fn particles(
        &mut self,
        time_s: f64,
        step: u64,
        p: &[ParticleRecord],
    ) -> Result<(), String> {
        let mut ch = self.particles;
        let r = self.write(&mut ch, time_s, &schema::point_cloud_json(time_s, step, p));
        self.particles = ch;
        r
    }

    /// Record a bond breakage event.
    pub fn bond_breaks(&mut self, time_s: f64, step: u64, count: u64) -> Result<(), String> {
        let mut ch = self.bonds;
        let r = self.write(&mut ch, time_s, &schema::bonds_json(time_s, step, count));
        self.bonds = ch;
        r
    }

    /// Write the summary section and close the file.
    pub fn finish(mut self) -> Result<(), String> {
        self.out
            .finish()
            .map_err(|e| format!("{}: {}", self.path, crate::error::cause_message(&e)))?;
        let mut w = self.out.into_inner();
        std::io::Write::flush(&mut w)
            .map_err(|e| format!("{}: {}", self.path, crate::error::cause_message(&e)))
    }
}
