#!/usr/bin/env python3
"""Subscribe to a live sionne run (`sionne run SCENE --publish`, or `sionne replay FILE`).

Needs the iceoryx2 Python binding from PyPI (`pip install "iceoryx2==0.10.*"`). Every stream is
opened with exactly the settings the run uses (see docs/telemetry.md): a service opened with
other settings, or a payload mirrored with another type name or size, fails with
`IncompatibleTypes` or an incompatible-attribute error.

    python3 subscribe.py [--service-prefix sionne] [--count N] [--seconds S] [--json]

Prints one line per sample received (or, with --json, one JSON object per line) until N samples
of each of the pressure, velocity and status streams have arrived (and one particle frame, if
--frames), or S seconds have passed; exits 1 if a stream received nothing. The face-load
stream (pylon scenes only) is printed when it has samples and not waited for.
"""

import argparse
import ctypes
import json
import sys
import time

import iceoryx2 as iox2
from importlib.metadata import version

BINDING_VERSION = version("iceoryx2")

MAX_CELLS = 16
MAX_FACE_BANDS = 32


class PressureSample(ctypes.Structure):
    """`sionne::PressureSample`, 280 bytes (the kernel's `PressureSample`)."""

    _fields_ = [
        ("time_s", ctypes.c_double),
        ("step", ctypes.c_uint64),
        ("count", ctypes.c_uint32),
        ("pad", ctypes.c_uint32),
        ("pressure_pa", ctypes.c_double * MAX_CELLS),
        ("height_m", ctypes.c_double * MAX_CELLS),
    ]

    @staticmethod
    def type_name() -> str:
        return "sionne::PressureSample"


class VelocitySample(ctypes.Structure):
    """`sionne::VelocitySample`, 280 bytes."""

    _fields_ = [
        ("time_s", ctypes.c_double),
        ("step", ctypes.c_uint64),
        ("count", ctypes.c_uint32),
        ("pad", ctypes.c_uint32),
        ("velocity_mps", ctypes.c_double * MAX_CELLS),
        ("height_m", ctypes.c_double * MAX_CELLS),
    ]

    @staticmethod
    def type_name() -> str:
        return "sionne::VelocitySample"


class FaceLoadSample(ctypes.Structure):
    """`sionne::FaceLoadSample`, 800 bytes: the pylon's upstream face, whole and per band."""

    _fields_ = [
        ("time_s", ctypes.c_double),
        ("step", ctypes.c_uint64),
        ("count", ctypes.c_uint32),
        ("pad", ctypes.c_uint32),
        ("pressure_pa", ctypes.c_double),
        ("z_lo_m", ctypes.c_double * MAX_FACE_BANDS),
        ("z_hi_m", ctypes.c_double * MAX_FACE_BANDS),
        ("band_pa", ctypes.c_double * MAX_FACE_BANDS),
    ]

    @staticmethod
    def type_name() -> str:
        return "sionne::FaceLoadSample"


class RunStatus(ctypes.Structure):
    """`sionne::RunStatus`, 56 bytes."""

    _fields_ = [
        ("step", ctypes.c_uint64),
        ("time_s", ctypes.c_double),
        ("steps_per_s", ctypes.c_double),
        ("kinetic_energy_j", ctypes.c_double),
        ("contacts", ctypes.c_uint32),
        ("bonds", ctypes.c_uint32),
        ("bonds_broken", ctypes.c_uint64),
        ("particles", ctypes.c_uint32),
        ("pad", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "sionne::RunStatus"


class ParticleRecord(ctypes.Structure):
    """`sionne::ParticleRecord`, 32 bytes: one element of a particle frame."""

    _fields_ = [
        ("position_m", ctypes.c_float * 3),
        ("radius_m", ctypes.c_float),
        ("velocity_mps", ctypes.c_float * 3),
        ("id", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "sionne::ParticleRecord"


class ParticleHeader(ctypes.Structure):
    """`sionne::ParticleHeader`, 16 bytes: the user header of a particle frame."""

    _fields_ = [("time_s", ctypes.c_double), ("step", ctypes.c_uint64)]

    @staticmethod
    def type_name() -> str:
        return "sionne::ParticleHeader"


assert ctypes.sizeof(PressureSample) == 280
assert ctypes.sizeof(VelocitySample) == 280
assert ctypes.sizeof(FaceLoadSample) == 800
assert ctypes.sizeof(RunStatus) == 56
assert ctypes.sizeof(ParticleRecord) == 32
assert ctypes.sizeof(ParticleHeader) == 16

# The settings every sionne service is opened with (host/src/telemetry/publish.rs).
MAX_SUBSCRIBERS = 8
MAX_PUBLISHERS = 2
MAX_NODES = 16
SAMPLE_BUFFER = 1024  # pressure, velocity, face load, status
FRAME_BUFFER = 2  # particles
HISTORY = 1


def open_service(node, name, payload, buffer, header=None):
    builder = node.service_builder(iox2.ServiceName.new(name)).publish_subscribe(payload)
    if header is not None:
        builder = builder.user_header(header)
    return (
        builder.enable_safe_overflow(True)
        .subscriber_max_buffer_size(buffer)
        .history_size(HISTORY)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_publishers(MAX_PUBLISHERS)
        .max_nodes(MAX_NODES)
        .open_or_create()
    )


def frame_length(payload) -> int:
    """Elements in a received particle frame.

    In iceoryx2 0.10 the Python binding's `Slice.len()` counts bytes, not elements
    (iceoryx2 issue 1533); divide by the element size there. Reading past the true length
    reads memory that is not part of the frame.
    """
    n = payload.len()
    if BINDING_VERSION.startswith("0.10."):
        n //= ctypes.sizeof(ParticleRecord)
    return n


def cells(values, heights, count):
    return [(heights[i], values[i]) for i in range(min(count, MAX_CELLS))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--service-prefix", default="sionne")
    ap.add_argument("--count", type=int, default=3, help="samples of each stream to wait for")
    ap.add_argument("--seconds", type=float, default=60.0, help="give up after this long")
    ap.add_argument("--frames", action="store_true", help="also wait for a particle frame")
    ap.add_argument("--json", action="store_true", help="one JSON object per sample")
    args = ap.parse_args()

    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    p = args.service_prefix
    subs = {
        "pressure": open_service(node, f"{p}/pylon/pressure", PressureSample, SAMPLE_BUFFER)
        .subscriber_builder()
        .buffer_size(SAMPLE_BUFFER)
        .create(),
        "velocity": open_service(node, f"{p}/pylon/velocity", VelocitySample, SAMPLE_BUFFER)
        .subscriber_builder()
        .buffer_size(SAMPLE_BUFFER)
        .create(),
        "face_load": open_service(node, f"{p}/pylon/face_load", FaceLoadSample, SAMPLE_BUFFER)
        .subscriber_builder()
        .buffer_size(SAMPLE_BUFFER)
        .create(),
        "status": open_service(node, f"{p}/run/status", RunStatus, SAMPLE_BUFFER)
        .subscriber_builder()
        .buffer_size(SAMPLE_BUFFER)
        .create(),
        "particles": open_service(
            node,
            f"{p}/particles",
            iox2.Slice[ParticleRecord],
            FRAME_BUFFER,
            header=ParticleHeader,
        )
        .subscriber_builder()
        .buffer_size(FRAME_BUFFER)
        .create(),
    }
    print(f"subscribed to {p}/...", file=sys.stderr, flush=True)
    got = {k: 0 for k in subs}
    deadline = time.monotonic() + args.seconds

    def out(kind, record):
        got[kind] += 1
        if args.json:
            print(json.dumps({"stream": kind, **record}), flush=True)
        else:
            print(kind, " ".join(f"{k}={v}" for k, v in record.items()), flush=True)

    def enough():
        streams = ["pressure", "velocity", "status"] + (["particles"] if args.frames else [])
        return all(got[k] >= (1 if k == "particles" else args.count) for k in streams)

    while not enough() and time.monotonic() < deadline:
        for kind, sub in subs.items():
            while True:
                sample = sub.receive()
                if sample is None:
                    break
                if kind == "particles":
                    h = sample.user_header().contents
                    frame = sample.payload()
                    n = frame_length(frame)
                    first = frame[0] if n > 0 else None
                    out(
                        kind,
                        {
                            "step": h.step,
                            "time_s": h.time_s,
                            "count": n,
                            "first_id": first.id if first else None,
                            "last_id": frame[n - 1].id if n > 0 else None,
                        },
                    )
                    continue
                s = sample.payload().contents
                if kind == "status":
                    out(
                        kind,
                        {
                            "step": s.step,
                            "time_s": s.time_s,
                            "kinetic_energy_j": s.kinetic_energy_j,
                            "contacts": s.contacts,
                            "bonds": s.bonds,
                            "particles": s.particles,
                        },
                    )
                elif kind == "face_load":
                    n = min(s.count, MAX_FACE_BANDS)
                    out(
                        kind,
                        {
                            "step": s.step,
                            "time_s": s.time_s,
                            "pressure_pa": s.pressure_pa,
                            "bands": [(s.z_lo_m[i], s.z_hi_m[i], s.band_pa[i]) for i in range(n)],
                        },
                    )
                else:
                    values = s.pressure_pa if kind == "pressure" else s.velocity_mps
                    out(
                        kind,
                        {
                            "step": s.step,
                            "time_s": s.time_s,
                            "count": s.count,
                            "cells": cells(values, s.height_m, s.count),
                        },
                    )
        time.sleep(0.01)
    missing = [k for k in ("pressure", "velocity", "status") if got[k] == 0]
    if args.frames and got["particles"] == 0:
        missing.append("particles")
    if missing:
        print(f"subscribe.py: nothing received on {', '.join(missing)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
