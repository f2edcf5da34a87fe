"""Layer 5 — calibration: CPM parameters from virtual material tests (:mod:`.material`:
calibrate, transfer, scale to new targets, the seed scatter) and fits on beam tests
(:mod:`.beam_fit`).

The public names of :mod:`.material` are re-exported here: ``from dem import calibration``.

May import: layers 0–4.
"""
from .material import *  # noqa: F401,F403
from .material import __all__  # noqa: F401
