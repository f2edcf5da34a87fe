"""Full calibration of the default uniform 10 mm model to the seed targets (data/seed/material.yaml).

Prints the DEM runs spent (calibration + seed scatter), achieved vs targets, the calibrated
parameters, their uncertainty from the packing seeds, and the wall time.
Reference: GrainLearning-style sequential Monte Carlo, about 80 runs for 3 parameters (issue 6);
goal <= 20 runs within 2 %.

Run: python benchmarks/bench_calibration.py [--seeds 1 2 3] [--out results/calibration.h5] [--json]
"""
import argparse
import json
import sys
import time

from dem import calibration

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--targets", default="data/seed/material.yaml")
ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
ap.add_argument("--out", default="/tmp/bench_calibration.h5")
ap.add_argument("--json", action="store_true")
ap.add_argument("--threads", type=int, default=None)
ap.add_argument("--platens", choices=["fixed", "free"], default="fixed",
                help="uniaxial platens: fixed (no slip, steel bearing blocks; default) or free (frictionless, YADE)")
a = ap.parse_args()
t0 = time.perf_counter()
log = None if a.json else (lambda r: print("  run %(run)2d %(test)-11s steps %(steps)6d  %(wall_s)5.1f s" % r,
                                         {k: round(v, 5) if isinstance(v, float) else v for k, v in r.items()
                                          if k in ("ktkn", "tan_phi", "nu", "E", "fc", "ft_split", "error")}, flush=True))
res = calibration.run_stage(a.out, a.targets, seeds=a.seeds, run_kw=dict(threads=a.threads), log=log, platens=a.platens)
wall = time.perf_counter() - t0
t = calibration.targets_from_yaml(a.targets)
sc = res["scatter"]
out = dict(runs_calibration=res["runs"], runs_uncertainty=sc.get("runs", 0), converged=res["converged"],
           wall_s=wall, achieved=res["achieved"], rel_error=res["rel_error"], targets=t.as_dict(),
           cpm_params=res["params"].as_dict(), slopes=res["slopes"], note=res.get("note", ""), per_seed=sc.get("per_seed"),
           macro_cv=sc.get("macro_cv"), param_rel_sd=sc.get("param_rel_sd"), reference_runs_smc=80)
if a.json:
    json.dump(out, sys.stdout, indent=1)
    print()
else:
    print(f"runs spent: {res['runs']} (calibration, goal <= 20; SMC reference ~80) + {out['runs_uncertainty']} (seed scatter)")
    for k in ("E", "nu", "fc", "ft_split"):
        print(f"  {k:9s} target {getattr(t, k):.5g}  achieved {res['achieved'][k]:.5g}  error {100 * res['rel_error'][k]:+.2f} %")
    print("calibrated:", json.dumps(res["params"].as_dict()))
    print("per seed:", json.dumps(sc.get("per_seed")))
    print("macro CV:", json.dumps(sc.get("macro_cv")), " param rel sd:", json.dumps(sc.get("param_rel_sd")))
    if res.get("note"):
        print("note:", res["note"])
    print(f"wall time {wall:.1f} s")
