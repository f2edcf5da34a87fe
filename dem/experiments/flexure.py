"""The four-point (ASTM C78 third-point) and centre-point flexural test of a DEM beam.

Setup (SI inside, mm at the edges):

* the beam is a packing in a box ``[x0, x0 + L] × [y0, y0 + B] × [z0, z0 + D]``; mid-span is at
  the box centre;
* ``loading = "cylinders"`` (default): supports and loading noses are rigid steel cylinders with
  their axes across the width (:mod:`dem.kernels.roller`), touching the rough sphere surface; every
  loading nose spins freely about its axis (ASTM C78 asks the blocks free to rotate); the support
  axes are fixed; by default (``support_spin = "pin-roller"``) the left support does not spin, so
  friction holds the beam's bottom face there (a pin: the beam has no free rigid-body slide along
  x, which Cundall's damping, acting on accelerations, would never stop), and the right one rolls;
  ``"free"`` lets both roll, ``"locked"`` restrains both (restrained supports); the noses move down
  together at the crosshead speed (a rigid spreader beam);
* ``loading = "glued"``: YADE peer mode (``shared/peers/yade/fourpoint_cpm.py``): the spheres
  of the top / bottom layer in a zone of width ``glued_zone_mm`` at each load / support line
  move together vertically, free horizontally and in rotation (:class:`dem.model.boundary.PrescribedGroup`);
* the crosshead speed ramps linearly from 0 over ``ramp_ms`` (as the YADE script) and then stays
  at ``rate_mm_per_s`` (default: :func:`auto_rate_mm_per_s`, 50 mm/s for YADE's peer material
  and beam, slower for a centre-loaded or notched beam) times ``rate_factor`` (default 1);
* ``dim = "2d"``: one layer of spheres moving in the x-z plane (y translation and x, z rotations
  blocked), the seed paper's kind of model;
* ``gravity = True`` adds self-weight (g along −z).

Stability: the time step is ``dt_safety`` × the P-wave step, as YADE's scripts set it.  Every
record checks the energy balance: no physical run can hold more kinetic energy than the work put
into it (the noses' work plus gravity's).  When the kinetic energy passes twice that work (the
margin covers the trapezoid estimate of the work between records) the explicit integration is
creating energy: the run stops, and it is run again from the start with half the time step, up to
``unstable_reruns`` times.  A run that stays unstable is reported with failure mode
``"unstable"`` and never counts as a result.

Measurements, every ``record_every`` steps: total load P (sum of the noses' reactions),
crosshead displacement, net mid-span deflection at mid-depth relative to the points above the
supports (ASTM C1609 yoke), the same at the load lines (``load_point_deflection_m``: the crosshead
without the bearings' local indentation), the change of length of the bottom face over the constant-moment
zone (crack-mouth opening gauge), energies, the largest κ/ε0; damage snapshots of every bond.

Results: :class:`FlexureResult` (with ASTM C78 strength by :mod:`dem.experiments.analysis`, main
crack, validity), written by :func:`run_stage` to an HDF5 stage file with PNG plots and an
optional ParaView series.
"""
from __future__ import annotations

import logging
import math
import sys
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from dem.experiments import analysis
from dem.model.boundary import PrescribedGroup, ramp
from dem.model.constants import G_STANDARD
from dem.model.mapping import dataclass_from_mapping
from dem.model.cpm import CpmParams
from dem.kernels.roller import CYL_COLUMNS

__all__ = ["FlexureConfig", "FlexureError", "FlexureResult", "run_flexure", "run_stage", "read_result",
           "config_from_dict"]

log = logging.getLogger("dem.experiments.flexure")

STEEL_DENSITY = 7850.0  # kg/m³, roller inertia only
#: a run counts as quasi-static when kinetic / elastic energy stays below this on the rising branch
QUASI_STATIC_LIMIT = 0.05


class FlexureError(ValueError):
    """Invalid flexure-test input (names the field)."""


@dataclass
class FlexureConfig:
    """Test set-up; lengths in mm, speeds in mm/s, as a lab sheet gives them."""

    span_mm: float = 450.0
    load_span_mm: float | None = None  # None: span/3 (ASTM C78); 0: centre-point (ASTM C293)
    loading: str = "cylinders"  # "cylinders" | "glued"
    support_diameter_mm: float = 30.0
    nose_diameter_mm: float = 30.0
    friction: float = 0.3  # steel on concrete, sphere-cylinder contacts
    support_friction: list | None = None  # (left, right) friction of the supports; None: ``friction``
    contact_stiffness_factor: float = 1.0  # kn = factor · π · young · r (a bond of length r)
    support_spin: str = "pin-roller"  # "pin-roller" | "free" (both roll) | "locked" (both restrained)
    glued_zone_mm: float = 20.0
    rate_mm_per_s: float | None = None  # crosshead speed; None: auto_rate_mm_per_s(material, geometry)
    rate_factor: float = 1.0  # multiplies the crosshead speed (a rate-convergence check: 0.5, 0.25, ...)
    ramp_ms: float = 2.0
    damping: float = 0.2
    dt_safety: float = 0.8
    dim: str = "3d"  # "3d" | "2d"
    gravity: bool = False
    stop_fraction: float = 0.3  # stop once the load fell below this fraction of the peak ...
    stop_after_peak_ratio: float = 1.5  # ... and the crosshead passed this multiple of its peak value
    min_peak_N: float = 0.0  # ... and the peak exceeded this (an early contact-chatter peak is no failure)
    max_crosshead_mm: float = 1.0
    max_steps: int = 400_000
    record_every: int = 25
    snapshots: int = 40  # damage snapshots stored over the run
    open_kappa_rel: float = 20.0  # a bond counts as an open crack for κ > this · ε0
    notch_depth_mm: float = 0.0  # central notch from the bottom face (0: none); bonds across it removed
    notch_width_mm: float = 0.0  # notch width: spheres whose centres lie in the slot are removed (0: a cut)
    max_deflection_mm: float | None = None  # also stop once the net mid-span deflection passes this
    threads: int | None = None
    unstable_reruns: int = 2  # reruns with half the time step after an energy blow-up (0: none)

    def __post_init__(self):
        def pos(name):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise FlexureError(f"flexure config: {name} must be a positive number, got {v!r}")

        if self.rate_mm_per_s is not None:
            pos("rate_mm_per_s")
        pos("rate_factor")
        for n in ("span_mm", "support_diameter_mm", "nose_diameter_mm", "glued_zone_mm",
                  "dt_safety", "max_crosshead_mm", "contact_stiffness_factor", "open_kappa_rel"):
            pos(n)
        for n in ("notch_depth_mm", "notch_width_mm"):
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise FlexureError(f"flexure config: {n} must be a number >= 0, got {v!r}")
        if self.max_deflection_mm is not None:
            pos("max_deflection_mm")
        if self.load_span_mm is not None and not (0 <= self.load_span_mm < self.span_mm):
            raise FlexureError(f"flexure config: load_span_mm must be in [0, span_mm), got {self.load_span_mm!r}")
        if self.loading not in ("cylinders", "glued"):
            raise FlexureError(f"flexure config: loading must be 'cylinders' or 'glued', got {self.loading!r}")
        if self.support_spin not in ("pin-roller", "free", "locked"):
            raise FlexureError(f"flexure config: support_spin must be 'pin-roller', 'free' or 'locked', "
                               f"got {self.support_spin!r}")
        if self.dim not in ("3d", "2d"):
            raise FlexureError(f"flexure config: dim must be '3d' or '2d', got {self.dim!r}")
        if not (0 <= self.friction <= 2):
            raise FlexureError(f"flexure config: friction must be in [0, 2], got {self.friction!r}")
        if self.support_friction is not None:
            sf = list(self.support_friction)
            if len(sf) != 2 or not all(isinstance(v, (int, float)) and 0 <= v <= 2 for v in sf):
                raise FlexureError(f"flexure config: support_friction must be two numbers in [0, 2] (left, right), "
                                   f"got {self.support_friction!r}")
            self.support_friction = [float(v) for v in sf]
        if not (0 < self.stop_fraction < 1):
            raise FlexureError(f"flexure config: stop_fraction must be in (0, 1), got {self.stop_fraction!r}")
        if not (0 <= self.damping < 1):
            raise FlexureError(f"flexure config: damping must be in [0, 1), got {self.damping!r}")
        if self.ramp_ms < 0:
            raise FlexureError(f"flexure config: ramp_ms must be >= 0, got {self.ramp_ms!r}")
        for n in ("record_every", "snapshots", "max_steps"):
            if int(getattr(self, n)) < 1:
                raise FlexureError(f"flexure config: {n} must be >= 1")
        if not (isinstance(self.unstable_reruns, int) and not isinstance(self.unstable_reruns, bool)
                and 0 <= self.unstable_reruns <= 6):
            raise FlexureError(f"flexure config: unstable_reruns must be an integer in [0, 6], "
                               f"got {self.unstable_reruns!r}")

    @property
    def load_span_m(self) -> float:
        return (self.span_mm / 3.0 if self.load_span_mm is None else self.load_span_mm) * 1e-3

    def to_dict(self) -> dict:
        return asdict(self)


#: crosshead speed for the YADE peer material (ε0 = 1e-4, young 30 GPa, 2500 kg/m³): YADE's 0.05 m/s
REFERENCE_RATE_MM_PER_S = 50.0


def _onset_strain_per_deflection(span: float, load_span: float, depth: float, notch: float) -> float:
    """S²·ε/δ / D of an elastic Euler–Bernoulli beam: the tension-face strain ε (at the notch tip's
    net section, D − a, where there is a notch) per mid-span deflection δ, times S²/D.  Two equal
    loads a' = (S − L)/2 from the supports: δ = F a' (3S² − 4a'²)/(24 E I) and ε = F a' (D/2)/(E I),
    so S² ε/(δ D) = 12/(3 − 4 (a'/S)²) — 6 for centre loading, 108/23 for third-point loading —
    and the net section multiplies ε by (D/(D − a))²."""
    alpha = (span - load_span) / (2.0 * span)
    return 12.0 / (3.0 - 4.0 * alpha * alpha) * (depth / (depth - notch)) ** 2


#: the YADE peer run's test: third-point loading of an unnotched beam
_REFERENCE_ONSET = 12.0 / (3.0 - 4.0 / 9.0)


def rate_geometry_factor(span_mm: float, load_span_mm: float | None, depth_mm: float,
                         notch_depth_mm: float = 0.0) -> float:
    """How much slower than the third-point peer beam a test must be loaded to stay as quasi-static.

    The loading time to crack onset, t = ε0 / (ε/δ · v), is kept the same multiple of the beam's
    fundamental bending period T1 = (2/π) S² √(ρA/(EI)) = (2√12/π) S²/(c D) as in the YADE peer
    run (third-point, no notch, the reference of :func:`auto_rate_mm_per_s`).  With
    ε/δ = (D/S²)·:func:`_onset_strain_per_deflection`, T1/t ∝ v·S²(ε/δ)/(c D ε0): the span and
    depth cancel for an unnotched beam and the speed scales with 1/(S²ε/(δD)) — 0.78 for centre
    loading — and a notch, which concentrates the strain on its ligament, slows it by
    ((D − a)/D)² more (a/D = 0.3: 0.49).  Exactly 1 for third-point loading without a notch (the
    seed's and the YADE peer's beam; their runs are unchanged)."""
    ls = span_mm / 3.0 if load_span_mm is None else float(load_span_mm)
    f = _REFERENCE_ONSET / _onset_strain_per_deflection(float(span_mm), ls, float(depth_mm), float(notch_depth_mm))
    return 1.0 if abs(f - 1.0) < 1e-9 else f


def auto_rate_mm_per_s(params: CpmParams, span_mm: float | None = None, load_span_mm: float | None = None,
                       depth_mm: float | None = None, notch_depth_mm: float = 0.0) -> float:
    """Default crosshead speed: 50 mm/s (the YADE peer script's) for the peer material, scaled by
    ε0·sqrt(E/ρ) — the strain at crack onset times the wave speed — so that a material that cracks
    at a smaller strain, or carries waves more slowly, is loaded proportionally slower and the test
    stays as quasi-static (same kinetic/elastic energy ratio) as the peer run.  The virtual
    material tests scale their rates the same way.  Given the test's span, load span (None: a
    third of the span), depth and notch depth [mm], also times :func:`rate_geometry_factor`, so a
    centre-loaded or notched beam is as quasi-static as the third-point peer beam: the notched
    Hoover B93 beam's peak fell 3.5 % when its speed was halved, the seed's four-point beam's 2 %."""
    c = math.sqrt(params.young / params.density)
    c_ref = math.sqrt(30e9 / 2500.0)
    v = REFERENCE_RATE_MM_PER_S * (params.eps0 / 1e-4) * (c / c_ref)
    if span_mm is None:
        return v
    if depth_mm is None:
        raise ValueError("auto_rate_mm_per_s: depth_mm is needed with span_mm")
    return v * rate_geometry_factor(span_mm, load_span_mm, depth_mm, notch_depth_mm)


def config_from_dict(d: dict | None) -> FlexureConfig:
    """A :class:`FlexureConfig` from a mapping; unknown keys are refused by name."""
    return dataclass_from_mapping(FlexureConfig, d, FlexureError, "flexure config")


@dataclass
class FlexureResult:
    """Everything measured in one flexure run (SI units)."""

    curve: dict  # time_s, load_N, crosshead_m, deflection_m, cmod_m, support_N, kappa_max_rel, energies...
    peak_load_N: float
    crosshead_at_peak_m: float
    deflection_at_peak_m: float
    strength: analysis.StrengthResult
    crack: analysis.CrackResult
    validity: analysis.ValidityResult
    crack_height_m: np.ndarray  # height of the main crack at each snapshot
    snapshot_time_s: np.ndarray
    snapshot_kappa_rel: np.ndarray  # (n_snap, n_bonds) float32, κ/ε0
    snapshot_positions: np.ndarray  # (n_snap, N, 3) float32, caller order [m]
    bond_pairs: np.ndarray  # (n_bonds, 2) caller sphere indices
    bond_contact_x_m: np.ndarray  # from mid-span, initial contact points
    bond_contact_z_m: np.ndarray  # from the bottom face
    final_omega: np.ndarray
    load_at_first_damage_N: float
    load_at_crack_onset_N: float
    steps: int
    wall_s: float
    dt: float
    n_spheres: int
    n_bonds: int
    quasi_static_ratio: float  # max kinetic / elastic energy before the peak
    geometry: dict
    config: dict
    params: dict
    positions0: np.ndarray = field(repr=False, default=None)
    positions: np.ndarray = field(repr=False, default=None)
    radii: np.ndarray = field(repr=False, default=None)
    bearings: dict = field(default_factory=dict)
    #: why each earlier attempt was thrown away (an energy blow-up), oldest first; empty: none
    reruns: list = field(default_factory=list)

    def summary(self) -> dict:
        """The figures people quote (mm, MPa, N)."""
        return dict(
            peak_load_N=self.peak_load_N,
            flexural_strength_MPa=self.strength.strength_Pa / 1e6,
            strength_formula=self.strength.formula,
            deflection_at_peak_mm=self.deflection_at_peak_m * 1e3,
            crosshead_at_peak_mm=self.crosshead_at_peak_m * 1e3,
            crack_x_mm=self.crack.x_m * 1e3 if self.crack.found else None,
            crack_height_mm=self.crack.height_m * 1e3,
            load_at_first_damage_N=self.load_at_first_damage_N,
            load_at_crack_onset_N=self.load_at_crack_onset_N,
            valid=bool(self.validity.valid and self.strength.valid),
            failure_mode=self.validity.mode,
            validity_reasons=list(self.validity.reasons),
            quasi_static_ratio=self.quasi_static_ratio,
            quasi_static=bool(self.quasi_static_ratio < QUASI_STATIC_LIMIT),
            rate_mm_per_s=self.bearings.get("rate_mm_per_s"),
            dt_safety=self.config.get("dt_safety"),
            reruns=list(self.reruns),
            steps=self.steps,
            wall_s=self.wall_s,
            n_spheres=self.n_spheres,
            n_bonds=self.n_bonds,
        )


# ------------------------------------------------------------------------------------------ geometry
def _beam_box(positions, radii, box=None):
    if box is not None:
        lo = np.asarray(box[0], float)
        hi = np.asarray(box[1], float)
    else:
        lo = (positions - radii[:, None]).min(axis=0)
        hi = (positions + radii[:, None]).max(axis=0)
    return lo, hi


def glued_layer(pos, rad, x, top, zone_w):
    """Spheres of the top (bottom) layer within ±zone_w/2 of x — the YADE script's rule."""
    cand = np.nonzero(np.abs(pos[:, 0] - x) < zone_w / 2)[0]
    if cand.size == 0:
        raise FlexureError(f"glued bearing: no sphere within {zone_w / 2 * 1e3:.1f} mm of x = {x * 1e3:.1f} mm")
    if top:
        zt = np.max(pos[cand, 2] + rad[cand])
        return cand[pos[cand, 2] + rad[cand] > zt - rad[cand]]
    zb = np.min(pos[cand, 2] - rad[cand])
    return cand[pos[cand, 2] - rad[cand] < zb + rad[cand]]


def _touching_axis_z(pos, rad, xc, R, top):
    """z of a cylinder axis at xc that just touches the highest (top) / lowest sphere surface."""
    dx = np.abs(pos[:, 0] - xc)
    m = dx < R + rad
    if not m.any():
        raise FlexureError(f"no sphere under a bearing at x = {xc * 1e3:.1f} mm")
    h = np.sqrt((R + rad[m]) ** 2 - dx[m] ** 2)
    return float(np.max(pos[m, 2] + h)) if top else float(np.min(pos[m, 2] - h))


def _near(pos, x, z, hx, hz):
    return np.nonzero((np.abs(pos[:, 0] - x) < hx) & (np.abs(pos[:, 2] - z) < hz))[0]


# ------------------------------------------------------------------------------------------ the run
class _Run:
    """The state one flexure run passes between its steps (internal indices, SI)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


def run_flexure(positions, radii, params: CpmParams | None = None, config: FlexureConfig | None = None,
                box=None, progress: bool | None = None, bond_setup=None) -> FlexureResult:
    """Simulate a flexure test to failure.

    Parameters
    ----------
    positions : (N, 3) sphere centres [m]; radii : (N,) [m]; the beam's axis is x, depth z.
    params : CPM material (:class:`dem.model.cpm.CpmParams`).
    config : :class:`FlexureConfig`.
    box : ``(lo, hi)`` corners of the beam [m] (default: the spheres' bounding box).
    progress : progress bar on stderr (default: when stderr is a terminal); log lines always.
    bond_setup : optional ``bond_setup(sim, geom)`` called once after the bonds formed and before
        the first step, to set per-bond strength (:meth:`dem.model.simulation.Simulation.set_bond_strength`,
        ``set_bond_damage``); ``geom`` holds per-bond arrays in bond order: ``contact_x_m`` (from
        mid-span), ``contact_y_m`` (from the front face y = lo), ``contact_z_m`` (from the bottom
        face), ``x1_m``, ``x2_m`` (the two sphere centres' x from mid-span), and the beam's
        ``length_m``, ``width_m``, ``depth_m``, ``span_m``, ``mean_radius_m``.

    With ``config.notch_depth_mm > 0`` the beam has a central notch from the bottom face: spheres
    whose centres lie in the slot ``|x| < notch_width/2, z < notch_depth`` are taken out, and the
    bonds whose two spheres lie on either side of mid-span with their contact point below the notch
    tip are cut (damage ω = 1 − 1e-12: no tension, no cohesion); those bonds are left out of the
    crack gauges.  The crack-mouth gauge then spans the notch mouth.
    """
    cfg = FlexureConfig() if config is None else config
    params = CpmParams() if params is None else params
    reruns = []
    while True:
        run = _setup(positions, radii, params, cfg, box)
        _mount_bearings(run)
        _place_gauges(run)
        _bond_geometry(run, bond_setup)
        _step_to_failure(run, progress)
        blown = run.state["unstable"]
        if blown is None or len(reruns) >= cfg.unstable_reruns:
            break
        reruns.append(f"dt_safety {cfg.dt_safety:g}: {blown}")
        log.warning("numerically unstable run (%s); running it again with dt_safety %g", blown, cfg.dt_safety / 2)
        cfg = replace(cfg, dt_safety=cfg.dt_safety / 2)
    if run.state["unstable"] is not None and run.peak[0] <= 0:
        raise FlexureError(f"the run blew up before it took any load ({run.state['unstable']}); "
                           f"lower dt_safety (now {cfg.dt_safety:g}) or raise unstable_reruns")
    res = _analyse(run)
    res.reruns = reruns
    return res


def _setup(positions, radii, params, cfg, box) -> _Run:
    """Check the input, cut the notch slot, build the :class:`Simulation`."""
    from dem.model.simulation import Simulation  # numba compile only when a run is asked for

    pos0 = np.ascontiguousarray(positions, dtype=np.float64)
    rad0 = np.ascontiguousarray(radii, dtype=np.float64)
    if pos0.ndim != 2 or pos0.shape[1] != 3 or rad0.shape != (pos0.shape[0],):
        raise FlexureError(f"positions must be (N, 3) and radii (N,), got {pos0.shape} and {rad0.shape}")
    lo, hi = _beam_box(pos0, rad0, box)
    L, B, D = hi - lo
    xm = 0.5 * (lo[0] + hi[0])
    span = cfg.span_mm * 1e-3
    ls = cfg.load_span_m
    if span >= L:
        raise FlexureError(f"span_mm = {cfg.span_mm} is not shorter than the beam ({L * 1e3:.1f} mm)")
    notch = cfg.notch_depth_mm * 1e-3
    if notch >= 0.9 * D:
        raise FlexureError(f"notch_depth_mm = {cfg.notch_depth_mm} leaves less than a tenth of the depth "
                           f"({D * 1e3:.1f} mm) as ligament")
    if cfg.notch_width_mm * 1e-3 >= 0.5 * span:
        raise FlexureError(f"notch_width_mm = {cfg.notch_width_mm} is not narrower than half the span")
    if notch > 0 and cfg.notch_width_mm > 0:
        slot = (np.abs(pos0[:, 0] - xm) < 0.5e-3 * cfg.notch_width_mm) & (pos0[:, 2] < lo[2] + notch)
        pos0 = np.ascontiguousarray(pos0[~slot])
        rad0 = np.ascontiguousarray(rad0[~slot])
    rbar = float(np.mean(rad0))
    if cfg.dim == "2d" and np.ptp(pos0[:, 1]) > 0.5 * float(rad0.min()):
        raise FlexureError("dim = '2d' needs a single layer of spheres in the x-z plane (pack the beam with a "
                           f"width of one sphere diameter); these centres spread {np.ptp(pos0[:, 1]) * 1e3:.1f} mm in y")
    t_start = time.perf_counter()
    grav = (0.0, 0.0, -G_STANDARD) if cfg.gravity else (0.0, 0.0, 0.0)
    sim = Simulation(pos0, rad0, params, damping=cfg.damping, dt_safety=cfg.dt_safety, gravity=grav,
                     threads=cfg.threads)
    if cfg.dim == "2d":
        sim.blocked[:] |= np.int8(2 | 8 | 32)  # y, rx, rz
    x_sup = np.array([xm - span / 2, xm + span / 2])
    x_nose = np.array([xm]) if ls == 0 else np.array([xm - ls / 2, xm + ls / 2])
    rate = (auto_rate_mm_per_s(params, span * 1e3, ls * 1e3, D * 1e3, notch * 1e3) if cfg.rate_mm_per_s is None
            else float(cfg.rate_mm_per_s)) * cfg.rate_factor
    tr, vr = ramp(rate * 1e-3, cfg.ramp_ms * 1e-3)
    bearings = dict(x_support_m=(x_sup - xm).tolist(), x_load_m=(x_nose - xm).tolist(), loading=cfg.loading,
                    rate_mm_per_s=rate)
    if notch > 0:
        bearings.update(notch_depth_mm=cfg.notch_depth_mm, notch_width_mm=cfg.notch_width_mm)
    return _Run(params=params, cfg=cfg, pos0=pos0, rad0=rad0, lo=lo, hi=hi, L=L, B=B, D=D, xm=xm, span=span,
                ls=ls, notch=notch, rbar=rbar, t_start=t_start, sim=sim, ipos=sim.pos, irad=sim.rad,
                x_sup=x_sup, x_nose=x_nose, rate=rate, tr=tr, vr=vr, bearings=bearings)


def _mount_bearings(run: _Run) -> None:
    """Glued layers or steel cylinders at the supports and loading lines."""
    cfg, sim, ipos, irad = run.cfg, run.sim, run.ipos, run.irad
    if cfg.loading == "glued":
        lod = np.concatenate([glued_layer(ipos, irad, x, True, cfg.glued_zone_mm * 1e-3) for x in run.x_nose])
        sup = np.concatenate([glued_layer(ipos, irad, x, False, cfg.glued_zone_mm * 1e-3) for x in run.x_sup])
        pub = sim.caller_index  # internal -> caller index for PrescribedGroup
        sim.add_group(PrescribedGroup(pub[lod], (0.0, 0.0, -1.0), run.tr, run.vr, dofs="z", update_every=1,
                                      name="load"))
        sim.add_group(PrescribedGroup(pub[sup], (0.0, 0.0, -1.0), [0.0], [0.0], dofs="z", update_every=1,
                                      name="support"))
        run.bearings.update(n_load_spheres=int(lod.size), n_support_spheres=int(sup.size))
        run.lod, run.sup, run.z_lod0 = lod, sup, float(ipos[lod, 2].mean())
        run.cyl = None
        return
    Rs = 0.5e-3 * cfg.support_diameter_mm
    Rn = 0.5e-3 * cfg.nose_diameter_mm
    kn = cfg.contact_stiffness_factor * math.pi * run.params.young
    kt = run.params.ktkn * kn
    rows, cands = [], []
    margin = cfg.max_crosshead_mm * 1e-3 + 2.0 * float(irad.max())
    mu_sup = cfg.support_friction if cfg.support_friction is not None else [cfg.friction] * 2
    for x, mu_s in zip(run.x_sup, mu_sup):
        zc = _touching_axis_z(ipos, irad, x, Rs, top=False)
        rows.append([x, zc, Rs, 0.0, 0.0, 0.0, kn, kt, mu_s])
    for x in run.x_nose:
        zc = _touching_axis_z(ipos, irad, x, Rn, top=True)
        rows.append([x, zc, Rn, 0.0, 0.0, 0.0, kn, kt, cfg.friction])
    cyl = np.array(rows, dtype=np.float64)
    assert cyl.shape[1] == len(CYL_COLUMNS)
    for c in range(cyl.shape[0]):
        d = np.hypot(ipos[:, 0] - cyl[c, 0], ipos[:, 2] - cyl[c, 1])
        cands.append(np.nonzero(d < cyl[c, 2] + irad + margin)[0])
    run.n_sup = len(run.x_sup)
    run.inertia = np.array([0.5 * STEEL_DENSITY * math.pi * cyl[c, 2] ** 2 * run.B * cyl[c, 2] ** 2
                            for c in range(cyl.shape[0])])
    run.bearings.update(support_diameter_mm=cfg.support_diameter_mm, nose_diameter_mm=cfg.nose_diameter_mm,
                        friction=cfg.friction, support_spin=cfg.support_spin)
    run.cyl, run.cands = cyl, cands


def _place_gauges(run: _Run) -> None:
    """Yoke points at mid-depth (mid-span, supports, load lines) and the crack-mouth gauge's ends."""
    ipos, irad, rbar, D, xm, lo, hi = run.ipos, run.irad, run.rbar, run.D, run.xm, run.lo, run.hi
    run.zbot, run.ztop, zmid = lo[2], hi[2], 0.5 * (lo[2] + hi[2])
    hz = max(1.5 * rbar, 0.08 * D)
    run.g_mid = _near(ipos, xm, zmid, 1.5 * rbar, hz)
    run.g_sup = [_near(ipos, x, zmid, 1.5 * rbar, hz) for x in run.x_sup]
    run.g_lp = [_near(ipos, x, zmid, 1.5 * rbar, hz) for x in run.x_nose]  # the beam at the load lines
    # the bottom-face gauge: over the constant-moment zone, or across the notch mouth
    half_gauge = 0.5e-3 * run.cfg.notch_width_mm + 1.5 * rbar if run.notch > 0 else max(run.ls / 2, D / 2)
    bottom = ipos[:, 2] - irad < run.zbot + 0.5 * rbar
    run.g_cl = np.nonzero(bottom & (np.abs(ipos[:, 0] - (xm - half_gauge)) < 1.5 * rbar))[0]
    run.g_cr = np.nonzero(bottom & (np.abs(ipos[:, 0] - (xm + half_gauge)) < 1.5 * rbar))[0]
    for name, g in (("mid-span yoke", run.g_mid), ("left support yoke", run.g_sup[0]),
                    ("right support yoke", run.g_sup[1]), ("left bottom gauge", run.g_cl),
                    ("right bottom gauge", run.g_cr), *(("load-point gauge", g) for g in run.g_lp)):
        if g.size == 0:
            raise FlexureError(f"no sphere found for the {name} point; the beam is too coarse for the gauges")
    run.z_mid0 = ipos[run.g_mid, 2].mean()
    run.z_sup0 = [ipos[g, 2].mean() for g in run.g_sup]
    run.z_lp0 = [ipos[g, 2].mean() for g in run.g_lp]
    run.gauge0 = ipos[run.g_cr, 0].mean() - ipos[run.g_cl, 0].mean()
    run.bearings["cmod_gauge_mm"] = 2e3 * half_gauge


#: damage given to the bonds across a notch: they carry no tension and no cohesion
NOTCH_OMEGA = 1.0 - 1e-12


def _bond_geometry(run: _Run, bond_setup) -> None:
    """Initial contact points of the bonds (crack maps), the user's bond set-up, the notch cut."""
    sim, pos0, rad0 = run.sim, run.pos0, run.rad0
    bp = sim.bond_pairs  # caller order; contact point x1 + (r1 - pd/2) n as Ig2_Sphere_Sphere_ScGeom
    dvec = pos0[bp[:, 1]] - pos0[bp[:, 0]]
    dist = np.linalg.norm(dvec, axis=1)
    arm = rad0[bp[:, 0]] - 0.5 * (rad0[bp[:, 0]] + rad0[bp[:, 1]] - dist)
    cp0 = pos0[bp[:, 0]] + (arm / dist)[:, None] * dvec
    run.bx = bx = cp0[:, 0] - run.xm
    run.bz = bz = cp0[:, 2] - run.zbot
    run.in_span = np.abs(bx) <= run.span / 2
    x1, x2 = pos0[bp[:, 0], 0] - run.xm, pos0[bp[:, 1], 0] - run.xm
    if bond_setup is not None:
        bond_setup(sim, dict(contact_x_m=bx, contact_y_m=cp0[:, 1] - run.lo[1], contact_z_m=bz,
                             x1_m=x1, x2_m=x2, length_m=float(run.L), width_m=float(run.B),
                             depth_m=float(run.D), span_m=run.span, mean_radius_m=run.rbar))
    run.live = None  # bonds that count for the crack gauges (None: all)
    if run.notch > 0:
        cut = (x1 * x2 < 0) & (bz < run.notch)
        if cut.any():
            w = np.where(cut, NOTCH_OMEGA, 0.0)
            sim.set_bond_damage(np.maximum(w, sim.bond_state()["omega"] * ~cut))
        run.live = ~cut
        run.bearings["notch_bonds_cut"] = int(cut.sum())


def _step_to_failure(run: _Run, progress) -> None:
    """Load the beam and record the gauges until it failed (or a travel limit)."""
    cfg, sim, ipos = run.cfg, run.sim, run.ipos
    eps0 = run.params.eps0
    dt = sim.dt
    rec = {k: [] for k in ("time_s", "load_N", "crosshead_m", "deflection_m", "load_point_deflection_m",
                           "cmod_m", "support_N",
                           "kappa_max_rel", "kinetic_J", "elastic_J", "damage_J", "plastic_J", "damping_J",
                           "external_J")}
    snaps_t, snaps_k, snaps_x = [], [], []
    peak = [0.0, 0.0, 0.0]  # load, crosshead, deflection
    state = dict(first=None, first_load=float("nan"), w_ext=0.0, last_P=0.0, last_u=0.0, qs=0.0, unstable=None)
    # gravity's work on the spheres: their weight times the fall of their centre of mass
    m_total = float(sim.mass.sum())
    g_weight = m_total * G_STANDARD if cfg.gravity else 0.0
    z_com0 = float(np.dot(sim.mass, ipos[:, 2])) / m_total
    est_steps = int(min(cfg.max_steps, (cfg.max_crosshead_mm * 1e-3 / (run.rate * 1e-3)
                                        + 0.5 * cfg.ramp_ms * 1e-3) / dt))
    snap_every = max(cfg.record_every, (est_steps // max(cfg.snapshots, 1)) // cfg.record_every * cfg.record_every)
    tty = sys.stderr.isatty() if progress is None else bool(progress)
    t_log = time.perf_counter()
    step = 0
    done = False
    cyl = run.cyl
    live = run.live
    max_defl = None if cfg.max_deflection_mm is None else cfg.max_deflection_mm * 1e-3
    if cyl is not None:
        from dem.kernels.roller import CYL_FIXED_FREE, CYL_FIXED_LOCKED, CYL_PRESCRIBED

        n_sup = run.n_sup
        # the cylinders live in the compiled step loop (Simulation.set_cylinders): supports fixed
        # (spin locked or free by support_spin), noses moving down at the crosshead program, free spin
        locked = [cfg.support_spin == "locked" or (cfg.support_spin == "pin-roller" and c == 0) for c in range(n_sup)]
        kinds = [CYL_FIXED_LOCKED if lk else CYL_FIXED_FREE for lk in locked] + [CYL_PRESCRIBED] * (cyl.shape[0] - n_sup)
        sim.set_cylinders(cyl, kinds, run.inertia, [sim.caller_index[c] for c in run.cands], run.tr, run.vr,
                          direction=[(0.0, -1.0)] * cyl.shape[0])
        cyl = sim.cyl  # live state
        cyl_out = sim.cyl_reaction  # (Fx, Fz, Ty, n) on each cylinder in the last step
    while step < cfg.max_steps and not done:
        n_run = min(cfg.record_every - step % cfg.record_every, cfg.max_steps - step)
        sim.run(n_run)
        step += n_run
        if step % cfg.record_every:
            continue
        # ---- measure
        if cyl is not None:
            P = float(cyl_out[n_sup:, 1].sum())
            Rsum = float(-cyl_out[:n_sup, 1].sum())
            u = float(sim.cyl_travel[n_sup])
        else:
            P = float(sim.force[run.lod, 2].sum())  # the beam pushes the load layer up
            Rsum = float(-sim.force[run.sup, 2].sum())
            u = run.z_lod0 - float(ipos[run.lod, 2].mean())
        sup_z = 0.5 * sum(ipos[g, 2].mean() - z0 for g, z0 in zip(run.g_sup, run.z_sup0))
        defl = -(ipos[run.g_mid, 2].mean() - run.z_mid0) + sup_z
        # the beam's own deflection at the load lines (mid-depth, relative to the supports): the
        # crosshead without the bearings' local indentation
        lpd = -sum(ipos[g, 2].mean() - z0 for g, z0 in zip(run.g_lp, run.z_lp0)) / len(run.g_lp) + sup_z
        cmod = (ipos[run.g_cr, 0].mean() - ipos[run.g_cl, 0].mean()) - run.gauge0
        kap = sim.bonds.kappa if live is None else np.where(live, sim.bonds.kappa, 0.0)
        kmax = float(kap.max()) / eps0 if kap.size else 0.0
        state["w_ext"] += 0.5 * (P + state["last_P"]) * (u - state["last_u"])
        state["last_P"], state["last_u"] = P, u
        en = sim.energies()
        w_ext = state["w_ext"] if cyl is not None else en["external"]
        if state["first_load"] != state["first_load"] and kmax > 1.0:  # nan: no bond past ε0 yet
            state["first_load"] = P
        if state["first"] is None and kmax > cfg.open_kappa_rel:
            # where the first macro-crack opens (κ past the open threshold): at the tension face in
            # flexure, under a bearing in punching; mere onset damage under a roller does not count
            b = int(np.argmax(kap))
            state["first"] = (float(run.bx[b]), float(run.bz[b] / run.D), float(P))
        for k, val in (("time_s", sim.time), ("load_N", P), ("crosshead_m", u), ("deflection_m", defl),
                       ("load_point_deflection_m", lpd),
                       ("cmod_m", cmod), ("support_N", Rsum), ("kappa_max_rel", kmax),
                       ("kinetic_J", en["kinetic"]), ("elastic_J", en["elastic"]), ("damage_J", en["damage"]),
                       ("plastic_J", en["plastic"]), ("damping_J", en["damping"]),
                       ("external_J", w_ext)):
            rec[k].append(val)
        if P > peak[0]:
            peak[:] = [P, u, defl]
        if step % snap_every == 0:
            snaps_t.append(sim.time)
            snaps_k.append((kap / eps0).astype(np.float32))
            snaps_x.append(sim.positions.astype(np.float32))
        # stop after the peak once the load has dropped; a drop with no bond past crack onset is
        # only believed after three times the peak's crosshead travel (contact chatter recovers)
        dropped = (peak[0] > max(0.0, cfg.min_peak_N) and P < cfg.stop_fraction * peak[0]
                   and u > cfg.stop_after_peak_ratio * peak[1])
        if ((dropped and (kmax >= 1.0 or u > 3.0 * peak[1])) or u > cfg.max_crosshead_mm * 1e-3
                or (max_defl is not None and defl > max_defl)):
            done = True
        # energy balance: more kinetic energy than the work put in is a numerical blow-up
        w_in = w_ext
        if g_weight:
            w_in += g_weight * (z_com0 - float(np.dot(sim.mass, ipos[:, 2])) / m_total)
        if en["kinetic"] > 2.0 * max(w_in, 0.0) + 1e-9:  # (1 nJ: round-off before the bearings touch)
            state["unstable"] = (f"numerical instability: kinetic energy {en['kinetic']:.3g} J exceeded twice the "
                                 f"work put in ({w_in:.3g} J) at step {step} (crosshead {u * 1e3:.3f} mm, "
                                 f"time step {dt:.3g} s = dt_safety {cfg.dt_safety:g} x the P-wave step)")
            done = True
        now = time.perf_counter()
        if tty:
            frac = min(1.0, u / (cfg.max_crosshead_mm * 1e-3))
            bar = "#" * int(30 * frac)
            sys.stderr.write(f"\r[{bar:<30}] step {step} u={u * 1e3:.3f} mm P={P / 1e3:.2f} kN "
                             f"peak={peak[0] / 1e3:.2f} kN")
            sys.stderr.flush()
        if now - t_log > 10.0 or done:
            log.info("step %d t=%.4g s crosshead %.4f mm load %.1f N peak %.1f N max kappa %.2f eps0",
                     step, sim.time, u * 1e3, P, peak[0], kmax)
            t_log = now
    if tty:
        sys.stderr.write("\n")
    run.wall = time.perf_counter() - run.t_start
    kap = sim.bonds.kappa if live is None else np.where(live, sim.bonds.kappa, 0.0)
    snaps_t.append(sim.time)
    snaps_k.append((kap / eps0).astype(np.float32))
    snaps_x.append(sim.positions.astype(np.float32))
    run.curve = {k: np.asarray(v, dtype=np.float64) for k, v in rec.items()}
    if (run.curve["load_N"].size == 0 or peak[0] <= 0) and state["unstable"] is None:
        raise FlexureError("the run recorded no load: the bearings never touched the beam")
    run.peak, run.state, run.dt = peak, state, dt
    run.snaps_t, run.snaps_k, run.snaps_x = snaps_t, snaps_k, snaps_x


def _analyse(run: _Run) -> FlexureResult:
    """What the lab reads: strength, main crack and its growth, validity, the quasi-static check."""
    cfg, sim, curve, peak, state = run.cfg, run.sim, run.curve, run.peak, run.state
    bx, bz, in_span, D, span, rbar = run.bx, run.bz, run.in_span, run.D, run.span, run.rbar
    eps0 = run.params.eps0
    # quasi-static check: kinetic / elastic energy on the rising branch above 30 % of the peak
    ipk = int(np.argmax(curve["load_N"]))
    rising = (np.arange(curve["load_N"].size) <= ipk) & (curve["load_N"] > 0.3 * peak[0]) & (curve["elastic_J"] > 0)
    state["qs"] = float(np.max(curve["kinetic_J"][rising] / curve["elastic_J"][rising])) if rising.any() else float("nan")

    bs = sim.bond_state()
    kap_rel = bs["kappa"] / eps0
    open_mask = (kap_rel > cfg.open_kappa_rel) & in_span
    if run.live is not None:
        in_span = in_span & run.live
        open_mask &= run.live
    crack = analysis.locate_main_crack(bx, bz, open_mask, 0.0, D, bin_m=2 * rbar, x_range_m=(-span / 2, span / 2))
    frac_x = crack.x_m if crack.found else None
    strength = analysis.flexural_strength(peak[0], span, run.B, D, run.ls, fracture_x_m=frac_x)
    ip = int(np.argmax(curve["load_N"]))
    k_at_peak = float(curve["kappa_max_rel"][ip])
    first = state["first"]
    start = None
    if run.notch > 0:  # the crack must start at the notch tip
        start = (0.5e-3 * cfg.notch_width_mm + 2.0 * rbar, (run.notch + 2.0 * rbar) / D)
    elif run.ls == 0:  # centre loading: the crack must start in the middle, at the tension face
        start = (max(0.5e-3 * cfg.nose_diameter_mm, 2.0 * rbar) + 0.1 * D, 0.25)
    validity = analysis.check_validity(
        crack, k_at_peak, np.concatenate([run.x_sup, run.x_nose]) - run.xm,
        max(cfg.support_diameter_mm, cfg.nose_diameter_mm) * 0.5e-3 if run.cyl is not None
        else cfg.glued_zone_mm * 0.5e-3,
        first[0] if first else None, first[1] if first else None,
        first_crack_load_fraction=first[2] / peak[0] if first and peak[0] > 0 else None,
        start_zone=start, instability=state["unstable"])
    snap_k = np.array(run.snaps_k)
    snaps_t = run.snaps_t
    heights = np.zeros(len(snaps_t))
    onset = float("nan")
    if crack.found:
        band = (np.abs(bx - crack.x_m) < 2 * rbar) & in_span
        for s in range(len(snaps_t)):
            m = band & (snap_k[s] > cfg.open_kappa_rel)
            heights[s] = float(bz[m].max()) if m.any() else 0.0
        # crack onset: first record where a bond of the main crack's band passed ε0 —
        # found from the snapshots' time, then the load at that time
        first_s = next((s for s in range(len(snaps_t)) if np.any(snap_k[s][band] > 1.0)), None)
        if first_s is not None:
            onset = float(np.interp(snaps_t[first_s], curve["time_s"], curve["load_N"]))
    geometry = dict(length_m=float(run.L), width_m=float(run.B), depth_m=float(D), span_m=span,
                    load_span_m=run.ls, mid_x_m=float(run.xm), bottom_z_m=float(run.zbot),
                    top_z_m=float(run.ztop))
    if run.notch > 0:
        geometry.update(notch_depth_m=run.notch, notch_width_m=cfg.notch_width_mm * 1e-3)
    return FlexureResult(
        curve=curve, peak_load_N=peak[0], crosshead_at_peak_m=peak[1], deflection_at_peak_m=peak[2],
        strength=strength, crack=crack, validity=validity, crack_height_m=heights,
        snapshot_time_s=np.asarray(snaps_t), snapshot_kappa_rel=snap_k, snapshot_positions=np.array(run.snaps_x),
        bond_pairs=sim.bond_pairs, bond_contact_x_m=bx, bond_contact_z_m=bz,
        final_omega=bs["omega"], load_at_first_damage_N=state["first_load"], load_at_crack_onset_N=onset,
        steps=sim.step_count, wall_s=run.wall, dt=run.dt, n_spheres=sim.n, n_bonds=sim.n_bonds,
        quasi_static_ratio=float(state["qs"]), geometry=geometry, config=cfg.to_dict(),
        params=run.params.as_dict(), positions0=run.pos0, positions=sim.positions, radii=run.rad0,
        bearings=run.bearings)

# ------------------------------------------------------------------------------------------ stage I/O
_SCALARS = ("peak_load_N", "crosshead_at_peak_m", "deflection_at_peak_m", "load_at_first_damage_N",
            "load_at_crack_onset_N", "steps", "wall_s", "dt", "n_spheres", "n_bonds", "quasi_static_ratio")


def write_result(res: FlexureResult, out_h5, params: dict, inputs) -> None:
    """Write a flexure result as a ``flexure`` stage file (atomic)."""
    import json

    import stageio

    with stageio.write_stage(out_h5, "flexure", params=params, inputs=inputs) as f:
        g = f.create_group("curve")
        for k, v in res.curve.items():
            g[k] = v
        f["crack/height_m"] = res.crack_height_m
        f["crack/snapshot_time_s"] = res.snapshot_time_s
        f.create_dataset("bonds/kappa_rel_snapshots", data=res.snapshot_kappa_rel, compression="gzip",
                         compression_opts=4, shuffle=True)
        f["bonds/contact_x_m"] = res.bond_contact_x_m
        f["bonds/contact_z_m"] = res.bond_contact_z_m
        f["bonds/final_omega"] = res.final_omega
        f.create_dataset("spheres/positions_snapshots", data=res.snapshot_positions, compression="gzip",
                         compression_opts=4, shuffle=True)
        f["bonds/pairs"] = res.bond_pairs
        f["spheres/positions0"] = res.positions0
        f["spheres/positions"] = res.positions
        f["spheres/radii"] = res.radii
        for k in _SCALARS:
            f.attrs[k] = getattr(res, k)
        f.attrs["summary"] = json.dumps(res.summary())
        f.attrs["strength"] = json.dumps(res.strength.to_dict())
        f.attrs["crack"] = json.dumps(res.crack.to_dict())
        f.attrs["validity"] = json.dumps(res.validity.to_dict())
        f.attrs["geometry"] = json.dumps(res.geometry)
        f.attrs["config"] = json.dumps(res.config)
        f.attrs["material"] = json.dumps(res.params)
        f.attrs["bearings"] = json.dumps(res.bearings)


def read_result(path) -> dict:
    """Read a ``flexure`` stage file: ``{"summary", "curve", "geometry", ...}`` (plain dicts/arrays)."""
    import json

    import stageio

    with stageio.read_stage(path, "flexure") as f:
        out = {k: json.loads(f.attrs[k]) for k in ("summary", "strength", "crack", "validity", "geometry",
                                                     "config", "material", "bearings")}
        out["curve"] = {k: f["curve"][k][...] for k in f["curve"]}
        out["crack_height_m"] = f["crack/height_m"][...]
        out["snapshot_time_s"] = f["crack/snapshot_time_s"][...]
        out["bond_contact_x_m"] = f["bonds/contact_x_m"][...]
        out["bond_contact_z_m"] = f["bonds/contact_z_m"][...]
        out["final_omega"] = f["bonds/final_omega"][...]
        for k in _SCALARS:
            out[k] = f.attrs[k].item() if hasattr(f.attrs[k], "item") else f.attrs[k]
    return out


def plot_result(res: FlexureResult, load_png, crack_png, title: str = "") -> None:
    """Load-deflection (crosshead and net) and the side-face crack map, PNG."""
    from dem.io import plots

    c = res.curve
    ip = int(np.argmax(c["load_N"]))
    s = res.summary()
    plots.plot_load_deflection(
        load_png,
        [("crosshead", c["crosshead_m"], c["load_N"]), ("net mid-span deflection (yoke)", c["deflection_m"], c["load_N"])],
        title=title or f"peak {res.peak_load_N / 1e3:.2f} kN, R = {s['flexural_strength_MPa']:.2f} MPa "
                       f"({res.validity.mode})",
        marks=[("peak", float(c["deflection_m"][ip]), float(c["load_N"][ip]))],
    )
    g = res.geometry
    bear = res.bearings.get("x_support_m", []) + res.bearings.get("x_load_m", [])
    plots.plot_crack_map(crack_png, res.bond_contact_x_m, res.bond_contact_z_m, res.final_omega,
                         g["length_m"], g["depth_m"], bear, res.crack.x_m if res.crack.found else None,
                         title=f"damage ω at the end (crack at {s['crack_x_mm'] if s['crack_x_mm'] is None else round(s['crack_x_mm'], 1)} mm from mid-span)")


def write_vtk(res: FlexureResult, folder, frames: int | None = None) -> None:
    """ParaView series ``beam.pvd`` of the damage snapshots: every sphere with its radius, its
    displacement and ``damage`` = the mean ω of its bonds (bond damage lives on contacts; the
    crack-map PNG shows the bonds themselves).  ``frames``: at most that many, evenly chosen."""
    from pathlib import Path

    from dem.model.cpm import CpmParams, damage
    from dem.io.vtk import write_pvd, write_vtu

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    p = CpmParams(**res.params)
    n = res.radii.size
    i, j = res.bond_pairs[:, 0], res.bond_pairs[:, 1]
    nb = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    ns = res.snapshot_time_s.size
    pick = range(ns) if not frames or frames >= ns else np.unique(np.linspace(0, ns - 1, frames).round().astype(int))
    items = []
    for k in pick:
        w = damage(p, res.snapshot_kappa_rel[k].astype(np.float64) * p.eps0)
        wsum = np.bincount(i, weights=w, minlength=n) + np.bincount(j, weights=w, minlength=n)
        x = res.snapshot_positions[k].astype(np.float64)
        name = f"beam_{k:04d}.vtu"
        write_vtu(folder / name, x, {"radius": res.radii, "displacement": x - res.positions0,
                                     "damage": wsum / np.maximum(nb, 1)})
        items.append((float(res.snapshot_time_s[k]), name))
    write_pvd(folder / "beam.pvd", items)


def run_stage(packing_h5, out_h5, material: dict | None = None, config: dict | None = None,
              load_png=None, crack_png=None, vtk_dir=None, material_h5=None) -> FlexureResult:
    """The flexure stage: packing file in, flexure file (+ PNGs, + optional VTK) out.

    material : CPM parameters by :class:`dem.model.cpm.CpmParams` field name (SI), overriding defaults
        (and a calibration file's values when ``material_h5`` is given).
    """
    from dem.geometry.packing import read_packing

    pk = read_packing(packing_h5)
    mat = {}
    inputs = [packing_h5]
    if material_h5 is not None:
        import json

        import stageio

        with stageio.read_stage(material_h5) as f:  # a calibration, or a mix's scaled parameters
            if "cpm_params" not in f.attrs:
                raise stageio.StageFileError(f"{material_h5}: is a '{f.attrs['stage']}' stage file without CPM "
                                             "parameters (expected a calibration stage file)")
            try:
                cal = json.loads(f.attrs["cpm_params"])
            except (TypeError, ValueError):
                raise stageio.StageFileError(f"{material_h5}: attribute 'cpm_params' is not JSON text") from None
            if not isinstance(cal, dict):
                raise stageio.StageFileError(f"{material_h5}: attribute 'cpm_params' must be a mapping")
            mat.update(cal)
        inputs.append(material_h5)
    mat.update(material or {})
    params = CpmParams.from_dict(mat)
    cfg = config_from_dict(config)
    lo, hi = pk.shape.bounds()
    res = run_flexure(pk.positions, pk.radii, params, cfg, box=(lo, hi))
    write_result(res, out_h5, params=dict(material=params.as_dict(), config=cfg.to_dict()), inputs=inputs)
    if load_png and crack_png:
        plot_result(res, load_png, crack_png)
    if vtk_dir:
        write_vtk(res, vtk_dir)
    return res
