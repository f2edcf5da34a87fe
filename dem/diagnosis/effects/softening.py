"""``softening``: wrong softening ductility or shape of the cohesive law: the fracture energy GF
scaled by GF_factor and the bilinear kink stress σ1/ft (fib MC2010: 0.2).  Mainly changes the
post-peak branch (and the peak a little, through the size effect); in the DEM it maps to CPM's
relDuctility.

Significance (:meth:`Softening.significant`): the fracture energy must be off by more than twice
the normal uncertainty of GF — log-standard deviation GF_LOG_SD = 0.3, the scatter of fib MC2010
eq. 5.1-9 that the calibration's prior on GF carries (dem.diagnosis.core.GF_PRIOR_LOG_SD) — i.e.
GF_factor outside [e^-0.6, e^0.6] = [0.55, 1.82].  The kink stress ratio alone is the softening
SHAPE, which differs between any two cohesive models (MC2010's bilinear, Hordijk's exponential,
the DEM's CPM law) on a normal specimen too: a better post-peak fit by the shape alone is model
error, not a wrong material — so only GF_factor is fitted and σ1/ft stays the baseline's."""
from __future__ import annotations

import math

from .base import Effect, Param


class Softening(Effect):
    name = "softening"
    enters = "material"
    doc = __doc__
    #: normal log-scatter of GF (fib MC2010 eq. 5.1-9, about 30 %): the same as the calibration prior
    GF_LOG_SD = 0.3

    def significant(self, params, aligned=None):
        f = float(params.get("GF_factor", 1.0))
        z = abs(math.log(f)) / self.GF_LOG_SD
        if z >= 2.0:
            return True, ""
        return False, (f"GF_factor {f:.2f} is within twice the normal GF scatter (|ln| = {abs(math.log(f)):.2f} "
                       f"< {2 * self.GF_LOG_SD:.1f}): a shape/ductility change that small is model error")

    def params(self, inp, rec):
        return [Param("GF_factor", 0.2, 3.5, 1.0, "-", log=True, doc="factor on the fracture energy")]

    def fixed(self, inp, rec):
        # the kink stays the baseline's (fib MC2010: 0.2): the softening shape differs between any
        # two cohesive models on a normal specimen too (module docstring) — it is part of the
        # model discrepancy, not a parameter of the effect
        return {"sigma1_ratio": float(inp.material.get("sigma1_ratio", 0.2))}

    def n_observed_params(self, inp, rec):
        return 0
