"""Combined gradation of a concrete mix from the aggregates' gradings and mix proportions."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import standards as std
from .sieve import (GradationInputError, GradationResult, fineness_modulus, max_size,
                    nominal_max_size, NMS_RETAINED_PERCENT)

__all__ = ["CombinedGradation", "combine", "passing_on"]


@dataclass
class CombinedGradation(GradationResult):
    """Grading of a blend.  ``retained_g`` and ``pan_g`` are grams per m³ of concrete
    (mass fractions times the aggregate contents); ``component_passing`` has shape
    (n_components, n_sieves), percent passing of each aggregate on ``sieve_mm``."""

    components: list[str] = field(default_factory=list)
    masses_kg_m3: np.ndarray = field(default_factory=lambda: np.zeros(0))
    weights: np.ndarray = field(default_factory=lambda: np.zeros(0))
    component_passing: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def extra_summary(self) -> dict:
        return {
            "components": {n: {"mass_kg_m3": float(m), "mass_fraction": round(float(w), 6)}
                           for n, m, w in zip(self.components, self.masses_kg_m3, self.weights)},
            "component_passing": {
                n: {std.sieve_key(s): round(float(p), 1) for s, p in zip(self.sieve_mm, row)}
                for n, row in zip(self.components, self.component_passing)},
        }


def passing_on(res: GradationResult, sieves_desc: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Percent passing of ``res`` on the sieves ``sieves_desc`` (mm, descending).

    Measured values where the sieve is in ``res``'s table.  Between two of its sieves: linear
    in log10(size).  Above its top sieve: 100 (exact when the top sieve passes 100 %, i.e.
    above the maximum size; otherwise assumed, with a warning).  Below its finest sieve: the
    last segment's log-linear slope continued, clipped to [0, passing on the finest sieve]
    (a warning says so).  Returns (passing, warnings).
    """
    s = np.asarray(res.sieve_mm, float)
    p = np.asarray(res.percent_passing, float)
    out = np.empty(len(sieves_desc))
    warns = []
    ls, lp = np.log10(s[::-1]), p[::-1]
    for j, d in enumerate(sieves_desc):
        hit = np.nonzero(np.isclose(s, d, rtol=1e-6, atol=0))[0]
        if len(hit):
            out[j] = p[hit[0]]
        elif d > s[0]:
            out[j] = 100.0
            if p[0] < 100.0 - 1e-9:
                warns.append(f"{res.name}: passing on {std.sieve_key(d)} mm (above its top sieve, "
                             f"which retains material) taken as 100")
        elif d < s[-1]:
            if len(s) >= 2 and s[-2] != s[-1]:
                slope = (p[-2] - p[-1]) / (math.log10(s[-2]) - math.log10(s[-1]))
            else:
                slope = 0.0
            v = p[-1] - slope * (math.log10(s[-1]) - math.log10(d))
            out[j] = min(max(v, 0.0), p[-1])
            warns.append(f"{res.name}: passing on {std.sieve_key(d)} mm (below its finest sieve) "
                         f"extrapolated log-linearly to {out[j]:.1f}")
        else:
            out[j] = float(np.interp(math.log10(d), ls, lp))
    return out, warns


#: most aggregate per m³ of concrete, kg: a solid m³ of the densest aggregates (barite, magnetite:
#: specific gravity below 5.2) is 5,200 kg; 10,000 is refused as implausible
MAX_KG_M3 = 10_000.0


def combine(results: Sequence[GradationResult], masses: Sequence[float],
            name: str = "combined", nms_retained_percent: float = NMS_RETAINED_PERCENT
            ) -> CombinedGradation:
    """Grading of a blend of ``results`` in the mass proportions ``masses``.

    ``masses``: mass of each aggregate per unit volume of concrete (kg/m³, e.g. the seed's
    Table 1: fine 744, coarse 1707); only the ratios matter for the percentages.  The combined
    passing on each sieve of the union of the tables is the mass-weighted mean of the
    aggregates' passing there (see :func:`passing_on` for sieves an aggregate lacks).
    """
    results = list(results)
    masses = np.asarray(masses, float)
    if len(results) == 0:
        raise GradationInputError("combine: no aggregates given")
    if masses.shape != (len(results),):
        raise GradationInputError(f"combine: {len(results)} aggregate(s) but {masses.size} mass(es)")
    for r, m in zip(results, masses):
        if not math.isfinite(m) or m < 0:
            raise GradationInputError(f"combine: mass of '{r.name}' must be a finite number >= 0, got {m}")
        if m > MAX_KG_M3:
            raise GradationInputError(f"combine: mass of '{r.name}' {m:g} kg/m³ is not plausible (at most "
                                      f"{MAX_KG_M3:g} kg per m³ of concrete)")
    if masses.sum() <= 0:
        raise GradationInputError("combine: the masses sum to zero")
    w = masses / masses.sum()
    union = sorted({float(s) for r in results for s in r.sieve_mm}, reverse=True)
    sieves = np.array(union)
    comp = np.empty((len(results), len(sieves)))
    warns: list[str] = []
    for i, r in enumerate(results):
        comp[i], wi = passing_on(r, sieves)
        warns += wi
    passing = np.clip(w @ comp, 0.0, 100.0)
    # keep the curve monotone against rounding in the weighted sum
    passing = np.minimum.accumulate(passing)
    above = np.concatenate([[100.0], passing[:-1]])
    pr = above - passing
    cum = 100.0 - passing
    pan_pct = float(passing[-1])
    total_g = float(masses.sum() * 1000.0)  # g per m³ of concrete
    ret_g = pr / 100.0 * total_g
    msize = max_size(sieves, np.where(pr > 1e-12, pr, 0.0))
    nms = nominal_max_size(sieves, cum, nms_retained_percent)
    fm, miss, note, fm_w = fineness_modulus(sieves, cum, passing, msize, None, pan_pct)
    warns += fm_w
    if fm is None:
        warns.append(note)
    return CombinedGradation(
        name=name, kind="combined", sieve_mm=sieves, retained_g=ret_g, percent_retained=pr,
        cumulative_retained=cum, percent_passing=passing, pan_g=pan_pct / 100.0 * total_g,
        pan_percent=pan_pct, fineness_modulus=fm, max_size_mm=msize, nominal_max_size_mm=nms,
        source=None, original_mass_g=None, sieved_mass_g=total_g, basis="mix",
        basis_mass_g=total_g, fm_missing_sieves=miss, warnings=warns,
        params={"masses_kg_m3": masses.tolist(), "components": [r.name for r in results],
                "nms_retained_percent": nms_retained_percent},
        components=[r.name for r in results], masses_kg_m3=masses, weights=w,
        component_passing=comp)
