"""Is the B93 prediction quasi-static?  The B93 beam of one packing seed, with the parameters a
``python -m dem predict data/records/hoover_b93 --json`` run ended with (its ``cpm_params``), at
crosshead speeds that are fractions of the default (dem.experiments.flexure.auto_rate_mm_per_s of
the B93 beam's geometry; before 2026-12-22 the default ignored the geometry and was 1/0.383 times
faster for this notched centre-loaded beam, so the README's earlier x0.25 is x0.65 of today's).
Prints, per rate, the peak, the steps and the load at a few net mid-span deflections.  A
numerical check of the loading rate: nothing here is fitted.

Run: PYTHONPATH=$PWD python benchmarks/bench_b93_rate.py PREDICT.json [--softening-law mc2010]
     [--rates 1,0.5,0.25] [--seed 1] [--threads 1]
"""
import argparse
import json
import time

import numpy as np

from dem.calibration import fracture
from dem.calibration.predict import end_deflection_mm, particle_mm, record_beam
from dem.experiments.flexure import auto_rate_mm_per_s
from dem.lab.records import load_record
from dem.model.cpm import CpmParams

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("predict_json", help="a dem predict --json output of the B93 record (its cpm_params are used)")
ap.add_argument("--softening-law", choices=["exponential", "mc2010"], default=None,
                help="override the JSON's softening law (a JSON written before the field existed has none)")
ap.add_argument("--rates", default="1,0.5", help="fractions of the default crosshead speed")
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--threads", type=int, default=1)
a = ap.parse_args()
d = json.load(open(a.predict_json))
kw = dict(d["cpm_params"])
if a.softening_law:
    kw["softening"] = a.softening_law
p = CpmParams(**kw)
rec = load_record("data/records/hoover_b93")
beam, dmm, end = record_beam(rec), particle_mm(rec), end_deflection_mm(rec)
pk = fracture.pack_beam(beam, dmm, seed=a.seed)
r0 = auto_rate_mm_per_s(p, beam.span_mm, beam.load_span_mm, beam.depth_mm, beam.notch_depth_mm)
out = dict(seed=a.seed, softening=p.softening, default_rate_mm_per_s=r0, runs={})
for f in (float(x) for x in a.rates.split(",")):
    t0 = time.perf_counter()
    res = fracture.run_beam(p, beam, dmm, end, packing=pk, threads=a.threads, rate_mm_per_s=r0 * f)
    c = res.curve
    dd, load = np.asarray(c["deflection_m"]) * 1e3, np.asarray(c["load_N"])
    out["runs"][f] = dict(peak_load_N=res.peak_load_N, steps=res.steps, mode=res.validity.mode,
                          load_at_mm={x: float(np.interp(x, dd, load)) for x in (0.03, 0.06, 0.08, 0.1, 0.15, 0.2)},
                          wall_s=time.perf_counter() - t0)
    print(json.dumps({f: out["runs"][f]}), flush=True)
