"""The Hoover et al. (2013) notched beams: B93 predicted from its stated fc, E and G_F, and the
D = 215 mm beam of the same batch predicted blind with the softening calibrated on B93's curve.

Data: data/records/hoover_b93 (mean curve and its min/max envelope; Hoover, Bažant, Vorel,
Wendner, Hubler, Eng. Fract. Mech. 114 (2013) 92–103, doi:10.1016/j.engfracmech.2013.08.007;
Wendner et al., Mater. Struct. 48 (2015) 3603–3626, doi:10.1617/s11527-014-0426-0).

Prints, for B93: peak, load at 0.1 mm deflection, work under the curve to the record's last
deflection, each against the mean curve (the issue's goals: 5 %, 20 %, 15 %) and whether the peak
is inside the envelope; with --b215: the blind D = 215 mm peak and nominal strength, the ratio
σN(215)/σN(93) (predicted/predicted and predicted/measured B93) against the test's 0.826 quoted in
the issue; the D = 215 mm curve itself is held out (its peak comparison needs it).

Run: python benchmarks/bench_hoover.py [--material results/calibration/uniform.h5] [--seeds 1]
     [--b215] [--json]
"""
import argparse
import json
import sys
import time

import numpy as np

from dem.calibration.material import read_calibration
from dem.calibration.predict import predict
from dem.lab.records import load_record

#: σN(215)/σN(93) of the test, as quoted in the issue's anchors (the curves are held out)
TEST_SIZE_RATIO = 0.826

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--material", default="results/calibration/uniform.h5")
ap.add_argument("--seeds", type=int, default=1)
ap.add_argument("--threads", type=int, default=None)
ap.add_argument("--b215", action="store_true", help="also the blind D = 215 mm prediction (--calibrate-on B93)")
ap.add_argument("--only-b215", action="store_true", help="only the D = 215 mm prediction")
ap.add_argument("--json", action="store_true")
a = ap.parse_args()
t0 = time.perf_counter()
cal = read_calibration(a.material)
b93 = load_record("data/records/hoover_b93")
seeds = tuple(range(1, a.seeds + 1))
say = (lambda m: print(m, file=sys.stderr, flush=True))
out = {}
env = {n: np.loadtxt(f"data/records/hoover_b93/envelope_{n}.csv", delimiter=",", skiprows=1) for n in ("min", "max")}
sn93_test = b93.peak_stress_MPa
if not a.only_b215:
    r = predict(b93, cal, seeds=seeds, threads=a.threads, log=say)
    lo, hi = float(env["min"][:, 1].max()), float(env["max"][:, 1].max())
    out["b93"] = dict(
        peak_N=r["peak_load_N"], peak_sd_N=r["peak_load_sd_N"], record_peak_N=r["record_peak_load_N"],
        peak_error_percent=r["peak_error_percent"], envelope_peak_N=[lo, hi],
        inside_envelope=bool(lo <= r["peak_load_N"] <= hi),
        load_at_0p1mm_N=r["load_at_0p1mm_N"], record_load_at_0p1mm_N=r["record_load_at_0p1mm_N"],
        load_at_0p1mm_error_percent=r["load_at_0p1mm_error_percent"],
        work_J=r["work_J"], record_work_J=r["record_work_J"], work_error_percent=r["work_error_percent"],
        rmse_N=r["rmse_N"], nominal_strength_MPa=r["nominal_strength_MPa"], GF_DEM_N_per_m=r["work_of_fracture_N_per_m"],
        rel_ductility=r["rel_ductility"], softening=r["softening"], material=r["material"],
        n_spheres=r["n_spheres"], steps=r["steps"], run_wall_s=r["run_wall_s"], wall_s=r["wall_s"],
        goals=dict(peak_within_5=abs(r["peak_error_percent"]) <= 5, load_0p1_within_20=abs(r["load_at_0p1mm_error_percent"]) <= 20,
                   work_within_15=abs(r["work_error_percent"]) <= 15))
if a.b215 or a.only_b215:
    b215 = load_record("data/blind/hoover_b215", require_curve=False)
    r2 = predict(b215, cal, calibrate_on=[b93], seeds=seeds, threads=a.threads, log=say)
    o = dict(peak_N=r2["peak_load_N"], peak_sd_N=r2["peak_load_sd_N"], nominal_strength_MPa=r2["nominal_strength_MPa"],
             rel_ductility=r2["rel_ductility"], softening=r2["softening"], n_spheres=r2["n_spheres"],
             steps=r2["steps"], run_wall_s=r2["run_wall_s"], wall_s=r2["wall_s"],
             ratio_to_measured_b93=r2["nominal_strength_MPa"] / sn93_test, test_ratio=TEST_SIZE_RATIO,
             note="the D = 215 mm curve is held out: its peak comparison needs it")
    if "b93" in out:
        o["ratio_predicted"] = r2["nominal_strength_MPa"] / out["b93"]["nominal_strength_MPa"]
    out["b215"] = o
out["wall_s"] = time.perf_counter() - t0
if a.json:
    json.dump(out, sys.stdout, indent=1, default=float)
    print(flush=True)
else:
    if "b93" in out:
        b = out["b93"]
        print(f"B93 peak {b['peak_N']:.0f} N (sd {b['peak_sd_N']:.0f}) vs mean curve {b['record_peak_N']:.0f} N: "
              f"{b['peak_error_percent']:+.1f} % (goal 5 %); envelope {b['envelope_peak_N'][0]:.0f}-"
              f"{b['envelope_peak_N'][1]:.0f} N: {'inside' if b['inside_envelope'] else 'OUTSIDE'}")
        print(f"B93 load at 0.1 mm {b['load_at_0p1mm_N']:.0f} N vs {b['record_load_at_0p1mm_N']:.0f} N: "
              f"{b['load_at_0p1mm_error_percent']:+.1f} % (goal 20 %)")
        print(f"B93 work to {b93.curve.deflection_mm.max():.3f} mm {b['work_J'] * 1e3:.1f} mJ vs {b['record_work_J'] * 1e3:.1f} mJ: "
              f"{b['work_error_percent']:+.1f} % (goal 15 %); rmse {b['rmse_N']:.0f} N; relDuctility {b['rel_ductility']:.3g}")
    if "b215" in out:
        b = out["b215"]
        print(f"B215 (blind) peak {b['peak_N']:.0f} N, sigma_N {b['nominal_strength_MPa']:.3f} MPa; sigma_N(215)/sigma_N(93) "
              f"{b.get('ratio_predicted', float('nan')):.3f} predicted/predicted, {b['ratio_to_measured_b93']:.3f} "
              f"predicted/measured B93; test {TEST_SIZE_RATIO}")
    print(f"wall {out['wall_s']:.0f} s", flush=True)
