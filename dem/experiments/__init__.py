"""Layer 3 — virtual experiments on a packing: the four-point flexure test (:mod:`.flexure`) and
its YADE-style glued-bearing variant (:mod:`.glued_beam`), material tests (compression,
tension, splitting: :mod:`.material_tests`) and the analysis of a run (strength by ASTM C78,
the main crack, validity: :mod:`.analysis`).

May import: :mod:`dem.kernels`, :mod:`dem.model`, :mod:`dem.io`, :mod:`dem.geometry`.
"""
