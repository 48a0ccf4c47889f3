#!/usr/bin/env python3
"""Peer harness: sionne vs LIGGGHTS vs LAMMPS on the same granular bed.

Steps (see README.md in this folder):
  1. build a seeded, deterministic jittered lattice of polydisperse spheres in the box
     (periodic x,y, frictional floor at z = 0) and let it fall / partly settle with LAMMPS
     for --settle-time seconds; LAMMPS write_data gives bed_settled.data (positions AND
     velocities), the common starting state of every program;
  2. run LAMMPS, LIGGGHTS (1 and 2 MPI processes) and sionne (1 and 2 threads) for --steps
     steps from that file with the same Hooke-with-history contact law;
  3. report throughput (particle-steps/s from each program's own loop timer) and the
     translational kinetic energy at every --ke-every steps, with relative differences
     to the LIGGGHTS and LAMMPS single-process runs.

Standard library only.  Nothing is written inside the repository: the work directory
defaults to a fresh temporary directory.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
TEMPLATES = HERE / "templates"
REPO_ROOT = HERE.parents[1]

# --------------------------------------------------------------------------------------
# Scene constants (the reference bed; SI units)
# --------------------------------------------------------------------------------------

BOX = (2.4, 2.4, 4.27)  # full-size box [m]; --scale shrinks x and y
RADIUS_MEAN, RADIUS_STD = 0.040, 0.004  # truncated normal radius distribution [m]
RADIUS_MIN, RADIUS_MAX = 0.032, 0.048
DENSITY = 500.0  # [kg/m^3]

# Hooke with history, damping per unit effective mass (LAMMPS gran/hooke/history
# convention): Fn = kn*delta - meff*gamma_n*vn, Ft = -kt*xi - meff*gamma_t*vt, |Ft| <= mu|Fn|
CONTACT = {
    "kn": 6283.0,  # [N/m]
    "kt": 2513.0,  # [N/m]
    "gn": 20.0,  # gamma_n [1/s]
    "gt": 10.0,  # gamma_t [1/s]
    "mu": 0.5,
}
DT = 1.0e-4  # [s]
GRAVITY = 9.81  # [m/s^2], along -z
SKIN = 0.016  # neighbour skin [m]

# Nominal nearest-neighbour distance of the initial lattice [m].  ABC-stacked triangular
# layers; 0.0923 m (2.3 mean radii) gives 43 680 spheres in the full box.  The largest
# spheres (96 mm diameter) can overlap a neighbour by a few mm at start; LAMMPS resolves
# that harmlessly during the settle phase, the other programs never see the lattice.
LATTICE_SPACING = 0.0923
LATTICE_JITTER = 0.001  # uniform jitter amplitude per coordinate [m]

MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


# --------------------------------------------------------------------------------------
# Bed construction
# --------------------------------------------------------------------------------------


class Rng:
    """Seeded generator built only on random.random() (whose stream is stable across
    Python versions), with our own Box-Muller so the bed is reproducible everywhere."""

    def __init__(self, seed: int):
        self._r = random.Random(seed)

    def uniform(self, lo: float, hi: float) -> float:
        return lo + (hi - lo) * self._r.random()

    def normal(self) -> float:
        u1 = 1.0 - self._r.random()  # (0, 1]
        u2 = self._r.random()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)

    def truncated_normal(self, mean: float, std: float, lo: float, hi: float) -> float:
        while True:
            x = mean + std * self.normal()
            if lo <= x <= hi:
                return x


def lattice_sites(lx: float, ly: float, lz: float, spacing: float):
    """ABC-stacked triangular layers, periodic in x and y, clear of the floor and lid by
    RADIUS_MAX.  Returns (sites, description)."""
    # never closer than `spacing` in a layer: a >= spacing along a row, and an even row
    # count (rows alternate their a/2 offset) with hypot(a/2, b) >= spacing
    nx = max(2, int(lx / spacing + 1e-9))
    a = lx / nx  # spacing along a row
    b_min = math.sqrt(max(spacing * spacing - a * a / 4.0, 0.0))
    ny = max(2, 2 * int(ly / b_min / 2.0 + 1e-9))
    b = ly / ny  # row spacing
    d_in = min(a, math.hypot(a / 2.0, b))  # in-layer nearest-neighbour distance
    # hollow-site stacking: layer k is shifted by k*(a/2, b/3); the closest sites of the
    # layer below are then at in-plane distances sqrt(a^2/4+b^2/9) and 2b/3
    reach2 = max(a * a / 4.0 + b * b / 9.0, 4.0 * b * b / 9.0)
    c = math.sqrt(max(d_in * d_in - reach2, (0.5 * d_in) ** 2))  # layer spacing
    nz = int((lz - 2.0 * RADIUS_MAX) / c) + 1
    sites = []
    for k in range(nz):
        z = RADIUS_MAX + k * c
        sx, sy = (k % 3) * a / 2.0, (k % 3) * b / 3.0
        for j in range(ny):
            for i in range(nx):
                x = (i * a + (j % 2) * a / 2.0 + sx) % lx
                y = (j * b + sy) % ly
                sites.append((x, y, z))
    desc = f"{nx} x {ny} x {nz} sites, row {a:.4f} m, rows {b:.4f} m, layers {c:.4f} m"
    return sites, desc


def data_box(path: Path):
    """(lx, ly, lz) of a LAMMPS data file whose box starts at the origin."""
    box = {}
    with open(path) as f:
        for line in f:
            tok = line.split()
            if len(tok) == 4 and tok[2] in ("xlo", "ylo", "zlo"):
                lo, hi = float(tok[0]), float(tok[1])
                if lo != 0.0:
                    raise ValueError(f"{path}: box must start at 0 ({line.strip()})")
                box[tok[2][0]] = hi
            if tok and tok[0] in ("Atoms", "Velocities"):
                break
    return box["x"], box["y"], box["z"]


def build_lattice(path: Path, box, seed: int, spacing: float, jitter: float) -> int:
    """Write the initial jittered lattice (atom_style sphere data file, at rest)."""
    lx, ly, lz = box
    sites, desc = lattice_sites(lx, ly, lz, spacing)
    rng = Rng(seed)
    lines = []
    for n, (x, y, z) in enumerate(sites, start=1):
        r = rng.truncated_normal(RADIUS_MEAN, RADIUS_STD, RADIUS_MIN, RADIUS_MAX)
        x = (x + rng.uniform(-jitter, jitter)) % lx
        y = (y + rng.uniform(-jitter, jitter)) % ly
        z = z + rng.uniform(-jitter, jitter)
        lines.append(f"{n} 1 {2.0 * r:.17g} {DENSITY:.17g} {x:.17g} {y:.17g} {z:.17g}")
    with open(path, "w") as f:
        f.write(f"sionne peer bed: jittered lattice, seed {seed}, {desc}\n\n")
        f.write(f"{len(lines)} atoms\n1 atom types\n\n")
        f.write(f"0 {lx:.17g} xlo xhi\n0 {ly:.17g} ylo yhi\n0 {lz:.17g} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        f.write("\n".join(lines))
        f.write("\n")
    print(f"lattice: {len(lines)} spheres ({desc})")
    return len(lines)


# --------------------------------------------------------------------------------------
# Running LAMMPS / LIGGGHTS
# --------------------------------------------------------------------------------------

PEERS = {
    # name: (executable candidates, template)
    "lammps": (["lmp", "lmp_serial", "lmp_mpi", "lammps"], "lammps.in"),
    "liggghts": (["liggghts", "lmp_liggghts"], "liggghts.in"),
}

LOOP_RE = re.compile(
    r"Loop time of\s+([0-9.eE+-]+)\s+on\s+(\d+)\s+procs?\s+for\s+(\d+)\s+steps\s+with\s+(\d+)\s+atoms"
)


def find_exe(candidates) -> str | None:
    for c in candidates:
        p = shutil.which(c)
        if p:
            return p
    return None


def mpi_works(np_: int, workdir: Path) -> bool:
    """True when `mpirun -np N` can start N processes here (as root if need be)."""
    mpirun = shutil.which("mpirun")
    if not mpirun:
        return False
    cmd = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(np_), "true"]
    try:
        r = subprocess.run(cmd, cwd=workdir, env={**os.environ, **MPI_ENV},
                           capture_output=True, timeout=60)
        return r.returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def parse_log(text: str):
    """Thermo rows of the (last) run as {step: {column: value}} plus the Loop-time line."""
    rows, header = {}, None
    for line in text.splitlines():
        tok = line.split()
        if not tok:
            continue
        if tok[0] == "Step":
            header = tok
        elif tok[0] == "Loop":
            header = None
        elif header and len(tok) == len(header):
            try:
                row = dict(zip(header, (float(t) for t in tok)))
            except ValueError:
                continue  # a warning or other message inside the thermo block
            rows[int(row["Step"])] = row
    loop = None
    for m in LOOP_RE.finditer(text):
        loop = {"seconds": float(m.group(1)), "procs": int(m.group(2)),
                "steps": int(m.group(3)), "atoms": int(m.group(4))}
    return rows, loop


def ke_columns(row: dict):
    """(translational, rotational) KE from a thermo row; LAMMPS labels computes c_ID,
    LIGGGHTS prints the bare ID."""
    tke = row.get("c_tke", row.get("tke"))
    rke = row.get("c_rke", row.get("rke"))
    return tke, rke


def run_peer(program: str, data: Path, steps: int, thermo: int, workdir: Path, tag: str,
             nproc: int = 1, grav: float = GRAVITY, wall: bool = True,
             out: Path | None = None, dump: Path | None = None, contact=None,
             dt: float = DT, timeout: float = 7200.0) -> dict:
    """Run one LAMMPS/LIGGGHTS job from a data file; return timing and KE rows."""
    exes, template = PEERS[program]
    exe = find_exe(exes)
    if exe is None:
        raise RuntimeError(f"{program}: executable not found (tried {', '.join(exes)})")
    c = {**CONTACT, **(contact or {})}
    variables = {
        "data": data.name if data.parent == workdir else str(data),
        "steps": steps, "thermo": thermo, "dt": repr(dt), "grav": repr(grav),
        "wall": int(wall), "skin": repr(SKIN),
        "doout": int(out is not None), "out": out.name if out else "none",
        "dodump": int(dump is not None), "dump": dump.name if dump else "none",
        **{k: repr(v) for k, v in c.items()},
    }
    log = workdir / f"{tag}.log"
    cmd = [exe, "-in", str(TEMPLATES / template), "-log", log.name, "-screen", "none"]
    for k, v in variables.items():
        cmd += ["-var", k, str(v)]
    env = dict(os.environ)
    if nproc > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nproc)] + cmd
        env.update(MPI_ENV)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True,
                          timeout=timeout)
    wall_s = time.perf_counter() - t0
    text = log.read_text(errors="replace") if log.exists() else ""
    err = [l for l in (text + proc.stdout + proc.stderr).splitlines() if l.startswith("ERROR")]
    if proc.returncode != 0 or err:
        raise RuntimeError(f"{program} ({tag}) failed, rc={proc.returncode}: "
                           f"{err[-1] if err else proc.stderr.strip()[-400:]} (log: {log})")
    rows, loop = parse_log(text)
    if loop is None:
        raise RuntimeError(f"{program} ({tag}): no 'Loop time' line in {log}")
    ke = {}
    for step, row in sorted(rows.items()):
        tke, rke = ke_columns(row)
        ke[step] = {"ke_translational_j": tke, "ke_rotational_j": rke}
    return {
        "program": program, "tag": tag, "procs": loop["procs"], "particles": loop["atoms"],
        "steps": loop["steps"], "loop_s": loop["seconds"], "process_wall_s": wall_s,
        "particle_steps_per_s": loop["atoms"] * loop["steps"] / loop["seconds"],
        "ke": ke, "log": str(log),
    }


# --------------------------------------------------------------------------------------
# Running sionne
# --------------------------------------------------------------------------------------

SCENE_TEMPLATE = """\
# Written by benches/peers/run_peers.py: the peer bed, same contact law as LAMMPS/LIGGGHTS.
[domain]
lo = [0.0, 0.0, 0.0]
hi = [{lx!r}, {ly!r}, {lz!r}]
periodic = [true, true, false]
floor = {floor}

[particles]
packing = "{packing}"
density = {density!r}

[contact]
law = "hooke"
kn = {kn!r}
kt = {kt!r}
gamma_n = {gn!r}
gamma_t = {gt!r}
mu = {mu!r}

[run]
dt = {dt!r}
gravity = [0.0, 0.0, {gz!r}]
# the peers have no overlap guard; this bed reaches ~0.7 R on the floor within 2000 steps
max_overlap_ratio = {max_overlap!r}
"""


def write_scene(path: Path, box, packing: str, floor: bool = True, grav: float = GRAVITY,
                contact=None, dt: float = DT, max_overlap: float = 1.0):
    c = {**CONTACT, **(contact or {})}
    path.write_text(SCENE_TEMPLATE.format(
        lx=box[0], ly=box[1], lz=box[2], floor="true" if floor else "false",
        packing=packing, density=DENSITY, dt=dt, gz=-grav if grav else 0.0,
        max_overlap=max_overlap, **c))


def resolve_sionne(path_opt: str | None, build: bool) -> Path | None:
    """Path of the sionne binary, building the default one with cargo if asked."""
    default = REPO_ROOT / "target" / "release" / "sionne"
    path = Path(path_opt).resolve() if path_opt else default
    if path.is_file() and os.access(path, os.X_OK):
        return path
    if path == default and build and shutil.which("cargo"):
        print("sionne: binary missing, trying `cargo build --release -p sionne-host` ...")
        r = subprocess.run(["cargo", "build", "--release", "-p", "sionne-host"],
                           cwd=REPO_ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            tail = "\n    ".join(r.stderr.strip().splitlines()[-5:])
            print(f"sionne: build failed:\n    {tail}")
        if path.is_file() and os.access(path, os.X_OK):
            return path
    print(f"sionne: SKIPPED - no executable at {path} "
          f"(build it with `cargo build --release -p sionne-host` or pass --sionne PATH)")
    return None


def run_sionne(exe: Path, scene: Path, steps: int, threads: int, every: int, workdir: Path,
               tag: str, timeout: float = 7200.0) -> dict:
    trace, summary = workdir / f"{tag}_trace.csv", workdir / f"{tag}_summary.json"
    cmd = [str(exe), "run", scene.name, "--steps", str(steps), "--threads", str(threads),
           "--trace", trace.name, "--trace-every", str(every),
           "--summary", summary.name, "--quiet"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout)
    wall_s = time.perf_counter() - t0
    (workdir / f"{tag}.log").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        raise RuntimeError(f"sionne ({tag}) failed, rc={proc.returncode}: "
                           f"{proc.stderr.strip()[-600:]}")
    s = json.loads(summary.read_text())
    ke = {}
    with open(trace, newline="") as f:
        for row in csv.DictReader(f):
            # ke_translational_j, ke_rotational_j, contacts, max_overlap_ratio, and
            # whatever other columns the trace has (e.g. wall_contacts)
            ke[int(row["step"])] = {k: float(v) for k, v in row.items()
                                    if k not in ("step", "time_s")}
    return {
        "program": "sionne", "tag": tag, "procs": int(s.get("threads", threads)),
        "particles": int(s["particles"]), "steps": int(s["steps"]),
        # sionne's wall_s may include setup; its particle_steps_per_s is the loop rate
        "loop_s": float(s["wall_s"]), "process_wall_s": wall_s,
        "particle_steps_per_s": float(s["particle_steps_per_s"]),
        "state_hash": s.get("state_hash"), "ke": ke, "log": str(workdir / f"{tag}.log"),
    }


# --------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------


def rel(a, b):
    if a is None or b is None or b == 0:
        return None
    return (a - b) / b


def summarize(results: list, checkpoints: list) -> dict:
    ref_lig = next((r for r in results if r["program"] == "liggghts" and r["procs"] == 1), None)
    ref_lmp = next((r for r in results if r["program"] == "lammps" and r["procs"] == 1), None)
    rows = []
    for r in results:
        row = {k: r[k] for k in ("program", "procs", "particles", "steps", "loop_s",
                                 "particle_steps_per_s", "particle_steps_per_s_all")}
        row["ratio_to_liggghts_1"] = (r["particle_steps_per_s"] / ref_lig["particle_steps_per_s"]
                                      if ref_lig else None)
        if "state_hash" in r:
            row["state_hash"] = r["state_hash"]
        row["ke"] = {}
        for s in checkpoints:
            e = r["ke"].get(s, {})
            t, w = e.get("ke_translational_j"), e.get("ke_rotational_j")
            entry = {"ke_translational_j": t, "ke_rotational_j": w}
            for name, ref in (("liggghts", ref_lig), ("lammps", ref_lmp)):
                if ref:
                    re_ = ref["ke"].get(s, {})
                    entry[f"rel_diff_to_{name}"] = rel(t, re_.get("ke_translational_j"))
                    entry[f"rot_rel_diff_to_{name}"] = rel(w, re_.get("ke_rotational_j"))
            for k in ("contacts", "wall_contacts", "max_overlap_ratio"):
                if k in e:
                    entry[k] = e[k]
            row["ke"][str(s)] = entry
        row["log"] = r["log"]
        rows.append(row)
    return {"rows": rows}


def print_table(summary: dict, checkpoints: list):
    def pct(v):
        return "-" if v is None else format(v, "+.2%")

    last = checkpoints[-1]
    cols = [("program", 9), ("np", 3), ("particles", 9), ("Mpart-steps/s", 13), ("vs LIG1", 7)]
    for s in checkpoints:
        cols += [(f"KEt@{s} [J]", 13), ("dLIG", 8), ("dLMP", 8)]
    cols += [(f"KEr@{last} [J]", 13), ("dLIG", 8), ("dLMP", 8)]
    print(" ".join(name.rjust(w) for name, w in cols))
    for r in summary["rows"]:
        ratio = r["ratio_to_liggghts_1"]
        cells = [r["program"], str(r["procs"]), str(r["particles"]),
                 format(r["particle_steps_per_s"] / 1e6, ".3f"),
                 "-" if ratio is None else format(ratio, ".2f")]
        for s in checkpoints:
            e = r["ke"][str(s)]
            t = e["ke_translational_j"]
            cells += ["-" if t is None else format(t, ".7g"),
                      pct(e.get("rel_diff_to_liggghts")), pct(e.get("rel_diff_to_lammps"))]
        e = r["ke"][str(last)]
        w = e["ke_rotational_j"]
        cells += ["-" if w is None else format(w, ".7g"),
                  pct(e.get("rot_rel_diff_to_liggghts")), pct(e.get("rot_rel_diff_to_lammps"))]
        print(" ".join(c.rjust(w) for c, (_, w) in zip(cells, cols)))
    print("np = MPI processes (LAMMPS, LIGGGHTS) or threads (sionne); KEt/KEr = translational/"
          "rotational KE;\ndLIG/dLMP = relative difference to the 1-process LIGGGHTS/LAMMPS run")


# --------------------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------------------


def best_of(repeat: int, run):
    """Call run(k) for k = 0..repeat-1; keep the fastest result, note all rates."""
    results = [run(k) for k in range(max(1, repeat))]
    best = max(results, key=lambda r: r["particle_steps_per_s"])
    best["particle_steps_per_s_all"] = [r["particle_steps_per_s"] for r in results]
    return best


def parse_list(s: str):
    return [int(x) for x in s.split(",") if x.strip()]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scale", type=float, default=1.0,
                    help="shrink the box in x and y by this factor (default 1 = 2.4 x 2.4 m)")
    ap.add_argument("--settle-time", type=float, default=0.3,
                    help="simulated time of the LAMMPS fall/settle phase [s] (default 0.3)")
    ap.add_argument("--steps", type=int, default=2000, help="benchmark steps (default 2000)")
    ap.add_argument("--ke-every", type=int, default=1000,
                    help="KE sampling interval in steps (default 1000)")
    ap.add_argument("--seed", type=int, default=1, help="lattice/radius seed (default 1)")
    ap.add_argument("--workdir", help="work directory (default: a new temporary directory; "
                    "never inside the repository)")
    ap.add_argument("--bed", help="reuse an existing settled data file instead of building one")
    ap.add_argument("--settle-np", type=int, default=1,
                    help="MPI processes for the settle phase (default 1; the settled state "
                    "depends on it)")
    ap.add_argument("--nprocs", default="1,2", help="MPI process counts for the peers (default 1,2)")
    ap.add_argument("--threads", default="1,2", help="sionne thread counts (default 1,2)")
    ap.add_argument("--sionne", help="sionne binary (default target/release/sionne in the repo)")
    ap.add_argument("--max-overlap-ratio", type=float, default=1.0,
                    help="sionne's overlap guard for the bed run, fraction of the smaller "
                    "radius (default 1.0, the largest it accepts: LAMMPS reaches ~0.7 on "
                    "the floor within 2000 steps of the full-size bed)")
    ap.add_argument("--no-build", action="store_true",
                    help="do not try to cargo-build a missing default sionne binary")
    ap.add_argument("--repeat", type=int, default=1,
                    help="run every configuration this many times and keep the fastest "
                    "(default 1)")
    ap.add_argument("--skip-liggghts", action="store_true")
    ap.add_argument("--skip-lammps", action="store_true")
    ap.add_argument("--skip-sionne", action="store_true")
    ap.add_argument("--contact", action="append", default=[], metavar="KEY=VALUE",
                    help="override a contact parameter for every program (keys: "
                    + ", ".join(CONTACT) + "; e.g. --contact kt=0 --contact gt=0 for a "
                    "normal-only diagnostic run)")
    ap.add_argument("--json", help="write the results table as JSON to this file")
    args = ap.parse_args(argv)
    overrides = {}  # applied to the benchmark runs, not to the settle phase
    for kv in args.contact:
        key, _, value = kv.partition("=")
        if key not in CONTACT:
            sys.exit(f"--contact: unknown key {key!r} (known: {', '.join(CONTACT)})")
        overrides[key] = float(value)

    if args.workdir:
        workdir = Path(args.workdir).resolve()
        workdir.mkdir(parents=True, exist_ok=True)
    else:
        workdir = Path(tempfile.mkdtemp(prefix="sionne-peers-"))
    if workdir == REPO_ROOT or REPO_ROOT in workdir.parents:
        sys.exit(f"refusing to write inside the repository: {workdir}")
    print(f"workdir: {workdir}")

    box = (BOX[0] * args.scale, BOX[1] * args.scale, BOX[2])
    settled = workdir / "bed_settled.data"
    nprocs = parse_list(args.nprocs)
    if any(n > 1 for n in nprocs) and not mpi_works(max(nprocs), workdir):
        print(f"mpirun -np {max(nprocs)} does not work here: peers run on 1 process only")
        nprocs = [1]

    # 1. the common starting state -----------------------------------------------------
    if args.bed:
        src = Path(args.bed).resolve()
        if src != settled:
            shutil.copyfile(src, settled)
        box = data_box(settled)
        print(f"bed: reusing {src} (box {box[0]:g} x {box[1]:g} x {box[2]:g} m)")
    else:
        lattice = workdir / "bed_lattice.data"
        build_lattice(lattice, box, args.seed, LATTICE_SPACING, LATTICE_JITTER)
        settle_steps = max(1, round(args.settle_time / DT))
        print(f"settle: LAMMPS, {settle_steps} steps ({args.settle_time} s) on "
              f"{args.settle_np} process(es) ...", flush=True)
        r = run_peer("lammps", lattice, settle_steps, max(1, settle_steps // 10), workdir,
                     "settle_lammps", nproc=args.settle_np, out=settled)
        last = r["ke"][max(r["ke"])]
        print(f"settle: done in {r['loop_s']:.1f} s, {r['particles']} particles, "
              f"KE_trans {last['ke_translational_j']:.6g} J, KE_rot {last['ke_rotational_j']:.6g} J")

    # 2. the runs ------------------------------------------------------------------------
    results = []
    for program, skip in (("liggghts", args.skip_liggghts), ("lammps", args.skip_lammps)):
        if skip:
            continue
        if find_exe(PEERS[program][0]) is None:
            print(f"{program}: SKIPPED - executable not found")
            continue
        for n in nprocs:
            print(f"{program}: {args.steps} steps on {n} process(es) ...", flush=True)
            try:
                r = best_of(args.repeat, lambda k: run_peer(
                    program, settled, args.steps, args.ke_every, workdir,
                    f"{program}_np{n}" + (f"_{k}" if k else ""), nproc=n, contact=overrides))
            except (RuntimeError, subprocess.TimeoutExpired) as e:
                print(f"{program}: FAILED on {n} process(es): {e}")
                continue
            print(f"{program}: {r['particles']} particles, loop {r['loop_s']:.2f} s, "
                  f"{r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s")
            results.append(r)

    if not args.skip_sionne:
        exe = resolve_sionne(args.sionne, build=not args.no_build)
        if exe:
            scene = workdir / "scene.toml"
            write_scene(scene, data_box(settled), settled.name, contact=overrides,
                        max_overlap=args.max_overlap_ratio)
            for t in parse_list(args.threads):
                print(f"sionne: {args.steps} steps on {t} thread(s) ...", flush=True)
                try:
                    r = best_of(args.repeat, lambda k: run_sionne(
                        exe, scene, args.steps, t, args.ke_every, workdir,
                        f"sionne_t{t}" + (f"_{k}" if k else "")))
                except (RuntimeError, subprocess.TimeoutExpired, OSError, KeyError,
                        ValueError) as e:
                    print(f"sionne: FAILED on {t} thread(s): {e}")
                    continue
                print(f"sionne: {r['particles']} particles, "
                      f"{r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s")
                results.append(r)

    if not results:
        sys.exit("no program ran")

    # 3. report ---------------------------------------------------------------------------
    checkpoints = list(range(args.ke_every, args.steps + 1, args.ke_every))
    if not checkpoints or checkpoints[-1] != args.steps:
        checkpoints.append(args.steps)
    summary = summarize(results, checkpoints)
    summary.update({
        "box_m": box, "scale": args.scale, "settle_time_s": args.settle_time,
        "steps": args.steps, "dt_s": DT, "seed": args.seed,
        "contact": {**CONTACT, **overrides},
        "gravity_m_s2": GRAVITY, "bed": str(settled), "workdir": str(workdir),
    })
    print()
    print_table(summary, checkpoints)
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2) + "\n")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
