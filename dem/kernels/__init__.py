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

Numba's on-disk cache (``cache=True``) is keyed by each source file's own time stamp, so a
kernel whose callee changed in another file (say ``_run_steps`` after an edit of
``bond_blocks.BLOCK``) would be loaded stale from the cache.  So the cache folder is named by a
hash of all this package's kernel sources: any change to any of them starts a fresh cache
(``__pycache__/numba-<hash>`` here, or ``~/.cache/concrete-dem/numba-<hash>`` when this folder is
read-only).  A ``NUMBA_CACHE_DIR`` in the environment wins.

May import: numpy, numba, and other modules of this package.  Nothing else of ``dem``.
"""
import os as _os

import numba as _numba

#: numba's threading layers in the order this package prefers them
THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]

if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(_os.environ):
    _numba.config.THREADING_LAYER_PRIORITY = list(THREADING_LAYER_PRIORITY)


def _sources_hash() -> str:
    """sha256 (20 hex digits) of this package's kernel sources, in name order."""
    import hashlib
    from pathlib import Path

    h = hashlib.sha256()
    for f in sorted(Path(__file__).resolve().parent.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:20]


def _cache_dir() -> str:
    """The numba cache folder for this version of the kernels (created; see the module docstring)."""
    from pathlib import Path

    tag = "numba-" + _sources_hash()
    for base in (Path(__file__).resolve().parent / "__pycache__", Path.home() / ".cache" / "concrete-dem"):
        d = base / tag
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if _os.access(d, _os.W_OK):
            return str(d)
    return ""  # numba's default locations


#: where numba caches the compiled kernels of this source version
NUMBA_CACHE_DIR = _os.environ.get("NUMBA_CACHE_DIR") or _cache_dir()
if NUMBA_CACHE_DIR and not _os.environ.get("NUMBA_CACHE_DIR"):
    _numba.config.CACHE_DIR = NUMBA_CACHE_DIR
