"""``strength_scatter``: spatial heterogeneity of the tensile (bond) strength.  The beam breaks
at its weakest section in the constant-moment zone (weakest link), so the peak is lower than the
mean strength gives and the crack sits off-centre.  Refit (deterministic): the local strength is
the expected minimum over the zone, ft·(1 + cov·z_n) (Blom's z_n for n = Ls/ℓ independent
sections), at the record's crack position when cracks.csv has one.  Parameters: cov (coefficient
of variation of ft), ℓ fixed at 50 mm (about 3–5 aggregate sizes; not identifiable from one
curve).  The bound on cov is COV_MAX = 0.5: beyond it more than Φ(−2) = 2.3 % of the sections
of a Gaussian strength field would have no tensile strength at all — a cracked material, which is
a ``flaw`` (a notch: no tensile capacity, extra compliance), not the scatter of an intact one.
From one specimen only the weakest section's strength is seen, so cov is recovered loosely.  A prior on cov
(log-normal around MC2010's 0.18, :meth:`StrengthScatter.prior_penalty`) keeps a single deep
weakness from being called scatter for free, and a crack outside the constant-moment zone costs
what a weakest link needs to be there (:meth:`StrengthScatter.outside_penalty`): a flaw puts the
crack where the flaw is, a scatter only rarely far from the maximum moment."""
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
    #: upper bound of cov: above 0.5 more than Φ(−1/0.5) = 2.3 % of the sections of a Gaussian
    #: strength field would have no tensile strength at all — a cracked (flawed) material, not a
    #: scatter of an intact one
    COV_MAX = 0.5

    def prior_penalty(self, params):
        c = float(params.get("cov", self.COV_PRIOR))
        pen = 0.0 if c <= self.COV_PRIOR else (math.log(c / self.COV_PRIOR) / self.COV_PRIOR_LOG_SD) ** 2
        return pen + self.outside_penalty(c, float(params.get("moment_ratio", 1.0)), float(params.get("n_sections", 1.0)))

    @staticmethod
    def outside_penalty(cov: float, moment_ratio: float, n_sections: float) -> float:
        """−2·ln of how much less likely a weakest-link crack is at a section whose moment is
        ``moment_ratio`` (< 1: outside the constant-moment zone) of the maximum than inside the
        zone.  With ft(x)/ft_mean ~ N(1, cov²) independent over sections of length ℓ, the crack
        goes there only if that section is weaker than the zone's minimum by the moment ratio:
        ft(x)/ft_mean ≤ m·(1 + cov·z_n) (z_n: Blom's expected minimum of the n zone sections), a
        standard-normal deviate z = (m·(1 + cov·z_n) − 1)/cov; the penalty is z² − z_n² (0 at
        m = 1, inside the zone).  A crack far outside the middle third needs a scatter so large
        that it is no scatter: that is a flaw's signature, not strength_scatter's."""
        if moment_ratio >= 1.0:
            return 0.0
        from ..hinge import expected_min_normal
        zn = float(expected_min_normal(max(1.0, n_sections)))
        c = max(float(cov), 1e-3)
        z = (moment_ratio * (1.0 + c * zn) - 1.0) / c
        return float(max(0.0, z * z - zn * zn)) if z < zn else 0.0

    def params(self, inp, rec):
        return [Param("cov", 0.0, self.COV_MAX, 0.1, "-", doc="coefficient of variation of the tensile strength")]

    def fixed(self, inp, rec):
        """The record's crack position, the moment there over the maximum (1 inside the
        constant-moment zone) and the zone's number of independent sections (Ls/ℓ)."""
        x = main_crack_x(rec)
        if x is None:
            return {}
        L, a, Ls = inp.span_m, inp.shear_span_m, inp.load_span_m
        m = min(1.0, (0.5 * L - abs(x)) / a) if (Ls > 0 and abs(x) > 0.5 * Ls and a > 0) else 1.0
        return {"x_m": x, "moment_ratio": max(float(m), 0.0),
                "n_sections": max(1.0, Ls / self.CORR_LENGTH_M)}

    def n_observed_params(self, inp, rec):
        return 0  # the crack position inside the zone does not change the curve of this model

    def apply(self, inp, params):
        p = {"corr_length_m": self.CORR_LENGTH_M, "mode": "expected", "x_m": 0.0}
        p.update(params)
        return inp.with_effect(self.name, p)
