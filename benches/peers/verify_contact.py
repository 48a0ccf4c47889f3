#!/usr/bin/env python3
"""Contact-law cross-check: the peer contact law on one- and two-particle collisions.

Runs the same small collisions in LAMMPS, LIGGGHTS and (when the binary exists) sionne,
with the contact law of run_peers.py (Hooke with history, gamma per unit effective mass),
no gravity, and compares them with closed forms:

  normal, linear spring-dashpot with damping force meff*gamma_n*vn:
      omega0 = sqrt(kn/meff),  zeta = gamma_n / (2*omega0),
      e = exp(-pi*zeta/sqrt(1 - zeta^2))            (meff = m1*m2/(m1+m2); wall: meff = m)
  tangential, sphere sliding over the floor for the whole contact:
      omega_y*R / dv_x = 5/2 exactly when the torque lever arm is R (I = 2/5 m R^2);
      a lever arm of R - delta/2 (LIGGGHTS) gives less.

The obliquely sticking cases have no simple closed form; they show how far the codes'
tangential semantics (lever arm, Coulomb rescaling of the history) move the result.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import tempfile
from pathlib import Path

sys.dont_write_bytecode = True  # keep the repository clean of __pycache__
import run_peers as rp  # noqa: E402  (same folder)

R = 0.04  # sphere radius [m]
MASS = rp.DENSITY * 4.0 / 3.0 * math.pi * R**3
INERTIA = 0.4 * MASS * R * R

# name: (description, floor?, steps, [(x, y, z, vx, vy, vz), ...])
CASES = {
    "pair_headon": ("two spheres head-on, 1 m/s approach", False, 600,
                    [(0.45, 0.5, 0.5, 0.5, 0.0, 0.0), (0.55, 0.5, 0.5, -0.5, 0.0, 0.0)]),
    "wall_normal": ("sphere onto the floor, vz = -1 m/s", True, 500,
                    [(0.5, 0.5, 0.05, 0.0, 0.0, -1.0)]),
    "wall_slide": ("sphere onto the floor, vx = 5, vz = -1 m/s (slides throughout)", True, 500,
                   [(0.5, 0.5, 0.05, 5.0, 0.0, -1.0)]),
    "wall_stick": ("sphere onto the floor, vx = 0.5, vz = -1 m/s (slip then stick)", True, 500,
                   [(0.5, 0.5, 0.05, 0.5, 0.0, -1.0)]),
    "pair_oblique": ("two spheres, 2 m/s approach, impact parameter b = R", False, 1200,
                     [(0.40, 0.48, 0.5, 1.0, 0.0, 0.0), (0.60, 0.52, 0.5, -1.0, 0.0, 0.0)]),
}


def closed_form_e(meff: float) -> float:
    w0 = math.sqrt(rp.CONTACT["kn"] / meff)
    zeta = rp.CONTACT["gn"] / (2.0 * w0)
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))


def write_data(path: Path, atoms):
    with open(path, "w") as f:
        f.write("sionne contact check\n\n")
        f.write(f"{len(atoms)} atoms\n1 atom types\n\n")
        f.write("0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n")
        for n, a in enumerate(atoms, start=1):
            f.write(f"{n} 1 {2 * R!r} {rp.DENSITY!r} {a[0]!r} {a[1]!r} {a[2]!r} 0 0 0\n")
        f.write("\nVelocities\n\n")
        for n, a in enumerate(atoms, start=1):
            f.write(f"{n} {a[3]!r} {a[4]!r} {a[5]!r} 0 0 0\n")


def read_last_dump(path: Path):
    """Per-atom rows of the last snapshot of a LAMMPS/LIGGGHTS custom dump."""
    lines = path.read_text().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[start].split()[2:]
    return [dict(zip(cols, map(float, l.split()))) for l in lines[start + 1:] if l.strip()]


def metrics(case: str, atoms0, ke0, ke1, final):
    """Derived quantities of one run; `final` is None for sionne (KE trace only)."""
    m = {"ke_trans_end_j": ke1[0], "ke_rot_end_j": ke1[1]}
    if case in ("pair_headon", "wall_normal"):
        m["e_from_ke"] = math.sqrt(ke1[0] / ke0)
    if final is None:
        return m
    if case == "pair_headon":
        m["e_from_v"] = (final[1]["vx"] - final[0]["vx"]) / (atoms0[0][3] - atoms0[1][3])
    if case.startswith("wall_"):
        a = final[0]
        m["e_from_v"] = -a["vz"] / atoms0[0][5]
        m["vx_end"], m["omega_y_R_end"] = a["vx"], a["omegay"] * R
        dvx = atoms0[0][3] - a["vx"]
        if dvx:
            m["omega_R_over_dvx"] = a["omegay"] * R / dvx
    if case == "pair_oblique":
        m["omega_z_R_end"] = [a["omegaz"] * R for a in final]
    return m


def run_case(program, case, workdir: Path, sionne=None, refine: int = 1):
    """One case in one program; `refine` divides the time step (same simulated time)."""
    desc, floor, steps, atoms = CASES[case]
    dt, steps = rp.DT / refine, steps * refine
    tag = f"{case}_{program}" + (f"_dt{refine}" if refine > 1 else "")
    data = workdir / f"{case}.data"
    write_data(data, atoms)
    ke0 = sum(0.5 * MASS * (a[3] ** 2 + a[4] ** 2 + a[5] ** 2) for a in atoms)
    if program == "sionne":
        scene = workdir / f"{tag}.toml"
        rp.write_scene(scene, (1.0, 1.0, 1.0), data.name, floor=floor, grav=0.0, dt=dt)
        r = rp.run_sionne(sionne, scene, steps, 1, steps, workdir, tag)
        end = r["ke"][max(r["ke"])]
        return metrics(case, atoms, ke0,
                       (end["ke_translational_j"], end["ke_rotational_j"]), None)
    dump = workdir / f"{tag}.dump"
    r = rp.run_peer(program, data, steps, steps, workdir, tag, grav=0.0, wall=floor, dump=dump,
                    dt=dt)
    end = r["ke"][steps]
    return metrics(case, atoms, ke0, (end["ke_translational_j"], end["ke_rotational_j"]),
                   read_last_dump(dump))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workdir", help="work directory (default: a new temporary directory)")
    ap.add_argument("--sionne", help="sionne binary (default target/release/sionne in the repo)")
    ap.add_argument("--json", help="write all results as JSON to this file")
    args = ap.parse_args(argv)
    workdir = Path(args.workdir).resolve() if args.workdir else Path(
        tempfile.mkdtemp(prefix="sionne-contact-"))
    workdir.mkdir(parents=True, exist_ok=True)
    if workdir == rp.REPO_ROOT or rp.REPO_ROOT in workdir.parents:
        sys.exit(f"refusing to write inside the repository: {workdir}")

    programs = [p for p in ("lammps", "liggghts") if rp.find_exe(rp.PEERS[p][0])]
    sionne = rp.resolve_sionne(args.sionne, build=False)
    if sionne:
        programs.append("sionne")

    e_pair, e_wall = closed_form_e(MASS / 2.0), closed_form_e(MASS)
    print(f"workdir: {workdir}")
    print(f"sphere R = {R} m, m = {MASS:.6g} kg; closed-form e: pair {e_pair:.6f} "
          f"(zeta {rp.CONTACT['gn'] / (2 * math.sqrt(rp.CONTACT['kn'] / (MASS / 2))):.5f}), "
          f"wall {e_wall:.6f} (zeta {rp.CONTACT['gn'] / (2 * math.sqrt(rp.CONTACT['kn'] / MASS)):.5f})")
    results = {"closed_form": {"e_pair": e_pair, "e_wall": e_wall}, "cases": {}}
    for case, (desc, *_rest) in CASES.items():
        print(f"\n{case}: {desc}")
        results["cases"][case] = {}
        for p in programs:
            try:
                m = run_case(p, case, workdir, sionne)
            except Exception as e:  # report and go on with the other programs
                print(f"  {p:9s} FAILED: {e}")
                continue
            results["cases"][case][p] = m
            shown = ", ".join(
                f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {[round(x, 6) for x in v]}"
                for k, v in m.items())
            print(f"  {p:9s} {shown}")
        if case in ("pair_headon", "wall_normal"):
            # the O(dt) gap to the closed form is the discrete contact start/end: show it
            # shrinking with the step
            for refine in (10, 100):
                for p in programs:
                    try:
                        m = run_case(p, case, workdir, sionne, refine=refine)
                    except Exception as e:
                        print(f"  {p:9s} dt/{refine} FAILED: {e}")
                        continue
                    results["cases"][case][f"{p}_dt/{refine}"] = m
                    print(f"  {p:9s} dt/{refine:<4d} e_from_ke {m['e_from_ke']:.6f}")
            print(f"  closed form e = {e_pair if case == 'pair_headon' else e_wall:.6f}")
        elif case == "wall_slide":
            print("  lever arm R gives omega_R_over_dvx = 2.5 exactly")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
