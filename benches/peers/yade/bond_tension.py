# Case 1: two bonded spheres pulled apart in the normal direction until the bond breaks.
# Run: yade -n -x bond_tension.py      (YADE 2023.02a, python3)
# Parameters: edit P below, or pass a JSON object in the env var YADE_BENCH_PARAMS
# (e.g. YADE_BENCH_PARAMS='{"normalCohesion": 2e4}'). Results: one line "RESULT {json}" on
# stdout, and the same JSON written to the file named by the env var YADE_BENCH_JSON if set.
import json, math, os

import inspect, sys
# This folder, found from the code's own file name (yade -x runs the script via exec).
sys.path.insert(0, os.path.dirname(os.path.abspath(inspect.getsourcefile(lambda: 0))))
from common import cohesive_material, load_params  # noqa: E402

P = load_params(dict(
    R=0.04,                 # sphere radius [m] (both spheres)
    density=500.0,          # [kg/m3]
    young=1e5,              # CohFrictMat.young [Pa]
    poisson=0.25,           # CohFrictMat.poisson = ks/kn
    frictionAngle=0.0,      # [rad]; enters the shear strength only
    normalCohesion=1e3,     # CohFrictMat.normalCohesion [Pa]; a_n = normalCohesion*min(R1,R2)^2
    shearCohesion=1e3,      # CohFrictMat.shearCohesion [Pa]
    momentRotationLaw=True,
    alphaKr=2.0, alphaKtw=2.0,
    v_pull=1e-3,            # imposed separation velocity of sphere 2 [m/s]; sphere 1 is fixed
    dt=1e-4,                # time step [s]
    bond="now",             # "now": spheres start touching, Ip2.setCohesionNow at step 1;
                            # "touch": sphere 2 starts at a gap and approaches at -v_pull,
                            #          Ip2.setCohesionOnNewContacts bonds at first touch,
                            #          then the velocity is reversed
    gap0=1e-5,              # initial gap for bond="touch" [m]
    max_time=10.0,          # give up after this simulated time [s]
))

from yade import *  # noqa: E402,F401,F403  (yade -x already provides these)

R = P["R"]
mat = cohesive_material(P)
x2 = 2 * R + (P["gap0"] if P["bond"] == "touch" else 0.0)
b1 = O.bodies.append(sphere((0, 0, 0), R, material=mat, fixed=True))
b2 = O.bodies.append(sphere((x2, 0, 0), R, material=mat, fixed=True))  # kinematic: velocity imposed
v0 = -P["v_pull"] if P["bond"] == "touch" else P["v_pull"]
O.bodies[b2].state.vel = Vector3(v0, 0, 0)

ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=(P["bond"] == "now"),
                                               setCohesionOnNewContacts=(P["bond"] == "touch"))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [ip2],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True)]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
]
O.dt = P["dt"]

phys0 = None
un0 = None
last = None          # (time, un, Fn) at the last step the bond carried load
t_formed = None
nsteps_max = int(P["max_time"] / P["dt"])
for k in range(nsteps_max):
    O.step()
    I = O.interactions[b1, b2] if O.interactions.has(b1, b2) else None
    if I is not None and I.isReal:
        if phys0 is None:
            phys0 = I.phys
            un0 = I.geom.penetrationDepth
            t_formed = O.time
            if P["bond"] == "touch":
                O.bodies[b2].state.vel = Vector3(P["v_pull"], 0, 0)
        Fn = I.phys.normalForce.dot(I.geom.normal)   # compression positive (YADE convention)
        last = (O.time, I.geom.penetrationDepth, Fn)
    elif phys0 is not None:
        break

d_break = (O.bodies[b2].state.pos - O.bodies[b1].state.pos).norm() - 2 * R  # gap at the step the bond broke
kn, ks = phys0.kn, phys0.ks
a_n = phys0.normalAdhesion
res = dict(
    case="tension",
    params=P,
    yade=dict(kn=kn, ks=ks, kr=phys0.kr, ktw=phys0.ktw, normalAdhesion=a_n, shearAdhesion=phys0.shearAdhesion),
    bond_formed_at_t=t_formed, un_at_bond=un0,
    measured=dict(
        F_rupture=-last[2],                        # max tensile force carried (last step before break)
        sep_rupture=-last[1],                      # separation (= -penetrationDepth) at that step
        sep_at_break_step=d_break,                 # separation at the step the interaction was erased
        t_rupture=last[0]),
    closed_form=dict(
        F_rupture=P["normalCohesion"] * R ** 2,    # a_n = Cn * min(R1,R2)^2
        kn=2 * P["young"] * R * R / (R + R),       # 2 E1 R1 E2 R2 / (E1 R1 + E2 R2)
        sep_rupture=P["normalCohesion"] * R ** 2 / kn + (un0 if P["bond"] == "touch" else 0.0)),
)
res["rel_err_F"] = res["measured"]["F_rupture"] / res["closed_form"]["F_rupture"] - 1
res["rel_err_sep"] = res["measured"]["sep_rupture"] / res["closed_form"]["sep_rupture"] - 1
res["resolution_F"] = kn * P["v_pull"] * P["dt"]   # force increment per step: the break is detected to within this
out = json.dumps(res, sort_keys=True)
print("RESULT " + out)
if os.environ.get("YADE_BENCH_JSON"):
    with open(os.environ["YADE_BENCH_JSON"], "w") as f:
        f.write(out + "\n")
