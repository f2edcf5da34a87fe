"""The flexure stage on YADE's reference packing: glued bearings (YADE's own boundary condition)
against YADE's recorded result, and rigid rollers on the same spheres.

    python benchmarks/bench_flexure_vs_yade.py [--json]

Prints, for each loading mode, peak load, R, crack position, failure mode and wall time, and
the ratio of the glued-mode peak to YADE's (shared/peers/yade/results/beam_1thread_summary.json).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from dem.experiments import flexure
from dem.model.cpm import CpmParams
from dem.geometry.yade_io import read_spheres

PEER = Path(__file__).resolve().parents[2] / "shared" / "peers" / "yade"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args(argv)
    sph = PEER / "results" / "beam_r5mm_packing.spheres"
    if not sph.exists():
        print(f"error: {sph} not found", file=sys.stderr)
        return 2
    ys = read_spheres(sph)
    pos, rad = ys.positions, ys.radii
    yade = json.loads((PEER / "results" / "beam_1thread_summary.json").read_text())
    box = (np.zeros(3), np.array([0.535, 0.105, 0.105]))  # the YADE script's box
    out = {"yade_peak_load_N": yade["peak_load_N"], "yade_run_s": yade["run_s"]}
    # YADE's script: 20 mm zones, head speed 0.05 m/s over a 2 ms ramp, damping 0.2, dt 0.8 P-wave
    for mode in ("glued", "cylinders"):
        cfg = flexure.FlexureConfig(loading=mode, rate_mm_per_s=50.0, ramp_ms=2.0, glued_zone_mm=20.0,
                                    max_crosshead_mm=0.6, threads=args.threads)
        r = flexure.run_flexure(pos, rad, CpmParams(), cfg, box=box, progress=False)
        s = r.summary()
        out[mode] = {k: s[k] for k in ("peak_load_N", "flexural_strength_MPa", "crack_x_mm", "crack_height_mm",
                                       "failure_mode", "deflection_at_peak_mm", "steps", "wall_s")}
        out[mode]["ratio_to_yade_peak"] = s["peak_load_N"] / yade["peak_load_N"]
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"YADE (recorded, glued bearings): peak {yade['peak_load_N']:.0f} N, {yade['run_s']:.1f} s")
        for mode in ("glued", "cylinders"):
            m = out[mode]
            print(f"ours, {mode:9s}: peak {m['peak_load_N']:.0f} N (x{m['ratio_to_yade_peak']:.3f} of YADE), "
                  f"R {m['flexural_strength_MPa']:.2f} MPa, crack {m['crack_x_mm']} mm, {m['failure_mode']}, "
                  f"{m['steps']} steps, {m['wall_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
