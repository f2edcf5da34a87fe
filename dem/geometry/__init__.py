"""Layer 2 — geometry: particle sizes from a sieve curve (:mod:`.sizes`), dense packings of a
box or a cylinder (:mod:`.packing`) and YADE sphere files (:mod:`.yade_io`).

May import: :mod:`dem.kernels` (cell lists), :mod:`dem.model`, :mod:`dem.io`, :mod:`gradation`.
"""
