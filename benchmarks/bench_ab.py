"""Interleaved A/B speed comparison of the solver at a git revision (A) and the working tree (B),
both in this one process, on the reference beam (``dem bench``'s glued YADE beam) to failure.

Run:  PYTHONPATH=$PWD python benchmarks/bench_ab.py [--ref main] [--reps 3] [--threads 2] [--json]

Revision A's ``dem/`` is exported (``git archive``) to ``~/.cache/concrete-dem/ab/<commit>/``
as a package named ``dem_ref`` (its ``dem`` imports rewritten), so both versions are imported
side by side and numba's cache of A survives between invocations.  Pairs of runs alternate
which version starts (A B, B A, …), each run the full reference beam with
one warm-up per version outside the timed region.  Within a run, A and B advance in lockstep:
each in its own thread, taking turns every ``--chunk`` × 50 steps, so both see the same
machine load (this machine is shared); the figure of a run is the sum of a version's own turns (from the first
recorded point on: the beam's setup is left out).  Prints, per version, every run's wall time, the median and the bond-steps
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
import threading
import time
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


def lockstep(versions: dict, spheres, threads: int, chunk: int) -> dict:
    """Run the reference beam with each version (name -> package) in its own Python thread, one
    at a time, handing over every ``chunk`` recorded points (50 steps each): both see the same
    machine load to within a chunk.  Returns each version's result with ``timed_s``, the sum of
    its own chunk times."""
    names = list(versions)
    turn = threading.Condition()
    state = dict(active=names[0], done=set())
    out = {}

    def other(v):
        rest = [w for w in names if w != v and w not in state["done"]]
        return rest[0] if rest else v

    def worker(v):
        read, run = _runner(versions[v])
        pos, rad = read(spheres)
        timed = [0.0]
        count = [0]
        with turn:
            turn.wait_for(lambda: state["active"] == v)
        t = [time.perf_counter()]

        def progress(step, head, F):
            count[0] += 1
            if count[0] == 1:  # the beam's setup (bonds, cell lists) is left out of the timing
                t[0] = time.perf_counter()
            if count[0] % chunk == 0:
                timed[0] += time.perf_counter() - t[0]
                with turn:
                    state["active"] = other(v)
                    turn.notify_all()
                    turn.wait_for(lambda: state["active"] == v)
                t[0] = time.perf_counter()

        r = run(pos, rad, threads=threads, progress=progress)
        timed[0] += time.perf_counter() - t[0]
        r["timed_s"] = timed[0]
        out[v] = r
        with turn:
            state["done"].add(v)
            state["active"] = other(v)
            turn.notify_all()

    ths = [threading.Thread(target=worker, args=(v,)) for v in names]
    for th in ths:
        th.start()
    for th in ths:
        th.join()
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ref", default="main", help="git revision of A (default main)")
    ap.add_argument("--reps", type=int, default=3, help="runs of each version (default 3)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=10, help="recorded points (50 steps each) per turn (default 10)")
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
    runs = {"A": [], "B": []}
    res = {}
    for k in range(a.reps):
        pair = ["A", "B"] if k % 2 == 0 else ["B", "A"]
        order += pair
        r = lockstep({v: pkgs[v] for v in pair}, spheres, a.threads, a.chunk)
        for v in pair:
            runs[v].append(r[v]["timed_s"])
            res[v] = r[v]
            print(f"{v}: {r[v]['timed_s']:.3f} s, {r[v]['steps']} steps, peak {r[v]['peak_load_N']!r} N",
                  file=sys.stderr)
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
