"""Do two source trees give the same pipeline figures on the same inputs?

Runs, in each tree (its own ``dem`` package, a fresh process each): the uniform calibration
(prism, disc, seeds 1-3, tol 2 %), the packing of beam L1 (504 x 105 x 105 mm, 10 mm spheres,
seed 1) and the L1 prediction on that packing with the *first* tree's calibration file, then
prints each figure side by side and whether they are bit-identical.  Both trees' module layouts
are handled (``dem.calibration.material`` / ``dem.calibration``, ``dem.experiments.flexure`` /
``dem.flexure``, ``dem.geometry.packing`` / ``dem.packing``).

Run: git worktree add /tmp/old 0735120
     python benchmarks/compare_trees.py --old /tmp/old [--new .] [--json]
(measured: 36 min 12 s for both trees on this 2-core machine beside another two-thread job).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

CHILD = r'''
import json, sys, h5py, numpy as np
root, work, cal_in = sys.argv[1], sys.argv[2], sys.argv[3]
sys.path.insert(0, root)
import dem
assert dem.__file__.startswith(root), dem.__file__
try:
    from dem.calibration import material as cal
    from dem.experiments import flexure
    from dem.geometry.packing import Box, pack, size_spec
    from dem.model.cpm import CpmParams
except ImportError:
    from dem import calibration as cal, flexure
    from dem.packing import Box, pack, size_spec
    from dem.cpm import CpmParams
runs = []
cal.run_stage(work + "/cal.h5", root + "/data/seed/material.yaml", seeds=[1, 2, 3], sizes={"diameter_mm": 10.0},
              tol=0.02, prism_dims=None, disc_dims=None, platens="fixed",
              log=lambda *a: runs.append(a[0]) if a and isinstance(a[0], dict) else None)
box = Box(0.504, 0.105, 0.105)
pk = pack(box, size_spec({"diameter_mm": 10.0}), 1)
np.save(work + "/positions.npy", pk.positions)
with h5py.File(work + "/cal.h5" if cal_in == "-" else cal_in, "r") as f:
    params = CpmParams.from_dict(json.loads(f.attrs["cpm_params"]))
res = flexure.run_flexure(pk.positions, pk.radii, params, flexure.FlexureConfig(span_mm=450.0, threads=1),
                          box=box.bounds(), progress=False)
json.dump(dict(calibration_runs=len(runs), fc=[r.get("fc") for r in runs if r.get("test") == "compression"],
               ft_split=[r.get("ft_split") for r in runs if r.get("test") == "split"],
               n_spheres=int(len(pk.radii)), peak_load_N=res.peak_load_N, steps=int(res.steps)),
          open(work + "/out.json", "w"))
'''


def run_tree(root, work, cal_in):
    os.makedirs(work, exist_ok=True)
    subprocess.run([sys.executable, "-c", CHILD, os.path.abspath(root), work, cal_in], check=True, cwd=work,
                   env={**os.environ, "PYTHONPATH": ""})
    with open(f"{work}/out.json") as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, help="the other tree (e.g. a git worktree of an older commit)")
    ap.add_argument("--new", default=".")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = run_tree(a.old, f"{tmp}/old", "-")
        new = run_tree(a.new, f"{tmp}/new", f"{tmp}/old/cal.h5")
        same_pos = bool(np.array_equal(np.load(f"{tmp}/old/positions.npy"), np.load(f"{tmp}/new/positions.npy")))
    out = dict(old=old, new=new, packing_identical=same_pos,
               identical={k: old[k] == new[k] for k in old})
    if a.json:
        print(json.dumps(out, indent=1))
        return
    for k in old:
        print(f"{k:18s} old {old[k]!s:40.40s} new {new[k]!s:40.40s} {'identical' if old[k] == new[k] else 'DIFFERENT'}")
    print(f"packing positions  {'identical' if same_pos else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
