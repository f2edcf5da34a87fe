"""The seed's beams (L1, L2) predicted again with the softening calibrated to fib MC2010's fracture
energy for fc = 25.13 MPa (G_F = 73·fcm^0.18, eq. 5.1-9), next to the uncalibrated prediction.

The uniform model of the pipeline: 10 mm spheres (the seed calibration's, data/seed/material.yaml
targets), each specimen's own beam (data/seed/flexure_tests.csv), four-point on rollers, span
450 mm, thirds, packing seeds 1..N as the pipeline's specimen_packing.  relDuctility is
calibrated by the virtual work-of-fracture test at the same sphere size
(dem.calibration.fracture.virtual_work_of_fracture).  Prints R = ASTM C78 per beam (mean ± s.d.
over the seeds whose beam broke by a flexural crack) against the lab's recomputed 5.70 and
6.04 MPa, with relDuctility 30 (YADE's, uncalibrated: --baseline) and calibrated.

With ``--tensile-target direct`` the calibration's stresses are first scaled (ε0 and sigma_t,
young fixed: exact) so that the model's direct tension test at 10 mm meets the calibration's
splitting target as an axial strength (fib MC2010 eq. 5.1-8, fctm = α_sp·fct,sp, α_sp = 1.0), as
``python -m dem predict --tensile-target direct`` does for a record
(dem.calibration.predict.scale_to_direct_tension); the softening is calibrated after that.
With ``--softening-law mc2010`` the bonds soften on fib MC2010's bilinear curve from the start
(as ``dem predict --softening-law mc2010``).

Run: python benchmarks/bench_seed_softening.py --material results/calibration/uniform.h5 [--seeds 3]
     [--baseline] [--tensile-target split|direct] [--softening-law exponential|mc2010] [--threads 2] [--json]
"""
import argparse
import csv
import json
import sys
import time
from dataclasses import replace

import numpy as np

from dem.calibration import fracture
from dem.calibration.material import read_calibration
from dem.experiments import flexure
from dem.geometry.packing import Box, pack
from dem.geometry.sizes import UniformSizes

#: the lab's flexural strengths recomputed from the printed loads (the audit: 14660·450/(105·105²),
#: 14800·450/(100·105²))
LAB_R_MPA = {"L1": 5.70, "L2": 6.04}
FC_MPA = 25.13  # data/seed/material.yaml

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--material", default="results/calibration/uniform.h5")
ap.add_argument("--seeds", type=int, default=3)
ap.add_argument("--threads", type=int, default=None)
ap.add_argument("--baseline", action="store_true", help="also run the beams with the calibration's relDuctility")
ap.add_argument("--tensile-target", choices=["split", "direct"], default="split",
                help="direct: scale the stresses so that the model's direct tension meets alpha_sp x ft_split first")
ap.add_argument("--softening-law", choices=["exponential", "mc2010"], default="exponential")
ap.add_argument("--json", action="store_true")
a = ap.parse_args()
t0 = time.perf_counter()
say = (lambda m: print(m, file=sys.stderr, flush=True))
cal = read_calibration(a.material)
base = replace(cal["params"], softening=a.softening_law)
d_mm = 10.0
tensile = dict(target=a.tensile_target)
if a.tensile_target == "direct":
    from dem.calibration.predict import scale_to_direct_tension
    from dem.model import concrete

    target = concrete.fct_from_splitting_MPa(cal["targets"].ft_split / 1e6) * 1e6
    base, tensile = scale_to_direct_tension(base, d_mm, target, "calibration ft_split (fib MC2010 eq. 5.1-8, alpha_sp 1)",
                                            threads=a.threads, log=say)
gf = fracture.mc2010_GF_N_per_m(FC_MPA)
pk = fracture.pack_beam(fracture.wof_beam(d_mm), d_mm, seed=1)
soft = fracture.calibrate_softening(
    lambda p: fracture.virtual_work_of_fracture(p, d_mm, packing=pk, threads=a.threads)[0].GF_N_per_m,
    base, gf, log=say)
with open("data/seed/flexure_tests.csv") as fh:
    specs = {r["code"]: r for r in csv.DictReader(fh)}
variants = {"calibrated": soft.params}
if a.baseline:
    variants = {"baseline": base, **variants}
out = dict(GF_target_N_per_m=gf, softening=soft.to_dict(), tensile=tensile, softening_law=a.softening_law, beams={})
for code, sp in specs.items():
    box = Box(float(sp["length_mm"]) * 1e-3, float(sp["width_mm"]) * 1e-3, float(sp["height_mm"]) * 1e-3)
    packs = [pack(box, UniformSizes(diameter=d_mm * 1e-3), seed=s) for s in range(1, a.seeds + 1)]
    row = {}
    for name, p in variants.items():
        Rs, modes = [], []
        for s, pkb in enumerate(packs, start=1):
            res = flexure.run_flexure(pkb.positions, pkb.radii, p,
                                      flexure.FlexureConfig(span_mm=float(sp["span_mm"]), threads=a.threads),
                                      box=pkb.shape.bounds(), progress=False)
            sm = res.summary()
            say(f"{code} {name} seed {s}: R {sm['flexural_strength_MPa']:.3f} MPa ({sm['failure_mode']}), "
                f"{res.steps} steps, {res.wall_s:.0f} s")
            modes.append(sm["failure_mode"])
            if sm["valid"]:
                Rs.append(sm["flexural_strength_MPa"])
        R = np.array(Rs)
        row[name] = dict(R_MPa=R.tolist(), modes=modes, mean=float(R.mean()) if R.size else None,
                         sd=float(R.std(ddof=1)) if R.size > 1 else None,
                         error_percent=100 * (R.mean() / LAB_R_MPA[code] - 1) if R.size else None)
    out["beams"][code] = dict(lab_R_MPa=LAB_R_MPA[code], **row)
out["wall_s"] = time.perf_counter() - t0
if a.json:
    json.dump(out, sys.stdout, indent=1)
    print()
else:
    print(f"relDuctility {soft.params.rel_ductility:.4g} for G_F {gf:.1f} N/m (virtual work of fracture "
          f"{soft.achieved:.1f} N/m, {soft.runs} runs)")
    for code, b in out["beams"].items():
        for name in variants:
            v = b[name]
            print(f"{code} {name:10s} R {v['mean']:.3f} ± {v['sd'] or 0:.3f} MPa vs {b['lab_R_MPa']:.2f}: "
                  f"{v['error_percent']:+.1f} %  ({len(v['R_MPa'])}/{a.seeds} valid)")
    print(f"wall {out['wall_s']:.0f} s")
