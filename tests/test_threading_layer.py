"""The parallel kernels run on OpenMP (or numba's workqueue), never on TBB unless asked: numba's TBB
layer can hang a process at exit (numba/numba#10556; dem.kernels' docstring)."""
import os
import subprocess
import sys

PROBE = """
import numpy as np, numba
from dem.model.simulation import Simulation
sim = Simulation(np.array([[0.0, 0, 0], [0.0099, 0, 0], [0.0198, 0, 0]]), np.full(3, 0.005), threads=2)
sim.run(3)
print(numba.threading_layer())
"""


def _layer(env):
    e = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING_LAYER")}
    e.update(env)
    r = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=e, timeout=600)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()[-1]


def test_the_kernels_prefer_openmp_then_workqueue_over_tbb():
    assert _layer({}) in ("omp", "workqueue")


def test_a_threading_layer_set_in_the_environment_wins():
    assert _layer({"NUMBA_THREADING_LAYER": "workqueue"}) == "workqueue"
