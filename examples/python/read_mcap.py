#!/usr/bin/env python3
"""Read a sionne recording with the PyPI `mcap` reader (CRCs checked) and `jsonschema`.

    python3 read_mcap.py FILE.mcap [--check]

Prints the channels, the playback range (from the chunk indexes, as viewers compute it), the
per-cell mean pressure and the particle frames. With --check, also validates every message
against its channel's embedded JSON Schema, decodes every particle frame's base64 data as
`ParticleRecord`s (32 bytes: x, y, z, radius, vx, vy, vz as float32, id as uint32) and
asserts that the playback range equals the first and last message times; exits 1 on any
failure, with one line saying what.
"""

import argparse
import base64
import json
import struct
import sys
from collections import defaultdict

import jsonschema
from mcap.reader import make_reader

POINT = struct.Struct("<7fI")  # ParticleRecord, little-endian
EPOCH_NS = 1_767_225_600_000_000_000  # simulated time 0 = 2026-01-01T00:00:00Z


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()

    failures = []
    with open(args.file, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            print(f"{args.file}: no summary section (not finished)", file=sys.stderr)
            return 1
        start = min(c.message_start_time for c in summary.chunk_indexes)
        end = max(c.message_end_time for c in summary.chunk_indexes)
        validators = {}
        for cid, ch in summary.channels.items():
            sch = summary.schemas[ch.schema_id]
            validators[cid] = jsonschema.Draft7Validator(json.loads(sch.data))
            print(f"channel {ch.topic}: {sch.name} ({sch.encoding}), {ch.message_encoding}")

        first = last = None
        count = 0
        pressure = defaultdict(list)
        frames = []
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            count += 1
            first = message.log_time if first is None else min(first, message.log_time)
            last = message.log_time if last is None else max(last, message.log_time)
            msg = json.loads(message.data)
            if args.check:
                errors = list(validators[channel.id].iter_errors(msg))
                if errors:
                    failures.append(f"{channel.topic} at {message.log_time}: {errors[0].message}")
            if channel.topic == "/pylon/pressure":
                for c in msg["cells"]:
                    if "pressure_pa" in c:
                        pressure[(c["index"], c["height_m"])].append(c["pressure_pa"])
            elif channel.topic == "/particles":
                raw = base64.b64decode(msg["data"])
                if len(raw) % msg["point_stride"] != 0 or msg["point_stride"] != POINT.size:
                    failures.append(f"/particles step {msg['step']}: {len(raw)} bytes, not whole points")
                    continue
                points = [POINT.unpack_from(raw, k) for k in range(0, len(raw), POINT.size)]
                ids = [p[7] for p in points]
                if args.check and ids != list(range(len(points))):
                    failures.append(f"/particles step {msg['step']}: ids not 0..n-1 in order")
                frames.append((msg["step"], len(points)))

    print(f"{count} messages; playback range {(start - EPOCH_NS) / 1e9:.6f} s to "
          f"{(end - EPOCH_NS) / 1e9:.6f} s of simulated time (from the chunk indexes)")
    for (i, h), values in sorted(pressure.items()):
        print(f"pressure cell {i} at {h} m: mean {sum(values) / len(values):.6g} Pa over {len(values)} samples")
    for step, n in frames:
        print(f"particle frame at step {step}: {n} particles")
    if args.check:
        if count == 0:
            failures.append("no messages")
        elif (start, end) != (first, last):
            failures.append(f"playback range {start}..{end} is not the messages' {first}..{last}")
    for line in failures:
        print(f"{args.file}: {line}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
