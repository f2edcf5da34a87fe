"""Is the seed's four-point beam loaded slowly enough?  The honest prediction's beam (a seed
specimen from data/seed/flexure_tests.csv, 10 mm spheres, the calibration's parameters, four-point
on rollers as the pipeline's ``prediction`` rule) at fractions of the default crosshead speed
(dem.experiments.flexure.auto_rate_mm_per_s), for packing seeds 1..N.  Prints one JSON line per
run: R (ASTM C78), failure mode, steps.  A numerical check of the loading rate: nothing fitted.

Run: PYTHONPATH=$PWD python benchmarks/bench_seed_rate.py --material results/calibration/uniform.h5
     [--code L1] [--seeds 3] [--rates 1,0.5,0.25] [--threads 1]
"""
import argparse
import csv
import json

from dem.calibration.material import read_calibration
from dem.experiments import flexure
from dem.geometry.packing import Box, pack
from dem.geometry.sizes import UniformSizes

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--material", default="results/calibration/uniform.h5")
ap.add_argument("--code", default="L1")
ap.add_argument("--seeds", type=int, default=3)
ap.add_argument("--rates", default="1,0.5,0.25")
ap.add_argument("--threads", type=int, default=1)
a = ap.parse_args()
p = read_calibration(a.material)["params"]
with open("data/seed/flexure_tests.csv") as fh:
    sp = {r["code"]: r for r in csv.DictReader(fh)}[a.code]
box = Box(float(sp["length_mm"]) * 1e-3, float(sp["width_mm"]) * 1e-3, float(sp["height_mm"]) * 1e-3)
for s in range(1, a.seeds + 1):
    pk = pack(box, UniformSizes(diameter=10e-3), seed=s)
    for f in (float(x) for x in a.rates.split(",")):
        cfg = flexure.FlexureConfig(span_mm=float(sp["span_mm"]), threads=a.threads, rate_factor=f)
        res = flexure.run_flexure(pk.positions, pk.radii, p, cfg, box=pk.shape.bounds(), progress=False)
        sm = res.summary()
        print(json.dumps(dict(code=a.code, seed=s, rate_factor=f, R_MPa=sm["flexural_strength_MPa"],
                              mode=sm["failure_mode"], steps=res.steps)), flush=True)
