"""``strength_scatter``: spatial heterogeneity of the tensile (bond) strength.  The beam breaks
at its weakest section in the constant-moment zone (weakest link), so the peak is lower than the
mean strength gives and the crack sits off-centre.  Refit (deterministic): the local strength is
the expected minimum over the zone, ft·(1 + cov·z_n) (Blom's z_n for n = Ls/ℓ independent
sections), at the record's crack position when cracks.csv has one.  Parameters: cov (coefficient
of variation of ft), ℓ fixed at 50 mm (about 3–5 aggregate sizes; not identifiable from one
curve).  The bound on cov is wide (0.95; the local strength is clipped at 0.2·ft): from one
specimen only the weakest section's strength is seen, and a cov above ~0.4 stands for one weak
zone more than for a scatter — but intact weak material, with no loss of stiffness, which is what
tells it from a ``flaw`` (a notch: no tensile capacity, extra compliance).  A prior on cov
(log-normal around MC2010's 0.18, :meth:`StrengthScatter.prior_penalty`) keeps a single deep
weakness from being called scatter for free."""
from __future__ import annotations

import math

from .base import Effect, Param, main_crack_x


class StrengthScatter(Effect):
    name = "strength_scatter"
    enters = "material"
    doc = __doc__
    CORR_LENGTH_M = 0.05
    #: prior on cov: log-normal around 0.18 (fib MC2010 eq. 5.1-4/5: fctk,0.05 = 0.7·fctm, i.e.
    #: cov = 0.3/1.645 = 0.18 for a normal distribution), log-standard deviation 0.5
    COV_PRIOR, COV_PRIOR_LOG_SD = 0.18, 0.5

    def prior_penalty(self, params):
        c = float(params.get("cov", self.COV_PRIOR))
        if c <= self.COV_PRIOR:
            return 0.0  # a small scatter is not a priori unlikely (only less detectable)
        return (math.log(c / self.COV_PRIOR) / self.COV_PRIOR_LOG_SD) ** 2

    def params(self, inp, rec):
        return [Param("cov", 0.0, 0.95, 0.1, "-", doc="coefficient of variation of the tensile strength")]

    def fixed(self, inp, rec):
        x = main_crack_x(rec)
        return {} if x is None else {"x_m": x}

    def n_observed_params(self, inp, rec):
        return 0  # the crack position inside the zone does not change the curve of this model

    def apply(self, inp, params):
        p = {"corr_length_m": self.CORR_LENGTH_M, "mode": "expected", "x_m": 0.0}
        p.update(params)
        return inp.with_effect(self.name, p)
