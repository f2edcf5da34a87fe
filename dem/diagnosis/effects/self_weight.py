"""``self_weight``: the beam's own weight, w = ρ·g·b·d, present before the test starts (machine
load and displacement are zeroed with it in place), adds M(x) = w/2·(L²/4 − x²) − w·o²/2 to the
test's moment (= w·L²/8 at mid-span without overhang o).  The test load at cracking drops by
about 2·M/a; negligible on short beams (the seed's 450 mm span: 0.6 % of the peak), a clear
shift on long slender ones.

The density is an observation when the record has one (material.density_kg_m3, else
specimen.mass_kg over the volume): the effect is then fully predicted, with no fitted parameter
(a lower peak by 2·M_sw/a and the whole cracked branch shifted down alike, the elastic slope
unchanged) — which is what tells it apart from a softening change on a brittle beam.  Without a
density in the record it is fitted within a concrete's 1500–3500 kg/m³."""
from __future__ import annotations

from .base import Effect, Param


def _record_density(rec) -> float | None:
    if rec is None:
        return None
    if rec.material.density_kg_m3 is not None:
        return float(rec.material.density_kg_m3)
    sp = rec.specimen
    if sp.mass_kg is not None:
        return float(sp.mass_kg / (sp.length_mm * sp.width_mm * sp.depth_mm * 1e-9))
    return None


class SelfWeight(Effect):
    name = "self_weight"
    enters = "boundary"
    doc = __doc__

    def params(self, inp, rec):
        if _record_density(rec) is not None:
            return []
        rho = float(inp.material.get("density_kg_m3", 2400.0) or 2400.0)
        rho = min(max(rho, 1500.0), 3500.0)
        return [Param("density_kg_m3", 1500.0, 3500.0, rho, "kg/m3", doc="density carried by the span")]

    def fixed(self, inp, rec):
        rho = _record_density(rec)
        return {} if rho is None else {"density_kg_m3": rho}

    def n_observed_params(self, inp, rec):
        return 0  # the density is the record's own (as E is for the baseline), not fitted

    def quick_fit(self, ctx):
        ps = self.params(ctx.base_input, ctx.record)
        return {"density_kg_m3": ps[0].default} if ps else None
