"""Scaling of the solver's cost with the number of bonds, and its memory per million bonds.

Run:  PYTHONPATH=$PWD python benchmarks/bench_scaling.py [--sizes 3e4 1e5 3e5 1e6] [--steps 300] [--threads 2] [--json]

Each size is a synthetic jittered-lattice block pulled apart at both ends (``dem bench
--scaling``'s :func:`dem.cli.bench.scaling_table`: cracking included), solved in its own
process so that its peak RSS (max RSS of that process, Python and numba included) belongs to
that size alone; one more process does only the warm-up, to give the base RSS.  Prints per
size: spheres, bonds, ns per bond-step and its ratio to the smallest size (1.0 = cost linear in
bonds), peak RSS, RSS above the base per million bonds, and the 1e6-bond RSS against the 1 GB
target.
"""
import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, sys
from dem.cli.bench import scaling_table, _warm_up, _maxrss_mib
size, steps, threads = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
if size == 0:
    _warm_up(threads)
    print(json.dumps(dict(peak_rss_MiB=_maxrss_mib())))
else:
    print(json.dumps(scaling_table(sizes=(size,), steps=steps, threads=threads)[0]))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=float, nargs="+", default=[3e4, 1e5, 3e5, 1e6])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)

    def child(size):
        p = subprocess.run([sys.executable, "-c", CHILD, str(size), str(a.steps), str(a.threads)],
                           capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(p.stderr[-800:])
        return json.loads(p.stdout.strip().splitlines()[-1])

    base = child(0)["peak_rss_MiB"]
    rows = [child(s) for s in a.sizes]
    ref = rows[0]["ns_per_bond_step"]
    for r in rows:
        r["ratio_to_smallest"] = r["ns_per_bond_step"] / ref
        r["rss_above_base_MiB_per_1e6_bonds"] = (r["peak_rss_MiB"] - base) / (r["n_bonds"] / 1e6)
    out = dict(threads=a.threads, steps=a.steps, base_rss_MiB=base, rows=rows)
    big = max(rows, key=lambda r: r["n_bonds"])
    out["largest_rss_vs_1GB"] = big["peak_rss_MiB"] / 1024.0
    if a.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{a.threads} thread(s), {a.steps} steps per size; base RSS (Python + numba, warm-up only) {base:.0f} MiB")
    print("| spheres | bonds | ns per bond-step | ratio to smallest | bond-steps/s | peak RSS | RSS above base per 10^6 bonds |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['n_spheres']:,} | {r['n_bonds']:,} | {r['ns_per_bond_step']:.1f} | {r['ratio_to_smallest']:.2f} | "
              f"{r['bond_steps_per_s'] / 1e6:.1f} M | {r['peak_rss_MiB']:.0f} MiB | "
              f"{r['rss_above_base_MiB_per_1e6_bonds']:.0f} MiB |")
    print(f"largest ({big['n_bonds']:,} bonds): peak RSS {big['peak_rss_MiB']:.0f} MiB = "
          f"{out['largest_rss_vs_1GB']:.2f} × the 1 GB target")
    return 0


if __name__ == "__main__":
    sys.exit(main())
