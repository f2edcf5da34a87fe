"""Virtual material tests on the beam's particle model: uniaxial compression / tension of a prism
or cylinder and the Brazilian splitting test of a disc.

Same sphere model as the beam (same size spec, same :class:`dem.model.cpm.CpmParams`), loaded like the
YADE peer script ``/work/shared/peers/yade/prism_cpm.py`` (``UniaxialStrainer`` with
``uniaxialTestFeatures(axis=2)``, ``blockDisplacements=False``, ``blockRotations=False``,
``setSpeeds=True``):

* platens = the spheres whose centre lies within ``dist_factor·r`` (YADE ``distFactor=2.2``) of
  the specimen's end faces along the loading axis (YADE ``negPosExtremeIds``: the end face is the
  axis-aligned bounding box of the spheres); each end moves as one body along the axis (axial DOF
  blocked, speed ±½·rate·L0, YADE ``asymmetry=0``), free laterally and in rotation
  (``platen_restraint="free"``, YADE's ``blockDisplacements=False``: frictionless platens), or
  held laterally as well (``platen_restraint="fixed"``: the no-slip limit of the end friction of
  steel bearing blocks on an uncapped specimen, ASTM C39/C39M "Apparatus — bearing blocks"; the end
  restraint confines the specimen ends and raises the measured strength, the reason for the
  standard height/diameter of 2 — Neville, *Properties of Concrete*, "Effect of end restraint";
  real friction restrains partially, so "fixed" is the upper limit);
* ``set_speeds``: every sphere starts with the axial velocity of the homogeneous strain-rate field
  (YADE ``setSpeeds=True``), so no stress wave runs through the specimen at the start;
* strain = change of the platen distance / its initial value (mean axial coordinate of each
  platen group); stress = mean of the two platen reactions / cross-section area;
* stop (YADE's ``rec()``) once |σ| < ``stop_ratio``·peak after ``min_records`` records, or
  |ε| > ``max_strain``.

Measured: E = least-squares slope of σ(ε) over the pre-peak points with 10 % < σ/peak < 40 %
(YADE's script uses the same window, end points only); ν = −(lateral strain)/(axial strain) over
the same window, the lateral strain being the change of the mean distance between opposite side
faces (spheres within one radius of the side face, middle half of the height; radial for a
cylinder), the axial strain measured on the same middle half (two gauge bands at ¼ and ¾ height);
peak stress and strain at peak.

Brazilian splitting: a disc (``Cylinder`` of diameter D and thickness L, axis z) loaded along x by
two glued strips — the spheres of the outermost layer along the two opposite generators at
x = min, max within ``strip_width/2`` of the diametral plane y = yc — moving together along x;
ft,split = 2 P / (π D L) with P the peak load (ASTM C496/C496M, "Calculation":
T = 2P/(πld)).  ASTM C496 bearing strips are 1 in (25 mm) wide, 1/8 in (3 mm) thick, for a
6 in (150 mm) cylinder, i.e. width/D = 1/6; that ratio is the default here.

Loading rate: ``rate=None`` takes YADE's script values (0.05 /s tension, 0.5 /s
compression; splitting 0.2 /s of δ/D, where 0.2 and 0.5 /s gave ft,split within 0.6 % on the
default disc) for young 30 GPa, ε0 1e-4, ρ 2500, scaled by (ε0/1e-4)·sqrt((young/ρ)/(30e9/2500)),
which keeps the number of time steps to the peak, hence the dynamic similarity, when young or ε0
change: the scaling laws of the calibration (stresses ∝ young·ε0 at fixed sigma_t/(young·ε0),
ktkn, tanφ, relDuctility) then hold exactly, not only quasi-statically.

Public API: :class:`UniaxialResult`, :class:`SplitResult`, :func:`default_rate`,
:func:`uniaxial_test`, :func:`splitting_test`, :func:`specimen`,
:func:`write_result`, :func:`read_result`, :func:`run_stage`, :class:`MaterialTestError`.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from dem.model.boundary import PrescribedGroup
from dem.experiments.analysis import prepeak_slope, prepeak_window
from dem.model.cpm import CpmParams
from dem.model.simulation import Simulation

__all__ = ["MaterialTestError", "UniaxialResult", "SplitResult", "default_rate", "uniaxial_test",
           "splitting_test", "specimen", "write_result", "read_result", "run_stage",
           "split_strength", "STAGE", "TESTS"]

STAGE = "material_test"
TESTS = ("compression", "tension", "split", "elastic")

# YADE prism_cpm.py defaults: RATE 0.05 (tension) / 0.5 (compression) [1/s] for this material
_REF = dict(young=30e9, eps0=1e-4, density=2500.0)
_REF_RATE = {"tension": 0.05, "compression": 0.5, "split": 0.2, "elastic": 0.05}


class MaterialTestError(ValueError):
    """Bad input of a virtual material test."""


def default_rate(test: str, params: CpmParams) -> float:
    """YADE's loading rate for ``test`` scaled to ``params`` (see the module docstring) [1/s]."""
    if test not in _REF_RATE:
        raise MaterialTestError(f"test: expected one of {', '.join(TESTS)}, got {test!r}")
    c = math.sqrt(params.young / params.density)
    c_ref = math.sqrt(_REF["young"] / _REF["density"])
    return _REF_RATE[test] * (params.eps0 / _REF["eps0"]) * (c / c_ref)


def split_strength(peak_load, diameter, length):
    """Splitting tensile strength 2P/(π D L) [Pa] (ASTM C496/C496M), P [N], D, L [m]."""
    if not (diameter > 0 and length > 0):
        raise MaterialTestError("split_strength: diameter and length must be > 0")
    return 2.0 * float(peak_load) / (math.pi * float(diameter) * float(length))


@dataclass
class UniaxialResult:
    """Result of :func:`uniaxial_test` (SI units; stresses and strains positive in the test's sense).

    E [Pa], nu [-], peak_stress [Pa], strain_at_peak [-], curve: dict of arrays ``strain``,
    ``stress`` [Pa], ``lateral_strain``, ``axial_strain_gauge`` (middle-half gauge), ``time_s``;
    steps, wall_s (stepping), n_spheres, n_bonds, area [m²], length0 [m], rate [1/s], test.
    """

    test: str
    E: float
    nu: float
    peak_stress: float
    strain_at_peak: float
    curve: dict
    steps: int
    wall_s: float
    n_spheres: int
    n_bonds: int
    area: float
    length0: float
    rate: float
    n_platen: tuple = (0, 0)
    damaged_fraction: float = 0.0
    solver_abort: str = ""
    platen_restraint: str = "free"

    def summary(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k != "curve"}
        d["n_platen"] = list(self.n_platen)
        return d


@dataclass
class SplitResult:
    """Result of :func:`splitting_test`: ft_split [Pa] = 2P/(πDL), peak_load [N], diameter,
    length [m], curve: ``displacement`` (diametral, m), ``load`` [N], ``time_s``; steps, wall_s."""

    test: str
    ft_split: float
    peak_load: float
    displacement_at_peak: float
    diameter: float
    length: float
    curve: dict
    steps: int
    wall_s: float
    n_spheres: int
    n_bonds: int
    rate: float
    n_strip: tuple = (0, 0)
    damaged_fraction: float = 0.0
    solver_abort: str = ""

    def summary(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k != "curve"}
        d["n_strip"] = list(self.n_strip)
        return d


def _check_spheres(positions, radii):
    pos = np.asarray(positions, float)
    if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 2:
        raise MaterialTestError(f"positions: expected an (n, 3) array with n >= 2, got shape {pos.shape}")
    rad = np.asarray(radii, float)
    if rad.ndim == 0:
        rad = np.full(pos.shape[0], float(rad))
    if rad.shape != (pos.shape[0],) or not np.all(rad > 0):
        raise MaterialTestError("radii: expected (n,) positive radii matching positions")
    return pos, rad


def extreme_ids(pos, rad, axis: int, dist_factor: float = 2.2):
    """YADE ``negPosExtremeIds``: spheres whose centre is within ``dist_factor``·r of the
    bounding-box faces (min of z−r, max of z+r) along ``axis``.  Returns (neg, pos) index arrays."""
    lo = float(np.min(pos[:, axis] - rad))
    hi = float(np.max(pos[:, axis] + rad))
    neg = np.nonzero(pos[:, axis] - dist_factor * rad < lo)[0]
    posi = np.nonzero(pos[:, axis] + dist_factor * rad > hi)[0]
    return neg, posi


def _damaged_fraction(sim, eps0):
    k = sim.bonds.kappa
    return float(np.mean(k > eps0)) if k.size else 0.0


def _run_guarded(sim, max_steps, rec, every, rows, col):
    """Run the loading; a solver failure after the peak (stress below 90 % of the peak) ends the
    test with the peak known and is reported in the result (``solver_abort``); before the peak it
    is re-raised."""
    step0 = sim.step_count
    try:
        sim.run(int(max_steps), rec, every=int(every))
        return sim.step_count - step0, ""
    except RuntimeError as exc:
        ys = [r[col] for r in rows]
        if len(ys) > 2 and ys[-1] < 0.9 * max(ys):
            return sim.step_count - step0, f"solver stopped after the peak: {exc}"
        raise


def uniaxial_test(positions, radii, params: CpmParams | None = None, test: str = "compression", *,
                  axis: int = 2, rate: float | None = None, area: float | None = None,
                  cross_section: str = "box", dist_factor: float = 2.2, set_speeds: bool = True,
                  damping: float = 0.2, dt_safety: float = 0.8, record_every: int = 20,
                  max_strain: float = 0.01, stop_ratio: float = 0.5, min_records: int = 50,
                  elastic_strain: float | None = None, max_steps: int = 400000,
                  platens=None, gauge_length: float | None = None, platen_restraint: str = "free",
                  threads: int | None = None) -> UniaxialResult:
    """Uniaxial compression/tension of a prism or cylinder (see the module docstring).

    positions (n,3) [m], radii (n,) [m]; params: CPM material; test: "compression", "tension" or
    "elastic" (compression stopped at ``elastic_strain``, default 0.3·ε0, before any bond yields;
    gives E and ν only).  area: cross-section [m²] (default: bounding-box section for
    ``cross_section="box"``, π D²/4 of the bounding box for ``"cylinder"``).  platens: optional
    (neg_ids, pos_ids) to use instead of YADE's extreme-layer rule (for the YADE cross-check).
    platen_restraint: "free" (frictionless, YADE's default) or "fixed" (no lateral slip at the
    platens; see the module docstring).
    gauge_length: length that divides the platen displacement [m] (default: the initial distance
    of the platen groups' mean axial coordinates; YADE's UniaxialStrainer uses the distance of
    the first sphere of each group, ``originalLength``).
    """
    params = CpmParams() if params is None else params
    pos, rad = _check_spheres(positions, radii)
    rate, elastic_strain = _check_uniaxial(test, axis, cross_section, platen_restraint, params, rate, elastic_strain)
    sign = 1.0 if test == "tension" else -1.0
    lat = [a for a in range(3) if a != axis]
    lo_b = np.min(pos - rad[:, None], axis=0)
    hi_b = np.max(pos + rad[:, None], axis=0)
    area = _cross_section_area(hi_b - lo_b, lat, cross_section) if area is None else area
    if not area > 0:
        raise MaterialTestError(f"area must be > 0, got {area!r}")
    neg, top = _platen_ids(pos, rad, axis, dist_factor, platens)
    z_neg0 = float(pos[neg, axis].mean())
    z_top0 = float(pos[top, axis].mean())
    L0 = z_top0 - z_neg0
    Lg = L0 if gauge_length is None else float(gauge_length)
    if not Lg > 0:
        raise MaterialTestError(f"gauge_length must be > 0, got {gauge_length!r}")
    sim = Simulation(pos, rad, params, damping=damping, dt_safety=dt_safety, threads=threads)
    _load_platens(sim, pos, axis, sign, neg, top, z_neg0, z_top0, 0.5 * rate * Lg, platen_restraint, set_speeds)
    gauges = _Gauges(sim, pos, rad, axis, lat, lo_b, hi_b, z_neg0, z_top0, cross_section)
    rec = _UniaxialRecorder(sim, test, axis, sign, area, L0, Lg, gauges, elastic_strain, stop_ratio, min_records,
                            max_strain, sim.internal_index(top), sim.internal_index(neg))

    t0 = time.perf_counter()
    steps, abort = _run_guarded(sim, max_steps, rec, record_every, rec.rows, 2)
    wall = time.perf_counter() - t0
    a = np.array(rec.rows, float).reshape(-1, 5)
    t_s, strain, stress, latr, gst = a.T
    ip = int(np.argmax(stress))
    E, nu = _elastic_constants(test, strain, stress, latr, gst)
    curve = dict(time_s=t_s, strain=strain, stress=stress, lateral_strain=latr, axial_strain_gauge=gst)
    return UniaxialResult(test=test, E=E, nu=nu, peak_stress=float(stress[ip]), strain_at_peak=float(strain[ip]),
                          curve=curve, steps=int(steps), wall_s=wall, n_spheres=int(pos.shape[0]),
                          n_bonds=int(sim.n_bonds), area=float(area), length0=float(L0), rate=float(rate),
                          n_platen=(int(neg.size), int(top.size)), platen_restraint=platen_restraint,
                          damaged_fraction=_damaged_fraction(sim, params.eps0),
                          solver_abort=abort or ("stopped: stress rose above the first peak after softening"
                                                 if rec.rose_again else ""))


def _check_uniaxial(test, axis, cross_section, platen_restraint, params, rate, elastic_strain):
    """Validated (strain rate [1/s], elastic-test end strain or None) of :func:`uniaxial_test`."""
    if test not in ("compression", "tension", "elastic"):
        raise MaterialTestError(f"test: expected compression, tension or elastic, got {test!r}")
    if axis not in (0, 1, 2):
        raise MaterialTestError(f"axis: expected 0, 1 or 2, got {axis!r}")
    if cross_section not in ("box", "cylinder"):
        raise MaterialTestError(f"cross_section: expected box or cylinder, got {cross_section!r}")
    if platen_restraint not in PLATENS:
        raise MaterialTestError(f"platen_restraint: expected one of {', '.join(PLATENS)}, got {platen_restraint!r}")
    if rate is None:
        rate = default_rate(test, params)
    if not (rate > 0 and math.isfinite(rate)):
        raise MaterialTestError(f"rate: must be a finite strain rate > 0 [1/s], got {rate!r}")
    if test == "elastic":
        elastic_strain = 0.3 * params.eps0 if elastic_strain is None else float(elastic_strain)
        if not elastic_strain > 0:
            raise MaterialTestError("elastic_strain must be > 0")
    return rate, elastic_strain


def _cross_section_area(ext, lat, cross_section) -> float:
    """The loaded section [m²] from the bounding-box extents: the box section, or π D²/4 of a
    cylinder whose D is the mean lateral extent."""
    if cross_section == "box":
        return float(ext[lat[0]] * ext[lat[1]])
    return float(math.pi * 0.25 * (0.5 * (ext[lat[0]] + ext[lat[1]])) ** 2)


def _platen_ids(pos, rad, axis, dist_factor, platens):
    """(negative, positive) platen sphere ids: YADE's extreme-layer rule, or the given pair."""
    if platens is None:
        neg, top = extreme_ids(pos, rad, axis, dist_factor)
    else:
        neg, top = (np.asarray(platens[0], np.int64), np.asarray(platens[1], np.int64))
    if neg.size == 0 or top.size == 0 or np.intersect1d(neg, top).size:
        raise MaterialTestError("platen layers are empty or overlap: the specimen is too short")
    return neg, top


def _load_platens(sim, pos, axis, sign, neg, top, z_neg0, z_top0, v_half, platen_restraint, set_speeds):
    """Both platen layers move apart (tension) or together at ``v_half`` each; with
    ``set_speeds`` the specimen starts with the matching linear velocity field (no impact)."""
    d = np.zeros(3)
    d[axis] = sign
    pd = "xyz"[axis] if platen_restraint == "free" else "xyz"  # fixed: lateral DOFs held too
    sim.add_group(PrescribedGroup(top, tuple(d), [0.0], [v_half], dofs=pd, name="platen+"))
    sim.add_group(PrescribedGroup(neg, tuple(-d), [0.0], [v_half], dofs=pd, name="platen-"))
    if set_speeds:
        zc = 0.5 * (z_top0 + z_neg0)
        v = np.zeros_like(pos)
        v[:, axis] = sign * (2.0 * v_half / (z_top0 - z_neg0)) * (pos[:, axis] - zc)
        v[top, axis] = sign * v_half
        v[neg, axis] = -sign * v_half
        sim.set_velocities(v)


class _Gauges:
    """The lateral strain (faces of a prism, or the mantle of a cylinder) and the axial gauge
    strain, both over the middle half of the height, from the simulation's internal positions."""

    def __init__(self, sim, pos, rad, axis, lat, lo_b, hi_b, z_neg0, z_top0, cross_section):
        self.axis, self.lat = axis, lat
        L0 = z_top0 - z_neg0
        mid = (pos[:, axis] > z_neg0 + 0.25 * L0) & (pos[:, axis] < z_top0 - 0.25 * L0)
        self.faces = []
        self.radial = None
        if cross_section == "box":
            for a in lat:
                fm = np.nonzero(mid & (pos[:, a] - rad < lo_b[a] + rad))[0]
                fp = np.nonzero(mid & (pos[:, a] + rad > hi_b[a] - rad))[0]
                if fm.size and fp.size:
                    self.faces.append((a, sim.internal_index(fm), sim.internal_index(fp)))
        else:
            c = 0.5 * (lo_b + hi_b)
            ext = hi_b - lo_b
            rr = np.hypot(pos[:, lat[0]] - c[lat[0]], pos[:, lat[1]] - c[lat[1]])
            R = 0.25 * (ext[lat[0]] + ext[lat[1]])
            sel = np.nonzero(mid & (rr + rad > R - rad))[0]
            self.radial = (sim.internal_index(sel), c) if sel.size else None
        g_lo = np.nonzero(np.abs(pos[:, axis] - (z_neg0 + 0.25 * L0)) < rad)[0]
        g_hi = np.nonzero(np.abs(pos[:, axis] - (z_top0 - 0.25 * L0)) < rad)[0]
        self.gauge = (sim.internal_index(g_lo), sim.internal_index(g_hi)) if g_lo.size and g_hi.size else None
        self.p0 = sim.pos.copy()

    def lateral(self, P) -> float:
        p0, lat = self.p0, self.lat
        vals = []
        for a, fm, fp in self.faces:
            w0 = p0[fp, a].mean() - p0[fm, a].mean()
            vals.append((P[fp, a].mean() - P[fm, a].mean()) / w0 - 1.0)
        if self.radial is not None:
            ids, c = self.radial
            r0 = np.hypot(p0[ids, lat[0]] - c[lat[0]], p0[ids, lat[1]] - c[lat[1]])
            r1 = np.hypot(P[ids, lat[0]] - c[lat[0]], P[ids, lat[1]] - c[lat[1]])
            vals.append(r1.mean() / r0.mean() - 1.0)
        return float(np.mean(vals)) if vals else float("nan")

    def axial(self, P) -> float:
        if self.gauge is None:
            return float("nan")
        p0, ax, (lo, hi) = self.p0, self.axis, self.gauge
        a0 = p0[hi, ax].mean() - p0[lo, ax].mean()
        return float((P[hi, ax].mean() - P[lo, ax].mean()) / a0 - 1.0)


class _UniaxialRecorder:
    """Called every ``record_every`` steps: appends (time, strain, stress, lateral strain, gauge
    strain), signed so that the test's own direction is positive, and says when to stop: the
    elastic strain reached; the stress down to ``stop_ratio`` of its peak; ``max_strain``; or a
    rise above the first peak after softening below 80 % of it — not the material's response
    (seen with the solver's lost-contact failure): the test ends at the softening."""

    def __init__(self, sim, test, axis, sign, area, L0, Lg, gauges, elastic_strain, stop_ratio, min_records,
                 max_strain, i_top, i_neg):
        self.test, self.axis, self.sign, self.area, self.L0, self.Lg = test, axis, sign, area, L0, Lg
        self.gauges, self.elastic_strain, self.stop_ratio = gauges, elastic_strain, stop_ratio
        self.min_records, self.max_strain, self.i_top, self.i_neg = min_records, max_strain, i_top, i_neg
        self.rows = []
        self.first_soft = None  # index of the first record below 80 % of the peak
        self.rose_again = False

    def __call__(self, s) -> bool:
        P, ax, sign, rows = s.pos, self.axis, self.sign, self.rows
        e = (P[self.i_top, ax].mean() - P[self.i_neg, ax].mean() - self.L0) / self.Lg
        f_top = s.force[self.i_top, ax].sum()
        f_neg = s.force[self.i_neg, ax].sum()
        stress = 0.5 * (f_neg - f_top) / self.area      # > 0 in tension
        rows.append((s.time, sign * e, sign * stress, sign * self.gauges.lateral(P), sign * self.gauges.axial(P)))
        if self.test == "elastic":
            return abs(e) >= self.elastic_strain
        ext_s = max(r[2] for r in rows)
        if ext_s > 0 and rows[-1][2] < self.stop_ratio * ext_s and len(rows) > self.min_records:
            return True
        if self.first_soft is None and ext_s > 0 and rows[-1][2] < 0.8 * ext_s:
            self.first_soft = len(rows) - 1
        if self.first_soft is not None and rows[-1][2] > max(r[2] for r in rows[: self.first_soft + 1]):
            rows.pop()
            self.rose_again = True
            return True
        return abs(e) > self.max_strain


def _elastic_constants(test, strain, stress, latr, gst):
    """(E [Pa], ν) of a uniaxial curve: the elastic test fits the part above 30 % of its end
    strain; a test to failure fits E by :func:`dem.experiments.analysis.prepeak_slope` and ν over 10–40 % of the peak stress."""
    if test == "elastic":
        m = strain > 0.3 * strain.max()
        E = float(np.polyfit(strain[m], stress[m], 1)[0]) if m.sum() >= 2 else float("nan")
        ok = m & np.isfinite(gst) & np.isfinite(latr)
        nu = float(-np.polyfit(gst[ok], latr[ok], 1)[0]) if ok.sum() >= 2 else float("nan")
    else:
        E = prepeak_slope(strain, stress)
        m = prepeak_window(stress, 0.1, 0.4) & np.isfinite(gst) & np.isfinite(latr)
        nu = float(-np.polyfit(gst[m], latr[m], 1)[0]) if m.sum() >= 2 else float("nan")
    return E, nu


def splitting_test(positions, radii, params: CpmParams | None = None, *, rate: float | None = None,
                   strip_width: float | None = None, diameter: float | None = None,
                   length: float | None = None, damping: float = 0.2, dt_safety: float = 0.8,
                   record_every: int = 20, max_strain: float = 0.01, stop_ratio: float = 0.5,
                   min_records: int = 50, max_steps: int = 400000,
                   threads: int | None = None) -> SplitResult:
    """Brazilian splitting of a disc whose axis is z, loaded along x (see the module docstring).

    rate: diametral displacement rate / D [1/s] (default YADE's tension rate, scaled);
    strip_width: width of each glued strip [m] (default D/6, ASTM C496's 25 mm / 150 mm);
    diameter, length: D and L of the formula (default: the spheres' bounding box).
    """
    params = CpmParams() if params is None else params
    pos, rad = _check_spheres(positions, radii)
    lo_b = np.min(pos - rad[:, None], axis=0)
    hi_b = np.max(pos + rad[:, None], axis=0)
    D = float(0.5 * ((hi_b - lo_b)[0] + (hi_b - lo_b)[1])) if diameter is None else float(diameter)
    Lz = float((hi_b - lo_b)[2]) if length is None else float(length)
    if not (D > 0 and Lz > 0):
        raise MaterialTestError("diameter and length must be > 0")
    w = D / 6.0 if strip_width is None else float(strip_width)
    if not (0 < w < D):
        raise MaterialTestError(f"strip_width must be in (0, D), got {w!r}")
    rate = default_rate("split", params) if rate is None else float(rate)
    if not (rate > 0 and math.isfinite(rate)):
        raise MaterialTestError(f"rate: must be > 0 [1/s], got {rate!r}")
    yc = 0.5 * (lo_b[1] + hi_b[1])
    band = np.abs(pos[:, 1] - yc) < 0.5 * w
    cand = np.nonzero(band)[0]
    if cand.size == 0:
        raise MaterialTestError("no sphere in the strip band")
    xmin = np.min(pos[cand, 0] - rad[cand])
    xmax = np.max(pos[cand, 0] + rad[cand])
    neg = cand[pos[cand, 0] - rad[cand] < xmin + rad[cand]]
    top = cand[pos[cand, 0] + rad[cand] > xmax - rad[cand]]
    if neg.size == 0 or top.size == 0:
        raise MaterialTestError("empty loading strip")
    v_half = 0.5 * rate * D
    sim = Simulation(pos, rad, params, damping=damping, dt_safety=dt_safety, threads=threads)
    sim.add_group(PrescribedGroup(top, (-1.0, 0.0, 0.0), [0.0], [v_half], dofs="x", name="strip+"))
    sim.add_group(PrescribedGroup(neg, (1.0, 0.0, 0.0), [0.0], [v_half], dofs="x", name="strip-"))
    i_top = sim.internal_index(top)
    i_neg = sim.internal_index(neg)
    x0 = sim.pos[i_top, 0].mean() - sim.pos[i_neg, 0].mean()
    rows = []

    def rec(s):
        dx = x0 - (s.pos[i_top, 0].mean() - s.pos[i_neg, 0].mean())
        load = 0.5 * (s.force[i_top, 0].sum() - s.force[i_neg, 0].sum())  # compressive load > 0
        rows.append((s.time, dx, load))
        pk = max(r[2] for r in rows)
        if pk > 0 and load < stop_ratio * pk and len(rows) > min_records:
            return True
        return dx / D > max_strain

    t0 = time.perf_counter()
    steps, abort = _run_guarded(sim, max_steps, rec, record_every, rows, 2)
    wall = time.perf_counter() - t0
    a = np.array(rows, float).reshape(-1, 3)
    ip = int(np.argmax(a[:, 2]))
    P = float(a[ip, 2])
    curve = dict(time_s=a[:, 0], displacement=a[:, 1], load=a[:, 2])
    return SplitResult(test="split", ft_split=split_strength(P, D, Lz), peak_load=P,
                       displacement_at_peak=float(a[ip, 1]), diameter=D, length=Lz, curve=curve,
                       steps=int(steps), wall_s=wall, n_spheres=int(pos.shape[0]), n_bonds=int(sim.n_bonds),
                       rate=float(rate), n_strip=(int(neg.size), int(top.size)),
                       damaged_fraction=_damaged_fraction(sim, params.eps0), solver_abort=abort)


# ----------------------------------------------------------------------------- specimens
#: default specimen sizes [m]: YADE prism (105 × 105 × 210 mm); Brazilian disc 100 × 50 mm
PRISM = (0.105, 0.105, 0.21)
#: lateral restraint of the uniaxial platens (see the module docstring)
PLATENS = ("free", "fixed")
DISC = (0.100, 0.050)


#: standard cylinder diameters [m] for specimens of a graded packing (:func:`specimen_dims_for`)
CYLINDER_DIAMETERS_M = (0.100, 0.150, 0.200, 0.250, 0.300)


def specimen_dims_for(spec) -> tuple[tuple, tuple]:
    """Prism (W, W, 2W) and disc (D, D/2) dimensions [m] for the material tests of a size spec:
    D the smallest standard cylinder diameter of :data:`CYLINDER_DIAMETERS_M` at least 3 x the
    largest sphere (ASTM C31/C192: the cylinder diameter at least 3 x the nominal maximum size of
    the coarse aggregate; the top sphere size bounds that size from above).  The prism has the
    cylinder's diameter as side and its 2:1 slenderness."""
    need = 3.0 * float(spec.d_max)
    D = next((d for d in CYLINDER_DIAMETERS_M if d >= need - 1e-12), None)
    if D is None:
        raise MaterialTestError(f"the largest sphere ({1e3 * spec.d_max:g} mm) needs a specimen over "
                                f"{1e3 * CYLINDER_DIAMETERS_M[-1]:g} mm (3 x the top size)")
    return (D, D, 2.0 * D), (D, 0.5 * D)


def specimen(test: str, sizes=None, seed: int = 0, dims=None, cylinder: bool = False, relax: bool = False,
             **pack_kw):
    """Pack the specimen of ``test`` with ``dem.geometry.packing.pack`` (same size spec as the beam).

    sizes: a size spec or a dict for :func:`dem.geometry.packing.size_spec` (default uniform 10 mm);
    dims: (W, W, H) of the prism, (D, H) of a cylinder/disc [m]; pack_kw: for ``pack``
    (e.g. ``solid_fraction``).  relax: when no ``solid_fraction`` is given and the packing's
    default target cannot be reached in this container (walls loosen a packing of large spheres
    in a small specimen), retry 0.02 lower, down to 0.55 (the target used is in the packing's
    ``target_solid_fraction`` metric).
    Returns a :class:`dem.geometry.packing.Packing`.
    """
    from dem.geometry.packing import Box, Cylinder, pack, size_spec
    from dem.geometry.sizes import UniformSizes

    spec = UniformSizes(0.010) if sizes is None else size_spec(sizes)
    if test == "split":
        D, L = DISC if dims is None else dims
        shape = Cylinder(0.5 * D, L)
    elif cylinder:
        D, H = (0.100, 0.200) if dims is None else dims
        shape = Cylinder(0.5 * D, H)
    else:
        W, B, H = PRISM if dims is None else dims
        shape = Box(W, B, H)
    if not relax or pack_kw.get("solid_fraction") is not None:
        return pack(shape, spec, seed, **pack_kw)
    from dem.geometry.packing import PackingError, default_solid_fraction

    phi = default_solid_fraction(spec)
    while True:
        try:
            return pack(shape, spec, seed, solid_fraction=phi, **pack_kw)
        except PackingError:
            if phi - 0.02 < 0.55 - 1e-9:
                raise
            phi = round(phi - 0.02, 4)


def run_test(test: str, positions, radii, params: CpmParams, shape_kind: str = "box", **kw):
    """Dispatch to :func:`uniaxial_test` / :func:`splitting_test`."""
    if test == "split":
        return splitting_test(positions, radii, params, **kw)
    if test not in ("compression", "tension", "elastic"):
        raise MaterialTestError(f"test: expected one of {', '.join(TESTS)}, got {test!r}")
    return uniaxial_test(positions, radii, params, test, cross_section="cylinder" if shape_kind == "cylinder" else "box", **kw)


# ----------------------------------------------------------------------------- stage files
def write_result(res, out_h5, params: CpmParams, inputs=(), extra: dict | None = None) -> None:
    """Write a "material_test" stage file: datasets ``curve/<name>`` (SI), attrs ``test``,
    ``result`` (JSON summary), ``cpm_params`` (JSON of the CpmParams fields)."""
    import stageio

    summ = res.summary()
    with stageio.write_stage(out_h5, STAGE, params=dict(test=res.test, material=params.as_dict(), **(extra or {})),
                             inputs=[str(p) for p in inputs]) as f:
        f.attrs["test"] = res.test
        f.attrs["result"] = json.dumps(stageio._jsonable(summ), sort_keys=True)
        f.attrs["cpm_params"] = json.dumps(params.as_dict(), sort_keys=True)
        g = f.create_group("curve")
        for k, v in res.curve.items():
            g.create_dataset(k, data=np.asarray(v, float))
        units = dict(time_s="s", strain="1", stress="Pa", lateral_strain="1", axial_strain_gauge="1",
                     displacement="m", load="N")
        for k in g:
            g[k].attrs["unit"] = units.get(k, "")


def read_result(path) -> dict:
    """Read a material-test stage file: {"test", "result", "cpm_params", "curve": {...}}."""
    import stageio

    with stageio.read_stage(path, STAGE) as f:
        out = dict(test=str(f.attrs["test"]), result=json.loads(f.attrs["result"]),
                   cpm_params=json.loads(f.attrs["cpm_params"]),
                   curve={k: np.asarray(f["curve"][k][...]) for k in f["curve"]})
    return out


def params_from_dict(material: dict | None) -> CpmParams:
    """CpmParams from a dict of field names (SI); unknown names are an error."""
    try:
        return CpmParams.from_dict(material)
    except ValueError as exc:
        raise MaterialTestError(str(exc)) from None


def run_stage(out_h5, test: str, packing_h5=None, sizes=None, seed: int = 0, material: dict | None = None,
              material_h5=None, dims=None, cylinder: bool = False, **kw):
    """The material-test stage: a packing file (or a fresh packing of ``sizes``/``seed``) in,
    a "material_test" stage file out.  material: CpmParams overrides (SI), applied over a
    calibration stage file's ``cpm_params`` when ``material_h5`` is given.  Returns the result."""
    if test not in TESTS:
        raise MaterialTestError(f"test: expected one of {', '.join(TESTS)}, got {test!r}")
    inputs = []
    mat = {}
    if material_h5 is not None:
        import stageio

        with stageio.read_stage(material_h5) as f:
            if "cpm_params" not in f.attrs:
                raise MaterialTestError(f"{material_h5}: no 'cpm_params' attribute (not a calibration file)")
            mat.update(json.loads(f.attrs["cpm_params"]))
        inputs.append(material_h5)
    mat.update(material or {})
    params = params_from_dict(mat)
    if packing_h5 is not None:
        from dem.geometry.packing import read_packing

        pk = read_packing(packing_h5)
        inputs.append(packing_h5)
    else:
        pk = specimen(test, sizes, seed, dims, cylinder)
    res = run_test(test, pk.positions, pk.radii, params, shape_kind=pk.shape.kind, **kw)
    write_result(res, out_h5, params, inputs, extra=dict(seed=pk.seed, shape=pk.shape.to_dict(),
                                                          packing_metrics=pk.metrics))
    return res
