"""``python -m dem bench``: speed of the DEM core on the reference beam, optionally against YADE.

The benchmark solves the YADE peer beam (``fourpoint_cpm.py``'s glued-layer four-point test on
``results/beam_r5mm_packing.spheres``: 5,100 spheres, 30,358 bonds) to failure and prints wall
time, bond-steps per second, peak memory, peak load and elastic slope; with ``--vs-yade`` it
also runs YADE on the same packing in the same invocation (``yade -n -x -j1``, about 2 minutes)
and prints the ratio of YADE's stepping time over ours.  ``--scaling`` adds a table of
bond-steps per second on synthetic jittered-lattice blocks up to ~10^6 bonds.
"""
from __future__ import annotations

import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["register", "handler", "beam_benchmark", "yade_beam", "scaling_table", "PEER_DIR"]

#: folder of the YADE peer scripts and results
PEER_DIR = Path(os.environ.get("DEM_YADE_PEER_DIR", Path(__file__).resolve().parents[3] / "shared" / "peers" / "yade"))
REF_SPHERES = PEER_DIR / "results" / "beam_r5mm_packing.spheres"
#: YADE figures recorded by the peer (results/beam_1thread_summary.json), used only as a label
RECORDED_YADE = dict(run_s=127.5515763759613, peak_load_N=20214.436477710784, steps=10901)


class BenchError(ValueError):
    pass


def _maxrss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _warm_up(threads):
    """Compile (or load from numba's cache) the kernels outside the timed region."""
    from dem.model.simulation import Simulation
    from dem.model.boundary import PrescribedGroup
    s = Simulation([[0, 0, 0], [0.0102, 0, 0], [0.0204, 0, 0]], 0.005, threads=threads, skin=1e-5)
    s.add_group(PrescribedGroup([0], (1, 0, 0), [0.0], [0.0], dofs="z", update_every=10))
    s.run(12, callback=lambda _: False, every=5)


def beam_benchmark(spheres=REF_SPHERES, threads: int | None = None) -> dict:
    """Solve the reference beam to failure with our solver; returns the result dict of
    :func:`dem.experiments.glued_beam.run_glued_beam` plus ``peak_rss_MiB``."""
    from dem.experiments.glued_beam import read_spheres, run_glued_beam
    if not Path(spheres).is_file():
        raise BenchError(f"{spheres}: sphere file not found")
    pos, rad = read_spheres(spheres)
    _warm_up(threads)
    res = run_glued_beam(pos, rad, threads=threads)
    res["peak_rss_MiB"] = _maxrss_mib()
    return res


def yade_beam(spheres=REF_SPHERES, threads: int = 1, script=None) -> dict | None:
    """Run YADE's ``fourpoint_cpm.py`` on the same packing; None when ``yade`` is not on PATH."""
    exe = shutil.which("yade")
    if exe is None:
        return None
    script = Path(script) if script else PEER_DIR / "fourpoint_cpm.py"
    with tempfile.TemporaryDirectory(prefix="yade_beam_") as tmp:
        env = dict(os.environ, OUT=tmp, SPHERES=str(spheres), OMP_NUM_THREADS=str(threads))
        t0 = time.perf_counter()
        proc = subprocess.run([exe, "-n", "-x", f"-j{threads}", str(script)], env=env, cwd=tmp,
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
        summ = Path(tmp) / "summary.json"
        if proc.returncode != 0 or not summ.is_file():
            raise BenchError(f"yade failed (exit {proc.returncode}): {proc.stderr[-500:]}")
        out = json.loads(summ.read_text())
        curve = np.loadtxt(Path(tmp) / "curve.csv", delimiter=",", skiprows=1)
    out["process_wall_s"] = wall
    out["curve"] = dict(time_s=curve[:, 0], head_m=curve[:, 1], deflection_m=curve[:, 2], load_N=curve[:, 3],
                        support_reaction_N=curve[:, 4])
    return out


def recorded_yade_curve():
    """YADE's recorded 1-thread curve (results/beam_curve.csv) as a dict of arrays, or None."""
    f = PEER_DIR / "results" / "beam_curve.csv"
    if not f.is_file():
        return None
    c = np.loadtxt(f, delimiter=",", skiprows=1)
    return dict(time_s=c[:, 0], head_m=c[:, 1], deflection_m=c[:, 2], load_N=c[:, 3], support_reaction_N=c[:, 4])


def _jittered_block(n_target_bonds: int, seed: int = 0, r: float = 0.005):
    spacing = 2.05 * r
    n_sph = max(8, int(n_target_bonds / 9.0))
    nx = max(2, int(round((n_sph * 4) ** (1 / 3))))
    ny = nz = max(2, int(round(math.sqrt(n_sph / nx))))
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    pos = g * spacing + rng.uniform(-0.1 * r, 0.1 * r, g.shape)
    rng.shuffle(pos)  # random input order: the solver's own cell sort must restore locality
    return pos, np.full(len(pos), r)


def scaling_table(sizes=(3e4, 1e5, 3e5, 1e6), steps: int = 300, threads: int | None = None) -> list[dict]:
    """Bond-steps per second on synthetic blocks pulled apart at both ends (cracking included)."""
    from dem.model.simulation import Simulation
    from dem.model.boundary import PrescribedGroup
    rows = []
    _warm_up(threads)
    for nb in sizes:
        pos, rad = _jittered_block(int(nb))
        t0 = time.perf_counter()
        sim = Simulation(pos, rad, threads=threads)
        x = pos[:, 0]
        lo = np.nonzero(x < x.min() + 0.005)[0]
        hi = np.nonzero(x > x.max() - 0.005)[0]
        sim.add_group(PrescribedGroup(lo, (-1, 0, 0), [0.0], [0.5], dofs="x", update_every=10))
        sim.add_group(PrescribedGroup(hi, (1, 0, 0), [0.0], [0.5], dofs="x", update_every=10))
        setup = time.perf_counter() - t0
        sim.run(5)
        t1 = time.perf_counter()
        sim.run(steps)
        wall = time.perf_counter() - t1
        rows.append(dict(n_spheres=sim.n, n_bonds=sim.n_bonds, steps=steps, wall_s=wall, setup_s=setup,
                         bond_steps_per_s=sim.n_bonds * steps / wall, ns_per_bond_step=wall / (sim.n_bonds * steps) * 1e9,
                         peak_rss_MiB=_maxrss_mib()))
    return rows


def run(vs_yade: bool = False, threads: int | None = None, scaling: bool = False) -> dict:
    """Everything the command prints, as a dict (JSON-ready except for the curves)."""
    import numba
    nthreads = int(threads) if threads else numba.get_num_threads()
    ours = beam_benchmark(threads=nthreads)
    out = dict(
        threads=nthreads, n_spheres=ours["n_spheres"], n_bonds=ours["n_bonds"], steps=ours["steps"],
        wall_s=ours["wall_s"], bond_steps_per_s=ours["bond_steps_per_s"],
        bond_steps_per_s_per_thread=ours["bond_steps_per_s"] / nthreads, peak_rss_MiB=ours["peak_rss_MiB"],
        peak_load_N=ours["peak_load_N"], flexural_strength_MPa=ours["flexural_strength_MPa"],
        slope_head_N_per_m=ours["slope_head_N_per_m"], slope_deflection_N_per_m=ours["slope_deflection_N_per_m"],
        n_damaged_bonds=int(ours["damage"]["omega"].size),
        yade_wall_s=None, yade_peak_load_N=None, yade_steps=None, ratio_vs_yade=None,
        yade_slope_head_N_per_m=None, yade_slope_deflection_N_per_m=None,
        recorded_yade_1thread_run_s=RECORDED_YADE["run_s"],
        recorded_yade_peak_load_N=RECORDED_YADE["peak_load_N"],
        ratio_vs_recorded_yade=RECORDED_YADE["run_s"] / ours["wall_s"],
    )
    from dem.experiments.analysis import prepeak_slope
    rec = recorded_yade_curve()
    if rec is not None:
        out["recorded_yade_slope_head_N_per_m"] = prepeak_slope(rec["head_m"], rec["load_N"])
        out["recorded_yade_slope_deflection_N_per_m"] = prepeak_slope(rec["deflection_m"], rec["load_N"])
    if vs_yade:
        y = yade_beam(threads=1)
        if y is not None:
            out.update(yade_wall_s=y["run_s"], yade_process_wall_s=y["process_wall_s"],
                       yade_peak_load_N=y["peak_load_N"], yade_steps=y["steps"],
                       ratio_vs_yade=y["run_s"] / ours["wall_s"],
                       yade_slope_head_N_per_m=prepeak_slope(y["curve"]["head_m"], y["curve"]["load_N"]),
                       yade_slope_deflection_N_per_m=prepeak_slope(y["curve"]["deflection_m"], y["curve"]["load_N"]))
        else:
            out["yade_note"] = "yade not on PATH"
    if scaling:
        out["scaling"] = scaling_table(threads=nthreads)
    return out


def _human(o: dict) -> str:
    L = []
    L.append(f"reference beam: {o['n_spheres']} spheres, {o['n_bonds']} bonds, {o['steps']} steps, "
             f"{o['threads']} thread(s)")
    L.append(f"  wall {o['wall_s']:.2f} s   {o['bond_steps_per_s'] / 1e6:.1f} M bond-steps/s "
             f"({o['bond_steps_per_s_per_thread'] / 1e6:.1f} M per thread)   peak RSS {o['peak_rss_MiB']:.0f} MiB")
    L.append(f"  peak load {o['peak_load_N']:.0f} N (R = {o['flexural_strength_MPa']:.2f} MPa), "
             f"slope {o['slope_head_N_per_m'] / 1e6:.1f} kN/mm (head), {o['slope_deflection_N_per_m'] / 1e6:.1f} kN/mm (net)")
    if o.get("yade_wall_s") is not None:
        L.append(f"YADE (same packing, 1 thread): wall {o['yade_wall_s']:.1f} s, {o['yade_steps']} steps, "
                 f"peak {o['yade_peak_load_N']:.0f} N, slope {o['yade_slope_head_N_per_m'] / 1e6:.1f} kN/mm (head)")
        L.append(f"  ratio YADE/ours = {o['ratio_vs_yade']:.1f}x   peak difference "
                 f"{100 * (o['peak_load_N'] / o['yade_peak_load_N'] - 1):+.2f} %")
    else:
        L.append(f"YADE not run (--vs-yade); recorded 1-thread YADE run: {o['recorded_yade_1thread_run_s']:.1f} s, "
                 f"peak {o['recorded_yade_peak_load_N']:.0f} N -> ratio {o['ratio_vs_recorded_yade']:.1f}x "
                 f"(recorded, not measured now)")
    if "scaling" in o:
        L.append("scaling (jittered lattice blocks, pulled apart):")
        L.append(f"  {'spheres':>9} {'bonds':>9} {'steps':>6} {'wall s':>8} {'M bond-steps/s':>15} {'ns/bond-step':>13}")
        for r in o["scaling"]:
            L.append(f"  {r['n_spheres']:>9} {r['n_bonds']:>9} {r['steps']:>6} {r['wall_s']:>8.2f} "
                     f"{r['bond_steps_per_s'] / 1e6:>15.1f} {r['ns_per_bond_step']:>13.1f}")
    return "\n".join(L)


def handler(args) -> int:
    try:
        o = run(vs_yade=args.vs_yade, threads=args.threads, scaling=args.scaling)
    except (ValueError, OSError) as e:
        print(f"dem bench: error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(o, indent=1, default=float))
    else:
        print(_human(o))
    return 0


def register(subparsers):
    p = subparsers.add_parser("bench", help="speed of the DEM core on the reference beam (optionally vs YADE)",
                              description=__doc__)
    p.add_argument("--vs-yade", action="store_true", help="also run YADE on the same packing (about 2 min)")
    p.add_argument("--json", action="store_true", help="print a JSON object")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    p.add_argument("--scaling", action="store_true", help="add the scaling table up to ~1e6 bonds")
    p.set_defaults(func=handler)
    return p
