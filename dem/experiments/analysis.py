"""What a lab reads off a flexure test: strength by ASTM C78 / C293, the main crack, validity.

Pure numpy, no solver state: the functions take arrays of bond damage and geometry, so they serve
simulated runs and (where the data exist) laboratory records alike.  SI units throughout
(metres, newtons, pascals); x is the beam axis measured from mid-span.
"""
from __future__ import annotations

from dataclasses import dataclass, asdict, field

import numpy as np

__all__ = [
    "StrengthResult",
    "flexural_strength",
    "CrackResult",
    "locate_main_crack",
    "ValidityResult",
    "check_validity",
    "WorkOfFracture",
    "work_of_fracture",
    "load_at",
]


@dataclass
class StrengthResult:
    """Modulus of rupture and how it was obtained."""

    strength_Pa: float
    formula: str  # "middle_third", "outside_middle_third", "centre_point", "not_valid"
    shear_span_m: float  # distance support -> nearest load line used in the formula
    valid: bool
    note: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


def flexural_strength(
    peak_load_N: float,
    span_m: float,
    width_m: float,
    depth_m: float,
    load_span_m: float,
    fracture_x_m: float | None = None,
) -> StrengthResult:
    """Modulus of rupture R of a simply supported beam in four- or three-point bending.

    Four-point bending with two equal loads P/2 a distance ``load_span_m`` apart, centred on a
    span ``span_m`` (ASTM C78 is the case load_span = span/3):

    * fracture inside the constant-moment zone:  R = 3·P·a/(b·d²), a = (L − Ls)/2 the shear span;
      for third-point loading a = L/3 and this is ASTM C78/C78M (Calculation, eq. 1), R = P·L/(b·d²);
    * fracture outside it by no more than 5 % of the span:  R = 3·P·a'/(b·d²) with a' the
      distance from the fracture line to the nearest support on the tension face
      (ASTM C78/C78M, Calculation, eq. 2);
    * further outside: the result is discarded (ASTM C78/C78M, Calculation), ``valid`` is False.

    ``load_span_m == 0`` is centre-point loading, R = 3·P·L/(2·b·d²) (ASTM C293/C293M, Calculation).

    Parameters
    ----------
    peak_load_N : maximum total applied load P, N.
    span_m, width_m, depth_m, load_span_m : L, b, d, Ls in metres.
    fracture_x_m : fracture position from mid-span (either sign), m; ``None`` = assume inside.
    """
    for name, v in (("peak_load_N", peak_load_N), ("span_m", span_m), ("width_m", width_m), ("depth_m", depth_m)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"flexural_strength: {name} must be a positive number, got {v!r}")
    if not (0 <= load_span_m < span_m):
        raise ValueError(f"flexural_strength: load_span_m must be in [0, span_m), got {load_span_m!r} (span {span_m!r})")
    P, L, b, d = float(peak_load_N), float(span_m), float(width_m), float(depth_m)
    if load_span_m == 0:
        return StrengthResult(1.5 * P * L / (b * d * d), "centre_point", L / 2, True)
    a = 0.5 * (L - load_span_m)
    if fracture_x_m is None or abs(fracture_x_m) <= 0.5 * load_span_m:
        return StrengthResult(3.0 * P * a / (b * d * d), "middle_third", a, True)
    xf = abs(float(fracture_x_m))
    a_f = 0.5 * L - xf  # distance from the fracture line to the nearest support
    outside = xf - 0.5 * load_span_m
    if outside <= 0.05 * L and a_f > 0:
        return StrengthResult(
            3.0 * P * a_f / (b * d * d), "outside_middle_third", a_f, True,
            f"fracture {outside * 1e3:.1f} mm outside the load span (<= 5 % of span): ASTM C78 eq. 2",
        )
    return StrengthResult(
        3.0 * P * max(a_f, 0.0) / (b * d * d), "not_valid", max(a_f, 0.0), False,
        f"fracture {outside * 1e3:.1f} mm outside the load span (> 5 % of span): ASTM C78 discards the test",
    )


@dataclass
class CrackResult:
    """The main (macro) crack found from bond damage."""

    found: bool
    x_m: float  # position from mid-span (nan if none)
    height_m: float  # height reached from the tension (bottom) face
    height_fraction: float  # height / depth
    opened_fraction: float  # fraction of the section's bonds at that x that are open
    n_open_bonds: int
    profile_x_m: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    profile_open: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("profile_x_m")
        d.pop("profile_open")
        return d


def locate_main_crack(
    contact_x_m: np.ndarray,
    contact_z_m: np.ndarray,
    open_mask: np.ndarray,
    bottom_z_m: float,
    depth_m: float,
    bin_m: float,
    x_range_m: tuple[float, float] | None = None,
) -> CrackResult:
    """Locate the main flexural crack: the x-band with the most open bonds.

    Parameters
    ----------
    contact_x_m, contact_z_m : (n_bonds,) contact-point position of each bond; x from mid-span.
    open_mask : (n_bonds,) bool, bonds counted as cracked (e.g. κ > 20·ε0, or ω > 0.9).
    bottom_z_m : z of the beam's tension face; depth_m : beam depth.
    bin_m : width of the x-bands (about one particle diameter).
    x_range_m : only bonds with x in this range are considered (default all).

    The crack height is the highest open bond, from the bottom face, within ±1 band of the peak
    band (a crack zigzags by about a particle).
    """
    x = np.asarray(contact_x_m, float)
    z = np.asarray(contact_z_m, float)
    m = np.asarray(open_mask, bool)
    if not (x.shape == z.shape == m.shape and x.ndim == 1):
        raise ValueError("locate_main_crack: contact_x_m, contact_z_m and open_mask must be 1-D of one length")
    if bin_m <= 0 or depth_m <= 0:
        raise ValueError("locate_main_crack: bin_m and depth_m must be positive")
    lo, hi = x_range_m if x_range_m is not None else ((x.min(), x.max()) if x.size else (0.0, 0.0))
    nb = max(1, int(np.ceil((hi - lo) / bin_m)))
    edges = lo + bin_m * np.arange(nb + 1)
    sel = (x >= lo) & (x <= hi)
    idx = np.clip(((x[sel] - lo) / bin_m).astype(int), 0, nb - 1)
    opened = np.bincount(idx, weights=m[sel].astype(float), minlength=nb)
    centres = 0.5 * (edges[:-1] + edges[1:])
    if opened.sum() == 0:
        return CrackResult(False, float("nan"), 0.0, 0.0, 0.0, 0, centres, opened)
    # smooth over 3 bands so a crack that straddles two bands is found at its centre
    sm = np.convolve(opened, [1.0, 1.0, 1.0], mode="same")
    k = int(np.argmax(sm))
    band = (idx >= k - 1) & (idx <= k + 1)
    xs, zs, ms = x[sel][band], z[sel][band], m[sel][band]
    x_c = float(np.average(xs[ms])) if ms.any() else float(centres[k])
    height = float(zs[ms].max() - bottom_z_m) if ms.any() else 0.0
    height = min(max(height, 0.0), depth_m)
    frac_open = float(ms.sum() / max(1, band.sum()))
    return CrackResult(True, x_c, height, height / depth_m, frac_open, int(m.sum()), centres, opened)


@dataclass
class ValidityResult:
    """Did the beam fail by a flexural crack, or by local bearing failure?"""

    valid: bool
    mode: str  # "flexural", "bearing", "no_crack", "off_start" (the crack started outside its zone),
    #            "unstable" (the explicit integration created energy: nothing of the run is a result)
    reasons: list[str]
    max_kappa_rel_at_peak: float
    crack_start_near_bearing: bool

    def to_dict(self) -> dict:
        return asdict(self)


def check_validity(
    crack: CrackResult,
    max_kappa_rel_at_peak: float,
    bearing_x_m: np.ndarray,
    bearing_radius_m: float,
    first_crack_x_m: float | None,
    first_crack_z_rel: float | None,
    min_height_fraction: float = 0.5,
    first_crack_load_fraction: float | None = None,
    carried_fraction: float = 0.8,
    start_zone: tuple[float, float] | None = None,
    instability: str | None = None,
) -> ValidityResult:
    """Classify the failure of a flexure run.

    A run is a valid flexural failure when (a) some bond had passed crack onset by the peak
    (``max_kappa_rel_at_peak`` = max κ/ε0 over bonds ≥ 1), (b) the main crack reached at least
    ``min_height_fraction`` of the depth, and (c) the first cracking did not start at a bearing
    (the first macro-crack within ``bearing_radius_m`` in x of a support or loading line while not
    at the tension face).
    The YADE lesson (shared/peers/yade/README.md): plates that punch in give a load drop with
    max κ below ε0 — condition (a) catches exactly that.

    Parameters
    ----------
    bearing_x_m : x from mid-span of the supports and loading lines.
    first_crack_x_m, first_crack_z_rel : where the first macro-crack opened (the first bond past the
        open-crack threshold; x from mid-span, z as a fraction of the depth from the bottom face),
        None when none did.  Onset damage under a roller is common and harmless; a macro-crack
        that opens there first is a bearing failure -- unless the beam then carried on: with
        ``first_crack_load_fraction`` (load when it opened / peak load) below ``carried_fraction``
        (the beam took at least 1/0.8 = 1.25 x that load afterwards) and the main crack a flexural
        one away from that bearing, the local crack was seating damage under a coarse particle,
        not the failure (reported in ``reasons``, the run stays valid).  Without the load fraction
        the strict rule applies.
    start_zone : ``(half_width_m, max_z_rel)``: where the first macro-crack must open in a
        three-point test — within ``half_width_m`` of mid-span and below ``max_z_rel`` of the depth
        (the notch tip of a notched beam, the tension face under the central nose).  A first crack
        there is not a bearing failure even under the nose; one outside it makes the run invalid
        (mode ``"off_start"``).  None: no such rule (four-point).
    instability : why the run was numerically unstable (the energy check of the flexure loop),
        None when it was not.  An unstable run is mode ``"unstable"`` whatever its crack looks
        like: after a blow-up the spheres fly apart and every bond reads as open.
    """
    reasons = [] if instability is None else [instability]
    near = False
    off = False
    if start_zone is not None and first_crack_x_m is not None and first_crack_z_rel is not None:
        hw, zmax = start_zone
        at_bearing = (np.min(np.abs(np.asarray(bearing_x_m, float) - first_crack_x_m)) <= bearing_radius_m
                      and first_crack_z_rel > 0.25)
        if abs(first_crack_x_m) <= hw and first_crack_z_rel <= zmax:
            first_crack_x_m = first_crack_z_rel = None  # where it should be: no bearing rule
        elif not at_bearing:  # (a crack at a bearing is judged by the bearing rule below)
            off = True
            reasons.append(f"first crack at x = {first_crack_x_m * 1e3:.1f} mm, {first_crack_z_rel:.2f} of the depth "
                           f"up: outside the start zone (|x| <= {hw * 1e3:.1f} mm, z <= {zmax:.2f} of the depth)")
    if max_kappa_rel_at_peak < 1.0:
        reasons.append(
            f"no bond had reached crack onset at the peak (max kappa = {max_kappa_rel_at_peak:.2f} eps0): "
            "the load fell for another reason (punching, crushing or instability under a bearing)"
        )
    if first_crack_x_m is not None and first_crack_z_rel is not None:
        d = np.min(np.abs(np.asarray(bearing_x_m, float) - first_crack_x_m))
        if d <= bearing_radius_m and first_crack_z_rel > 0.25:
            carried = (first_crack_load_fraction is not None and first_crack_load_fraction < carried_fraction
                       and crack.found and crack.height_fraction >= min_height_fraction
                       and abs(crack.x_m - first_crack_x_m) > bearing_radius_m)
            where = (f"first crack at x = {first_crack_x_m * 1e3:.1f} mm, {first_crack_z_rel:.2f} of the depth up, "
                     f"within {bearing_radius_m * 1e3:.1f} mm of a bearing")
            if carried:
                reasons.append(f"note: {where} at {100 * first_crack_load_fraction:.0f} % of the peak load; the beam "
                               f"carried on to a flexural crack at x = {crack.x_m * 1e3:.1f} mm (local seating damage, "
                               "not the failure)")
            else:
                near = True
                reasons.append(f"{where}: local bearing failure")
    if not crack.found:
        reasons.append("no macro-crack found")
    elif crack.height_fraction < min_height_fraction:
        reasons.append(
            f"main crack reached only {crack.height_fraction:.2f} of the depth (< {min_height_fraction:.2f})"
        )
    if instability is not None:
        mode = "unstable"
    elif max_kappa_rel_at_peak < 1.0 or near:
        mode = "bearing"
    elif off:
        mode = "off_start"
    elif not crack.found or crack.height_fraction < min_height_fraction:
        mode = "no_crack"
    else:
        mode = "flexural"
    if mode == "flexural":  # notes only: a valid run lists no reasons against it
        reasons = [r for r in reasons if r.startswith("note:")]
    return ValidityResult(mode == "flexural", mode, reasons, float(max_kappa_rel_at_peak), near)


@dataclass
class WorkOfFracture:
    """RILEM TC 50-FMC work-of-fracture result (SI)."""

    GF_N_per_m: float  # (W0 + m·g·δ0) / A_lig
    work_J: float  # W0: area under the load-deflection curve up to δ0
    self_weight_work_J: float  # m·g·δ0
    end_deflection_m: float  # δ0: where the integration stopped
    end_load_fraction: float  # load at δ0 / peak (RILEM integrates to P = 0: above 0 the tail is cut)
    ligament_area_m2: float

    def to_dict(self) -> dict:
        return asdict(self)


def work_of_fracture(deflection_m, load_N, ligament_area_m2: float, self_weight_N: float = 0.0,
                     end_deflection_m: float | None = None) -> WorkOfFracture:
    """Fracture energy by the work of fracture, RILEM TC 50-FMC (1985), "Determination of the
    fracture energy of mortar and concrete by means of three-point bend tests on notched beams",
    Mater. Struct. 18: G_F = (W0 + m·g·δ0) / A_lig, with W0 the area under the load vs load-point
    (mid-span) deflection curve to the final deflection δ0, m·g the weight of the beam between the
    supports (plus loading fixtures not attached to the machine), A_lig = b·(D − a).

    deflection_m, load_N : the curve, (n,) each, deflection growing; the integral runs over the
        rows with deflection ≤ ``end_deflection_m`` (default: all rows), trapezoidal, the curve
        interpolated at the end; negative loads count as they are.
    self_weight_N : m·g; 0 when the test (a simulation without gravity) carries no self weight.
    Returns :class:`WorkOfFracture`; ``end_load_fraction`` says how far from P = 0 the curve ends
    (RILEM integrates to the end of the tail: a cut tail under-counts).
    """
    d = np.asarray(deflection_m, dtype=float)
    P = np.asarray(load_N, dtype=float)
    if d.ndim != 1 or d.shape != P.shape or d.size < 2:
        raise ValueError(f"work_of_fracture: deflection and load must be 1-D of equal length >= 2, got "
                         f"{d.shape} and {P.shape}")
    if not (np.isfinite(ligament_area_m2) and ligament_area_m2 > 0):
        raise ValueError(f"work_of_fracture: ligament_area_m2 must be > 0, got {ligament_area_m2!r}")
    end = float(d[-1]) if end_deflection_m is None else float(end_deflection_m)
    keep = d <= end
    dd = np.append(d[keep], end) if end > d[keep][-1] else d[keep]
    pp = np.append(P[keep], np.interp(end, d, P)) if end > d[keep][-1] else P[keep]
    w0 = float(np.sum(0.5 * (pp[1:] + pp[:-1]) * np.diff(dd)))
    ws = float(self_weight_N) * (end - float(d[0]))
    peak = float(np.max(P))
    return WorkOfFracture((w0 + ws) / ligament_area_m2, w0, ws, end,
                          float(pp[-1] / peak) if peak > 0 else float("nan"), float(ligament_area_m2))


def load_at(deflection_m, load_N, at_m: float) -> float:
    """The load at deflection ``at_m`` on a curve (first crossing, linear between rows); NaN when
    the curve never reaches it."""
    d = np.asarray(deflection_m, dtype=float)
    P = np.asarray(load_N, dtype=float)
    k = np.nonzero(d >= at_m)[0]
    if k.size == 0:
        return float("nan")
    i = int(k[0])
    if i == 0:
        return float(P[0])
    f = (at_m - d[i - 1]) / (d[i] - d[i - 1]) if d[i] > d[i - 1] else 1.0
    return float(P[i - 1] + f * (P[i] - P[i - 1]))


def prepeak_window(y, lo: float = 0.1, hi: float = 0.4) -> np.ndarray:
    """(n,) bool: the points up to the peak of ``y`` with lo·peak < y < hi·peak (peak = max y)."""
    y = np.asarray(y, float)
    ip = int(np.argmax(y)) if y.size else 0
    P = y[ip] if y.size else 0.0
    m = np.zeros(y.size, bool)
    m[: ip + 1] = (y[: ip + 1] > lo * P) & (y[: ip + 1] < hi * P)
    return m


def prepeak_slope(x, y, lo: float = 0.1, hi: float = 0.4) -> float:
    """Least-squares slope of y(x) over :func:`prepeak_window` (the elastic slope of a test curve:
    N/m for a load against a displacement, Pa for a stress against a strain).  NaN when fewer than
    2 points fall in the window."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    m = prepeak_window(y, lo, hi)
    if m.sum() < 2:
        return float("nan")
    return float(np.polyfit(x[m], y[m], 1)[0])
