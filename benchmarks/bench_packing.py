"""Packing benchmark: speed (10,000 and 100,000 spheres) and the beam's solid fractions.

Run on one core:  NUMBA_NUM_THREADS=1 python benchmarks/bench_packing.py [--quick] [--no-beam]

Speed cases: uniform 10 mm spheres, and the synthetic graded curve below (dmin 4.75 mm), at
the default target solid fractions in a box with the beam's proportions (535 : 105 : 105)
scaled to hold N spheres.  Targets (issue 3): 10,000
spheres < 10 s, 100,000 < 120 s.  The numba compile is done first and not timed.

Beam cases: the 535 × 105 × 105 mm beam with uniform 10 mm spheres (target >= 0.55) and
with the graded default (dmin 4.75 mm; target >= 0.60), from ``--gradation FILE.h5`` or
else a synthetic combined curve (ASTM C33 size No. 57 coarse and C33 fine aggregate
mid-band, mixed 1707 : 744 kg/m³).  Figures are printed with the ratio to the target.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time


from dem.geometry.packing import DEFAULT_SOLID_FRACTION, Box, pack
from dem.geometry.sizes import UniformSizes, graded_from_curve, graded_from_gradation_file

# synthetic combined gradation (mid-band values of ASTM C33 Table 1 fine aggregate and
# Table 3 size No. 57; 19 mm for No. 57 interpolated between its 25 and 12.5 mm limits)
SIEVES_MM = [37.5, 25.0, 19.0, 12.5, 9.5, 4.75, 2.36, 1.18, 0.6, 0.3, 0.15]
COARSE57 = [100, 97.5, 80, 42.5, 25, 5, 2.5, 0, 0, 0, 0]
FINE = [100, 100, 100, 100, 100, 97.5, 90, 67.5, 42.5, 20, 6]
MIX_KG = {"fine": 744.0, "coarse": 1707.0}


def synthetic_combined():
    w = MIX_KG["coarse"] / (MIX_KG["coarse"] + MIX_KG["fine"])
    return SIEVES_MM, [w * c + (1 - w) * f for c, f in zip(COARSE57, FINE)]


def box_for(n, vol_per_sphere=math.pi / 6 * 0.010 ** 3, phi=DEFAULT_SOLID_FRACTION["uniform"]):
    """Box of the beam's proportions holding about n spheres at solid fraction phi."""
    vol = n * vol_per_sphere / phi
    s = (vol / (0.535 * 0.105 * 0.105)) ** (1 / 3)
    return Box(0.535 * s, 0.105 * s, 0.105 * s)


def line(label, p, extra=""):
    m = p.metrics
    print(f"{label:34s} N={m['n_spheres']:7d}  phi={m['solid_fraction']:.4f}  "
          f"max_ov/r={m['max_overlap_rel']:.2e}  bonds/sphere={m['mean_bonds_per_sphere']:.2f}  "
          f"KS={m.get('ks_distance', float('nan')):.4f}  removed={m['n_removed']}  "
          f"steps={m['steps']}  {m['seconds']:.2f} s {extra}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="skip the 100,000-sphere case")
    ap.add_argument("--no-beam", action="store_true", help="skip the beam cases")
    ap.add_argument("--no-speed", action="store_true", help="skip the speed cases")
    ap.add_argument("--gradation", help="gradation stage file (HDF5) for the graded beam")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    print(f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', '(unset)')}  python {sys.version.split()[0]}")
    t = time.perf_counter()
    pack(Box(0.05, 0.05, 0.05), UniformSizes(0.010), seed=0, solid_fraction=0.45)  # compile / load the cache
    print(f"warm-up (compile or cache load): {time.perf_counter() - t:.1f} s")
    if not a.no_speed:
        s_mm, pp = synthetic_combined()
        g = graded_from_curve(s_mm, pp, dmin_mm=4.75, source="synthetic")
        phi_g = DEFAULT_SOLID_FRACTION["graded"]
        for n, target in [(10_000, 10.0)] + ([] if a.quick else [(100_000, 120.0)]):
            p = pack(box_for(n), UniformSizes(0.010), seed=a.seed)
            s = p.metrics["seconds"]
            line(f"speed uniform {n:,}", p, f"(target < {target:g} s, ratio {s / target:.2f})")
            p = pack(box_for(n, vol_per_sphere=g.mean_particle_volume(), phi=phi_g), g, seed=a.seed)
            s = p.metrics["seconds"]
            line(f"speed graded {n:,} (synthetic)", p, f"(target < {target:g} s, ratio {s / target:.2f})")
    if not a.no_beam:
        beam = Box(0.535, 0.105, 0.105)
        p = pack(beam, UniformSizes(0.010), seed=a.seed)
        line("beam uniform 10 mm", p, f"(target phi >= 0.55, ratio {p.metrics['solid_fraction'] / 0.55:.3f})")
        if a.gradation:
            g = graded_from_gradation_file(a.gradation, dmin_mm=4.75)
            src = a.gradation
        else:
            s_mm, pp = synthetic_combined()
            g = graded_from_curve(s_mm, pp, dmin_mm=4.75, source="synthetic C33 No.57 + fine, 1707:744")
            src = "synthetic"
        p = pack(beam, g, seed=a.seed)
        line(f"beam graded ({src})", p, f"(target phi >= 0.60, ratio {p.metrics['solid_fraction'] / 0.60:.3f}; "
             f"mass resolved {g.mass_fraction_resolved:.3f}, d {g.d_min * 1e3:.2f}-{g.d_max * 1e3:.1f} mm)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
