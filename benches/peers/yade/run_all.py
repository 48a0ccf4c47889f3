#!/usr/bin/env python3
"""Run the YADE cross-checks of the parallel bond and print one summary table.

    python3 benches/peers/yade/run_all.py [--yade yade] [--json out.json] [--only NAME ...]

Each case is `yade -n -x SCRIPT` with parameters passed as JSON in YADE_BENCH_PARAMS; the
script prints "RESULT {json}". Runs happen in a temporary directory (nothing is written in
the repository). Python 3 standard library only. Needs YADE 2023.02a (`apt-get install yade`).
"""
import argparse, json, math, os, shutil, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))

def pfc_to_yade(modulus, kappa, tensile, cohesion, friction_angle=0.0):
    """YADE CohFrictMat parameters whose pair stiffnesses and strengths equal those of a PFC
    linear parallel bond (lambda = 1, beta = 0, equal radii) with bond modulus `modulus` (Pa),
    normal-to-shear ratio `kappa`, tensile strength `tensile` and cohesion `cohesion` (Pa)."""
    return dict(young=math.pi * modulus / 2, poisson=1.0 / kappa, alphaKr=kappa / 4.0, alphaKtw=0.5,
                normalCohesion=math.pi * tensile, shearCohesion=math.pi * cohesion,
                frictionAngle=friction_angle)


def runs(pfc):
    # name, script, parameter overrides
    r = [
        ("tension", "bond_tension.py", {}),
        ("tension_touch", "bond_tension.py", {"bond": "touch"}),
        ("shear_line", "bond_shear.py", {}),
        ("shear_circle", "bond_shear.py", {"keep_distance": True}),
        ("vibration", "bond_vibration.py", {}),
        ("cantilever", "bond_cantilever.py", {}),
        ("cantilever_total_form", "bond_cantilever.py", {"useIncrementalForm": False}),
        # alphaKr = 1/(4 nu), alphaKtw = 1/2: YADE's four stiffnesses equal a PFC parallel bond
        # with lambda = 1, E_bond = 2 E_yade / pi, kappa = 1/nu (README, "Mapping")
        ("cantilever_alpha_matched", "bond_cantilever.py", {"alphaKr": 1.0, "alphaKtw": 0.5}),
    ]
    # the same cases with YADE parameters mapped from sionne's parallel-bond parameters
    for name, script, over in [("pfc_tension", "bond_tension.py", {}),
                               ("pfc_shear_line", "bond_shear.py", {}),
                               ("pfc_vibration", "bond_vibration.py", {}),
                               ("pfc_cantilever", "bond_cantilever.py", {})]:
        p = dict(pfc)
        if script == "bond_cantilever.py":
            p["normalCohesion"] = p["shearCohesion"] = 1e6 * math.pi   # never breaks
        p.update(over)
        r.append((name, script, p))
    return r


def run(yade, script, params, workdir, timeout):
    env = dict(os.environ, YADE_BENCH_PARAMS=json.dumps(params))
    env.pop("YADE_BENCH_JSON", None)
    p = subprocess.run([yade, "-n", "-x", os.path.join(HERE, script)], cwd=workdir, env=env,
                       stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout)
    for line in p.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    raise RuntimeError("%s %s: no RESULT line (exit %d)\n%s" % (script, params, p.returncode, p.stderr[-2000:]))


def summary(name, r):
    m, c = r["measured"], r["closed_form"]
    if r["case"] == "tension":
        return [(name, "F_rupture [N]", m["F_rupture"], c["F_rupture"], r["rel_err_F"]),
                (name, "separation at rupture [m]", m["sep_rupture"], c["sep_rupture"], r["rel_err_sep"])]
    if r["case"] == "shear":
        return [(name, "Fs_rupture [N]", m["Fs_rupture"], c["Fs_rupture"], r["rel_err_Fs"]),
                (name, "tangential disp. at rupture [m]", m["tangential_disp_at_rupture"],
                 c["tangential_disp_at_rupture"], r["rel_err_disp"])]
    if r["case"] == "vibration":
        return [(name, "frequency [Hz] (vs sqrt(kn/m_c)/2pi)", m["frequency"], c["frequency"], r["rel_err_f"]),
                (name, "frequency [Hz] (vs leapfrog)", m["frequency"], c["frequency_leapfrog"], r["rel_err_f_leapfrog"]),
                (name, "time in tension per cycle [s]", m["tension_half_period"], c["tension_half_period"],
                 m["tension_half_period"] / c["tension_half_period"] - 1)]
    if r["case"] == "cantilever":
        return [(name, "tip deflection [m] (vs discrete chain)", m["tip_deflection"], c["tip_deflection_discrete"],
                 r["rel_err_vs_discrete"]),
                (name, "tip deflection [m] (vs Euler-Bernoulli)", m["tip_deflection"],
                 c["tip_deflection_euler_bernoulli"], r["rel_err_vs_euler_bernoulli"]),
                (name, "tip deflection [m] (vs Timoshenko)", m["tip_deflection"], c["tip_deflection_timoshenko"],
                 r["rel_err_vs_timoshenko"]),
                (name, "tip rotation [rad] (vs discrete = EB)", m["tip_rotation"], c["tip_rotation_discrete"],
                 r["rel_err_rotation_vs_discrete"])]
    return []


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--yade", default="yade", help="YADE executable (default: yade on PATH)")
    ap.add_argument("--json", help="write all results to this file")
    ap.add_argument("--only", nargs="*", help="run only these case names")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per case")
    ap.add_argument("--pfc-modulus", type=float, default=1e5, help="sionne bond modulus E_bond, Pa (default 1e5)")
    ap.add_argument("--pfc-kappa", type=float, default=2.5, help="sionne bond stiffness ratio kappa (default 2.5)")
    ap.add_argument("--pfc-tensile", type=float, default=1e3, help="sionne bond tensile strength, Pa (default 1e3)")
    ap.add_argument("--pfc-cohesion", type=float, default=1e3, help="sionne bond cohesion, Pa (default 1e3)")
    a = ap.parse_args()
    pfc = pfc_to_yade(a.pfc_modulus, a.pfc_kappa, a.pfc_tensile, a.pfc_cohesion)
    if shutil.which(a.yade) is None:
        sys.exit("yade not found (apt-get install -y yade)")
    results = {}
    rows = []
    with tempfile.TemporaryDirectory(prefix="sionne-yade-") as wd:
        for name, script, params in runs(pfc):
            if a.only and name not in a.only:
                continue
            r = run(a.yade, script, params, wd, a.timeout)
            results[name] = r
            rows += summary(name, r)
    w = max(len(r[0]) for r in rows)
    q = max(len(r[1]) for r in rows)
    print("%-*s  %-*s  %15s  %15s  %10s" % (w, "case", q, "quantity", "YADE", "closed form", "rel. err"))
    for n, what, meas, cf, err in rows:
        print("%-*s  %-*s  %15.9g  %15.9g  %10.2e" % (w, n, q, what, meas, cf, err))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
