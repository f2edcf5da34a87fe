"""``self_weight``: the beam's own weight, w = ρ·g·b·d, present before the test starts (machine
load and displacement are zeroed with it in place), adds M(x) = w/2·(L²/4 − x²) − w·o²/2 to the
test's moment (= w·L²/8 at mid-span without overhang o).  The test load at cracking drops by
about 2·M/a; negligible on short beams (the seed's 450 mm span: 0.6 % of the peak), a clear
shift on long slender ones.

The density is an observation when the record has one (material.density_kg_m3, else
specimen.mass_kg over the volume): the effect is then fully predicted, with no fitted parameter
(a lower peak by 2·M_sw/a and the whole cracked branch shifted down alike, the elastic slope
unchanged) — which is what tells it apart from a softening change on a brittle beam.  Without a
density in the record it is fitted within a concrete's 1500–3500 kg/m³.

Significance (:meth:`SelfWeight.significant`): the drop of the test load it causes, 2·M_sw/a
with M_sw = ρ·g·b·d·L²/8 (the overhang's relief neglected: an upper bound), must exceed twice the
normal specimen scatter of the modulus of rupture (2 × 5.7 %, ASTM C78/C78M precision statement,
:data:`dem.diagnosis.locate.TAU_PEAK`) — below that a self weight cannot be what a mismatch is.
With the record's density and a significant size it is *predicted* (:meth:`SelfWeight.predicted`):
tested against the baseline even when no regime is flagged (a slender beam's peak lowered by
its own weight by 2–3 tolerances is missed by the per-regime flags about half the time)."""
from __future__ import annotations

from dem.model.constants import G_STANDARD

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

    @staticmethod
    def load_drop_fraction(density_kg_m3: float, span_m: float, load_span_m: float, width_m: float,
                           depth_m: float, peak_N: float) -> float:
        """Drop of the test load at cracking caused by the self weight, as a fraction of
        ``peak_N``: 2·M_sw/a / peak, M_sw = ρ·g·b·d·L²/8, a = (L − Ls)/2 (third-point: L/3)."""
        a = 0.5 * (span_m - load_span_m) if load_span_m > 0 else 0.5 * span_m
        M = density_kg_m3 * G_STANDARD * width_m * depth_m * span_m ** 2 / 8.0
        return float(2.0 * M / a / peak_N) if (a > 0 and peak_N > 0) else 0.0

    def significant(self, params, aligned=None):
        from ..locate import TAU_PEAK
        if aligned is None:
            return True, ""
        f = self.load_drop_fraction(float(params.get("density_kg_m3", 0.0)), aligned.span_m, aligned.load_span_m,
                                    aligned.width_m, aligned.depth_m, aligned.peak_N)
        if f >= 2.0 * TAU_PEAK:
            return True, ""
        return False, (f"the self weight lowers the test load by {f:.1%} of the peak, within twice the normal "
                       f"specimen scatter ({2 * TAU_PEAK:.1%})")

    def predicted(self, inp, rec):
        from ..locate import TAU_PEAK
        rho = _record_density(rec)
        if rho is None:
            return False
        pk = rec.peak_load_N if rec is not None else 0.0  # the record's peak, as significant() uses
        return self.load_drop_fraction(rho, inp.span_m, inp.load_span_m, inp.width_m, inp.depth_m,
                                       pk) >= 2.0 * TAU_PEAK
