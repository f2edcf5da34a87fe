"""``softening``: wrong softening ductility or shape of the cohesive law: the fracture energy GF
scaled by GF_factor and the bilinear kink stress σ1/ft (fib MC2010: 0.2).  Mainly changes the
post-peak branch (and the peak a little, through the size effect); in the DEM it maps to CPM's
relDuctility."""
from __future__ import annotations

from .base import Effect, Param


class Softening(Effect):
    name = "softening"
    enters = "material"
    doc = __doc__

    def params(self, inp, rec):
        r0 = float(inp.material.get("sigma1_ratio", 0.2))
        return [Param("GF_factor", 0.2, 3.5, 1.0, "-", log=True, doc="factor on the fracture energy"),
                Param("sigma1_ratio", 0.05, 0.5, min(max(r0, 0.05), 0.5), "-", doc="bilinear kink stress / ft")]
