# Case 2: two bonded spheres sheared (tangential relative velocity imposed) until the bond breaks.
# Run: yade -n -x bond_shear.py      (YADE 2023.02a, python3)
# Parameters: edit P below, or pass a JSON object in the env var YADE_BENCH_PARAMS.
# Results: one line "RESULT {json}" on stdout, and the same JSON written to the file named by
# the env var YADE_BENCH_JSON if set.
import json, math, os

import inspect, sys
# This folder, found from the code's own file name (yade -x runs the script via exec).
sys.path.insert(0, os.path.dirname(os.path.abspath(inspect.getsourcefile(lambda: 0))))
from common import cohesive_material, load_params  # noqa: E402

P = load_params(dict(
    R=0.04, density=500.0, young=1e5, poisson=0.25,
    frictionAngle=0.0,      # [rad]; YADE's shear strength is a_s + Fn*tan(phi) (Fn compression > 0)
    normalCohesion=1e3,     # [Pa]; a_n = Cn*min(R)^2
    shearCohesion=1e3,      # [Pa]; a_s = Cs*min(R)^2
    momentRotationLaw=True, alphaKr=2.0, alphaKtw=2.0,
    v_shear=1e-3,           # imposed tangential (y) velocity of sphere 2 [m/s]; sphere 1 fixed
    dt=1e-4,
    keep_distance=False,    # True: sphere 2 moves on a circle around sphere 1 (centre distance 2R
                            # kept, no normal force); False: straight line along y (the centre
                            # distance grows as sqrt(4R^2+u^2): a small tension appears)
    max_time=20.0,
))

from yade import *  # noqa: E402,F401,F403

R = P["R"]
mat = cohesive_material(P)
b1 = O.bodies.append(sphere((0, 0, 0), R, material=mat, fixed=True))
b2 = O.bodies.append(sphere((2 * R, 0, 0), R, material=mat, fixed=True))  # kinematic
O.bodies[b2].state.vel = Vector3(0, P["v_shear"], 0)

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True)],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True)]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
]
O.dt = P["dt"]

phys0 = None
last = None
s_arc = 0.0
for k in range(int(P["max_time"] / P["dt"])):
    if P["keep_distance"]:
        # velocity tangent to the circle of radius 2R around sphere 1, magnitude v_shear
        p = O.bodies[b2].state.pos
        n = p / p.norm()
        t = Vector3(-n[1], n[0], 0)
        # one step along the chord keeps |p| = 2R to second order; correct the radius exactly
        O.bodies[b2].state.pos = n * (2 * R)
        O.bodies[b2].state.vel = t * P["v_shear"]
    O.step()
    s_arc += P["v_shear"] * P["dt"]
    I = O.interactions[b1, b2] if O.interactions.has(b1, b2) else None
    if I is not None and I.isReal:
        if phys0 is None:
            phys0 = I.phys
        ph = I.phys
        if ph.cohesionBroken:      # broke this step (shear): the interaction lingers one step as frictional
            break
        pos2 = O.bodies[b2].state.pos
        last = dict(t=O.time, Fs=ph.shearForce.norm(), Fn=ph.normalForce.dot(I.geom.normal),
                    un=I.geom.penetrationDepth, uy=pos2[1], arc=s_arc)
    elif phys0 is not None:
        break

ks = phys0.ks
a_s = phys0.shearAdhesion
tanphi = math.tan(P["frictionAngle"])
res = dict(
    case="shear", params=P,
    yade=dict(kn=phys0.kn, ks=ks, kr=phys0.kr, ktw=phys0.ktw, normalAdhesion=phys0.normalAdhesion, shearAdhesion=a_s),
    measured=dict(Fs_rupture=last["Fs"], Fn_at_rupture=last["Fn"], un_at_rupture=last["un"],
                  tangential_disp_at_rupture=(last["arc"] if P["keep_distance"] else last["uy"]),
                  t_rupture=last["t"]),
    closed_form=dict(
        Fs_rupture=P["shearCohesion"] * R ** 2 + last["Fn"] * tanphi,   # a_s + Fn tan(phi), with the measured Fn
        ks=P["poisson"] * 2 * P["young"] * R * R / (R + R),
        tangential_disp_at_rupture=(P["shearCohesion"] * R ** 2 + last["Fn"] * tanphi) / ks),
)
res["rel_err_Fs"] = res["measured"]["Fs_rupture"] / res["closed_form"]["Fs_rupture"] - 1
res["rel_err_disp"] = res["measured"]["tangential_disp_at_rupture"] / res["closed_form"]["tangential_disp_at_rupture"] - 1
res["resolution_F"] = ks * P["v_shear"] * P["dt"]
out = json.dumps(res, sort_keys=True)
print("RESULT " + out)
if os.environ.get("YADE_BENCH_JSON"):
    with open(os.environ["YADE_BENCH_JSON"], "w") as f:
        f.write(out + "\n")
