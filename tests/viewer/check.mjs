// What Foxglove and Lichtblick do when they open a sionne recording, with their own npm
// packages, for each file given on the command line:
//
// 1. open it with @mcap/core's McapIndexedReader and compute the playback range from the
//    chunk indexes, as Lichtblick's McapIndexedIterableSource.initialize() does (minimum
//    messageStartTime, maximum messageEndTime over the chunk indexes); it must equal the
//    first and the last message's log time;
// 2. turn every channel's JSON Schema into message definitions with a port of Lichtblick's
//    parseJsonSchema (packages/mcap-support/src/parseJsonSchema.ts, 1.28): the same walk,
//    the same errors — a channel it throws on is dropped by the viewer;
// 3. check that the embedded foxglove.* schemas are the official ones of @foxglove/schemas
//    (PointCloud with sionne's two extra fields time_s and step), and validate every
//    message with ajv against its own embedded schema and every foxglove.* message against
//    the official schema; decode each point cloud's base64 data as the viewer's
//    postprocessing does and check its size.
//
// Exit code 0 when every file passes, 1 with one line per failure otherwise.

import { McapIndexedReader } from "@mcap/core";
import Ajv from "ajv";
import foxglove from "@foxglove/schemas/jsonschema.js";
import { open } from "node:fs/promises";

/** A port of Lichtblick's parseJsonSchema: the message definitions of a JSON Schema, or a
 * throw where the viewer throws. Returns the map of type name to field list. */
function parseJsonSchema(root, rootTypeName) {
  const datatypes = new Map();
  function addFields(schema, typeName, keyPath) {
    const fields = [];
    if (schema.type !== "object") {
      throw new Error(`Expected "type": "object" for schema ${typeName}, got ${JSON.stringify(schema.type)}`);
    }
    for (const [name, field] of Object.entries(schema.properties)) {
      const at = keyPath.concat(name).join(".");
      if (Array.isArray(field.oneOf)) {
        if (field.oneOf.every((alt) => typeof alt.const === "number")) {
          for (const alt of field.oneOf) {
            fields.push({ name: alt.title, type: "uint32", isConstant: true, value: alt.const });
          }
          fields.push({ name, type: "uint32" });
          continue;
        }
        throw new Error(`Unsupported type for ${at}: oneOf alternatives must have number values`);
      }
      switch (field.type) {
        case "boolean":
          fields.push({ name, type: "bool" });
          break;
        case "string":
          if (field.contentEncoding === undefined) {
            fields.push({ name, type: "string" });
          } else if (field.contentEncoding === "base64") {
            fields.push({ name, type: "uint8", isArray: true });
          } else {
            throw new Error(`Unsupported contentEncoding ${JSON.stringify(field.contentEncoding)} in ${at}`);
          }
          break;
        case "number":
        case "integer":
          fields.push({ name, type: "float64" });
          break;
        case "object": {
          const nested = `${typeName}.${name}`;
          addFields(field, nested, keyPath.concat(name));
          fields.push({ name, type: nested, isComplex: true });
          break;
        }
        case "array": {
          const items = field.items;
          switch (items.type) {
            case "boolean":
              fields.push({ name, type: "bool", isArray: true });
              break;
            case "string":
              if (items.contentEncoding !== undefined) {
                throw new Error(`Unsupported contentEncoding ${JSON.stringify(items.contentEncoding)} for array item ${at}`);
              }
              fields.push({ name, type: "string", isArray: true });
              break;
            case "number":
            case "integer":
              fields.push({ name, type: "float64", isArray: true });
              break;
            case "object": {
              const nested = `${typeName}.${name}`;
              addFields(items, nested, keyPath.concat(name));
              fields.push({ name, type: nested, isComplex: true, isArray: true });
              break;
            }
            default:
              throw new Error(`Unsupported type ${JSON.stringify(items.type)} for array item ${at}`);
          }
          break;
        }
        default:
          throw new Error(`Unsupported type ${JSON.stringify(field.type)} for ${at}`);
      }
    }
    datatypes.set(typeName, { definitions: fields });
  }
  addFields(root, rootTypeName, []);
  return datatypes;
}

/** A file as @mcap/core's IReadable. */
async function readable(path) {
  const fh = await open(path, "r");
  const { size } = await fh.stat();
  return {
    fh,
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buf = new Uint8Array(Number(length));
      await fh.read(buf, 0, Number(length), Number(offset));
      return buf;
    },
  };
}

/** JSON with every object's keys sorted (the recorder writes its schemas with sorted keys). */
function canonical(v) {
  if (Array.isArray(v)) return `[${v.map(canonical).join(",")}]`;
  if (v !== null && typeof v === "object") {
    return `{${Object.keys(v).sort().map((k) => `${JSON.stringify(k)}:${canonical(v[k])}`).join(",")}}`;
  }
  return JSON.stringify(v);
}

function withoutSionneFields(schema) {
  const copy = structuredClone(schema);
  delete copy.properties.time_s;
  delete copy.properties.step;
  return copy;
}

const ajv = new Ajv({ strict: false, allErrors: false });
const official = {
  "foxglove.PointCloud": ajv.compile(foxglove.PointCloud),
  "foxglove.SceneUpdate": ajv.compile(foxglove.SceneUpdate),
};

async function check(path) {
  const failures = [];
  const fail = (what) => failures.push(`${path}: ${what}`);
  const file = await readable(path);
  const reader = await McapIndexedReader.Initialize({ readable: file });

  // 1. The playback range, from the chunk indexes.
  let start;
  let end;
  for (const chunk of reader.chunkIndexes) {
    if (start === undefined || chunk.messageStartTime < start) start = chunk.messageStartTime;
    if (end === undefined || chunk.messageEndTime > end) end = chunk.messageEndTime;
  }

  // 2. Message definitions of every channel; 3. the schemas themselves.
  const validators = new Map();
  const fieldsWalked = new Map();
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (schema === undefined) {
      fail(`${channel.topic}: no schema`);
      continue;
    }
    if (channel.messageEncoding !== "json" || schema.encoding !== "jsonschema") {
      fail(`${channel.topic}: ${channel.messageEncoding} with ${schema.encoding}, not json with jsonschema`);
      continue;
    }
    const parsed = JSON.parse(new TextDecoder().decode(schema.data));
    try {
      const types = parseJsonSchema(parsed, schema.name);
      let n = 0;
      for (const t of types.values()) n += t.definitions.length;
      fieldsWalked.set(channel.topic, n);
    } catch (e) {
      fail(`${channel.topic} (${schema.name}): the viewer drops the channel: ${e.message}`);
    }
    if (schema.name === "foxglove.SceneUpdate") {
      if (canonical(parsed) !== canonical(foxglove.SceneUpdate)) {
        fail(`${channel.topic}: the embedded foxglove.SceneUpdate is not the official schema`);
      }
    }
    if (schema.name === "foxglove.PointCloud") {
      if (canonical(withoutSionneFields(parsed)) !== canonical(foxglove.PointCloud)) {
        fail(`${channel.topic}: the embedded foxglove.PointCloud is not the official schema plus time_s, step`);
      }
    }
    validators.set(channel.id, { own: ajv.compile(parsed), name: schema.name, topic: channel.topic });
  }

  // Every message against its schema(s); the first and last log time.
  let first;
  let last;
  let count = 0;
  const perTopic = new Map();
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    count += 1;
    if (first === undefined || m.logTime < first) first = m.logTime;
    if (last === undefined || m.logTime > last) last = m.logTime;
    const v = validators.get(m.channelId);
    if (v === undefined) continue;
    perTopic.set(v.topic, (perTopic.get(v.topic) ?? 0) + 1);
    const msg = JSON.parse(new TextDecoder().decode(m.data));
    if (!v.own(msg)) {
      fail(`${v.topic} message at ${m.logTime}: fails its own schema: ${ajv.errorsText(v.own.errors)}`);
      continue;
    }
    const strict = official[v.name];
    if (strict !== undefined && !strict(msg)) {
      fail(`${v.topic} message at ${m.logTime}: fails the official ${v.name}: ${ajv.errorsText(strict.errors)}`);
    }
    if (v.name === "foxglove.PointCloud") {
      const bytes = Buffer.from(msg.data, "base64");
      if (bytes.length % msg.point_stride !== 0 || msg.data.length === 0) {
        fail(`${v.topic}: ${bytes.length} bytes of data is not whole points of ${msg.point_stride}`);
      }
    }
  }
  if (count === 0) fail("no messages");
  if (start !== first || end !== last) {
    fail(`playback range from the chunk indexes ${start}..${end} is not the messages' ${first}..${last}`);
  }
  await file.fh.close();
  const topics = [...perTopic.entries()].map(([t, n]) => `${t} ${n} (${fieldsWalked.get(t)} fields)`);
  return {
    failures,
    summary: `${path}: ${count} messages, range ${Number(last - first) / 1e9} s from the chunk indexes; ${topics.join(", ")}`,
  };
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node check.mjs FILE.mcap…");
  process.exit(2);
}
let failed = 0;
for (const f of files) {
  try {
    const { failures, summary } = await check(f);
    for (const line of failures) console.error(line);
    failed += failures.length;
    if (failures.length === 0) console.log(`ok ${summary}`);
  } catch (e) {
    console.error(`${f}: ${e.message}`);
    failed += 1;
  }
}
process.exit(failed === 0 ? 0 : 1);
