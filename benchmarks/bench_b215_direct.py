"""The blind D = 215 mm Hoover beam with the direct tension target (dem.calibration.predict.
match_direct_tension), the softening calibrated on the B93 record's curve (--calibrate-on), and
B93 run with the same parameters for the size-effect ratio sigmaN(215)/sigmaN(93).  One packing
seed each, one thread.  Prints JSON.  Nothing of a D = 215 mm curve is read (this repository has
none).

With ``--softening-law mc2010`` the bonds soften on fib MC2010's bilinear curve (as ``dem predict
--softening-law mc2010``), from the direct tension test on.

Run: PYTHONPATH=$PWD python benchmarks/bench_b215_direct.py [--material results/calibration/uniform.h5]
     [--softening-law exponential|mc2010]
"""
import argparse
import json
import sys
import time
from dataclasses import replace

from dem.calibration.material import read_calibration
from dem.calibration.predict import (calibrate_for, match_direct_tension, material_params, particle_mm,
                                     record_beam, simulate_record)
from dem.experiments import analysis
from dem.lab.records import load_record
t0 = time.perf_counter()
log = lambda m: print(m, file=sys.stderr, flush=True)
ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--material", default="results/calibration/uniform.h5")
ap.add_argument("--threads", type=int, default=1)
ap.add_argument("--softening-law", choices=["exponential", "mc2010"], default="exponential")
a = ap.parse_args()
cal = read_calibration(a.material)
b215 = load_record("data/blind/hoover_b215", require_curve=False)
b93 = load_record("data/records/hoover_b93")
d = particle_mm(b215)
p, info = material_params(b215, cal)
p = replace(p, softening=a.softening_law)
p, ten = match_direct_tension(b215, p, d, threads=a.threads, log=log)
p, soft = calibrate_for(b215, p, d, calibrate_on=[b93], threads=a.threads, log=log)
out = dict(tensile=ten, softening=soft, rel_ductility=p.rel_ductility, softening_law=p.softening)
for name, rec, end in (("b93", b93, None), ("b215", b215, 0.3)):
    r = simulate_record(rec, p, d, seeds=(1,), end_mm=end, threads=a.threads, log=log)[0]
    bm = record_beam(rec)
    sn = analysis.flexural_strength(r.peak_load_N, bm.span_mm * 1e-3, bm.width_mm * 1e-3, bm.depth_mm * 1e-3,
                                    bm.load_span_mm * 1e-3).strength_Pa / 1e6
    out[name] = dict(peak_load_N=r.peak_load_N, sigmaN_MPa=sn, mode=r.validity.mode, steps=r.steps,
                     n_spheres=r.n_spheres, wall_s=r.wall_s)
out["ratio"] = out["b215"]["sigmaN_MPa"] / out["b93"]["sigmaN_MPa"]
out["wall_s"] = time.perf_counter() - t0
print(json.dumps(out, indent=1, default=str))
