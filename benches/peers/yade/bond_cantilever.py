# Case 4: cantilever made of a straight chain of bonded spheres. Sphere 0 is clamped
# (all six DOFs blocked), a constant transverse force F acts on the last sphere; Cundall's
# non-viscous damping in NewtonIntegrator lets the chain settle; the static tip deflection is
# compared with
#   - the exact static solution of YADE's discrete chain (bending springs kr, shear springs ks):
#       delta = N F/ks + F R^2 N (4N^2-1)/(3 kr),     theta_tip = F R N^2/kr
#   - Euler-Bernoulli  delta = F L^3/(3 EI)  with L = 2 N R and EI = kr * 2R
#   - Timoshenko       delta = F L^3/(3 EI) + F L/GA  with GA = ks * 2R
# where N = number of bonds (spheres - 1), all spheres of radius R.
# Run: yade -n -x bond_cantilever.py      (YADE 2023.02a, python3)
# Parameters: edit P below, or pass a JSON object in the env var YADE_BENCH_PARAMS.
# Results: one line "RESULT {json}" on stdout, and the same JSON written to the file named by
# the env var YADE_BENCH_JSON if set.
import json, math, os

import inspect, sys
# This folder, found from the code's own file name (yade -x runs the script via exec).
sys.path.insert(0, os.path.dirname(os.path.abspath(inspect.getsourcefile(lambda: 0))))
from common import cohesive_material, load_params  # noqa: E402

P = load_params(dict(
    R=0.04, density=500.0, young=1e5, poisson=0.25, frictionAngle=0.0,
    normalCohesion=1e6, shearCohesion=1e6,   # strong enough never to break here
    alphaKr=2.0, alphaKtw=2.0,
    n_spheres=10,
    F=2e-3,                  # tip force along +y [N]
    damping=0.4,             # NewtonIntegrator.damping (Cundall non-viscous)
    dt_factor=0.2,           # dt = dt_factor * PWaveTimeStep()
    useIncrementalForm=True, # Law2 moment formulation (False: total form from relative orientation)
    max_time=60.0,           # simulated-time cap [s]
    tol=1e-7,                # stop when unbalancedForce() < tol and the tip speed is tiny
))

from yade import *  # noqa: E402,F401,F403
from yade import utils  # noqa: E402

R = P["R"]
n = int(P["n_spheres"])
N = n - 1
mat = cohesive_material(P, moment_rotation_law=True)
ids = [O.bodies.append(sphere((2 * R * i, 0, 0), R, material=mat)) for i in range(n)]
O.bodies[ids[0]].state.blockedDOFs = "xyzXYZ"
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=1.01, label="bo1")]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.01, label="ig2")], [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True)],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=P["useIncrementalForm"])]),
    NewtonIntegrator(damping=P["damping"], gravity=(0, 0, 0)),
]
O.dt = P["dt_factor"] * utils.PWaveTimeStep()
# 2*R*i is not exact in floating point: neighbours may be 1e-17 m apart. Detect with a 1 %
# enlargement on the first step (the usual YADE idiom), then return to exact contact detection;
# existing bonds persist while they are cohesive.
O.step()   # bonds form between touching neighbours
bo1.aabbEnlargeFactor = 1.0
ig2.interactionDetectionFactor = 1.0
assert len([i for i in O.interactions if i.isReal]) == N, "expected one bond per neighbour pair"
ph = O.interactions[ids[0], ids[1]].phys
kn, ks, kr, ktw = ph.kn, ph.ks, ph.kr, ph.ktw
O.forces.setPermF(ids[-1], Vector3(0, P["F"], 0))

nmax = int(P["max_time"] / O.dt)
chunk = 1000
steps = 0
while steps < nmax:
    O.run(chunk, True)
    steps += chunk
    if utils.unbalancedForce() < P["tol"] and O.bodies[ids[-1]].state.vel.norm() < 1e-9:
        break

tip = O.bodies[ids[-1]].state
delta = tip.pos[1]
theta = tip.rot()[2] if hasattr(tip, "rot") else None
F = P["F"]
L = 2 * N * R
EI = kr * 2 * R
GA = ks * 2 * R
d_discrete = N * F / ks + F * R ** 2 * N * (4 * N ** 2 - 1) / (3 * kr)
d_eb = F * L ** 3 / (3 * EI)
d_timo = d_eb + F * L / GA
res = dict(
    case="cantilever", params=P,
    yade=dict(kn=kn, ks=ks, kr=kr, ktw=ktw, dt=O.dt, mass=tip.mass, inertia=tip.inertia[0]),
    settled=dict(time=O.time, steps=steps, unbalancedForce=utils.unbalancedForce(), tip_speed=tip.vel.norm()),
    measured=dict(tip_deflection=delta, tip_rotation=theta, tip_axial_disp=tip.pos[0] - 2 * R * N,
                  profile_y=[O.bodies[i].state.pos[1] for i in ids]),
    closed_form=dict(L=L, EI_eff=EI, GA_eff=GA,
                     tip_deflection_discrete=d_discrete, tip_deflection_euler_bernoulli=d_eb,
                     tip_deflection_timoshenko=d_timo, tip_rotation_discrete=F * R * N ** 2 / kr,
                     tip_rotation_euler_bernoulli=F * L ** 2 / (2 * EI)),
)
res["rel_err_vs_discrete"] = delta / d_discrete - 1
res["rel_err_vs_euler_bernoulli"] = delta / d_eb - 1
res["rel_err_vs_timoshenko"] = delta / d_timo - 1
if theta is not None:
    res["rel_err_rotation_vs_discrete"] = theta / (F * R * N ** 2 / kr) - 1
out = json.dumps(res, sort_keys=True)
print("RESULT " + out)
if os.environ.get("YADE_BENCH_JSON"):
    with open(os.environ["YADE_BENCH_JSON"], "w") as f:
        f.write(out + "\n")
