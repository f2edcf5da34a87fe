"""The bond pass alone on the reference beam's bonds: ns per bond for the 2-way interleaved
kernel against a ``--ways`` variant generated from the same source, interleaved in one process,
with a check that both write the same bits.

Run:  PYTHONPATH=$PWD python benchmarks/bench_bond_pass.py [--ways 4] [--calls 300] [--rounds 5] [--threads 1]
"""
import argparse
import statistics
import sys
import time

import numba
import numpy as np

from dem.cli.bench import REF_SPHERES
from dem.experiments.glued_beam import read_spheres
from dem.kernels.integrate import _contact_pass, _load_bond_pass
from dem.model.simulation import Simulation

NAMES = ("nrm", "eps_t", "eps_tpl", "eps_npl", "eps_n", "sig_n", "kappa", "omega", "w_n", "w_pl", "out")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ways", type=int, default=4)
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args(argv)
    numba.set_num_threads(a.threads)
    pos, rad = read_spheres(REF_SPHERES)
    sim = Simulation(pos, rad, threads=a.threads)
    rng = np.random.default_rng(1)
    sim.vel[:] = rng.normal(0, 0.01, sim.vel.shape)
    sim.angvel[:] = rng.normal(0, 2.0, sim.angvel.shape)
    sim.pos[:] += rng.normal(0, 2e-6, sim.pos.shape)  # strains around ε0: some damage, some slip
    other = _load_bond_pass(a.ways)
    nb = sim.n_bonds
    kernels = {2: _load_bond_pass(2), a.ways: other}
    base = {k: getattr(sim.bonds, k).copy() for k in NAMES}
    res = {}
    for w, k in kernels.items():  # compile, and the bits of one call from the same state
        rec = sim.bonds.record()._replace(**{n: v.copy() for n, v in base.items()})
        k(rec, sim._particles(), sim.dt, sim._material())
        m = w * (nb // w)
        _contact_pass(rec, m, nb, sim._particles(), sim.dt, sim._material())
        res[w] = rec
    same = all(np.array_equal(getattr(res[2], n), getattr(res[a.ways], n)) for n in NAMES)
    times = {w: [] for w in kernels}
    for r in range(a.rounds):
        for w in (list(kernels) if r % 2 == 0 else list(kernels)[::-1]):
            rec = sim.bonds.record()._replace(**{n: v.copy() for n, v in base.items()})
            P, M = sim._particles(), sim._material()
            t0 = time.perf_counter()
            for _ in range(a.calls):
                kernels[w](rec, P, sim.dt, M)
            times[w].append((time.perf_counter() - t0) / (a.calls * nb) * 1e9)
    for w, t in times.items():
        print(f"{w}-way: ns per bond {', '.join(f'{x:.2f}' for x in t)}; median {statistics.median(t):.2f}")
    print(f"ratio {a.ways}-way / 2-way = {statistics.median(times[a.ways]) / statistics.median(times[2]):.4f}; "
          f"bit-identical: {same}; {nb} bonds, {a.threads} thread(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
