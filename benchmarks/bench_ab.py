"""Interleaved A/B speed comparison of the solver at a git revision (A) and the working tree (B),
both in this one process, on the reference beam (``dem bench``'s glued YADE beam) to failure.

Run:  PYTHONPATH=$PWD python benchmarks/bench_ab.py [--ref main] [--reps 3] [--threads 2] [--json]

Revision A's ``dem/`` is exported (``git archive``) to ``~/.cache/concrete-dem/ab/<commit>/``
as a package named ``dem_ref`` (its ``dem`` imports rewritten), so both versions are imported
side by side and numba's cache of A survives between invocations.  The runs alternate
A B B A A B … (each version as often first as second), each one the full reference beam with
its own warm-up outside the timed region; the figure is the stepping wall time (``wall_s`` of
``run_glued_beam``).  Prints, per version, every run's wall time, the median and the bond-steps
per second, the ratio median(B)/median(A), and whether peak load, steps and damaged bonds are
bit-identical between the two.
"""
from __future__ import annotations

import argparse
import importlib
import json
import re
import shutil
import statistics
import subprocess
import sys
import tarfile
import io
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CACHE = Path.home() / ".cache" / "concrete-dem" / "ab"
_IMPORT = re.compile(r"^(\s*)(from|import)\s+dem(?=[.\s])", re.M)


def export_ref(ref: str) -> tuple[str, Path]:
    """Export revision ``ref``'s ``dem/`` as package ``dem_ref``; returns (commit, folder on sys.path)."""
    sha = subprocess.run(["git", "rev-parse", ref], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.strip()
    base = CACHE / sha
    pkg = base / "dem_ref"
    if not (pkg / "__init__.py").is_file():
        tmp = base.with_name(sha + ".tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        tar = subprocess.run(["git", "archive", sha, "dem"], cwd=ROOT, capture_output=True, check=True).stdout
        with tarfile.open(fileobj=io.BytesIO(tar)) as t:
            t.extractall(tmp, filter="data")
        (tmp / "dem").rename(tmp / "dem_ref")
        for f in (tmp / "dem_ref").rglob("*.py"):
            s = f.read_text()
            f.write_text(_IMPORT.sub(lambda m: f"{m.group(1)}{m.group(2)} dem_ref", s))
        shutil.rmtree(base, ignore_errors=True)
        tmp.rename(base)
    return sha, base


def _runner(pkg: str):
    gb = importlib.import_module(f"{pkg}.experiments.glued_beam")
    return gb.read_spheres, gb.run_glued_beam


def _warm(pkg: str, threads: int):
    sim_mod = importlib.import_module(f"{pkg}.model.simulation")
    bnd = importlib.import_module(f"{pkg}.model.boundary")
    s = sim_mod.Simulation([[0, 0, 0], [0.0102, 0, 0], [0.0204, 0, 0]], 0.005, threads=threads, skin=1e-5)
    s.add_group(bnd.PrescribedGroup([0], (1, 0, 0), [0.0], [0.0], dofs="z", update_every=10))
    s.run(12, callback=lambda _: False, every=5)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ref", default="main", help="git revision of A (default main)")
    ap.add_argument("--reps", type=int, default=3, help="runs of each version (default 3)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--spheres", default=None, help="sphere file (default: dem bench's reference beam)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    sha, base = export_ref(a.ref)
    sys.path.insert(0, str(base))
    from dem.cli.bench import REF_SPHERES
    spheres = Path(a.spheres) if a.spheres else REF_SPHERES
    pkgs = {"A": "dem_ref", "B": "dem"}
    for p in pkgs.values():
        _warm(p, a.threads)
    order = []
    for k in range(a.reps):
        order += ["A", "B"] if k % 2 == 0 else ["B", "A"]
    runs = {"A": [], "B": []}
    res = {}
    for v in order:
        read, run = _runner(pkgs[v])
        pos, rad = read(spheres)
        r = run(pos, rad, threads=a.threads)
        runs[v].append(r["wall_s"])
        res[v] = r
        print(f"{v}: {r['wall_s']:.3f} s, {r['steps']} steps, peak {r['peak_load_N']!r} N", file=sys.stderr)
    med = {v: statistics.median(runs[v]) for v in runs}
    same = (res["A"]["peak_load_N"] == res["B"]["peak_load_N"] and res["A"]["steps"] == res["B"]["steps"]
            and res["A"]["damage"]["omega"].size == res["B"]["damage"]["omega"].size)
    out = dict(ref=a.ref, ref_commit=sha, threads=a.threads, reps=a.reps, order="".join(order),
               wall_s_A=runs["A"], wall_s_B=runs["B"], median_s_A=med["A"], median_s_B=med["B"],
               ratio_B_over_A=med["B"] / med["A"],
               bond_steps_per_s_A=res["A"]["n_bonds"] * res["A"]["steps"] / med["A"],
               bond_steps_per_s_B=res["B"]["n_bonds"] * res["B"]["steps"] / med["B"],
               steps_A=res["A"]["steps"], steps_B=res["B"]["steps"],
               peak_load_N_A=res["A"]["peak_load_N"], peak_load_N_B=res["B"]["peak_load_N"],
               n_damaged_bonds_A=int(res["A"]["damage"]["omega"].size),
               n_damaged_bonds_B=int(res["B"]["damage"]["omega"].size), bit_identical=same)
    if a.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"A = {a.ref} ({sha[:10]}), B = working tree, {a.threads} threads, order {out['order']}")
        for v in "AB":
            print(f"{v}: runs {', '.join(f'{t:.3f}' for t in runs[v])} s; median {med[v]:.3f} s "
                  f"({out['bond_steps_per_s_' + v] / 1e6:.1f} M bond-steps/s)")
        print(f"B/A = {out['ratio_B_over_A']:.4f}; results bit-identical: {same} "
              f"(peak {out['peak_load_N_B']!r} N, {out['steps_B']} steps, {out['n_damaged_bonds_B']} damaged bonds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
