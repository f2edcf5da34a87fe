"""The softening of the CPM bond law calibrated to a fracture energy.

The CPM's fracture energy is not an input: a bond softens over εf = relDuctility·ε0 of its own
length, so the energy a crack dissipates per unit area grows with relDuctility and with the
sphere size.  Here the sphere size is a stated material parameter, tied to the maximum aggregate
size (:func:`particle_diameter_mm`), not to the specimen, and ``rel_ductility`` is calibrated so
that a virtual test dissipates the target fracture energy; one calibration then serves every
specimen size of that concrete.

Targets, in this order: the record's measured G_F (``material.GF_N_per_m``), else fib Model Code
2010's G_F = 73·fcm^0.18 N/m (eq. 5.1-9, :func:`dem.model.concrete.fracture_energy_N_per_m`).

Two measures of the DEM's G_F:

* :func:`virtual_work_of_fracture`: the RILEM TC 50-FMC (1985) work-of-fracture test on a notched
  three-point beam whose size is fixed by the particle size (:data:`WOF_BEAM`, a/D = 1/3), loaded
  to a small fraction of the peak: G_F = (W0 + m·g·δ0)/A_lig
  (:func:`dem.experiments.analysis.work_of_fracture`; the virtual test has no gravity, so m·g = 0);
* :func:`record_work`: on a record's own specimen, the work under the record's load-deflection
  curve against the simulated curve's, over the record's deflection range (``--calibrate-on``).

:func:`calibrate_softening` runs a safeguarded secant on ln G_F against ln relDuctility (the
dissipated energy grows about linearly with εf once it dominates the elastic part), each step one
DEM run, until the measure is within ``tol``.

SI inside; mm, N/m at the edges as the names say.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from dem.experiments import analysis, flexure
from dem.geometry.packing import Box, pack
from dem.geometry.sizes import UniformSizes
from dem.model.concrete import fracture_energy_N_per_m
from dem.model.cpm import CpmParams

__all__ = ["FractureError", "particle_diameter_mm", "mc2010_GF_N_per_m", "WOF_BEAM", "NotchedBeam",
           "pack_beam", "three_point_config", "cracking_load_N", "virtual_work_of_fracture", "record_work",
           "calibrate_softening",
           "SofteningResult", "softening_stage", "SOFTENING_STAGE"]


class FractureError(ValueError):
    """Bad input to the fracture-energy calibration (names the field)."""


#: sphere diameter / maximum aggregate size: the DEM's particle stands for the coarse aggregate's
#: upper half; a stated modelling choice of this project, not a standard's figure
PARTICLE_TO_MAX_AGGREGATE = 0.5


def particle_diameter_mm(max_aggregate_mm: float) -> float:
    """Sphere diameter of the DEM concrete, mm: :data:`PARTICLE_TO_MAX_AGGREGATE` × the maximum
    aggregate size (10 mm aggregate: 5 mm spheres)."""
    if not (isinstance(max_aggregate_mm, (int, float)) and math.isfinite(max_aggregate_mm) and max_aggregate_mm > 0):
        raise FractureError(f"max_aggregate_mm must be a positive number, got {max_aggregate_mm!r}")
    return PARTICLE_TO_MAX_AGGREGATE * float(max_aggregate_mm)


def mc2010_GF_N_per_m(fcm_MPa: float) -> float:
    """fib Model Code 2010 eq. 5.1-9: G_F = 73·fcm^0.18, N/m (fcm in MPa)."""
    return fracture_energy_N_per_m(fcm_MPa)


@dataclass(frozen=True)
class NotchedBeam:
    """A (notched) beam in three-point bending, mm: length, width b, depth D, span S, notch a."""

    length_mm: float
    width_mm: float
    depth_mm: float
    span_mm: float
    notch_depth_mm: float = 0.0
    notch_width_mm: float = 0.0
    load_span_mm: float = 0.0

    def __post_init__(self):
        for k in ("length_mm", "width_mm", "depth_mm", "span_mm"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise FractureError(f"beam {k} must be a positive number, got {v!r}")
        if not (0 <= self.notch_depth_mm < self.depth_mm):
            raise FractureError(f"beam notch_depth_mm must be in [0, depth), got {self.notch_depth_mm!r}")
        if self.span_mm >= self.length_mm:
            raise FractureError(f"beam span {self.span_mm} mm must be shorter than its length {self.length_mm} mm")

    @property
    def ligament_area_m2(self) -> float:
        return self.width_mm * (self.depth_mm - self.notch_depth_mm) * 1e-6


#: the virtual work-of-fracture beam in particle diameters d: D = 12 d, b = 6 d, S = 3 D,
#: length 3.4 D, notch D/3 (a zero-width cut) — RILEM TC 50-FMC's proportions (S/D = 3 to 8,
#: a/D = 1/3 ... 1/2) at the smallest size that keeps a dozen particles across the depth
WOF_BEAM = dict(depth=12.0, width=6.0, span=36.0, length=40.8, notch=4.0)


#: the virtual test stops at 1 % of the peak or at this deflection / depth (the tail beyond carries
#: a few per cent of the work: ``WorkOfFracture.end_load_fraction`` says how much is cut)
WOF_END_DEFLECTION_REL = 0.008


def wof_beam(d_mm: float) -> NotchedBeam:
    """The virtual work-of-fracture beam for spheres of diameter ``d_mm``."""
    w = WOF_BEAM
    return NotchedBeam(length_mm=w["length"] * d_mm, width_mm=w["width"] * d_mm, depth_mm=w["depth"] * d_mm,
                       span_mm=w["span"] * d_mm, notch_depth_mm=w["notch"] * d_mm)


def pack_beam(beam: NotchedBeam, d_mm: float, seed: int = 1):
    """Dense packing of uniform spheres of diameter ``d_mm`` in the beam's box.  Returns the
    :class:`dem.geometry.packing.Packing`."""
    return pack(Box(beam.length_mm * 1e-3, beam.width_mm * 1e-3, beam.depth_mm * 1e-3),
                UniformSizes(diameter=d_mm * 1e-3), seed=seed)


def three_point_config(beam: NotchedBeam, d_mm: float, max_deflection_mm: float, **over) -> flexure.FlexureConfig:
    """Flexure configuration of a (notched) three-point test on steel rollers to
    ``max_deflection_mm`` of net mid-span deflection (the run goes on past the peak: stop at 1 %
    of the peak or at that deflection)."""
    roller = max(2.0 * d_mm, min(30.0, 0.2 * beam.depth_mm))
    kw = dict(span_mm=beam.span_mm, load_span_mm=beam.load_span_mm, notch_depth_mm=beam.notch_depth_mm,
              notch_width_mm=beam.notch_width_mm, support_diameter_mm=roller, nose_diameter_mm=roller,
              stop_fraction=0.01, stop_after_peak_ratio=3.0, max_deflection_mm=max_deflection_mm,
              max_crosshead_mm=3.0 * max_deflection_mm + 0.5, max_steps=2_000_000, snapshots=10)
    kw.update(over)
    return flexure.FlexureConfig(**kw)


def cracking_load_N(beam: NotchedBeam, ft_Pa: float) -> float:
    """Elastic cracking load of ``beam``'s net section, N: the load at which the bending stress on
    the ligament (D − a) reaches ``ft_Pa`` — centre loading P = (2/3)·ft·b·(D − a)²/S, two loads
    at a' = (S − L)/2 from the supports P = (1/3)·ft·b·(D − a)²/a'."""
    # the modulus of rupture is linear in the load: the load whose R on the ligament is ft
    unit = analysis.flexural_strength(1.0, beam.span_mm * 1e-3, beam.width_mm * 1e-3,
                                      (beam.depth_mm - beam.notch_depth_mm) * 1e-3, beam.load_span_mm * 1e-3)
    return ft_Pa / unit.strength_Pa


def run_beam(params: CpmParams, beam: NotchedBeam, d_mm: float, max_deflection_mm: float, seed: int = 1,
             packing=None, threads=None, **over) -> flexure.FlexureResult:
    """One three-point run of ``beam`` (packed here unless ``packing`` is given).  The run may stop
    after a load drop only past a fifth of the beam's elastic cracking load at the bond strength
    (:func:`cracking_load_N`): a slowly loaded coarse beam can show an early peak of a few newtons
    while the rollers seat on its rough faces, which is no failure."""
    pk = pack_beam(beam, d_mm, seed) if packing is None else packing
    over.setdefault("min_peak_N", 0.2 * cracking_load_N(beam, params.young * params.eps0))
    cfg = three_point_config(beam, d_mm, max_deflection_mm, threads=threads, **over)
    lo, hi = pk.shape.bounds()
    return flexure.run_flexure(pk.positions, pk.radii, params, cfg, box=(lo, hi), progress=False)


def virtual_work_of_fracture(params: CpmParams, d_mm: float, seed: int = 1, packing=None, threads=None,
                             rate_factor: float = 1.0):
    """RILEM TC 50-FMC work of fracture of the DEM concrete on :func:`wof_beam` (no self weight in
    the simulation, so m·g·δ0 = 0), the crosshead at ``rate_factor`` times the default speed.
    Returns ``(WorkOfFracture, FlexureResult)``."""
    beam = wof_beam(d_mm)
    res = run_beam(params, beam, d_mm, max_deflection_mm=WOF_END_DEFLECTION_REL * beam.depth_mm,
                   seed=seed, packing=packing, threads=threads, rate_factor=rate_factor)
    c = res.curve
    return analysis.work_of_fracture(c["deflection_m"], c["load_N"], beam.ligament_area_m2), res


def record_work(defl_mm, load_N, end_mm: float) -> float:
    """Work under a load-deflection curve from 0 to ``end_mm``, J (N and mm in)."""
    d = np.asarray(defl_mm, float) * 1e-3
    return analysis.work_of_fracture(d, np.asarray(load_N, float), 1.0, end_deflection_m=end_mm * 1e-3).work_J


@dataclass
class SofteningResult:
    """Outcome of :func:`calibrate_softening`."""

    params: CpmParams
    target: float
    achieved: float
    rel_error: float
    converged: bool
    runs: int
    history: list = field(default_factory=list)  # [rel_ductility, measure] per run
    wall_s: float = 0.0
    what: str = ""

    def to_dict(self) -> dict:
        return dict(rel_ductility=self.params.rel_ductility, target=self.target, achieved=self.achieved,
                    rel_error=self.rel_error, converged=self.converged, runs=self.runs, history=self.history,
                    wall_s=self.wall_s, what=self.what)


def calibrate_softening(measure, params: CpmParams, target: float, tol: float = 0.05, max_runs: int = 5,
                        what: str = "G_F [N/m]", bounds=(1.5, 2000.0), log=None) -> SofteningResult:
    """Find ``rel_ductility`` with ``measure(params) == target`` within ``tol`` (relative).

    measure : ``measure(CpmParams) -> float``, one DEM run (a fracture energy or a work), growing
        with rel_ductility.
    Safeguarded secant on ln(measure) vs ln(rel_ductility): first step with exponent 1, then the
    secant slope clipped to [0.3, 3]; bisection in log once bracketed.  Returns
    :class:`SofteningResult` (the best run when it did not converge in ``max_runs``).
    """
    if not (isinstance(target, (int, float)) and math.isfinite(target) and target > 0):
        raise FractureError(f"softening target must be a positive number, got {target!r}")
    t0 = time.perf_counter()
    hist: list = []
    lo_b, hi_b = bounds
    rd = float(params.rel_ductility)
    below, above = None, None  # (ln rd, ln m) bracketing points
    best = None
    for run in range(max_runs):
        p = replace(params, rel_ductility=rd)
        m = float(measure(p))
        hist.append([rd, m])
        if log:
            log(f"softening run {run + 1}: rel_ductility {rd:.4g} -> {what} {m:.4g} (target {target:.4g})")
        err = m / target - 1.0
        if best is None or abs(err) < abs(best[2]):
            best = (p, m, err)
        if abs(err) <= tol or not (m > 0):
            break
        pt = (math.log(rd), math.log(m))
        if m < target:
            below = pt if below is None or pt[0] > below[0] else below
        else:
            above = pt if above is None or pt[0] < above[0] else above
        if below is not None and above is not None:
            # secant between the bracket, kept inside it
            s = (above[1] - below[1]) / (above[0] - below[0]) if above[0] != below[0] else 1.0
            x = below[0] + (math.log(target) - below[1]) / max(s, 1e-3)
            lo_x, hi_x = sorted((below[0], above[0]))
            if not (lo_x < x < hi_x):
                x = 0.5 * (lo_x + hi_x)
        else:
            if len(hist) >= 2:
                (r1, m1), (r2, m2) = hist[-2], hist[-1]
                s = math.log(m2 / m1) / math.log(r2 / r1) if r2 != r1 and m1 > 0 else 1.0
                s = min(3.0, max(0.3, s))
            else:
                s = 1.0
            x = math.log(rd) + (math.log(target) - math.log(m)) / s
        rd = float(min(hi_b, max(lo_b, math.exp(x))))
        if rd == hist[-1][0]:
            break
    p, m, err = best
    return SofteningResult(p, float(target), m, err, abs(err) <= tol, len(hist), hist,
                           time.perf_counter() - t0, what)


#: stage name of :func:`softening_stage`'s file
SOFTENING_STAGE = "softening"


def softening_stage(calibration_h5, out_h5, d_mm: float, GF_N_per_m: float | None = None, seed: int = 1,
                    threads=None, tol: float = 0.05, log=None) -> dict:
    """The stage of a calibration with its softening calibrated to a fracture energy: read the
    ``calibration`` stage file, calibrate ``rel_ductility`` by :func:`calibrate_softening` with the
    virtual work-of-fracture test at spheres of ``d_mm`` (the calibration's own size) to
    ``GF_N_per_m``, else fib MC2010's 73·fcm^0.18 (eq. 5.1-9) of the calibration's fc target, and
    write ``out_h5`` (stage ``softening``): attrs ``cpm_params`` (JSON, what a flexure stage reads
    as its material), ``softening`` (the calibration's runs), ``GF_target_N_per_m``, ``GF_source``.
    Nothing of a beam test is used: the result is still a prediction.  Returns the softening dict."""
    import json

    import stageio
    from dem.calibration.material import read_calibration

    if not (isinstance(d_mm, (int, float)) and math.isfinite(d_mm) and d_mm > 0):
        raise FractureError(f"d_mm: the sphere diameter must be a positive number, got {d_mm!r}")
    cal = read_calibration(calibration_h5)
    if GF_N_per_m is None:
        fc = cal["targets"].fc / 1e6
        GF_N_per_m, src = mc2010_GF_N_per_m(fc), f"fib MC2010 73 fcm^0.18 (eq. 5.1-9), fcm = {fc:.4g} MPa (the calibration's target)"
    else:
        src = "given"
    pk = pack_beam(wof_beam(d_mm), d_mm, seed=seed)
    res = calibrate_softening(
        lambda p: virtual_work_of_fracture(p, d_mm, packing=pk, threads=threads)[0].GF_N_per_m,
        cal["params"], GF_N_per_m, tol=tol, log=log)
    soft = dict(res.to_dict(), GF_target_N_per_m=GF_N_per_m, GF_source=src, d_mm=d_mm, seed=seed,
                wof_beam_mm=wof_beam(d_mm).__dict__)
    with stageio.write_stage(out_h5, SOFTENING_STAGE, params=dict(d_mm=d_mm, GF_N_per_m=GF_N_per_m, seed=seed, tol=tol),
                             inputs=[calibration_h5]) as f:
        f.attrs["cpm_params"] = json.dumps(res.params.as_dict(), sort_keys=True)
        f.attrs["softening"] = json.dumps(soft, default=str)
        f.attrs["GF_target_N_per_m"] = GF_N_per_m
        f.attrs["GF_source"] = src
        f.attrs["mode"] = "softening calibrated to G_F by the virtual work-of-fracture test (a prediction)"
    return soft
