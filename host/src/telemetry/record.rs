//! The MCAP recorder: the run's samples as JSON messages with JSON Schemas
//! ([`super::schema`]), the scene file as an attachment, the program and scene parameters as
//! metadata.
//!
//! Every timestamp (`log_time` = `publish_time`) is the sample's simulated time on the fixed
//! epoch [`EPOCH_NS`], so a rerun of the same scene writes the same messages (only
//! `/run/status.steps_per_s`, a wall-clock rate, differs).
//!
//! **Off the stepping thread.** The run loop's calls copy the sample into a bounded queue
//! and return; a writer thread serialises the JSON and writes the file. A full queue never
//! blocks the step: the sample is dropped and counted, and [`Recorder::finish`] reports the
//! count (a `recorder` metadata record and a line on stderr). Particle frames travel in
//! buffers that the writer hands back for reuse, at most [`FRAME_BYTES_IN_FLIGHT`] at a
//! time.
//!
//! **File layout.** Metadata and the scene attachment come first; a channel and its schema
//! are written just before the channel's first message, so every chunk holds messages and
//! its index starts at its first message (viewers take the playback range from the chunk
//! indexes). Chunks are uncompressed, at most [`CHUNK_SIZE`], and each status ends the
//! current chunk and flushes the file, so a hard-killed run leaves a file that readers
//! stream up to its last status written; [`Recorder::finish`] (also run on Ctrl-C by the run
//! loop, and on drop) writes the summary section.

use super::read::Event;
use super::schema::{self, EPOCH_NS};
use super::{FaceLoadSample, RunInfo};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};
use serde_json::Value;
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Target size of a chunk before it is closed, bytes.
pub const CHUNK_SIZE: u64 = 64 * 1024;

/// Samples the queue to the writer thread holds before the recorder drops one.
pub const QUEUE: usize = 8192;

/// Bytes of particle frames queued or being written at once (each frame is a copy); one
/// frame is always let through when none is on its way, however large.
pub const FRAME_BYTES_IN_FLIGHT: usize = 64 << 20;

/// What the stepping side hands to the writer thread: a message of the recording, as the
/// reader gives it back (`Other` is the pylon's 3D scene).
type Job = Event;

/// An open recording: the stepping side of the queue.
pub struct Recorder {
    path: String,
    queue: Option<SyncSender<Job>>,
    writer: Option<JoinHandle<Result<(), String>>>,
    /// Frame buffers the writer has finished with.
    spare: Receiver<Vec<ParticleRecord>>,
    /// Bytes of frames queued or being written.
    frames_in_flight: Arc<AtomicUsize>,
    dropped: Arc<AtomicU64>,
    /// The writer's error, once it has failed.
    failure: Arc<Mutex<Option<String>>>,
}

impl Recorder {
    /// Create the file and write the header, metadata and the scene attachment, start the
    /// writer thread, and queue the pylon's 3D scene (when given).
    pub fn create(path: &Path, info: &RunInfo) -> Result<Recorder, String> {
        let name = format!("--record {}", path.display());
        let out = open(path, info).map_err(|e| format!("{name}: {e}"))?;
        let (queue, jobs) = mpsc::sync_channel(QUEUE);
        let (give_back, spare) = mpsc::channel();
        let frames_in_flight = Arc::new(AtomicUsize::new(0));
        let dropped = Arc::new(AtomicU64::new(0));
        let failure = Arc::new(Mutex::new(None));
        let worker = Worker {
            out,
            channels: BTreeMap::new(),
            buf: Vec::new(),
            scratch: Vec::new(),
            give_back,
            frames_in_flight: Arc::clone(&frames_in_flight),
            dropped: Arc::clone(&dropped),
        };
        let fail = Arc::clone(&failure);
        let label = name.clone();
        let writer = std::thread::Builder::new()
            .name("sionne-recorder".into())
            .spawn(move || {
                let r = worker.run(&jobs).map_err(|e| format!("{label}: {e}"));
                if let Err(e) = &r {
                    if let Ok(mut f) = fail.lock() {
                        *f = Some(e.clone());
                    }
                }
                r
            })
            .map_err(|e| format!("{name}: cannot start the writer thread: {e}"))?;
        let mut r = Recorder {
            path: name,
            queue: Some(queue),
            writer: Some(writer),
            spare,
            frames_in_flight,
            dropped,
            failure,
        };
        if let Some(g) = &info.geometry {
            r.send(Job::Other(schema::scene_update_json(g)))?;
        }
        Ok(r)
    }

    /// Queue a job; a full queue drops it (counted), a failed writer is an error.
    fn send(&mut self, job: Job) -> Result<(), String> {
        let Some(q) = self.queue.as_ref() else {
            return Err(format!("{}: already finished", self.path));
        };
        match q.try_send(job) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(job)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                if let Job::Particles(_, _, buf) = job {
                    self.frames_in_flight
                        .fetch_sub(frame_bytes(&buf), Ordering::Relaxed);
                }
                Ok(())
            }
            Err(TrySendError::Disconnected(_)) => Err(self.failed()),
        }
    }

    fn failed(&self) -> String {
        self.failure
            .lock()
            .ok()
            .and_then(|f| f.clone())
            .unwrap_or_else(|| format!("{}: the writer thread stopped", self.path))
    }

    /// Record a pressure sample.
    pub fn pressure(&mut self, s: &PressureSample) -> Result<(), String> {
        self.send(Job::Pressure(*s))
    }

    /// Record a velocity sample.
    pub fn velocity(&mut self, s: &VelocitySample) -> Result<(), String> {
        self.send(Job::Velocity(*s))
    }

    /// Record a face-load sample.
    pub fn face_load(&mut self, s: &FaceLoadSample) -> Result<(), String> {
        self.send(Job::FaceLoad(Box::new(*s)))
    }

    /// Record a run status (the writer then ends the chunk and flushes the file).
    pub fn status(&mut self, s: &RunStatus) -> Result<(), String> {
        self.send(Job::Status(*s))
    }

    /// Record a particle frame (copied into a reused buffer; dropped and counted when
    /// it would take the frames on their way past [`FRAME_BYTES_IN_FLIGHT`]).
    pub fn particles(
        &mut self,
        time_s: f64,
        step: u64,
        p: &[ParticleRecord],
    ) -> Result<(), String> {
        let bytes = frame_bytes(p);
        let queued = self.frames_in_flight.load(Ordering::Relaxed);
        if queued > 0 && queued + bytes > FRAME_BYTES_IN_FLIGHT {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return Ok(());
        }
        let mut buf = self.spare.try_recv().unwrap_or_default();
        buf.clear();
        buf.extend_from_slice(p);
        self.frames_in_flight.fetch_add(bytes, Ordering::Relaxed);
        self.send(Job::Particles(time_s, step, buf))
    }

    /// Record a bond breakage event.
    pub fn bond_breaks(&mut self, time_s: f64, step: u64, count: u64) -> Result<(), String> {
        self.send(Job::BondBreaks(time_s, step, count))
    }

    /// Messages dropped so far because the writer fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Let the writer take what is queued, write the summary section and close the file.
    pub fn finish(mut self) -> Result<(), String> {
        self.close()
    }

    fn close(&mut self) -> Result<(), String> {
        drop(self.queue.take());
        match self.writer.take() {
            Some(w) => w
                .join()
                .map_err(|_| format!("{}: the writer thread panicked", self.path))?,
            None => Ok(()),
        }
    }
}

impl Drop for Recorder {
    /// A recorder left without [`Recorder::finish`] (a run that stopped on an error) still
    /// finishes its file.
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// The size of a frame's copy, bytes.
fn frame_bytes(p: &[ParticleRecord]) -> usize {
    std::mem::size_of_val(p)
}

/// Create the file with its header, metadata and the scene attachment.
fn open(path: &Path, info: &RunInfo) -> Result<Writer<BufWriter<File>>, String> {
    let file = File::create(path).map_err(|e| crate::error::io_message(&e))?;
    let opts = WriteOptions::new()
        .compression(None)
        .profile("")
        .chunk_size(Some(CHUNK_SIZE));
    let mut out = opts
        .create(BufWriter::new(file))
        .map_err(|e| crate::error::cause_message(&e))?;
    let program = BTreeMap::from([
        ("name".to_owned(), "sionne".to_owned()),
        ("version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
        (
            "precision".to_owned(),
            sionne_kernel::math::PRECISION.to_owned(),
        ),
        ("scene".to_owned(), info.scene_origin.clone()),
        ("epoch_ns".to_owned(), EPOCH_NS.to_string()),
    ]);
    let io = |e: mcap::McapError| crate::error::cause_message(&e);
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
    Ok(out)
}

/// A channel and its message counter.
#[derive(Clone, Copy, Debug)]
struct Channel {
    id: u16,
    sequence: u32,
}

/// The writer thread's state.
struct Worker {
    out: Writer<BufWriter<File>>,
    /// Channels written so far, by topic.
    channels: BTreeMap<&'static str, Channel>,
    /// The message being written.
    buf: Vec<u8>,
    /// A frame's bytes before base64.
    scratch: Vec<u8>,
    give_back: Sender<Vec<ParticleRecord>>,
    frames_in_flight: Arc<AtomicUsize>,
    dropped: Arc<AtomicU64>,
}

impl Worker {
    /// Write every job until the stepping side closes the queue, then the summary.
    fn run(mut self, jobs: &Receiver<Job>) -> Result<(), String> {
        let io = |e: mcap::McapError| crate::error::cause_message(&e);
        for job in jobs {
            self.job(job).map_err(io)?;
        }
        let dropped = self.dropped.load(Ordering::Relaxed);
        if dropped > 0 {
            self.out
                .write_metadata(&Metadata {
                    name: "recorder".to_owned(),
                    metadata: BTreeMap::from([(
                        "dropped_messages".to_owned(),
                        dropped.to_string(),
                    )]),
                })
                .map_err(io)?;
            eprintln!(
                "sionne: warning: the recording dropped {dropped} messages (the writer fell behind; fewer frames or a larger --sample-every help)"
            );
        }
        self.out.finish().map_err(io)?;
        let mut file = self.out.into_inner();
        std::io::Write::flush(&mut file).map_err(|e| crate::error::io_message(&e))
    }

    fn job(&mut self, job: Job) -> Result<(), mcap::McapError> {
        self.buf.clear();
        match job {
            Job::Pressure(s) => {
                schema::write_pressure(&mut self.buf, &s);
                self.write(Stream::Pressure, s.time_s)
            }
            Job::Velocity(s) => {
                schema::write_velocity(&mut self.buf, &s);
                self.write(Stream::Velocity, s.time_s)
            }
            Job::FaceLoad(s) => {
                schema::write_face_load(&mut self.buf, &s);
                self.write(Stream::FaceLoad, s.time_s)
            }
            Job::Status(s) => {
                schema::write_status(&mut self.buf, &s);
                self.write(Stream::Status, s.time_s)?;
                self.out.flush()
            }
            Job::Particles(time_s, step, frame) => {
                schema::write_point_cloud(&mut self.buf, &mut self.scratch, time_s, step, &frame);
                self.frames_in_flight
                    .fetch_sub(frame_bytes(&frame), Ordering::Relaxed);
                let _ = self.give_back.send(frame);
                self.write(Stream::Particles, time_s)
            }
            Job::BondBreaks(time_s, step, count) => {
                schema::write_bonds(&mut self.buf, time_s, step, count);
                self.write(Stream::Bonds, time_s)
            }
            Job::Other(v) => {
                serde_json::to_writer(&mut self.buf, &v)
                    .map_err(|e| mcap::McapError::Io(e.into()))?;
                self.write(Stream::Geometry, 0.0)
            }
        }
    }

    /// Write `self.buf` as the next message of `stream` at simulated time `time_s`,
    /// creating the channel (and its schema) at its first message.
    fn write(&mut self, stream: Stream, time_s: f64) -> Result<(), mcap::McapError> {
        let (topic, schema_name, schema_of) = stream.describe();
        if !self.channels.contains_key(topic) {
            let data =
                serde_json::to_vec(&schema_of()).map_err(|e| mcap::McapError::Io(e.into()))?;
            let sid = self.out.add_schema(schema_name, "jsonschema", &data)?;
            let id = self.out.add_channel(sid, topic, "json", &BTreeMap::new())?;
            self.channels.insert(topic, Channel { id, sequence: 0 });
        }
        let Some(ch) = self.channels.get_mut(topic) else {
            return Ok(());
        };
        let t = schema::stamp_ns(time_s);
        let header = MessageHeader {
            channel_id: ch.id,
            sequence: ch.sequence,
            log_time: t,
            publish_time: t,
        };
        ch.sequence = ch.sequence.wrapping_add(1);
        self.out.write_to_known_channel(&header, &self.buf)
    }
}

/// The recorded streams.
#[derive(Clone, Copy, Debug)]
enum Stream {
    Pressure,
    Velocity,
    FaceLoad,
    Status,
    Particles,
    Bonds,
    Geometry,
}

impl Stream {
    /// Topic, schema name and schema.
    fn describe(self) -> (&'static str, &'static str, fn() -> Value) {
        match self {
            Stream::Pressure => (
                schema::PRESSURE_TOPIC,
                schema::PRESSURE_SCHEMA,
                schema::pressure_schema,
            ),
            Stream::Velocity => (
                schema::VELOCITY_TOPIC,
                schema::VELOCITY_SCHEMA,
                schema::velocity_schema,
            ),
            Stream::FaceLoad => (
                schema::FACE_LOAD_TOPIC,
                schema::FACE_LOAD_SCHEMA,
                schema::face_load_schema,
            ),
            Stream::Status => (
                schema::STATUS_TOPIC,
                schema::STATUS_SCHEMA,
                schema::status_schema,
            ),
            Stream::Particles => (
                schema::PARTICLES_TOPIC,
                schema::POINT_CLOUD_SCHEMA,
                schema::point_cloud_schema,
            ),
            Stream::Bonds => (
                schema::BONDS_TOPIC,
                schema::BONDS_SCHEMA,
                schema::bonds_schema,
            ),
            Stream::Geometry => (
                schema::GEOMETRY_TOPIC,
                schema::SCENE_UPDATE_SCHEMA,
                schema::scene_update_schema,
            ),
        }
    }
}
