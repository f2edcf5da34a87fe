"""Calibration of the CPM micro-parameters to macroscopic targets with few DEM runs.

Targets (SI): ``E`` [Pa], ``nu`` [-], ``fc`` [Pa] (uniaxial compression of a prism), ``ft_split``
[Pa] (Brazilian disc, 2P/(πDL)).  Calibrated: ``ktkn``, ``young``, ``eps0``, ``sigma_t``
(``tan_phi``, ``rel_ductility``, ``density``, ``interaction_radius`` stay as given).

The structure of the model makes most of the search analytic (:mod:`dem.experiments.material_tests` scales the
loading rate so that these hold exactly, not only quasi-statically; tests check them):

* elastic regime: ν depends on ``ktkn`` (and the packing) only; E = young · e(ktkn);
* with s = sigma_t / (young·ε0), ``ktkn``, ``tan_phi``, ``rel_ductility`` fixed, every stress is
  young·ε0 · Φ(s, …): fc and ft,split scale with young·ε0, the ratio fc/ft,split depends on s only.

Procedure (each DEM run counted):

1. ν: elastic runs at ktkn = base, then a guess from the isotropic-assembly estimate
   ν ≈ (1 − α)/(4 + α) (α = kT/kN, Liao et al. 1997) corrected by the first run's ratio, then
   secant steps until |ν − target| ≤ tol·target;
2. E: young ← young · E_target / E(ktkn) (the elastic run at the final ktkn; no new run);
3. fc/ft,split: one compression and one splitting run per iteration; a safeguarded secant on
   log(lever) against log(fc/ft) (first step at most ×1.12, then ×1.5; bisection in log once the
   target is bracketed; a run the solver gives up on counts and steps back) until the ratio is within
   tol.  Levers are tried in turn (default ``tan_phi`` then s): when one proves insensitive
   (|d ln R/d ln lever| < 0.2 over two points), the next continues from the best point so far.
   Measured on the default uniform 10 mm prism/disc (seed 1): with frictionless platens fc/ft,split
   ≈ 7.2 and flat in tan_phi from 0.8 to 1.0, in s and in relDuctility (7.3 at 100), rising with the
   interaction radius only to a plateau ≈ 8.2 (1.75–1.85) — the target 8.79 is out of reach; with
   the platens held laterally (``platens="fixed"``, the default: the lab's fc comes from a specimen
   between steel bearing blocks whose end friction confines it, ASTM C39) fc rises by ≈ 20 % and
   fc/ft,split reaches ≈ 8.6;
4. ft,split: ε0 ← ε0 · ft_target / ft with sigma_t scaled alike (s kept; exact, no new run);
5. verification: an elastic, a compression and a splitting run with the final parameters.

Uncertainty: the verification set is repeated on further packing seeds; the scatter of E, ν, fc,
ft,split is mapped to the parameters with the same laws (δyoung/young = δE/E,
δktkn = δν / (dν/dktkn), δs/s = (δR/R)/(d ln R/d ln s), δε0/ε0 = δft/ft).

:func:`transfer` carries calibrated parameters over to another packing (another gradation, seed or
specimen size) with 3 DEM runs per correction instead of a new search: measure, correct by the
same scaling laws and the source calibration's slopes, measure again.

:func:`scale_params` maps calibrated parameters to new targets (E, fc, ft,split at the same ν and
fc/ft ratio exactly; a new fc/ft ratio or ν from the local slopes stored in the calibration).

Public API: :class:`Targets`, :func:`targets_from_yaml`, :class:`Calibrator`, :func:`calibrate`,
:func:`scale_params`, :func:`write_calibration`, :func:`read_calibration`, :func:`run_stage`,
:class:`CalibrationError`.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, asdict, replace

import numpy as np

from dem.experiments import material_tests
from dem.model.cpm import CpmParams

__all__ = ["CalibrationError", "Targets", "targets_from_yaml", "Calibrator", "calibrate", "transfer", "scale_params",
           "write_calibration", "read_calibration", "run_stage", "STAGE"]

STAGE = "calibration"


class CalibrationError(ValueError):
    """Bad calibration input (targets file, parameters) or a calibration that cannot converge."""


@dataclass(frozen=True)
class Targets:
    """Macroscopic targets, SI: E [Pa], nu [-], fc [Pa], ft_split [Pa]."""

    E: float = 30e9
    nu: float = 0.2
    fc: float = 25.13e6
    ft_split: float = 2.86e6

    def __post_init__(self):
        for k in ("E", "fc", "ft_split"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise CalibrationError(f"target {k} must be a finite number > 0, got {v!r}")
        if not (isinstance(self.nu, (int, float)) and 0.0 < self.nu < 0.5):
            raise CalibrationError(f"target nu must be in (0, 0.5), got {self.nu!r}")

    def as_dict(self) -> dict:
        return asdict(self)


def targets_from_yaml(path) -> Targets:
    """Targets from a material file like ``data/seed/material.yaml`` (E_GPa, poisson, fc_MPa,
    ft_split_MPa)."""
    from pathlib import Path

    import stageio

    if not Path(path).exists() and not Path(path).is_symlink():
        raise CalibrationError(f"{path}: no such targets file")
    try:
        d = stageio.load_yaml(Path(path))
    except stageio.YamlError as exc:
        raise CalibrationError(str(exc)) from None
    if not isinstance(d, dict):
        raise CalibrationError(f"{path}: expected a mapping with E_GPa, poisson, fc_MPa, ft_split_MPa")
    need = {"E_GPa": 1e9, "poisson": 1.0, "fc_MPa": 1e6, "ft_split_MPa": 1e6}
    vals = {}
    for k, scale in need.items():
        if k not in d:
            raise CalibrationError(f"{path}: field {k!r} missing (need {', '.join(need)})")
        try:
            vals[k] = float(d[k]) * scale
        except (TypeError, ValueError):
            raise CalibrationError(f"{path}: field {k!r} must be a number, got {d[k]!r}") from None
    try:
        return Targets(E=vals["E_GPa"], nu=vals["poisson"], fc=vals["fc_MPa"], ft_split=vals["ft_split_MPa"])
    except CalibrationError as exc:
        raise CalibrationError(f"{path}: {exc}") from None


def _nu_liao(a):
    return (1.0 - a) / (4.0 + a)


def _alpha_for_nu(nu):
    # inverse of (1 - a)/(4 + a) = nu
    return (1.0 - 4.0 * nu) / (1.0 + nu)


class Calibrator:
    """Runs the virtual tests on fixed specimens and counts the DEM runs.

    prism, disc : (positions, radii) of the compression prism and the splitting disc [m]
    run_kw : extra keywords for the tests (e.g. ``threads``)
    platens : lateral restraint of the uniaxial (elastic and compression) platens, "fixed" (default:
        no slip, the limit of a standard test between steel bearing blocks) or "free" (frictionless,
        YADE's UniaxialStrainer default); see :mod:`dem.experiments.material_tests`
    """

    def __init__(self, prism, disc, run_kw: dict | None = None, log=None, platens: str = "fixed"):
        if platens not in material_tests.PLATENS:
            raise CalibrationError(f"platens: expected one of {', '.join(material_tests.PLATENS)}, got {platens!r}")
        self.platens = platens
        self.prism = prism
        self.disc = disc
        self.run_kw = dict(run_kw or {})
        self.runs = 0
        self.history: list[dict] = []
        self.wall_s = 0.0
        self.log = log

    def _note(self, kind, params, res, **vals):
        self.runs += 1
        self.wall_s += res.wall_s
        row = dict(run=self.runs, test=kind, steps=res.steps, wall_s=res.wall_s,
                   ktkn=params.ktkn, young=params.young, eps0=params.eps0, sigma_t=params.sigma_t,
                   tan_phi=params.tan_phi, **vals)
        self.history.append(row)
        if self.log:
            self.log(row)

    def failed(self, params, exc):
        self.runs += 1
        row = dict(run=self.runs, test="compression", steps=0, wall_s=0.0, ktkn=params.ktkn, young=params.young,
                   eps0=params.eps0, sigma_t=params.sigma_t, tan_phi=params.tan_phi, error=str(exc))
        self.history.append(row)
        if self.log:
            self.log(row)

    def elastic(self, params):
        r = material_tests.uniaxial_test(*self.prism, params, "elastic", platen_restraint=self.platens, **self.run_kw)
        self._note("elastic", params, r, E=r.E, nu=r.nu)
        return r

    def compression(self, params):
        r = material_tests.uniaxial_test(*self.prism, params, "compression", platen_restraint=self.platens, **self.run_kw)
        self._note("compression", params, r, fc=r.peak_stress, E_slope=r.E, nu_slope=r.nu)
        return r

    def split(self, params):
        r = material_tests.splitting_test(*self.disc, params, **self.run_kw)
        self._note("split", params, r, ft_split=r.ft_split)
        return r


def _s_of(p: CpmParams) -> float:
    return p.sigma_t / (p.young * p.eps0)


def _with_s(p: CpmParams, s: float) -> CpmParams:
    return replace(p, sigma_t=s * p.young * p.eps0)


def scale_stresses(p: CpmParams, f: float) -> CpmParams:
    """ε0 × f with sigma_t × f (s = sigma_t/(young ε0) kept): every stress scales by f exactly."""
    return replace(p, eps0=p.eps0 * f, sigma_t=p.sigma_t * f)


def calibrate(cal: Calibrator, targets: Targets, base: CpmParams | None = None, tol: float = 0.02,
              max_iter: int = 10, lever: str | tuple = ("tan_phi", "s")) -> dict:
    """Calibrate ``base`` (its tan_phi, rel_ductility, density, interaction_radius kept) to
    ``targets`` within relative ``tol``; returns a dict with ``params`` (CpmParams), ``achieved``,
    ``runs``, ``history``, ``slopes`` (d ln R/d ln s, dν/dktkn, e(ktkn)=E/young), ``converged``."""
    p = CpmParams() if base is None else base
    levers = (lever,) if isinstance(lever, str) else tuple(lever)
    if not levers or any(lv not in ("tan_phi", "s") for lv in levers):
        raise CalibrationError(f"lever: expected 'tan_phi', 's' or a sequence of them, got {lever!r}")
    inner = 0.5 * tol  # aim inside the band so that the verification lands within tol
    # 1. nu -> ktkn
    pts = []
    a = p.ktkn
    r = cal.elastic(p)
    pts.append((a, r.nu, r.E))
    if abs(r.nu - targets.nu) > inner * targets.nu:
        c = r.nu / _nu_liao(a) if _nu_liao(a) > 0 else 1.0
        a2 = _alpha_for_nu(min(max(targets.nu / c, 1e-3), 0.249))
        a2 = max(a2, 1e-3)
        for _ in range(max_iter):
            r = cal.elastic(replace(p, ktkn=a2))
            pts.append((a2, r.nu, r.E))
            if abs(r.nu - targets.nu) <= inner * targets.nu:
                break
            (a0, n0, _), (a1, n1, _) = pts[-2], pts[-1]
            if n1 == n0:
                break
            a2 = max(1e-3, a1 + (targets.nu - n1) * (a1 - a0) / (n1 - n0))
    best = min(pts, key=lambda t: abs(t[1] - targets.nu))
    a, nu_a, E_a = best
    if len(pts) >= 2:
        srt = sorted(pts)
        dnu = np.polyfit([q[0] for q in srt], [q[1] for q in srt], 1)[0]
    else:
        dnu = float("nan")
    # 2. E -> young
    e_ratio = E_a / p.young
    p = replace(p, ktkn=a, young=targets.E / e_ratio, sigma_t=p.sigma_t * (targets.E / e_ratio) / p.young)
    # 3. fc/ft -> lever(s); 4. ft -> eps0 (exact scaling, applied after every split run so that the
    # next runs are at the right ft level).  When a lever proves insensitive, the next one in
    # ``levers`` continues from the best point so far.
    R_t = targets.fc / targets.ft_split
    spts: list = []  # (lever name, x, R, fc, ft, eps0, params)
    slopes_R = {}
    notes = []
    start = None
    for lv in levers:
        p, res_lv = _ratio_search(cal, p, targets, lv, inner, max_iter, spts, start)
        slopes_R[lv] = res_lv["slope"]
        if res_lv["converged"]:
            break
        notes.append(res_lv["note"])
        if spts:
            start = min(spts, key=lambda t: abs(t[2] - R_t))
            p = start[6]
    if not spts:
        raise CalibrationError("calibration: every compression run failed; no fc/ft_split point")
    best = min(spts, key=lambda t: abs(t[2] - R_t))
    _, x_b, R_b, fc_b, ft_b, eps0_b, p_b = best
    p = scale_stresses(p_b, targets.ft_split / ft_b)
    insensitive = abs(R_b - R_t) > inner * R_t
    # 5. verification
    ve = cal.elastic(p)
    vc = cal.compression(p)
    vs = cal.split(p)
    achieved = dict(E=ve.E, nu=ve.nu, fc=vc.peak_stress, ft_split=vs.ft_split,
                    E_compression_slope=vc.E, strain_at_peak=vc.strain_at_peak)
    rel = {k: achieved[k] / getattr(targets, k) - 1.0 for k in ("E", "nu", "fc", "ft_split")}
    slopes = {"levers": list(levers), "dnu_dktkn": float(dnu), "E_per_young": e_ratio}
    for lv, sl in slopes_R.items():
        slopes["dlnR_dlns" if lv == "s" else "dlnR_dlntanphi"] = sl
    # the lever a later change of fc/ft_split (scale_params) uses: the most effective one measured
    ok = {lv: abs(sl) for lv, sl in slopes_R.items() if sl is not None and math.isfinite(sl)}
    slopes["lever"] = max(ok, key=ok.get) if ok else levers[0]
    return dict(params=p, achieved=achieved, rel_error=rel, converged=all(abs(v) <= tol for v in rel.values()),
                note=("; ".join(notes) + f"; best fc/ft_split {R_b:.3f} vs target {R_t:.3f}") if insensitive else "",
                runs=cal.runs, history=list(cal.history), tol=tol, platens=cal.platens,
                slopes=slopes,
                curves=dict(elastic=ve.curve, compression=vc.curve, split=vs.curve))


def transfer(cal: Calibrator, targets: Targets, params: CpmParams, slopes: dict, tol: float = 0.02,
             max_iter: int = 3) -> dict:
    """Carry calibrated ``params`` (of another packing: another seed, gradation or specimen size)
    over to the packing of ``cal`` with few DEM runs: measure E, ν, fc, ft,split (one elastic, one
    compression, one splitting run), correct with the scaling laws of the module docstring — ktkn
    by ``slopes["dnu_dktkn"]``, young ∝ E, the fc/ft,split lever by its calibrated slope (when
    |d ln R/d ln lever| ≥ 0.2), ε0 ∝ ft,split — and measure again, until all four are within
    ``tol`` or ``max_iter`` measurements were made.  The slopes are the source calibration's (local
    derivatives of the model, assumed to carry over; the measured result says whether they did).
    Returns the dict of :func:`calibrate` (``achieved`` = the last measurement, ``mode`` =
    "transfer")."""
    if not isinstance(params, CpmParams):
        raise CalibrationError("transfer: params must be a CpmParams")
    slopes = dict(slopes or {})
    lever = slopes.get("lever", "s")
    key = "dlnR_dlns" if lever == "s" else "dlnR_dlntanphi"
    slope_R = slopes.get(key)
    dnu = slopes.get("dnu_dktkn")
    p = params
    notes = []
    lever_ok = slope_R is not None and math.isfinite(slope_R) and abs(slope_R) >= 0.2
    for it in range(max_iter):
        ve, vc, vs = cal.elastic(p), cal.compression(p), cal.split(p)
        achieved = dict(E=ve.E, nu=ve.nu, fc=vc.peak_stress, ft_split=vs.ft_split,
                        E_compression_slope=vc.E, strain_at_peak=vc.strain_at_peak)
        rel = {k: achieved[k] / getattr(targets, k) - 1.0 for k in ("E", "nu", "fc", "ft_split")}
        curves = dict(elastic=ve.curve, compression=vc.curve, split=vs.curve)
        # done when all four are met, or E, nu, ft,split are and fc cannot be moved (no usable lever)
        if all(abs(v) <= tol for v in rel.values()) or it == max_iter - 1 or (
                not lever_ok and all(abs(rel[k]) <= tol for k in ("E", "nu", "ft_split"))):
            if not lever_ok and abs(rel["fc"]) > tol and not notes:
                notes.append(f"fc/ft_split {achieved['fc'] / achieved['ft_split']:.3f} vs target "
                             f"{targets.fc / targets.ft_split:.3f}: the source calibration's lever {lever} is "
                             f"insensitive (d ln R/d ln {lever} = {slope_R}); ratio kept")
            break
        young, ktkn, s, tan_phi = p.young, p.ktkn, _s_of(p), p.tan_phi
        if abs(rel["nu"]) > 0.5 * tol and dnu and math.isfinite(dnu) and abs(dnu) > 1e-6:
            ktkn = max(1e-3, ktkn + (targets.nu - ve.nu) / dnu)
        young = young * targets.E / ve.E
        R, R_t = vc.peak_stress / vs.ft_split, targets.fc / targets.ft_split
        if abs(R / R_t - 1.0) > tol:  # (the scaling of fc with young·eps0 holds to ~1 %, measured)
            if lever_ok:
                step = max(-math.log(1.5), min(math.log(1.5), math.log(R_t / R) / slope_R))
                if lever == "s":
                    s = s * math.exp(step)
                else:
                    tan_phi = tan_phi * math.exp(step)
        eps0 = p.eps0 * (targets.ft_split / vs.ft_split) / (young / p.young)
        p = replace(p, young=young, ktkn=ktkn, tan_phi=tan_phi, eps0=eps0, sigma_t=s * young * eps0)
    out_slopes = {**slopes, "E_per_young": achieved["E"] / p.young}
    return dict(params=p, achieved=achieved, rel_error=rel, converged=all(abs(v) <= tol for v in rel.values()),
                note="; ".join(notes), runs=cal.runs, history=list(cal.history), tol=tol, platens=cal.platens,
                slopes=out_slopes, curves=curves, mode="transfer")


def _ratio_search(cal, p, targets, lever, inner, max_iter, spts, start=None):
    """Safeguarded secant on log(lever) against log(fc/ft_split): one compression and one split
    run per iteration (first step at most ×1.12, then ×1.5; bisection in log once bracketed; a run
    the solver gives up on counts and steps back).  Appends (lever, x, R, fc, ft, eps0, params) to
    ``spts``; returns (params, dict(converged, slope, note))."""
    R_t = targets.fc / targets.ft_split
    get = (lambda q: q.tan_phi) if lever == "tan_phi" else _s_of
    put = (lambda q, v: replace(q, tan_phi=v)) if lever == "tan_phi" else _with_s
    lo_x, hi_x = (0.05, 5.0) if lever == "tan_phi" else (0.05, 20.0)
    mine = []
    fails: list[float] = []  # lever values whose compression run the solver gave up on (treated as above)
    x = get(p)
    slope_R = 1.0  # initial guess of d ln R / d ln x
    if start is not None:  # continue from a point already run (by an earlier lever): no new run
        _, _, R0, _, ft0, _, p0 = start
        mine.append((x, R0))
        p = scale_stresses(p0, targets.ft_split / ft0)
        step = math.log(R_t / R0) / slope_R
        x = x * math.exp(max(-math.log(1.12), min(math.log(1.12), step)))
    for _ in range(max_iter):
        p = put(p, x)
        try:
            rc = cal.compression(p)
        except RuntimeError as exc:  # the solver gave up during the loading: count it, step back
            cal.failed(p, exc)
            fails.append(x)
            good = [q for q in mine if q[1] < R_t]
            x = math.sqrt(x * max(good, key=lambda q: q[0])[0]) if good else x / 1.15
            continue
        rs = cal.split(p)
        R = rc.peak_stress / rs.ft_split
        mine.append((x, R))
        spts.append((lever, x, R, rc.peak_stress, rs.ft_split, p.eps0, p))
        p = scale_stresses(p, targets.ft_split / rs.ft_split)
        if abs(R - R_t) <= inner * R_t:
            return p, dict(converged=True, slope=slope_R, note="")
        if len(mine) >= 2:
            (x0, R0), (x1, R1) = mine[-2], mine[-1]
            if R1 != R0 and x1 != x0:
                slope_R = (math.log(R1) - math.log(R0)) / (math.log(x1) - math.log(x0))
        below = [q for q in mine if q[1] < R_t]
        above = [q for q in mine if q[1] > R_t]
        if len(mine) >= 2 and abs(slope_R) < 0.2 and not (below and (above or fails)):
            return p, dict(converged=False, slope=slope_R,
                           note=f"fc/ft_split is insensitive to {lever} (d ln R/d ln {lever} = {slope_R:.3f})")
        step = (math.log(R_t) - math.log(R)) / slope_R if abs(slope_R) > 0.05 else math.copysign(math.log(2.0), math.log(R_t / R))
        cap = math.log(1.12) if len(mine) == 1 else math.log(1.5)  # fc is steep in tan_phi
        step = max(-cap, min(cap, step))
        x_new = x * math.exp(step)
        if below and (above or fails):
            xb = max(below, key=lambda q: q[1])[0]
            xa = min([q[0] for q in above] + fails, key=lambda v: abs(math.log(v / xb)))
            x_new = math.sqrt(min(xa, xb) * max(xa, xb))  # bracketed: bisect in log(lever)
        x = min(hi_x, max(lo_x, x_new))
    return p, dict(converged=False, slope=slope_R, note=f"{lever}: no convergence in {max_iter} iterations")


def seed_scatter(params: CpmParams, specimens, slopes: dict, targets: Targets, run_kw=None,
                 platens: str = "fixed") -> dict:
    """Measure E, ν, fc, ft,split on further packings ``specimens`` = [(seed, prism, disc), ...]
    with ``params`` (3 runs each) and propagate the scatter to the parameters."""
    rows = []
    runs = 0
    for seed, prism, disc in specimens:
        c = Calibrator(prism, disc, run_kw, platens=platens)
        e = c.elastic(params)
        k = c.compression(params)
        s = c.split(params)
        runs += c.runs
        rows.append(dict(seed=int(seed), E=e.E, nu=e.nu, fc=k.peak_stress, ft_split=s.ft_split,
                         n_spheres_prism=int(len(prism[1])), n_spheres_disc=int(len(disc[1]))))
    return dict(per_seed=rows, runs=runs)


def scatter_stats(rows, params: CpmParams, slopes: dict) -> dict:
    """Mean and coefficient of variation of E, ν, fc, ft,split over the per-seed ``rows`` and their
    propagation to the parameters (relative standard deviations; see the module docstring)."""
    out = {}
    if len(rows) < 2:
        return out
    arr = {k: np.array([r[k] for r in rows], float) for k in ("E", "nu", "fc", "ft_split")}
    cv = {k: float(np.std(v, ddof=1) / np.mean(v)) for k, v in arr.items()}
    sd_nu = float(np.std(arr["nu"], ddof=1))
    R = arr["fc"] / arr["ft_split"]
    cvR = float(np.std(R, ddof=1) / np.mean(R))
    d = slopes.get("dnu_dktkn", float("nan"))
    d_ok = bool(d) and math.isfinite(d)
    lever = slopes.get("lever", "s")
    key = "dlnR_dlns" if lever == "s" else "dlnR_dlntanphi"
    rs = abs(float(slopes.get(key) or 1.0))
    rel = dict(young=cv["E"], ktkn=(sd_nu / abs(d) / params.ktkn) if d_ok else None, eps0=cv["ft_split"])
    rel[lever] = cvR / max(rs, 1e-9)
    rel["sigma_t"] = math.sqrt(rel["young"] ** 2 + rel["eps0"] ** 2 + rel.get("s", 0.0) ** 2)
    out["macro_mean"] = {k: float(np.mean(v)) for k, v in arr.items()}
    out["macro_cv"] = cv
    out["ratio_cv"] = cvR
    out["param_rel_sd"] = rel
    out["param_sd"] = {k: (v * getattr(params, k) if v is not None else None)
                       for k, v in rel.items() if k != "s"}
    return out


def scale_params(params: CpmParams, from_targets: Targets, to_targets: Targets, slopes: dict | None = None,
                 ratio: str = "follow") -> CpmParams:
    """Map calibrated ``params`` (which reach ``from_targets``) to ``to_targets`` without DEM runs.

    Exact (scaling laws): young ∝ E and young·ε0 ∝ ft,split (hence fc too), with
    s = sigma_t/(young ε0), ktkn, tan_phi fixed when ν and fc/ft,split are unchanged.  A change of
    ν or of fc/ft,split needs ``slopes`` (``dnu_dktkn``; ``dlnR_dlntanphi`` or ``dlnR_dlns`` per
    ``slopes["lever"]``, from the calibration) and is first-order only.  ``ratio="keep"`` keeps the
    calibrated fc/ft,split (E and ft,split are met exactly, fc follows ft,split); with
    ``"follow"`` a ratio change the model cannot follow (|d ln R/d ln lever| < 0.2, a lever that
    barely moves fc/ft,split) is refused rather than extrapolated.
    """
    if ratio not in ("follow", "keep"):
        raise CalibrationError(f"scale_params: ratio must be 'follow' or 'keep', got {ratio!r}")
    if not isinstance(params, CpmParams):
        raise CalibrationError("params must be a CpmParams")
    f, t = from_targets, to_targets
    ktkn = params.ktkn
    s = _s_of(params)
    young = params.young * t.E / f.E
    eps0 = params.eps0 * (t.ft_split / f.ft_split) / (t.E / f.E)
    dR = math.log((t.fc / t.ft_split) / (f.fc / f.ft_split))
    tan_phi = params.tan_phi
    if abs(dR) > 1e-12 and ratio == "follow":
        lever = (slopes or {}).get("lever", "s")
        key = "dlnR_dlns" if lever == "s" else "dlnR_dlntanphi"
        if not slopes or not slopes.get(key):
            raise CalibrationError(f"scale_params: a new fc/ft_split ratio needs slopes['{key}'] (from the calibration)")
        if abs(slopes[key]) < 0.2:
            raise CalibrationError(
                f"scale_params: fc/ft_split {f.fc / f.ft_split:.3f} -> {t.fc / t.ft_split:.3f} is out of the model's "
                f"reach (d ln R/d ln {lever} = {slopes[key]:.3f}); use ratio='keep' to meet E and ft_split only")
        if lever == "s":
            s = s * math.exp(dR / slopes[key])
        else:
            tan_phi = tan_phi * math.exp(dR / slopes[key])
    if abs(t.nu - f.nu) > 1e-12:
        if not slopes or not slopes.get("dnu_dktkn"):
            raise CalibrationError("scale_params: a new nu needs slopes['dnu_dktkn']")
        ktkn = ktkn + (t.nu - f.nu) / slopes["dnu_dktkn"]
        if ktkn <= 0:
            raise CalibrationError(f"scale_params: nu {t.nu} is out of reach (ktkn would be {ktkn:.3g})")
    return replace(params, young=young, eps0=eps0, ktkn=ktkn, tan_phi=tan_phi, sigma_t=s * young * eps0)


# ----------------------------------------------------------------------------- stage files
def write_calibration(out_h5, result: dict, targets: Targets, scatter: dict | None, params_meta: dict,
                      inputs=()) -> None:
    """Write the "calibration" stage: attrs ``cpm_params`` (JSON of CpmParams fields), ``targets``,
    ``achieved``, ``rel_error``, ``runs``, ``runs_uncertainty``, ``slopes``, ``per_seed``,
    ``uncertainty``, ``history`` (all JSON, SI); datasets ``curves/<test>/<name>``."""
    import stageio

    with stageio.write_stage(out_h5, STAGE, params=params_meta, inputs=[str(p) for p in inputs]) as f:
        J = lambda o: json.dumps(stageio._jsonable(o), sort_keys=True)  # noqa: E731
        f.attrs["cpm_params"] = J(result["params"].as_dict())
        f.attrs["targets"] = J(targets.as_dict())
        f.attrs["achieved"] = J(result["achieved"])
        f.attrs["rel_error"] = J(result["rel_error"])
        f.attrs["converged"] = bool(result["converged"])
        f.attrs["note"] = str(result.get("note", ""))
        f.attrs["runs"] = int(result["runs"])
        f.attrs["slopes"] = J(result["slopes"])
        f.attrs["history"] = J(result["history"])
        f.attrs["wall_s"] = float(result.get("wall_s", 0.0))
        f.attrs["mode"] = str(result.get("mode", "search"))
        f.attrs["n_spheres"] = J(result.get("n_spheres", {}))
        sc = scatter or {}
        f.attrs["runs_uncertainty"] = int(sc.get("runs", 0))
        f.attrs["per_seed"] = J(sc.get("per_seed", []))
        f.attrs["uncertainty"] = J({k: sc[k] for k in ("macro_mean", "macro_cv", "ratio_cv", "param_rel_sd", "param_sd") if k in sc})
        g = f.create_group("curves")
        for test, cur in result.get("curves", {}).items():
            h = g.create_group(test)
            for k, v in cur.items():
                h.create_dataset(k, data=np.asarray(v, float))


def read_calibration(path) -> dict:
    """Read a calibration stage file; ``params`` is a CpmParams, ``targets`` a Targets."""
    import stageio

    with stageio.read_stage(path, STAGE) as f:
        d = {k: json.loads(f.attrs[k]) for k in ("cpm_params", "targets", "achieved", "rel_error", "slopes",
                                                 "history", "per_seed", "uncertainty")}
        d["runs"] = int(f.attrs["runs"])
        d["runs_uncertainty"] = int(f.attrs["runs_uncertainty"])
        d["converged"] = bool(f.attrs["converged"])
        d["wall_s"] = float(f.attrs["wall_s"])
        d["mode"] = str(f.attrs.get("mode", "search"))
        d["n_spheres"] = json.loads(f.attrs.get("n_spheres", "{}"))
    d["params"] = CpmParams(**d["cpm_params"])
    d["targets"] = Targets(**d["targets"])
    return d


def run_stage(out_h5, targets: Targets | str, seeds=(1,), sizes=None, base: dict | None = None, tol: float = 0.02,
              prism_dims=None, disc_dims=None, run_kw=None, log=None, platens: str = "fixed",
              gradation_h5=None, transfer_from=None, solid_fraction=None) -> dict:
    """The calibration stage: calibrate on the first seed's specimens, measure the scatter on the
    others, write ``out_h5``.  targets: a Targets or a material YAML path; platens: the uniaxial
    platens' lateral restraint ("fixed" or "free", see :class:`Calibrator`).

    sizes: a size spec or its dict (:func:`dem.geometry.packing.size_spec`; default uniform 10 mm); a graded
    dict (``{"dmin_mm": ..}``) needs ``gradation_h5`` (a gradation stage file: the combined curve).
    Specimen sizes: ``prism_dims``/``disc_dims`` [m], else the defaults of :mod:`dem.experiments.material_tests`
    for uniform spheres and :func:`dem.experiments.material_tests.specimen_dims_for` (3 x the top size) for a
    graded spec.  transfer_from: a calibration stage file whose parameters are carried over to these
    specimens by :func:`transfer` (3 DEM runs per correction) instead of the full search.
    solid_fraction: the specimens' packing target (None: :func:`dem.geometry.packing.pack`'s default).
    Returns the result dict (with ``scatter``)."""
    from dem.geometry.packing import size_spec
    from dem.geometry.sizes import GradedSizes, UniformSizes

    inputs = []
    if not isinstance(targets, Targets):
        inputs.append(str(targets))
        targets = targets_from_yaml(targets)
    seeds = [int(s) for s in seeds]
    if not seeds or any(s < 0 for s in seeds):
        raise CalibrationError(f"seeds: need at least one non-negative seed, got {seeds!r}")
    spec = UniformSizes(0.010) if sizes is None else size_spec(sizes, gradation_h5)
    if gradation_h5 is not None:
        inputs.append(str(gradation_h5))
    if isinstance(spec, GradedSizes) and (prism_dims is None or disc_dims is None):
        auto_prism, auto_disc = material_tests.specimen_dims_for(spec)
        prism_dims = prism_dims or auto_prism
        disc_dims = disc_dims or auto_disc
    src = None
    if transfer_from is not None:
        src = read_calibration(transfer_from)
        inputs.append(str(transfer_from))
    b = src["params"] if src is not None else material_tests.params_from_dict(base)
    t0 = time.perf_counter()
    specs = []
    for sd in seeds:
        kw = {"relax": True} if solid_fraction is None else {"solid_fraction": float(solid_fraction)}
        pr = material_tests.specimen("compression", spec, sd, prism_dims, **kw)
        dk = material_tests.specimen("split", spec, sd, disc_dims, **kw)
        if sd == seeds[0]:
            phis = dict(prism=float(pr.metrics.get("target_solid_fraction", float("nan"))),
                        disc=float(dk.metrics.get("target_solid_fraction", float("nan"))))
        specs.append((sd, (pr.positions, pr.radii), (dk.positions, dk.radii)))
    cal = Calibrator(specs[0][1], specs[0][2], run_kw, log, platens=platens)
    if src is not None:
        res = transfer(cal, targets, b, src["slopes"], tol=tol)
        res["note"] = "; ".join(x for x in (f"transferred from {transfer_from}", res.get("note", "")) if x)
    else:
        res = calibrate(cal, targets, b, tol=tol)
    scatter = (seed_scatter(res["params"], specs[1:], res["slopes"], targets, run_kw, platens=platens)
               if len(specs) > 1 else {})
    # the calibration seed's own verification joins the per-seed table
    if scatter:
        a = res["achieved"]
        scatter["per_seed"].insert(0, dict(seed=seeds[0], E=a["E"], nu=a["nu"], fc=a["fc"], ft_split=a["ft_split"],
                                            n_spheres_prism=int(len(specs[0][1][1])),
                                            n_spheres_disc=int(len(specs[0][2][1]))))
        scatter.update(scatter_stats(scatter["per_seed"], res["params"], res["slopes"]))
    res["wall_s"] = time.perf_counter() - t0
    res["scatter"] = scatter
    res["n_spheres"] = dict(prism=int(len(specs[0][1][1])), disc=int(len(specs[0][2][1])),
                            prism_solid_fraction_target=phis["prism"], disc_solid_fraction_target=phis["disc"])
    meta = dict(seeds=seeds, sizes=(spec.describe() if isinstance(spec, GradedSizes) else
                                   sizes if sizes is not None else {"diameter_mm": 10.0}),
                base=b.as_dict(), tol=tol, platens=platens, mode=res.get("mode", "search"),
                solid_fraction=solid_fraction,
                transfer_from=str(transfer_from) if transfer_from is not None else None,
                prism_dims=list(prism_dims or material_tests.PRISM), disc_dims=list(disc_dims or material_tests.DISC))
    write_calibration(out_h5, res, targets, scatter, meta, inputs)
    return res
