"""Layer 0 — numba kernels, private to the package.

The bond law (:mod:`.bond`), the contact pass and step loop (:mod:`.integrate`), the rigid
rollers' contact (:mod:`.roller`) and the cell lists (:mod:`.cells`).  Plain arrays and floats
in, SI units, no validation, no configuration, no I/O.

How the parallel kernels run: numba's threading layer is chosen here, before any parallel launch.
Numba prefers TBB when a TBB library is installed (YADE's Debian package pulls one in), and its
TBB layer can hang a process at exit: ``tbb::finalize`` in numba's ``unload_tbb`` waits forever
on a spinning worker (numba/numba#10556, open; seen here with libtbb.so.12.8 in ``python -m dem
predict`` and in Snakemake jobs, which then never end).  So OpenMP comes first, then numba's own
workqueue, TBB last.  The results do not depend on the layer (the reference beam is bit-identical
under all three: ``NUMBA_THREADING_LAYER=omp|workqueue|tbb python benchmarks/bench_solver.py
--threads 2 --no-yade --no-scaling``).  A ``NUMBA_THREADING_LAYER`` or
``NUMBA_THREADING_LAYER_PRIORITY`` in the environment wins.

May import: numpy, numba, and other modules of this package.  Nothing else of ``dem``.
"""
import os as _os

import numba as _numba

#: numba's threading layers in the order this package prefers them
THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]

if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(_os.environ):
    _numba.config.THREADING_LAYER_PRIORITY = list(THREADING_LAYER_PRIORITY)
