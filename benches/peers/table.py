#!/usr/bin/env python3
"""The performance table of docs/performance.md in one command.

Runs the peer harness (run_peers.py) once with the f32 binary and every peer (LIGGGHTS and
LAMMPS on 1 and 2 processes, sionne on 1 and 2 threads), then the f64 binary on the same
settled bed, and prints one Markdown table: program, build, processes/threads, particles,
M particle-steps/s, the ratio to LIGGGHTS on one process, the KE at the last checkpoint and
its difference to LAMMPS on one process. Python 3 standard library only.

    python3 benches/peers/table.py --f32 target/release/sionne \\
        --f64 target/f64/release/sionne [--repeat 3] [--steps 2000] [--workdir DIR]

Any option after `--` goes to run_peers.py unchanged (e.g. `-- --scale 0.5`).
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def harness(args, extra, sionne, json_out, more):
    cmd = [sys.executable, str(HERE / "run_peers.py"), "--sionne", str(sionne), "--no-build",
           "--json", str(json_out), "--steps", str(args.steps),
           "--ke-every", str(args.steps // 2), "--repeat", str(args.repeat)] + more + extra
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True, stdout=sys.stderr)
    return json.loads(Path(json_out).read_text())


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    extra = []
    if "--" in argv:
        k = argv.index("--")
        argv, extra = argv[:k], argv[k + 1:]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--f32", required=True, help="the default (f32) sionne binary")
    ap.add_argument("--f64", help="the f64 build of sionne (left out when not given)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per configuration, fastest kept")
    ap.add_argument("--steps", type=int, default=2000, help="measured steps (default 2000)")
    ap.add_argument("--workdir", help="work directory (default: a new temporary one)")
    args = ap.parse_args(argv)
    work = Path(args.workdir or tempfile.mkdtemp(prefix="sionne-table-"))
    work.mkdir(parents=True, exist_ok=True)

    first = harness(args, extra, args.f32, work / "f32.json", ["--workdir", str(work / "f32")])
    rows = [(r, "f32" if r["program"] == "sionne" else "-") for r in first["rows"]]
    if args.f64:
        bed = first["bed"]
        more = ["--workdir", str(work / "f64"), "--bed", str(bed),
                "--skip-liggghts", "--skip-lammps"]
        second = harness(args, extra, args.f64, work / "f64.json", more)
        lig1 = next((r for r, _ in rows if r["program"] == "liggghts" and r["procs"] == 1), None)
        for r in second["rows"]:
            if lig1:
                r["ratio_to_liggghts_1"] = r["particle_steps_per_s"] / lig1["particle_steps_per_s"]
            rows.append((r, "f64"))

    last = str(args.steps)
    lmp1 = next((r for r, _ in rows if r["program"] == "lammps" and r["procs"] == 1), None)
    print(f"Peer bed: {rows[0][0]['particles']} spheres, {args.steps} steps, fastest of "
          f"{args.repeat} runs per row.\n")
    print("| program | build | procs/threads | M particle-steps/s | × LIGGGHTS 1 | "
          f"KE_trans @{last} [J] | vs LAMMPS 1 |")
    print("|---|---|---|---|---|---|---|")
    for r, build in rows:
        ke = r.get("ke", {}).get(last, {}).get("ke_translational_j")
        d = ""
        if ke is not None and lmp1 is not None:
            ref = lmp1["ke"][last]["ke_translational_j"]
            d = f"{100 * (ke - ref) / ref:+.2f} %"
        ratio = r.get("ratio_to_liggghts_1")
        print(f"| {r['program']} | {build} | {r['procs']} | "
              f"{r['particle_steps_per_s'] / 1e6:.3f} | "
              f"{'' if ratio is None else f'{ratio:.2f}'} | "
              f"{'' if ke is None else f'{ke:.2f}'} | {d} |")


if __name__ == "__main__":
    main()
