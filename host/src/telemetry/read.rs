//! Reading a recording back: every message decoded to the exact sample that was recorded
//! (replay, inspect, tests). A file cut short or damaged is read up to the first bad
//! record, and the reason is kept ([`Recording::problem`]); a chunk whose CRC does not
//! match its content (a changed byte) is damage too, and so is an attachment's. A file
//! that is not MCAP at all, or not a regular file (a FIFO, a device such as `/dev/zero`,
//! a folder), is an error, refused before anything is read. Nothing here panics on any
//! input.

use super::{schema, FaceLoadSample, MAX_FACE_BANDS};
use mcap::read::Options;
use mcap::records::Record;
use serde_json::Value;
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample, MAX_CELLS};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A message of a recording: decoded by the reader, or on its way to the recorder's writer.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// `/pylon/pressure`.
    Pressure(PressureSample),
    /// `/pylon/velocity`.
    Velocity(VelocitySample),
    /// `/pylon/face_load` (boxed: the sample is 800 bytes, the other variants at most 280).
    FaceLoad(Box<FaceLoadSample>),
    /// `/run/status`.
    Status(RunStatus),
    /// `/particles`: time (s), step and the particles.
    Particles(f64, u64, Vec<ParticleRecord>),
    /// `/run/bond_breaks`: time (s), step and the bonds broken in that step.
    BondBreaks(f64, u64, u64),
    /// Any other topic (the pylon's 3D scene): kept as JSON.
    Other(Value),
}

/// One message of a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Timed {
    /// `log_time`, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// Topic.
    pub topic: String,
    /// Schema name ("" without a schema).
    pub schema: String,
    /// Payload size, bytes.
    pub bytes: usize,
    /// The decoded message.
    pub event: Event,
}

/// A channel of the recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Topic.
    pub topic: String,
    /// Message encoding.
    pub encoding: String,
    /// Schema name and encoding ("" without a schema).
    pub schema: (String, String),
}

/// A recording, read as far as it is readable.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Messages in file order.
    pub messages: Vec<Timed>,
    /// Channels by id.
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// Attachments: name, media type, size in bytes.
    pub attachments: Vec<(String, String, usize)>,
    /// Metadata records: name and key–value pairs.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Whether the file has a readable summary section (it was finished).
    pub finished: bool,
    /// Why reading stopped before the end, if it did (cut short, damaged).
    pub problem: Option<String>,
}

/// Why a file is not a recording at all (one that is cut short or damaged is read as far
/// as it goes instead, see [`Recording::problem`]).
#[derive(Debug)]
pub enum ReadError {
    /// The file cannot be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A folder, FIFO, device or socket.
    NotAFile {
        /// The file.
        path: PathBuf,
        /// What it is, in words.
        kind: &'static str,
    },
    /// No MCAP magic at the start (`path` is None for bytes held in memory).
    NotMcap {
        /// The file.
        path: Option<PathBuf>,
    },
    /// MCAP magic, but the records cannot be read at all.
    Unreadable {
        /// The file (None for bytes held in memory).
        path: Option<PathBuf>,
        /// The MCAP reader's message.
        why: String,
    },
}

impl ReadError {
    /// The error of bytes read from the file `path`.
    fn at(self, file: &Path) -> ReadError {
        match self {
            ReadError::NotMcap { .. } => ReadError::NotMcap {
                path: Some(file.to_owned()),
            },
            ReadError::Unreadable { why, .. } => ReadError::Unreadable {
                path: Some(file.to_owned()),
                why,
            },
            other => other,
        }
    }
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            ReadError::NotAFile { path, kind } => write!(
                f,
                "{}: not a regular file ({kind}); give an MCAP recording",
                path.display()
            ),
            ReadError::NotMcap { path } | ReadError::Unreadable { path, .. } => {
                if let Some(p) = path {
                    write!(f, "{}: ", p.display())?;
                }
                match self {
                    ReadError::Unreadable { why, .. } => {
                        write!(f, "not a readable MCAP file ({why})")
                    }
                    _ => f.write_str("not an MCAP file (no MCAP magic at the start)"),
                }
            }
        }
    }
}

impl std::error::Error for ReadError {}

/// Read the file at `path` (a regular file, or a link to one).
///
/// # Errors
///
/// The file cannot be read, is not a regular file, or is not MCAP.
pub fn read_file(path: &Path) -> Result<Recording, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_owned(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(ReadError::NotAFile {
            path: path.to_owned(),
            kind: kind(meta.file_type()),
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    read_bytes(&bytes).map_err(|e| e.at(path))
}

fn unreadable(e: &mcap::McapError) -> ReadError {
    ReadError::Unreadable {
        path: None,
        why: e.to_string(),
    }
}

/// What a file that is not a regular file is, in words.
fn kind(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Read a recording held in memory; `Err` only when it is not an MCAP file at all.
///
/// # Errors
///
/// [`ReadError::NotMcap`] when the bytes do not start with the MCAP magic,
/// [`ReadError::Unreadable`] when their records cannot be read at all.
pub fn read_bytes(bytes: &[u8]) -> Result<Recording, ReadError> {
    if bytes.len() < MAGIC.len() || !bytes.starts_with(MAGIC) {
        return Err(ReadError::NotMcap { path: None });
    }
    let mut rec = Recording::default();
    if let Ok(Some(summary)) = mcap::Summary::read(bytes) {
        rec.finished = true;
        for (id, c) in &summary.channels {
            rec.channels.insert(*id, channel_info(c));
        }
    }
    // Top-level records: attachments, metadata, and the chunks' CRCs (the first chunk that
    // fails its CRC: how many messages come before it, and why).
    let mut bad_chunk: Option<(usize, String)> = None;
    let mut messages_before = 0;
    match mcap::read::LinearReader::new_with_options(bytes, Options::IgnoreEndMagic.into()) {
        Ok(reader) => {
            for r in reader {
                match r {
                    Ok(Record::Attachment { header, data, .. }) => {
                        rec.attachments
                            .push((header.name, header.media_type, data.len()));
                    }
                    Ok(Record::Metadata(m)) => rec.metadata.push((m.name, m.metadata)),
                    Ok(Record::Chunk { header, data }) if bad_chunk.is_none() => {
                        if let Some(why) = chunk_damage(&header, &data) {
                            bad_chunk = Some((messages_before, why));
                        } else {
                            messages_before += chunk_messages(header, &data);
                        }
                    }
                    Ok(_) => {}
                    Err(e @ mcap::McapError::BadAttachmentCrc { .. }) => {
                        rec.problem = Some(format!("damaged: an attachment fails its CRC ({e})"));
                        break;
                    }
                    Err(_) => break,
                }
            }
        }
        Err(e) => return Err(unreadable(&e)),
    }
    let stream = mcap::MessageStream::new_with_options(
        bytes,
        Options::IgnoreEndMagic | Options::ValidateChunkCrcs,
    )
    .map_err(|e| unreadable(&e))?;
    for m in stream {
        if let Some((n, why)) = &bad_chunk {
            if rec.messages.len() == *n {
                rec.problem = Some(format!("damaged: {why}, after {n} messages"));
                break;
            }
        }
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                if rec.problem.is_none() {
                    rec.problem = Some(cut_message(&e, rec.messages.len()));
                }
                break;
            }
        };
        rec.channels
            .entry(m.channel.id)
            .or_insert_with(|| channel_info(&m.channel));
        let schema_name = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        match decode(&m.channel.topic, &m.data) {
            Ok(event) => rec.messages.push(Timed {
                log_time_ns: m.log_time,
                topic: m.channel.topic.clone(),
                schema: schema_name,
                bytes: m.data.len(),
                event,
            }),
            Err(e) => {
                rec.problem = Some(format!(
                    "damaged message {} on {} ({e})",
                    rec.messages.len() + 1,
                    m.channel.topic
                ));
                break;
            }
        }
    }
    if rec.problem.is_none() && !rec.finished {
        rec.problem = Some(format!(
            "the recording was not finished (no summary section; {} messages read)",
            rec.messages.len()
        ));
    }
    Ok(rec)
}

/// Why an uncompressed chunk is damaged: its CRC does not match its records (a CRC of 0
/// means none was written). Compressed chunks are checked while they are decompressed.
fn chunk_damage(header: &mcap::records::ChunkHeader, data: &[u8]) -> Option<String> {
    if !header.compression.is_empty() || header.uncompressed_crc == 0 {
        return None;
    }
    let computed = crc32fast::hash(data);
    (computed != header.uncompressed_crc).then(|| {
        format!(
            "a chunk fails its CRC check (saved {:08X}, computed {computed:08X})",
            header.uncompressed_crc
        )
    })
}

/// Messages in a chunk.
fn chunk_messages(header: mcap::records::ChunkHeader, data: &[u8]) -> usize {
    mcap::read::ChunkReader::new(header, data).map_or(0, |records| {
        records
            .filter(|r| matches!(r, Ok(Record::Message { .. })))
            .count()
    })
}

fn cut_message(e: &mcap::McapError, n: usize) -> String {
    match e {
        mcap::McapError::BadChunkCrc { .. } => {
            format!("damaged: a chunk fails its CRC check after {n} messages ({e})")
        }
        _ => format!("cut short or damaged after {n} messages ({e})"),
    }
}

fn channel_info(c: &mcap::Channel<'_>) -> ChannelInfo {
    ChannelInfo {
        topic: c.topic.clone(),
        encoding: c.message_encoding.clone(),
        schema: c
            .schema
            .as_ref()
            .map(|s| (s.name.clone(), s.encoding.clone()))
            .unwrap_or_default(),
    }
}

/// What is wrong with one recorded message (the field, as the schema names it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DecodeError {
    /// Not JSON.
    Json(String),
    /// A float field holds something else.
    NotANumber(String),
    /// An unsigned integer field is missing or holds something else.
    NoUnsigned(String),
    /// An integer field beyond the u32 range.
    AboveU32(String),
    /// More entries (cells, bands) than the sample type holds.
    CountAbove {
        /// `count`.
        count: u32,
        /// The most the sample type holds.
        max: usize,
    },
    /// The list of entries (`cells`, `bands`) is not an array.
    NoList(&'static str),
    /// The list holds another number of entries than `count`.
    ListForCount {
        /// The list (`cells`, `bands`).
        list: &'static str,
        /// Entries in the list.
        entries: usize,
        /// `count`.
        count: u32,
    },
    /// A particle frame without its `data` string.
    NoData,
    /// `data` is not base64.
    Base64(String),
    /// `data` is not a whole number of 32-byte points.
    Points,
}

impl std::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DecodeError::Json(e) => write!(f, "bad JSON: {e}"),
            DecodeError::NotANumber(key) => write!(f, "{key}: not a number"),
            DecodeError::NoUnsigned(key) => write!(f, "no unsigned integer field {key}"),
            DecodeError::AboveU32(key) => write!(f, "{key}: above the u32 range"),
            DecodeError::CountAbove { count, max } => write!(f, "count {count} above {max}"),
            DecodeError::NoList(list) => write!(f, "no array field {list}"),
            DecodeError::ListForCount {
                list,
                entries,
                count,
            } => write!(f, "{entries} {list} for count {count}"),
            DecodeError::NoData => f.write_str("no string field data"),
            DecodeError::Base64(e) => write!(f, "data: bad base64 ({e})"),
            DecodeError::Points => f.write_str("data: not a whole number of 32-byte points"),
        }
    }
}

impl std::error::Error for DecodeError {}

/// Decode one message of `topic` (JSON).
///
/// # Errors
///
/// The message is not JSON, or a field of its topic is missing or out of range.
pub fn decode(topic: &str, data: &[u8]) -> Result<Event, DecodeError> {
    let v: Value = serde_json::from_slice(data).map_err(|e| DecodeError::Json(e.to_string()))?;
    Ok(match topic {
        schema::PRESSURE_TOPIC => {
            let (time_s, step, count, p, h) = cells(&v, "pressure_pa")?;
            Event::Pressure(PressureSample {
                time_s,
                step,
                count,
                pad: 0,
                pressure_pa: p,
                height_m: h,
            })
        }
        schema::VELOCITY_TOPIC => {
            let (time_s, step, count, u, h) = cells(&v, "velocity_mps")?;
            Event::Velocity(VelocitySample {
                time_s,
                step,
                count,
                pad: 0,
                velocity_mps: u,
                height_m: h,
            })
        }
        schema::FACE_LOAD_TOPIC => {
            let mut s = FaceLoadSample {
                time_s: float(&v, "time_s")?,
                step: uint(&v, "step")?,
                pressure_pa: float(&v, "pressure_pa")?,
                ..FaceLoadSample::ZERO
            };
            let bands = entries(&v, "bands", MAX_FACE_BANDS)?;
            s.count = bands.len() as u32;
            for (i, b) in bands.iter().enumerate() {
                s.z_lo_m[i] = float(b, "z_lo_m")?;
                s.z_hi_m[i] = float(b, "z_hi_m")?;
                s.band_pa[i] = float(b, "pressure_pa")?;
            }
            Event::FaceLoad(Box::new(s))
        }
        schema::STATUS_TOPIC => Event::Status(RunStatus {
            step: uint(&v, "step")?,
            time_s: float(&v, "time_s")?,
            steps_per_s: float(&v, "steps_per_s")?,
            kinetic_energy_j: float(&v, "kinetic_energy_j")?,
            contacts: u32_of(&v, "contacts")?,
            bonds: u32_of(&v, "bonds")?,
            bonds_broken: uint(&v, "bonds_broken")?,
            particles: u32_of(&v, "particles")?,
            pad: 0,
        }),
        schema::PARTICLES_TOPIC => {
            use base64::Engine as _;
            let data = v
                .get("data")
                .and_then(Value::as_str)
                .ok_or(DecodeError::NoData)?;
            let raw = base64::engine::general_purpose::STANDARD
                .decode(data)
                .map_err(|e| DecodeError::Base64(e.to_string()))?;
            let p = schema::particles_from_bytes(&raw).ok_or(DecodeError::Points)?;
            Event::Particles(float(&v, "time_s")?, uint(&v, "step")?, p)
        }
        schema::BONDS_TOPIC => {
            Event::BondBreaks(float(&v, "time_s")?, uint(&v, "step")?, uint(&v, "count")?)
        }
        _ => Event::Other(v),
    })
}

/// A float field: left out (or `null`, as older recordings wrote it) when it was not finite.
fn float(v: &Value, key: &str) -> Result<f64, DecodeError> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(f64::NAN),
        Some(x) => x
            .as_f64()
            .ok_or_else(|| DecodeError::NotANumber(key.to_owned())),
    }
}

fn uint(v: &Value, key: &str) -> Result<u64, DecodeError> {
    v.get(key)
        .and_then(Value::as_u64)
        .ok_or_else(|| DecodeError::NoUnsigned(key.to_owned()))
}

fn u32_of(v: &Value, key: &str) -> Result<u32, DecodeError> {
    u32::try_from(uint(v, key)?).map_err(|_| DecodeError::AboveU32(key.to_owned()))
}

type Cells = (f64, u64, u32, [f64; MAX_CELLS], [f64; MAX_CELLS]);

/// The entries of the array field `list`, as many as `count` says and at most `max`.
fn entries<'v>(v: &'v Value, list: &'static str, max: usize) -> Result<&'v [Value], DecodeError> {
    let count = u32_of(v, "count")?;
    if count as usize > max {
        return Err(DecodeError::CountAbove { count, max });
    }
    let entries = v
        .get(list)
        .and_then(Value::as_array)
        .ok_or(DecodeError::NoList(list))?;
    if entries.len() != count as usize {
        return Err(DecodeError::ListForCount {
            list,
            entries: entries.len(),
            count,
        });
    }
    Ok(entries)
}

fn cells(v: &Value, key: &str) -> Result<Cells, DecodeError> {
    let list = entries(v, "cells", MAX_CELLS)?;
    let count = list.len() as u32;
    let (mut values, mut heights) = ([0.0; MAX_CELLS], [0.0; MAX_CELLS]);
    for (i, c) in list.iter().enumerate() {
        values[i] = float(c, key)?;
        heights[i] = float(c, "height_m")?;
    }
    Ok((
        float(v, "time_s")?,
        uint(v, "step")?,
        count,
        values,
        heights,
    ))
}
