"""Cross-check of the uniaxial prism tests against YADE on the same spheres (issue 4/6).

Runs benchmarks/yade_prism_export.py (= /work/shared/peers/yade/prism_cpm.py unchanged, plus an
export of its packing, platen ids, section area and gauge length) for MODE=tension and
compression when YADE is installed (or reuses --yade-dir), then runs dem.experiments.material_tests on the
same spheres with the same platens, area, gauge length and strain rate, and prints E and the
peak stress of both codes and the relative difference (goal: within 5 %).

Run: python benchmarks/bench_material_yade.py [--yade-dir DIR] [--json]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

import numpy as np

from dem.experiments import material_tests
from dem.experiments.analysis import prepeak_slope
from dem.model.cpm import CpmParams
from dem.experiments.glued_beam import read_spheres

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--yade-dir", default="/tmp/yade_prism_export")
ap.add_argument("--rerun-yade", action="store_true")
ap.add_argument("--json", action="store_true")
a = ap.parse_args()
here = os.path.dirname(os.path.abspath(__file__))
os.makedirs(a.yade_dir, exist_ok=True)
for mode in ("tension", "compression"):
    if a.rerun_yade or not os.path.exists(os.path.join(a.yade_dir, f"prism_{mode}_features.json")):
        if shutil.which("yade") is None:
            sys.exit("YADE is not installed and no exported run is in --yade-dir")
        env = dict(os.environ, MODE=mode, OUT=a.yade_dir)
        subprocess.run(["yade", "-n", "-x", "-j1", os.path.join(here, "yade_prism_export.py")], env=env,
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
pos, rad = read_spheres(os.path.join(a.yade_dir, "prism_packing.spheres"))
out = {}
for mode in ("tension", "compression"):
    feat = json.load(open(os.path.join(a.yade_dir, f"prism_{mode}_features.json")))
    yc = np.loadtxt(os.path.join(a.yade_dir, f"prism_{mode}_curve.csv"), delimiter=",", skiprows=1)
    ye, ys = np.abs(yc[:, 0]), np.abs(yc[:, 1])
    r = material_tests.uniaxial_test(pos, rad, CpmParams(), mode, platens=(feat["negIds"], feat["posIds"]), area=feat["area"],
                         gauge_length=feat["originalLength"], rate=0.05 if mode == "tension" else 0.5)
    yE = prepeak_slope(ye, ys)
    row = dict(n_spheres=int(len(rad)), yade_E_GPa=yE / 1e9, yade_E_script_GPa=feat["result"]["E_GPa"],
               yade_peak_MPa=float(ys.max()) / 1e6, yade_steps=feat["result"]["steps"], yade_wall_s=feat["result"]["run_s"],
               yade_n_bonds=feat["n_bonds"], ours_E_GPa=r.E / 1e9, ours_peak_MPa=r.peak_stress / 1e6,
               ours_nu=r.nu, ours_steps=r.steps, ours_wall_s=r.wall_s, ours_n_bonds=r.n_bonds,
               ours_strain_at_peak=r.strain_at_peak, yade_strain_at_peak=float(ye[np.argmax(ys)]))
    row["dE_pct"] = 100 * (row["ours_E_GPa"] / row["yade_E_GPa"] - 1)
    row["dpeak_pct"] = 100 * (row["ours_peak_MPa"] / row["yade_peak_MPa"] - 1)
    out[mode] = row
if a.json:
    json.dump(out, sys.stdout, indent=1)
    print()
else:
    for mode, r in out.items():
        print(f"{mode:12s} E: YADE {r['yade_E_GPa']:.2f} (script {r['yade_E_script_GPa']:.2f}) ours {r['ours_E_GPa']:.2f} GPa "
              f"({r['dE_pct']:+.1f} %); peak: YADE {r['yade_peak_MPa']:.2f} ours {r['ours_peak_MPa']:.2f} MPa "
              f"({r['dpeak_pct']:+.1f} %); bonds {r['yade_n_bonds']}/{r['ours_n_bonds']}; "
              f"steps {r['yade_steps']}/{r['ours_steps']}; wall {r['yade_wall_s']:.1f}/{r['ours_wall_s']:.1f} s")
