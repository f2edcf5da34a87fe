"""Benchmark of the DEM core (issue 4): the reference beam to failure, YADE on the same packing
in the same invocation (when ``yade`` is on PATH), and a scaling table up to ~10^6 bonds.

Run:  python benchmarks/bench_solver.py [--threads N] [--no-yade] [--no-scaling] [--json]
      (``python -m dem bench --vs-yade --scaling`` prints the same figures)

Also runs the YADE prism tests (prism_cpm.py through the wrapper YADE_PRISM_WRAPPER below, which
saves its packing) and the same tests in our solver: E and strength in tension and compression.

Prints wall time, bond-steps per second, peak memory (max RSS of this process, numba included),
peak load and elastic slopes of ours and YADE's, the ratio YADE wall / our wall, and the table.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dem.model.boundary import PrescribedGroup
from dem.cli.bench import _human, run
from dem.experiments.glued_beam import read_spheres
from dem.model.simulation import Simulation

HERE = Path(__file__).resolve().parent


#: run by YADE: executes the peer prism_cpm.py unchanged in its physics, and also saves what our
#: solver needs to run the same test (packing, UniaxialStrainer ids/area, dt, rows)
YADE_PRISM_WRAPPER = r"""
import os, json
src_path = os.environ.get('PRISM_SCRIPT', '/work/shared/peers/yade/prism_cpm.py')
src = open(src_path).read()
hook1 = "sp.toSimulation(material=mat)"
hook2 = "bb = uniaxialTestFeatures(axis=2)"
assert hook1 in src and hook2 in src, 'prism_cpm.py changed: export hooks not found'
src = src.replace(hook1, hook1 + "\nsp.save(os.path.join(out, 'packing.spheres'))")
exec(compile(src, src_path, 'exec'))
feat = dict(posIds=[int(i) for i in bb['posIds']], negIds=[int(i) for i in bb['negIds']], area=float(bb['area']),
            dt=float(O.dt), rows=[list(r) for r in rows], result=res, mode=mode, rate=rate)
json.dump(feat, open(os.path.join(out, 'prism_export.json'), 'w'))
"""


def yade_prism(mode: str, out_dir: Path) -> dict:
    """Run the peer prism_cpm.py in YADE through the export wrapper (same physics, packing saved)."""
    env = dict(os.environ, MODE=mode, OUT=str(out_dir), OMP_NUM_THREADS="1")
    wrapper = out_dir / "prism_export_wrapper.py"
    wrapper.write_text(YADE_PRISM_WRAPPER)
    t0 = time.perf_counter()
    p = subprocess.run([shutil.which("yade"), "-n", "-x", "-j1", str(wrapper)], env=env,
                       cwd=out_dir, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"yade prism ({mode}) failed: {p.stderr[-800:]}")
    d = json.loads((out_dir / "prism_export.json").read_text())
    d["process_wall_s"] = time.perf_counter() - t0
    return d


def _prism_post(rows):
    """prism_cpm.py's post-processing: peak |stress| and E from the first/last point in 10-40 % of it."""
    es = [(abs(e), abs(s)) for e, s in rows]
    peak = max(s for e, s in es)
    lin = [(e, s) for e, s in es if 0.1 * peak < s < 0.4 * peak]
    E = (lin[-1][1] - lin[0][1]) / (lin[-1][0] - lin[0][0])
    return peak, E


def prism_ours(d: dict, spheres: Path, threads=None) -> dict:
    """The same uniaxial test in our solver: UniaxialStrainer(setSpeeds=True, asymmetry=0,
    blockDisplacements=False, blockRotations=False) replicated: end spheres blocked along z and
    moved at ±(rate L0)/2 from the end of step 0, the other spheres given the linear initial
    velocity field at the end of step 0; stress = (Σ F_neg - Σ F_pos)/(2 A); strain from the
    first pos/neg ids; recorded every 20 steps; same stop rule and post-processing."""
    pos, rad = read_spheres(spheres)
    sim = Simulation(pos, rad, damping=0.2, dt_safety=0.8, threads=threads)
    if abs(sim.dt / d["dt"] - 1) > 1e-12:
        raise RuntimeError(f"time step differs from YADE's: {sim.dt} vs {d['dt']}")
    mode = d["mode"]
    rate = d["rate"] if mode == "tension" else -d["rate"]
    pid = np.array(d["posIds"], dtype=np.int64)
    nid = np.array(d["negIds"], dtype=np.int64)
    A = d["area"]
    L0 = pos[pid[0], 2] - pos[nid[0], 2]
    speed = rate * L0  # signed absSpeed
    v = 0.5 * speed
    sim.add_group(PrescribedGroup(nid, (0, 0, 1), [0.0], [-v], dofs="z", update_every=1, start_step=0))
    sim.add_group(PrescribedGroup(pid, (0, 0, 1), [0.0], [v], dofs="z", update_every=1, start_step=0))
    sim.vel[:, 2] = 0.0  # YADE sets the speeds at the end of step 0
    t0 = time.perf_counter()
    sim.run(1)
    inner = np.setdiff1d(np.arange(len(pos)), np.concatenate([pid, nid]))
    p0 = sim.positions[nid[0], 2]
    p1 = sim.positions[pid[0], 2]
    ii = sim.internal_index(inner)
    sim.vel[ii, 2] = (sim.pos[ii, 2] - p0) / (p1 - p0) * speed - 0.5 * speed
    ip = sim.internal_index(pid)
    ineg = sim.internal_index(nid)
    rows = []

    def rec(s):
        e = (s.pos[ip[0], 2] - s.pos[ineg[0], 2]) / L0 - 1
        st = (s.force[ineg, 2].sum() - s.force[ip, 2].sum()) / (2 * A)
        rows.append((e, st))
        ext = max(abs(r[1]) for r in rows)
        return bool((ext > 0 and abs(st) < 0.5 * ext and len(rows) > 50) or abs(e) > 0.01)

    sim.run(10 ** 6, callback=rec, every=20)
    wall = time.perf_counter() - t0
    peak, E = _prism_post(rows)
    return dict(mode=mode, n_spheres=len(pos), n_bonds=sim.n_bonds, peak_MPa=peak / 1e6, E_GPa=E / 1e9,
                steps=sim.step_count, run_s=wall)


def prism_crosscheck(threads=None) -> list[dict]:
    out = []
    if shutil.which("yade") is None:
        return out
    for mode in ("tension", "compression"):
        with tempfile.TemporaryDirectory(prefix=f"prism_{mode}_") as tmp:
            y = yade_prism(mode, Path(tmp))
            o = prism_ours(y, Path(tmp) / "packing.spheres", threads=threads)
        yr = y["result"]
        out.append(dict(mode=mode, n_spheres=o["n_spheres"], n_bonds=o["n_bonds"],
                        yade_E_GPa=yr["E_GPa"], ours_E_GPa=o["E_GPa"],
                        yade_strength_MPa=yr["peak_MPa"], ours_strength_MPa=o["peak_MPa"],
                        dE_pct=100 * (o["E_GPa"] / yr["E_GPa"] - 1),
                        dstrength_pct=100 * (o["peak_MPa"] / yr["peak_MPa"] - 1),
                        yade_steps=yr["steps"], ours_steps=o["steps"], yade_run_s=yr["run_s"], ours_run_s=o["run_s"]))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--no-yade", action="store_true")
    ap.add_argument("--no-scaling", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--prism-only", action="store_true", help="only the prism cross-check")
    a = ap.parse_args(argv)
    if a.prism_only:
        o = {}
    else:
        o = run(vs_yade=not a.no_yade, threads=a.threads, scaling=not a.no_scaling)
    if not a.no_yade:
        o["prism"] = prism_crosscheck(threads=a.threads)
    if a.json:
        print(json.dumps(o, indent=1, default=float))
    else:
        if not a.prism_only:
            print(_human(o))
        for r in o.get("prism", []):
            print(f"prism {r['mode']:>11} ({r['n_spheres']} spheres, {r['n_bonds']} bonds): "
                  f"E {r['ours_E_GPa']:.2f} vs YADE {r['yade_E_GPa']:.2f} GPa ({r['dE_pct']:+.2f} %), "
                  f"strength {r['ours_strength_MPa']:.3f} vs {r['yade_strength_MPa']:.3f} MPa "
                  f"({r['dstrength_pct']:+.2f} %), steps {r['ours_steps']} vs {r['yade_steps']}, "
                  f"run {r['ours_run_s']:.1f} s vs {r['yade_run_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
