"""``flaw``: a pre-existing weak zone or crack (a notch-like defect with no tensile capacity) of
depth a at position x.  The crack forms there when that section's capacity, for its moment, is
the lowest (a flaw in the shear span must be deeper to win).  Lowers the peak, adds a little
local compliance, and puts the crack where the flaw is — possibly outside the middle third.
Refit: depth fitted; x from the record's main crack (cracks.csv), else searched too.  The
objective is flat below the depth at which the flawed section starts to govern (the crack stays
where it was), so quick_fit scans the depth on a grid first (QUICK_GRID simulator calls) and the
bounded search starts from the best of them."""
from __future__ import annotations

import math

import numpy as np

from .base import Effect, Param, main_crack_x


class Flaw(Effect):
    name = "flaw"
    enters = "material"
    doc = __doc__

    def params(self, inp, rec):
        ps = [Param("depth_m", 0.0, 0.5 * inp.depth_m, 0.1 * inp.depth_m, "m", doc="depth of the weak zone")]
        if main_crack_x(rec) is None:
            ps.append(Param("x_m", -0.5 * inp.span_m, 0.5 * inp.span_m, 0.0, "m", doc="position from mid-span"))
        return ps

    def fixed(self, inp, rec):
        x = main_crack_x(rec)
        return {} if x is None else {"x_m": x}

    QUICK_GRID = 8

    def quick_fit(self, ctx):
        """Best depth of a grid 0.04..0.5·depth (x fixed from the record, or mid-span)."""
        ps = self.params(ctx.base_input, ctx.record)
        fixed = self.fixed(ctx.base_input, ctx.record)
        x = fixed.get("x_m", 0.0)
        best = None
        for a in np.linspace(0.04, 0.5, self.QUICK_GRID) * ctx.base_input.depth_m:
            p = {"depth_m": float(a), "x_m": x}
            c = ctx.comparison(self, p)
            rss = math.log(max(float(np.dot(c.residual, c.residual)), 1e-300))
            from ..fit import CRACK_IN_FIT
            if CRACK_IN_FIT:  # the refit's objective: the crack position is evidence too
                rss += c.crack_chi2 / 30.0
            if best is None or rss < best[0]:
                best = (rss, p)
        out = {"depth_m": best[1]["depth_m"]}
        if len(ps) > 1:
            out["x_m"] = x
        return out
