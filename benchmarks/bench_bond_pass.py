"""The bond pass alone on the reference beam's bonds: ns per bond for the SIMD block kernel
(:func:`dem.kernels.bond_blocks._bond_pass`, what the solver uses for bonds) against the scalar
contact pass (:func:`dem.kernels.integrate._contact_pass`, one contact at a time, what the solver
uses for Verlet contacts) on the same state, interleaved in one process, with a check that both
write the same bits.

The state: the reference beam's bonds with random sphere velocities and spins and positions
jittered by ``--jitter`` m (2e-6: strains around ε0, so some bonds damage and slip).  Each timed
round starts again from that state and calls the kernel ``--calls`` times from a numba loop
(no Python dispatch in the timed region).

Run:  PYTHONPATH=$PWD python benchmarks/bench_bond_pass.py [--calls 200] [--rounds 7] [--threads 1] [--jitter 2e-6]
"""
import argparse
import statistics
import sys
import time

import numba
import numpy as np

from dem.cli.bench import REF_SPHERES
from dem.experiments.glued_beam import read_spheres
from dem.kernels.bond_blocks import BLOCK, _bond_pass
from dem.kernels.integrate import _contact_pass
from dem.model.simulation import Simulation, _ContactSet

NAMES = ("L0", "refpd", "area", "nrm", "eps_t", "eps_tpl", "eps_npl", "eps_n", "sig_n", "kappa", "omega",
         "w_n", "w_pl", "f_eps0", "f_c0")


@numba.njit
def _repeat_blocks(B, P, dt, M, n):
    for _ in range(n):
        _bond_pass(B, P, dt, M)


@numba.njit
def _repeat_scalar(C, P, dt, M, n):
    for _ in range(n):
        _contact_pass(C, 0, C.i.shape[0], P, dt, M)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--jitter", type=float, default=2e-6)
    a = ap.parse_args(argv)
    numba.set_num_threads(a.threads)
    pos, rad = read_spheres(REF_SPHERES)
    sim = Simulation(pos, rad, threads=a.threads)
    rng = np.random.default_rng(1)
    sim.vel[:] = rng.normal(0, 0.01, sim.vel.shape)
    sim.angvel[:] = rng.normal(0, 2.0, sim.angvel.shape)
    sim.pos[:] += rng.normal(0, a.jitter, sim.pos.shape)
    b = sim.bonds
    nb = len(b)
    buf0 = b.buf.copy()
    ref = _ContactSet(b.i, b.j, sim.pos, sim.rad, True, sim.n)
    state0 = {k: getattr(b, k).copy() for k in NAMES}
    P, M, dt = sim._particles(), sim._material(), sim.dt

    def reset():
        b.buf[...] = buf0
        for k, v in state0.items():
            getattr(ref, k)[...] = v

    reset()  # compile, and the bits after three calls from the same state
    _repeat_blocks(b.record(), P, dt, M, 3)
    _repeat_scalar(ref.record(), P, dt, M, 3)
    same = all(np.array_equal(getattr(b, k), getattr(ref, k)) for k in NAMES) and np.array_equal(b.out, ref.out)
    damaged = int(np.count_nonzero(ref.omega > 0))
    times = {"blocks": [], "scalar": []}
    for r in range(a.rounds):
        for name in (("blocks", "scalar") if r % 2 == 0 else ("scalar", "blocks")):
            reset()
            t0 = time.perf_counter()
            if name == "blocks":
                _repeat_blocks(b.record(), P, dt, M, a.calls)
            else:
                _repeat_scalar(ref.record(), P, dt, M, a.calls)
            times[name].append((time.perf_counter() - t0) / (a.calls * nb) * 1e9)
    for name, t in times.items():
        print(f"{name}: ns per bond {', '.join(f'{x:.2f}' for x in t)}; median {statistics.median(t):.2f}")
    print(f"ratio scalar / blocks = {statistics.median(times['scalar']) / statistics.median(times['blocks']):.3f}; "
          f"bit-identical: {same}; {nb} bonds ({damaged} damaged), block {BLOCK}, {a.threads} thread(s)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
