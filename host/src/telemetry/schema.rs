//! The recording's message formats: topics, JSON Schemas, and the JSON of each message.
//!
//! Samples are JSON objects whose numeric fields plot in Foxglove/Lichtblick by path (for
//! example `/pylon/pressure.cells[0].pressure_pa`). Floats are written by `serde_json`
//! (shortest representation that reads back to the same bits, and the host parses with
//! `float_roundtrip`), so [`super::read`] gives back the exact samples; a float that is not
//! finite is left out of its message (no schema requires a float field) and read back as
//! NaN. Array entries at and beyond a sample's `count`
//! are not written (they are zero by the sample types' contract) and come back as zero.
//! Particle frames are `foxglove.PointCloud` messages whose base64 `data` is the frame's
//! [`ParticleRecord`]s in their `#[repr(C)]` little-endian layout (32 bytes a point), with
//! two extra fields, `time_s` and `step`, that viewers ignore. The pylon is a
//! `foxglove.SceneUpdate` with every field present. Both foxglove schemas are the official
//! ones (`foxglove/*.json`, from `@foxglove/schemas` 2.1.0), embedded as they are.
//!
//! Each sample's JSON is written straight into a byte buffer (no `serde_json::Value` on the
//! way), since the recorder writes thousands of them a second.

use super::{CellGeometry, FaceLoadSample, PylonGeometry};
use base64::Engine as _;
use serde_json::{json, Value};
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample};
use std::io::Write as _;

/// Topic of pressure samples.
pub const PRESSURE_TOPIC: &str = "/pylon/pressure";
/// Topic of velocity samples.
pub const VELOCITY_TOPIC: &str = "/pylon/velocity";
/// Topic of the upstream face's load.
pub const FACE_LOAD_TOPIC: &str = "/pylon/face_load";
/// Topic of run statuses.
pub const STATUS_TOPIC: &str = "/run/status";
/// Topic of particle frames.
pub const PARTICLES_TOPIC: &str = "/particles";
/// Topic of bond breakage events.
pub const BONDS_TOPIC: &str = "/run/bond_breaks";
/// Topic of the pylon's 3D scene.
pub const GEOMETRY_TOPIC: &str = "/pylon/geometry";

/// Schema name of pressure samples.
pub const PRESSURE_SCHEMA: &str = "sionne.PressureSample";
/// Schema name of velocity samples.
pub const VELOCITY_SCHEMA: &str = "sionne.VelocitySample";
/// Schema name of the upstream face's load.
pub const FACE_LOAD_SCHEMA: &str = "sionne.FaceLoadSample";
/// Schema name of run statuses.
pub const STATUS_SCHEMA: &str = "sionne.RunStatus";
/// Schema name of bond breakage events.
pub const BONDS_SCHEMA: &str = "sionne.BondBreaks";
/// Foxglove's point cloud.
pub const POINT_CLOUD_SCHEMA: &str = "foxglove.PointCloud";
/// Foxglove's 3D scene update.
pub const SCENE_UPDATE_SCHEMA: &str = "foxglove.SceneUpdate";

/// Bytes per point of a particle frame.
pub const POINT_STRIDE: usize = 32;

/// Nanoseconds from the Unix epoch to simulated time zero (2026-01-01T00:00:00Z): a fixed
/// date, so that a rerun gives the same timestamps.
pub const EPOCH_NS: u64 = 1_767_225_600_000_000_000;

/// The timestamp (ns since the Unix epoch) of simulated time `time_s`.
pub fn stamp_ns(time_s: f64) -> u64 {
    let ns = (time_s * 1e9).round();
    if ns.is_finite() && ns > 0.0 {
        EPOCH_NS.saturating_add(ns as u64)
    } else {
        EPOCH_NS
    }
}

fn time_json(ns: u64) -> Value {
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

/// A float field: left out of a message when its value is not finite (JSON has no NaN; an
/// empty velocity probe reads NaN), so no schema requires one.
fn number(description: &str) -> Value {
    json!({ "type": "number", "description": format!("{description}; left out when not finite") })
}

fn integer(description: &str) -> Value {
    json!({ "type": "integer", "minimum": 0, "description": description })
}

fn cells_schema(title: &str, value: &str, value_doc: &str) -> Value {
    json!({
        "title": title,
        "type": "object",
        "properties": {
            "time_s": number("simulated time, s"),
            "step": integer("step number"),
            "count": integer("cells in use (the length of cells)"),
            "cells": {
                "type": "array",
                "items": {
                    "title": format!("{title}.Cell"),
                    "type": "object",
                    "properties": {
                        "index": integer("cell index"),
                        "height_m": number("height of the cell above the ground, m"),
                        value: number(value_doc),
                    },
                    "required": ["index"]
                }
            }
        },
        "required": ["step", "count", "cells"]
    })
}

/// JSON Schema of pressure samples.
pub fn pressure_schema() -> Value {
    cells_schema(PRESSURE_SCHEMA, "pressure_pa", "pressure on the cell, Pa")
}

/// JSON Schema of velocity samples.
pub fn velocity_schema() -> Value {
    cells_schema(
        VELOCITY_SCHEMA,
        "velocity_mps",
        "flow speed at the sensor, m/s",
    )
}

/// JSON Schema of the upstream face's load.
pub fn face_load_schema() -> Value {
    let title = FACE_LOAD_SCHEMA;
    json!({
        "title": title,
        "type": "object",
        "properties": {
            "time_s": number("simulated time, s"),
            "step": integer("step number"),
            "pressure_pa": number("streamwise load on the whole upstream face over its projected area (width x flow height), Pa"),
            "count": integer("height bands (the length of bands)"),
            "bands": {
                "type": "array",
                "items": {
                    "title": format!("{title}.Band"),
                    "type": "object",
                    "properties": {
                        "index": integer("band index, from the floor up"),
                        "z_lo_m": number("bottom of the band, m"),
                        "z_hi_m": number("top of the band, m"),
                        "pressure_pa": number("streamwise load on the band over its projected area (width x band height), Pa"),
                    },
                    "required": ["index"]
                }
            }
        },
        "required": ["step", "count", "bands"]
    })
}

/// JSON Schema of run statuses.
pub fn status_schema() -> Value {
    json!({
        "title": STATUS_SCHEMA,
        "type": "object",
        "properties": {
            "step": integer("step number"),
            "time_s": number("simulated time, s"),
            "steps_per_s": number("wall-clock stepping rate, steps/s (not reproducible)"),
            "kinetic_energy_j": number("kinetic energy, J"),
            "contacts": integer("touching pairs"),
            "bonds": integer("live parallel bonds"),
            "bonds_broken": integer("bonds broken since the start"),
            "particles": integer("particles"),
        },
        "required": ["step", "contacts", "bonds", "bonds_broken", "particles"]
    })
}

/// JSON Schema of bond breakage events.
pub fn bonds_schema() -> Value {
    json!({
        "title": BONDS_SCHEMA,
        "type": "object",
        "properties": {
            "time_s": number("simulated time, s"),
            "step": integer("step number"),
            "count": integer("bonds broken during this step"),
        },
        "required": ["step", "count"]
    })
}

/// The official `foxglove.PointCloud` JSON Schema (`@foxglove/schemas` 2.1.0, MIT).
const FOXGLOVE_POINT_CLOUD: &str = include_str!("foxglove/PointCloud.json");
/// The official `foxglove.SceneUpdate` JSON Schema (`@foxglove/schemas` 2.1.0, MIT).
const FOXGLOVE_SCENE_UPDATE: &str = include_str!("foxglove/SceneUpdate.json");

fn official(text: &str) -> Value {
    // Checked by `official_schemas_parse` below: the text is shipped with the program.
    serde_json::from_str(text).unwrap_or(Value::Null)
}

/// JSON Schema of `foxglove.PointCloud`: the official schema with sionne's two extra
/// fields, `time_s` and `step`, which viewers ignore.
pub fn point_cloud_schema() -> Value {
    let mut s = official(FOXGLOVE_POINT_CLOUD);
    if let Some(Value::Object(props)) = s.get_mut("properties") {
        props.insert("time_s".into(), number("sionne: simulated time, s"));
        props.insert("step".into(), integer("sionne: step number"));
    }
    s
}

/// JSON Schema of `foxglove.SceneUpdate`: the official schema.
pub fn scene_update_schema() -> Value {
    official(FOXGLOVE_SCENE_UPDATE)
}

/// A JSON object written straight into a byte buffer (the messages of every sample: no
/// intermediate `Value`). Keys are sionne's own ASCII names; floats are written as
/// `serde_json` writes them (shortest form that reads back to the same bits).
struct Obj<'a> {
    out: &'a mut Vec<u8>,
    empty: bool,
}

impl<'a> Obj<'a> {
    fn open(out: &'a mut Vec<u8>) -> Obj<'a> {
        out.push(b'{');
        Obj { out, empty: true }
    }

    fn key(&mut self, k: &str) {
        if !self.empty {
            self.out.push(b',');
        }
        self.empty = false;
        self.out.push(b'"');
        self.out.extend_from_slice(k.as_bytes());
        self.out.extend_from_slice(b"\":");
    }

    /// `"k":x`, or nothing when `x` is not finite (JSON has no NaN).
    fn float(&mut self, k: &str, x: f64) -> &mut Self {
        if x.is_finite() {
            self.key(k);
            // Writing into a Vec cannot fail.
            let _ = serde_json::to_writer(&mut *self.out, &x);
        }
        self
    }

    fn uint(&mut self, k: &str, n: u64) -> &mut Self {
        self.key(k);
        let _ = write!(self.out, "{n}");
        self
    }

    fn close(&mut self) {
        self.out.push(b'}');
    }
}

fn write_cells(out: &mut Vec<u8>, s: (f64, u64, u32), heights: &[f64], values: &[f64], key: &str) {
    let (time_s, step, count) = s;
    let mut o = Obj::open(out);
    o.float("time_s", time_s)
        .uint("step", step)
        .uint("count", u64::from(count));
    o.key("cells");
    o.out.push(b'[');
    let n = (count as usize).min(heights.len());
    for i in 0..n {
        if i > 0 {
            o.out.push(b',');
        }
        Obj::open(o.out)
            .uint("index", i as u64)
            .float("height_m", heights[i])
            .float(key, values[i])
            .close();
    }
    o.out.push(b']');
    o.close();
}

/// The JSON of a pressure sample, appended to `out`.
pub fn write_pressure(out: &mut Vec<u8>, s: &PressureSample) {
    let head = (s.time_s, s.step, s.count);
    write_cells(out, head, &s.height_m, &s.pressure_pa, "pressure_pa");
}

/// The JSON of a velocity sample, appended to `out`.
pub fn write_velocity(out: &mut Vec<u8>, s: &VelocitySample) {
    let head = (s.time_s, s.step, s.count);
    write_cells(out, head, &s.height_m, &s.velocity_mps, "velocity_mps");
}

/// The JSON of a face-load sample, appended to `out`.
pub fn write_face_load(out: &mut Vec<u8>, s: &FaceLoadSample) {
    let mut o = Obj::open(out);
    o.float("time_s", s.time_s)
        .uint("step", s.step)
        .float("pressure_pa", s.pressure_pa)
        .uint("count", u64::from(s.count));
    o.key("bands");
    o.out.push(b'[');
    for i in 0..(s.count as usize).min(s.band_pa.len()) {
        if i > 0 {
            o.out.push(b',');
        }
        Obj::open(o.out)
            .uint("index", i as u64)
            .float("z_lo_m", s.z_lo_m[i])
            .float("z_hi_m", s.z_hi_m[i])
            .float("pressure_pa", s.band_pa[i])
            .close();
    }
    o.out.push(b']');
    o.close();
}

/// The JSON of a run status, appended to `out`.
pub fn write_status(out: &mut Vec<u8>, s: &RunStatus) {
    Obj::open(out)
        .uint("step", s.step)
        .float("time_s", s.time_s)
        .float("steps_per_s", s.steps_per_s)
        .float("kinetic_energy_j", s.kinetic_energy_j)
        .uint("contacts", u64::from(s.contacts))
        .uint("bonds", u64::from(s.bonds))
        .uint("bonds_broken", s.bonds_broken)
        .uint("particles", u64::from(s.particles))
        .close();
}

/// The JSON of a bond breakage event, appended to `out`.
pub fn write_bonds(out: &mut Vec<u8>, time_s: f64, step: u64, count: u64) {
    Obj::open(out)
        .float("time_s", time_s)
        .uint("step", step)
        .uint("count", count)
        .close();
}

/// A frame's points in their wire layout (little-endian `ParticleRecord`s).
pub fn particle_bytes(p: &[ParticleRecord]) -> Vec<u8> {
    let mut out = Vec::with_capacity(p.len() * POINT_STRIDE);
    put_particle_bytes(&mut out, p);
    out
}

/// [`particle_bytes`] appended to `out`.
fn put_particle_bytes(out: &mut Vec<u8>, p: &[ParticleRecord]) {
    out.reserve(p.len() * POINT_STRIDE);
    for r in p {
        for x in r.position_m {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(&r.radius_m.to_le_bytes());
        for v in r.velocity_mps {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&r.id.to_le_bytes());
    }
}

/// The inverse of [`particle_bytes`] (None when the length is not a whole number of points).
pub fn particles_from_bytes(b: &[u8]) -> Option<Vec<ParticleRecord>> {
    if b.len() % POINT_STRIDE != 0 {
        return None;
    }
    let f = |c: &[u8], k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
    Some(
        b.chunks_exact(POINT_STRIDE)
            .map(|c| ParticleRecord {
                position_m: [f(c, 0), f(c, 4), f(c, 8)],
                radius_m: f(c, 12),
                velocity_mps: [f(c, 16), f(c, 20), f(c, 24)],
                id: u32::from_le_bytes([c[28], c[29], c[30], c[31]]),
            })
            .collect(),
    )
}

fn identity_pose() -> Value {
    pose_at([0.0; 3], [0.0, 0.0, 0.0, 1.0])
}

fn pose_at(p: [f64; 3], q: [f64; 4]) -> Value {
    json!({
        "position": { "x": p[0], "y": p[1], "z": p[2] },
        "orientation": { "x": q[0], "y": q[1], "z": q[2], "w": q[3] }
    })
}

/// The JSON of a particle frame as `foxglove.PointCloud`, appended to `out`; `scratch`
/// holds the frame's bytes on the way to base64 (kept between frames, so that a frame
/// allocates nothing once the buffers have grown).
pub fn write_point_cloud(
    out: &mut Vec<u8>,
    scratch: &mut Vec<u8>,
    time_s: f64,
    step: u64,
    p: &[ParticleRecord],
) {
    let field =
        |name: &str, offset: usize, ty: u32| json!({ "name": name, "offset": offset, "type": ty });
    let head = json!({
        "timestamp": time_json(stamp_ns(time_s)),
        "frame_id": "world",
        "pose": identity_pose(),
        "point_stride": POINT_STRIDE,
        "fields": [
            field("x", 0, 7), field("y", 4, 7), field("z", 8, 7), field("radius", 12, 7),
            field("vx", 16, 7), field("vy", 20, 7), field("vz", 24, 7), field("id", 28, 5),
        ],
    });
    let _ = serde_json::to_writer(&mut *out, &head);
    out.pop(); // the closing brace: the object goes on
    let mut o = Obj { out, empty: false };
    o.float("time_s", time_s).uint("step", step);
    o.key("data");
    scratch.clear();
    put_particle_bytes(scratch, p);
    let at = o.out.len();
    o.out.push(b'"');
    o.out.resize(
        at + 1 + base64::encoded_len(scratch.len(), true).unwrap_or(0),
        0,
    );
    let n = base64::engine::general_purpose::STANDARD
        .encode_slice(&scratch[..], &mut o.out[at + 1..])
        .unwrap_or(0);
    o.out.truncate(at + 1 + n);
    o.out.push(b'"');
    o.close();
}

/// The rotation taking +z onto the unit vector `n`, as a quaternion `[x, y, z, w]`.
fn z_to(n: [f64; 3]) -> [f64; 4] {
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if !(len.is_finite() && len > 0.0) {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let n = [n[0] / len, n[1] / len, n[2] / len];
    let w = 1.0 + n[2];
    if w < 1e-12 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let q = [-n[1], n[0], 0.0, w];
    let m = (q[0] * q[0] + q[1] * q[1] + q[3] * q[3]).sqrt();
    [q[0] / m, q[1] / m, 0.0, q[3] / m]
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({ "r": r, "g": g, "b": b, "a": a })
}

fn entity(id: &str, stamp: &Value) -> serde_json::Map<String, Value> {
    let empty = Value::Array(Vec::new());
    let mut e = serde_json::Map::new();
    e.insert("timestamp".into(), stamp.clone());
    e.insert("frame_id".into(), json!("world"));
    e.insert("id".into(), json!(id));
    e.insert("lifetime".into(), json!({ "sec": 0, "nsec": 0 }));
    e.insert("frame_locked".into(), json!(false));
    e.insert("metadata".into(), empty.clone());
    for k in [
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ] {
        e.insert(k.into(), empty.clone());
    }
    e
}

fn prism_triangles(g: &PylonGeometry) -> Vec<Value> {
    let [z0, z1] = g.z_range;
    let pts = &g.footprint_xy;
    let v = |p: [f64; 2], z: f64| json!({ "x": p[0], "y": p[1], "z": z });
    let mut out = Vec::new();
    let n = pts.len();
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        out.extend([v(a, z0), v(b, z0), v(b, z1), v(a, z0), v(b, z1), v(a, z1)]);
    }
    for i in 1..n.saturating_sub(1) {
        // Caps: fans from the first corner (the footprint is convex), bottom facing down.
        out.extend([v(pts[0], z0), v(pts[i + 1], z0), v(pts[i], z0)]);
        out.extend([v(pts[0], z1), v(pts[i], z1), v(pts[i + 1], z1)]);
    }
    out
}

fn cell_cylinder(c: &CellGeometry) -> Value {
    json!({
        "pose": pose_at(c.center, z_to(c.normal)),
        "size": { "x": 2.0 * c.radius, "y": 2.0 * c.radius, "z": 0.01 },
        "bottom_scale": 1.0, "top_scale": 1.0,
        "color": color(1.0, 0.4, 0.1, 1.0),
    })
}

fn cell_label(k: usize, c: &CellGeometry) -> Value {
    let p = [
        c.center[0] + 0.02 * c.normal[0],
        c.center[1] + 0.02 * c.normal[1],
        c.center[2] + 0.02 * c.normal[2],
    ];
    json!({
        "pose": pose_at(p, [0.0, 0.0, 0.0, 1.0]),
        "billboard": true, "font_size": 14.0, "scale_invariant": true,
        "color": color(1.0, 1.0, 1.0, 1.0), "text": format!("cell {k}"),
    })
}

/// The pylon and its cells as a `foxglove.SceneUpdate` at simulated time 0.
pub fn scene_update_json(g: &PylonGeometry) -> Value {
    let stamp = time_json(EPOCH_NS);
    let mut pylon = entity("pylon", &stamp);
    pylon.insert(
        "triangles".into(),
        json!([{
            "pose": identity_pose(),
            "points": prism_triangles(g),
            "color": color(0.6, 0.6, 0.65, 0.8),
            "colors": [],
            "indices": [],
        }]),
    );
    let mut cells = entity("cells", &stamp);
    cells.insert(
        "cylinders".into(),
        Value::Array(g.cells.iter().map(cell_cylinder).collect()),
    );
    cells.insert(
        "texts".into(),
        Value::Array(
            g.cells
                .iter()
                .enumerate()
                .map(|(k, c)| cell_label(k, c))
                .collect(),
        ),
    );
    json!({ "deletions": [], "entities": [Value::Object(pylon), Value::Object(cells)] })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn particle_bytes_round_trip() {
        let p = [ParticleRecord {
            position_m: [0.1, -2.5, 3.0e-7],
            radius_m: 0.04,
            velocity_mps: [f32::MIN_POSITIVE, 1.0, -0.0],
            id: 0xdead_beef,
        }];
        let b = particle_bytes(&p);
        assert_eq!(b.len(), POINT_STRIDE);
        assert_eq!(particles_from_bytes(&b).expect("whole points"), p);
        assert!(particles_from_bytes(&b[..31]).is_none());
    }

    #[test]
    fn official_schemas_parse() {
        for (s, title) in [
            (point_cloud_schema(), POINT_CLOUD_SCHEMA),
            (scene_update_schema(), SCENE_UPDATE_SCHEMA),
        ] {
            assert_eq!(s["title"], title);
            assert!(s["required"].is_array(), "{title}");
        }
        assert_eq!(
            point_cloud_schema()["properties"]["step"]["type"],
            "integer"
        );
    }

    #[test]
    fn messages_are_the_json_of_the_sample() {
        let mut s = VelocitySample {
            time_s: 0.5,
            step: 3,
            count: 2,
            ..VelocitySample::ZERO
        };
        s.velocity_mps[..2].copy_from_slice(&[f64::NAN, 1.0 / 3.0]);
        s.height_m[..2].copy_from_slice(&[0.25, 1.0]);
        let mut out = Vec::new();
        write_velocity(&mut out, &s);
        let v: Value = serde_json::from_slice(&out).expect("JSON");
        assert_eq!(
            v,
            json!({ "time_s": 0.5, "step": 3, "count": 2, "cells": [
                { "index": 0, "height_m": 0.25 },
                { "index": 1, "height_m": 1.0, "velocity_mps": 1.0 / 3.0 }
            ] })
        );
        let p = [ParticleRecord {
            position_m: [1.0, 2.0, 3.0],
            radius_m: 0.04,
            velocity_mps: [0.0; 3],
            id: 7,
        }];
        let (mut out, mut scratch) = (Vec::new(), Vec::new());
        write_point_cloud(&mut out, &mut scratch, 0.5, 3, &p);
        let v: Value = serde_json::from_slice(&out).expect("JSON");
        let data = base64::engine::general_purpose::STANDARD
            .decode(v["data"].as_str().expect("data"))
            .expect("base64");
        assert_eq!(particles_from_bytes(&data).expect("points"), p);
        assert_eq!(
            (v["step"].as_u64(), v["point_stride"].as_u64()),
            (Some(3), Some(32))
        );
    }

    #[test]
    fn stamps_are_on_the_fixed_epoch() {
        assert_eq!(stamp_ns(0.0), EPOCH_NS);
        assert_eq!(stamp_ns(1.5), EPOCH_NS + 1_500_000_000);
        assert_eq!(stamp_ns(f64::NAN), EPOCH_NS);
        assert_eq!(stamp_ns(-1.0), EPOCH_NS);
    }

    #[test]
    fn z_to_maps_z_onto_the_normal() {
        for n in [
            [1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
            [0.6, 0.0, 0.8],
        ] {
            let [x, y, z, w] = z_to(n);
            // Third column of the rotation matrix = R·ẑ.
            let r = [
                2.0 * (x * z + w * y),
                2.0 * (y * z - w * x),
                1.0 - 2.0 * (x * x + y * y),
            ];
            for a in 0..3 {
                assert!((r[a] - n[a]).abs() < 1e-12, "{n:?} -> {r:?}");
            }
        }
    }
}
