//! What the viewers (Foxglove, Lichtblick) need of a recording, checked in Rust on every
//! test run (`tests/viewer/run.sh` checks the same with the viewers' own npm packages):
//! the chunk indexes span exactly the first to the last message (the viewers take the
//! playback range from them), every chunk holds messages, every embedded JSON Schema walks
//! the way the viewers' `parseJsonSchema` walks it, and every message validates against its
//! own schema — a reading that is not finite included.

use crate::telemetry_common::Scratch;
use serde_json::Value;
use sionne_host::telemetry::read;
use sionne_host::telemetry::schema;
use sionne_host::telemetry::{
    CellGeometry, FaceLoadSample, PylonGeometry, RunInfo, Telemetry, TelemetryOptions,
};
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample};
use std::path::Path;

/// A recording of every stream, with a NaN velocity reading (an empty probe) and a NaN
/// kinetic energy, over several chunks.
fn record(path: &Path, geometry: bool) {
    let opts = TelemetryOptions {
        record: Some(path.to_owned()),
        ..TelemetryOptions::default()
    };
    let info = RunInfo {
        scene_origin: "viewer-test".into(),
        scene_text: "[run]\ndt = 1e-4\n".into(),
        metadata: vec![("k".into(), "v".into())],
        geometry: geometry.then(|| PylonGeometry {
            footprint_xy: vec![[0.0, -0.3], [0.5, -0.3], [0.7, 0.0], [0.5, 0.3], [0.0, 0.3]],
            z_range: [0.0, 3.0],
            cells: vec![CellGeometry {
                center: [0.0, 0.0, 1.0],
                normal: [-1.0, 0.0, 0.0],
                radius: 0.05,
            }],
        }),
    };
    let mut t = Telemetry::open(&opts, &info).expect("open");
    for k in 1..=200u64 {
        let time_s = k as f64 * 1e-3;
        let mut p = PressureSample {
            time_s,
            step: 10 * k,
            count: 3,
            ..PressureSample::ZERO
        };
        p.pressure_pa[..3].copy_from_slice(&[k as f64, 2.5e3, 1.0 / 3.0]);
        p.height_m[..3].copy_from_slice(&[0.5, 1.5, 2.5]);
        t.pressure(&p).expect("pressure");
        let mut u = VelocitySample {
            time_s,
            step: 10 * k,
            count: 3,
            ..VelocitySample::ZERO
        };
        u.velocity_mps[..3].copy_from_slice(&[f64::NAN, 4.0, -0.0]);
        u.height_m[..3].copy_from_slice(&[0.5, 1.5, 2.5]);
        t.velocity(&u).expect("velocity");
        let mut f = FaceLoadSample {
            time_s,
            step: 10 * k,
            count: 2,
            pressure_pa: if k == 7 { f64::NAN } else { 3.0e4 },
            ..FaceLoadSample::ZERO
        };
        f.z_lo_m[..2].copy_from_slice(&[0.0, 1.0]);
        f.z_hi_m[..2].copy_from_slice(&[1.0, 2.0]);
        f.band_pa[..2].copy_from_slice(&[4.0e4, f64::INFINITY]);
        t.face_load(&f).expect("face load");
        if k % 50 == 0 {
            let frame: Vec<ParticleRecord> = (0..300)
                .map(|i| ParticleRecord {
                    position_m: [i as f32 * 0.01, 0.0, 1.0],
                    radius_m: 0.04,
                    velocity_mps: [4.0, 0.0, -0.5],
                    id: i,
                })
                .collect();
            t.particles(time_s, 10 * k, &frame).expect("frame");
            t.bond_breaks(time_s, 10 * k, 3).expect("bonds");
        }
        if k % 10 == 0 {
            t.status(&RunStatus {
                step: 10 * k,
                time_s,
                steps_per_s: 1e4,
                kinetic_energy_j: if k == 100 { f64::NAN } else { 1.5 },
                contacts: 7,
                bonds: 2,
                bonds_broken: k,
                particles: 300,
                pad: 0,
            })
            .expect("status");
        }
    }
    t.finish().expect("finish");
}

/// Defect 1 of issue 21: the first chunk held only schemas and channels, so its index said
/// `message_start_time = 0` and the viewers' timeline ran from 1970.
#[test]
fn chunk_indexes_span_exactly_the_messages() {
    let dir = Scratch::new("viewer-chunks");
    for geometry in [true, false] {
        let path = dir.path(&format!("chunks-{geometry}.mcap"));
        record(&path, geometry);
        let bytes = std::fs::read(&path).expect("read");
        let summary = mcap::Summary::read(&bytes)
            .expect("summary")
            .expect("present");
        let times: Vec<u64> = mcap::MessageStream::new(&bytes)
            .expect("stream")
            .map(|m| m.expect("message").log_time)
            .collect();
        let (first, last) = (times[0], *times.last().expect("messages"));
        assert!(first >= schema::EPOCH_NS);
        assert!(summary.chunk_indexes.len() > 3, "several chunks");
        for c in &summary.chunk_indexes {
            assert!(
                !c.message_index_offsets.is_empty(),
                "a chunk without messages at {}",
                c.chunk_start_offset
            );
            assert!(c.message_start_time >= first && c.message_end_time <= last);
        }
        let start = summary.chunk_indexes.iter().map(|c| c.message_start_time);
        let end = summary.chunk_indexes.iter().map(|c| c.message_end_time);
        assert_eq!(start.min(), Some(first), "geometry {geometry}");
        assert_eq!(end.max(), Some(last), "geometry {geometry}");
        let stats = summary.stats.expect("statistics");
        assert_eq!(
            (stats.message_start_time, stats.message_end_time),
            (first, last)
        );
    }
}

/// The shipped recording's chunk indexes start at its first message too.
#[test]
fn the_shipped_recording_starts_at_its_first_message() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/mini-plug.mcap");
    let bytes = std::fs::read(shipped).expect("recordings/mini-plug.mcap");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("present");
    let first = mcap::MessageStream::new(&bytes)
        .expect("stream")
        .next()
        .expect("a message")
        .expect("readable")
        .log_time;
    let start = summary
        .chunk_indexes
        .iter()
        .map(|c| c.message_start_time)
        .min();
    assert_eq!(start, Some(first));
    assert_eq!(first, schema::EPOCH_NS, "simulated time 0");
}

/// The walk of Lichtblick's `parseJsonSchema` (packages/mcap-support): every object has
/// `"type": "object"` and `properties`; every field is an enum (`oneOf` of numeric
/// `const`s) or has one `type` of boolean, string (no encoding or base64), number, integer,
/// object or array; array items are one of those too. Returns the fields walked.
fn walk(schema: &Value, path: &str) -> Result<usize, String> {
    if schema.get("type").and_then(Value::as_str) != Some("object") {
        return Err(format!("{path}: not \"type\": \"object\""));
    }
    let props = schema
        .get("properties")
        .and_then(Value::as_object)
        .ok_or_else(|| format!("{path}: no properties"))?;
    let mut n = 0;
    for (name, field) in props {
        let here = format!("{path}.{name}");
        n += 1;
        if let Some(alts) = field.get("oneOf").and_then(Value::as_array) {
            if alts
                .iter()
                .all(|a| a.get("const").is_some_and(Value::is_number))
            {
                continue;
            }
            return Err(format!(
                "{here}: oneOf alternatives must have number values"
            ));
        }
        match field.get("type").and_then(Value::as_str) {
            Some("boolean" | "number" | "integer") => {}
            Some("string") => match field.get("contentEncoding").and_then(Value::as_str) {
                None | Some("base64") => {}
                Some(e) => return Err(format!("{here}: contentEncoding {e}")),
            },
            Some("object") => n += walk(field, &here)?,
            Some("array") => {
                let items = field
                    .get("items")
                    .ok_or_else(|| format!("{here}: no items"))?;
                match items.get("type").and_then(Value::as_str) {
                    Some("boolean" | "number" | "integer") => {}
                    Some("string") if items.get("contentEncoding").is_none() => {}
                    Some("object") => n += walk(items, &here)?,
                    t => return Err(format!("{here}[]: unsupported type {t:?}")),
                }
            }
            _ => return Err(format!("{here}: unsupported type {:?}", field.get("type"))),
        }
    }
    Ok(n)
}

/// JSON Schema validation for the keywords the recordings' schemas use: type, properties,
/// required, items, oneOf of consts, minimum, maximum.
fn validate(schema: &Value, v: &Value, path: &str) -> Result<(), String> {
    if let Some(alts) = schema.get("oneOf").and_then(Value::as_array) {
        let ok = alts.iter().any(|a| a.get("const") == Some(v));
        return if ok {
            Ok(())
        } else {
            Err(format!("{path}: {v} is none of the enum's values"))
        };
    }
    let ty = schema.get("type").and_then(Value::as_str);
    let fits = match ty {
        Some("object") => v.is_object(),
        Some("array") => v.is_array(),
        Some("string") => v.is_string(),
        Some("boolean") => v.is_boolean(),
        Some("number") => v.is_number(),
        Some("integer") => v.is_u64() || v.is_i64(),
        _ => true,
    };
    if !fits {
        return Err(format!("{path}: {v} is not of type {ty:?}"));
    }
    if let (Some(lo), Some(x)) = (schema.get("minimum").and_then(Value::as_f64), v.as_f64()) {
        if x < lo {
            return Err(format!("{path}: {x} below {lo}"));
        }
    }
    if let (Some(hi), Some(x)) = (schema.get("maximum").and_then(Value::as_f64), v.as_f64()) {
        if x > hi {
            return Err(format!("{path}: {x} above {hi}"));
        }
    }
    if let (Some(req), Some(obj)) = (
        schema.get("required").and_then(Value::as_array),
        v.as_object(),
    ) {
        for key in req.iter().filter_map(Value::as_str) {
            if !obj.contains_key(key) {
                return Err(format!("{path}: required {key} missing"));
            }
        }
    }
    if let (Some(props), Some(obj)) = (
        schema.get("properties").and_then(Value::as_object),
        v.as_object(),
    ) {
        for (k, x) in obj {
            if let Some(s) = props.get(k) {
                validate(s, x, &format!("{path}.{k}"))?;
            }
        }
    }
    if let (Some(items), Some(arr)) = (schema.get("items"), v.as_array()) {
        for (i, x) in arr.iter().enumerate() {
            validate(items, x, &format!("{path}[{i}]"))?;
        }
    }
    Ok(())
}

/// Defects 2 and 5 of issue 21: the SceneUpdate schema had items without properties (the
/// viewers' walk throws on them), and a NaN reading was written as `null` against a
/// `"type": "number"` schema.
#[test]
fn every_schema_walks_and_every_message_fits_its_schema() {
    let dir = Scratch::new("viewer-schemas");
    let path = dir.path("schemas.mcap");
    record(&path, true);
    let bytes = std::fs::read(&path).expect("read");
    let mut checked = std::collections::BTreeMap::<String, usize>::new();
    let mut nan_seen = 0;
    for m in mcap::MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("message");
        let s = m.channel.schema.as_ref().expect("a schema");
        assert_eq!(s.encoding, "jsonschema");
        let schema: Value = serde_json::from_slice(&s.data).expect("schema JSON");
        let fields = walk(&schema, &s.name).unwrap_or_else(|e| panic!("{e}"));
        let v: Value = serde_json::from_slice(&m.data).expect("message JSON");
        validate(&schema, &v, &m.channel.topic).unwrap_or_else(|e| panic!("{e}"));
        if m.channel.topic == schema::VELOCITY_TOPIC {
            assert!(v["cells"][0].get("velocity_mps").is_none(), "{v}");
            assert!(v["cells"][1]["velocity_mps"].is_number());
            nan_seen += 1;
        }
        if m.channel.topic == schema::FACE_LOAD_TOPIC {
            // Not finite: left out, as the cells' readings are.
            assert!(v["bands"][1].get("pressure_pa").is_none(), "{v}");
            assert!(v["bands"][0]["pressure_pa"].is_number(), "{v}");
            assert_eq!(v.get("pressure_pa").is_none(), v["step"] == 70, "{v}");
        }
        *checked.entry(s.name.clone()).or_default() = fields;
    }
    assert_eq!(nan_seen, 200);
    // The official schemas, complete: the SceneUpdate walks hundreds of fields.
    assert!(checked["foxglove.SceneUpdate"] >= 200, "{checked:?}");
    assert_eq!(checked.len(), 7, "{checked:?}");
    let scene = schema::scene_update_schema();
    let entity = &scene["properties"]["entities"]["items"];
    assert!(entity["required"].as_array().is_some_and(|r| r.len() == 14));
    assert!(scene["properties"]["deletions"]["items"]["properties"]["type"]["oneOf"].is_array());
    assert_eq!(
        entity["properties"]["triangles"]["items"]["properties"]["points"]["items"]["title"],
        "foxglove.Point3"
    );
    // The NaN reads back as NaN.
    let rec = read::read_file(&path).expect("read back");
    let nan = rec.messages.iter().find_map(|m| match &m.event {
        read::Event::Velocity(u) => Some(u.velocity_mps[0]),
        _ => None,
    });
    assert!(nan.is_some_and(f64::is_nan));
    let ke = rec.messages.iter().find_map(|m| match &m.event {
        read::Event::Status(s) if s.step == 1000 => Some(s.kinetic_energy_j),
        _ => None,
    });
    assert!(ke.is_some_and(f64::is_nan));
}
