# Shared pieces of the YADE bond cases: parameter overrides and the cohesive material.
import json
import os


def load_params(defaults):
    """The case's defaults, overridden by the JSON object in YADE_BENCH_PARAMS."""
    params = dict(defaults)
    params.update(json.loads(os.environ.get("YADE_BENCH_PARAMS", "{}")))
    return params


def cohesive_material(P, moment_rotation_law=None):
    """A fragile, cohesive CohFrictMat from the case parameters; returns its id."""
    from yade import O, CohFrictMat
    law = P["momentRotationLaw"] if moment_rotation_law is None else moment_rotation_law
    return O.materials.append(CohFrictMat(
        young=P["young"], poisson=P["poisson"], density=P["density"], frictionAngle=P["frictionAngle"],
        normalCohesion=P["normalCohesion"], shearCohesion=P["shearCohesion"], isCohesive=True,
        fragile=True, momentRotationLaw=law, alphaKr=P["alphaKr"], alphaKtw=P["alphaKtw"]))
