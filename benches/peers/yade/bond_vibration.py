# Case 3: axial vibration of a bonded pair of free spheres after a small initial stretch
# (no damping, no gravity). Compares the measured frequency with sqrt(kn/m_c)/(2 pi),
# m_c = m1 m2/(m1+m2), and with the leapfrog-discrete frequency (2/dt) asin(omega dt/2)/(2 pi).
# Run: yade -n -x bond_vibration.py      (YADE 2023.02a, python3)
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
    normalCohesion=1e3, shearCohesion=1e3,   # a_n = 1.6 N here; the stretch force kn*s0 must stay below it
    momentRotationLaw=True, alphaKr=2.0, alphaKtw=2.0,
    s0=1e-4,                # initial stretch (gap) [m], split symmetrically between the two spheres
    dt=1e-5,
    periods=20,             # simulated length, in theoretical periods
))

from yade import *  # noqa: E402,F401,F403

R = P["R"]
mat = cohesive_material(P)
b1 = O.bodies.append(sphere((0, 0, 0), R, material=mat))
b2 = O.bodies.append(sphere((2 * R, 0, 0), R, material=mat))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True)],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True)]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
]
O.dt = P["dt"]
O.step()   # bond forms touching, stress-free (penetration 0)
I = O.interactions[b1, b2]
kn = I.phys.kn
# impose the stretch after the bond exists; velocities zero
O.bodies[b1].state.pos = Vector3(-P["s0"] / 2, 0, 0)
O.bodies[b2].state.pos = Vector3(2 * R + P["s0"] / 2, 0, 0)
for b in (b1, b2):
    O.bodies[b].state.vel = Vector3(0, 0, 0)

m1, m2 = O.bodies[b1].state.mass, O.bodies[b2].state.mass
mc = m1 * m2 / (m1 + m2)
omega = math.sqrt(kn / mc)
f_th = omega / (2 * math.pi)
f_leap = 2 / P["dt"] * math.asin(omega * P["dt"] / 2) / (2 * math.pi)
nsteps = int(P["periods"] / f_th / P["dt"])
t0 = O.time
gaps, times = [], []
Fmax = 0.0
for k in range(nsteps):
    O.step()
    g = (O.bodies[b2].state.pos - O.bodies[b1].state.pos).norm() - 2 * R   # separation, tension > 0
    gaps.append(g)
    times.append(O.time)
    if O.interactions.has(b1, b2):
        Fmax = max(Fmax, -O.interactions[b1, b2].phys.normalForce.dot(O.interactions[b1, b2].geom.normal))
# zero crossings of the separation (linear interpolation): up = into tension, down = into compression
cross, down = [], []
for k in range(1, len(gaps)):
    if (gaps[k - 1] < 0 <= gaps[k]) or (gaps[k - 1] >= 0 > gaps[k]):
        a = gaps[k - 1] / (gaps[k - 1] - gaps[k])
        tc = times[k - 1] + a * (times[k] - times[k - 1])
        (cross if gaps[k] >= 0 else down).append(tc)
period = (cross[-1] - cross[0]) / (len(cross) - 1)
f_meas = 1 / period
# time spent in tension per cycle (up-crossing to the next down-crossing): the part of the cycle
# that a bond in parallel with a no-tension contact (sionne) must reproduce on its own
spans = [min(d for d in down if d > u) - u for u in cross if any(d > u for d in down)]
t_tension = sum(spans) / len(spans)
res = dict(
    case="vibration", params=P,
    yade=dict(kn=kn, ks=I.phys.ks, m1=m1, m2=m2, m_c=mc),
    measured=dict(frequency=f_meas, n_periods=len(cross) - 1, max_tension_force=Fmax,
                  tension_half_period=t_tension,
                  amplitude_max=max(gaps), amplitude_min=min(gaps)),
    closed_form=dict(frequency=f_th, frequency_leapfrog=f_leap, omega=omega, max_tension_force=kn * P["s0"],
                     tension_half_period=math.pi / omega,
                     amplitude=P["s0"]),
    still_bonded=O.interactions.has(b1, b2),
)
res["rel_err_f"] = f_meas / f_th - 1
res["rel_err_f_leapfrog"] = f_meas / f_leap - 1
out = json.dumps(res, sort_keys=True)
print("RESULT " + out)
if os.environ.get("YADE_BENCH_JSON"):
    with open(os.environ["YADE_BENCH_JSON"], "w") as f:
        f.write(out + "\n")
