"""From a sieve curve to the radii of the DEM spheres.

A gradation gives the *mass* percent passing at each sieve.  The DEM model resolves only
the particles coarser than a cut-off diameter ``dmin`` (default 4.75 mm, the No. 4 sieve
that separates coarse from fine aggregate in ASTM C33 / C125); everything finer is lumped
into the matrix.  Within each resolved sieve interval ``[a, b]`` the diameters are drawn
from a power-law *number* density ``n(d) ∝ d^-q``:

``"mass-log"`` (default, q = 4)
    mass spread uniformly over ``log d`` inside the interval — consistent with the
    semi-logarithmic interpolation of the passing curve used for ``dmin`` between sieves
    (mass density per unit d ∝ 1/d, so number density ∝ (1/d)/d³).
``"mass-linear"`` (q = 3)
    mass spread uniformly over ``d`` (number density ∝ mass density / d³).
``"loguniform"`` (q = 1)
    diameters log-uniform in number.

Each interval receives the number of spheres whose expected volume equals its share of
the resolved mass (same density for all particles), so the sample honours the mass-based
curve.  Within an interval the sample is stratified (one draw per quantile stratum), which
keeps the Kolmogorov–Smirnov distance to the target small.  An optional ``scale``
multiplies all resolved diameters (coarse-graining), after the cut-off is applied to the
real sizes.

``UniformSizes`` is the reference model of the seed paper (10 mm spheres).

Units: SI (metres) in the objects; ``*_mm`` arguments only at the edges.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "SizeSpecError",
    "UniformSizes",
    "GradedSizes",
    "graded_from_curve",
    "graded_from_gradation_file",
    "read_gradation_curve",
    "SAMPLING_EXPONENTS",
    "ks_distance",
]

#: number-density exponents q of n(d) ∝ d^-q for each sampling mode
SAMPLING_EXPONENTS = {"mass-log": 4.0, "mass-linear": 3.0, "loguniform": 1.0}


class SizeSpecError(ValueError):
    """A particle-size specification or the sieve curve it comes from is unusable.

    ``field`` names what is wrong: ``"curve"`` (the sieve data), ``"dmin_mm"``, ``"scale"``,
    ``"sampling"`` or ``"diameter"``.
    """

    def __init__(self, message: str, field: str = "curve"):
        super().__init__(message)
        self.field = field


def _int_pow(a: float, b: float, k: float) -> float:
    """∫_a^b x^k dx."""
    if abs(k + 1.0) < 1e-12:
        return math.log(b / a)
    return (b ** (k + 1.0) - a ** (k + 1.0)) / (k + 1.0)


def _power_cdf(d, a: float, b: float, q: float):
    """CDF on [a, b] of the number density ∝ d^-q (vectorised in d)."""
    d = np.clip(np.asarray(d, dtype=float), a, b)
    if b <= a:
        return np.where(d >= b, 1.0, 0.0)
    if abs(q - 1.0) < 1e-12:
        return np.log(d / a) / math.log(b / a)
    e = 1.0 - q
    return (d ** e - a ** e) / (b ** e - a ** e)


def _power_ppf(u, a: float, b: float, q: float):
    """Inverse of :func:`_power_cdf`."""
    u = np.asarray(u, dtype=float)
    if b <= a:
        return np.full_like(u, a)
    if abs(q - 1.0) < 1e-12:
        return a * (b / a) ** u
    e = 1.0 - q
    return (a ** e + u * (b ** e - a ** e)) ** (1.0 / e)


def _mean_d3(a: float, b: float, q: float) -> float:
    """E[d³] for the number density ∝ d^-q on [a, b]."""
    if b <= a:
        return a ** 3
    return _int_pow(a, b, 3.0 - q) / _int_pow(a, b, -q)


def ks_distance(diameters, cdf) -> float:
    """Kolmogorov–Smirnov distance sup|F_n − F| between a sample and a continuous CDF."""
    x = np.sort(np.asarray(diameters, dtype=float))
    n = x.size
    if n == 0:
        return 1.0
    f = np.asarray(cdf(x), dtype=float)
    i = np.arange(1, n + 1)
    return float(max(np.max(i / n - f), np.max(f - (i - 1) / n)))


class _SizeSummary:
    """What both size specs report (they provide kind, mass_fraction_resolved, expected_count,
    mean_particle_volume, d_min, d_max)."""

    def summary(self, volume: float, solid_fraction: float) -> dict:
        """Mass fraction resolved and the particle count implied for a container of
        ``volume`` (m³) packed at ``solid_fraction``."""
        return {"kind": self.kind, "mass_fraction_resolved": float(self.mass_fraction_resolved),
                "expected_count": float(self.expected_count(volume, solid_fraction)),
                "mean_particle_volume_m3": float(self.mean_particle_volume()),
                "d_min_m": self.d_min, "d_max_m": self.d_max, "solid_fraction": float(solid_fraction)}


@dataclass(frozen=True)
class UniformSizes(_SizeSummary):
    """All spheres of one diameter ``diameter`` (m)."""

    diameter: float = 0.010

    def __post_init__(self):
        if not (np.isfinite(self.diameter) and self.diameter > 0):
            raise SizeSpecError(f"diameter: must be a positive length, got {self.diameter!r} m", "diameter")

    kind = "uniform"

    @property
    def d_max(self) -> float:
        return float(self.diameter)

    @property
    def d_min(self) -> float:
        return float(self.diameter)

    @property
    def mass_fraction_resolved(self) -> float:
        return 1.0

    def mean_particle_volume(self) -> float:
        return math.pi / 6.0 * self.diameter ** 3

    def expected_count(self, volume: float, solid_fraction: float) -> float:
        """Number of spheres giving ``solid_fraction`` of ``volume`` (m³)."""
        return solid_fraction * volume / self.mean_particle_volume()

    def sample_radii(self, volume: float, solid_fraction: float, rng=None) -> np.ndarray:
        """(N,) radii in m, N = round(expected_count)."""
        n = int(round(self.expected_count(volume, solid_fraction)))
        return np.full(n, 0.5 * self.diameter)

    def ks(self, radii) -> float:
        """KS distance of the radii to the target: 0 if all have the diameter, else the
        fraction that does not."""
        d = 2.0 * np.asarray(radii, dtype=float)
        if d.size == 0:
            return 1.0
        return float(np.mean(np.abs(d - self.diameter) > 1e-9 * self.diameter))

    def describe(self) -> dict:
        return {"kind": "uniform", "diameter_m": float(self.diameter), "mass_fraction_resolved": 1.0}


@dataclass(frozen=True)
class GradedSizes(_SizeSummary):
    """Resolved part of a gradation as sieve intervals of model diameters.

    Attributes
    ----------
    edges : (K+1,) ascending interval edges of the *model* diameters (m), i.e. real
        sieve sizes above the cut-off (and the cut-off itself) times ``scale``.
    mass_fractions : (K,) share of the *resolved* mass in each interval (sums to 1).
    q : number-density exponent (see ``SAMPLING_EXPONENTS``).
    mass_fraction_resolved : resolved share of the whole aggregate mass (0–1].
    dmin_real, scale, sampling : the parameters that made it.
    """

    edges: np.ndarray
    mass_fractions: np.ndarray
    q: float
    mass_fraction_resolved: float
    dmin_real: float
    scale: float = 1.0
    sampling: str = "mass-log"
    source: str = ""
    kind: str = field(default="graded", init=False)

    @property
    def d_max(self) -> float:
        return float(self.edges[-1])

    @property
    def d_min(self) -> float:
        return float(self.edges[0])

    def _interval_mean_volumes(self) -> np.ndarray:
        return np.array([math.pi / 6.0 * _mean_d3(a, b, self.q)
                         for a, b in zip(self.edges[:-1], self.edges[1:])])

    def number_weights(self) -> np.ndarray:
        """Expected number share of each interval."""
        w = self.mass_fractions / self._interval_mean_volumes()
        return w / w.sum()

    def mean_particle_volume(self) -> float:
        return float(1.0 / np.sum(self.mass_fractions / self._interval_mean_volumes()))

    def expected_count(self, volume: float, solid_fraction: float) -> float:
        return solid_fraction * volume / self.mean_particle_volume()

    def cdf(self, d):
        """Target number CDF of the model diameters."""
        d = np.asarray(d, dtype=float)
        w = self.number_weights()
        out = np.zeros_like(d)
        for wk, a, b in zip(w, self.edges[:-1], self.edges[1:]):
            out += wk * _power_cdf(d, a, b, self.q)
        return out

    def sample_radii(self, volume: float, solid_fraction: float, rng) -> np.ndarray:
        """Radii (m), descending, whose expected total volume is ``solid_fraction*volume``.

        Each interval gets ``round(V_k / mean volume_k)`` spheres, drawn by stratified
        inverse-CDF sampling with ``rng`` (a ``numpy.random.Generator``).
        """
        rng = np.random.default_rng(rng)
        vsol = solid_fraction * volume
        out = []
        for mk, vk, a, b in zip(self.mass_fractions, self._interval_mean_volumes(),
                                self.edges[:-1], self.edges[1:]):
            nk = int(round(mk * vsol / vk))
            if nk <= 0:
                continue
            u = (np.arange(nk) + rng.random(nk)) / nk
            out.append(_power_ppf(u, a, b, self.q))
        if not out:
            return np.empty(0)
        d = np.concatenate(out)
        return np.sort(0.5 * d)[::-1].copy()

    def ks(self, radii) -> float:
        return ks_distance(2.0 * np.asarray(radii, dtype=float), self.cdf)

    def describe(self) -> dict:
        return {
            "kind": "graded",
            "edges_m": [float(x) for x in self.edges],
            "mass_fractions": [float(x) for x in self.mass_fractions],
            "sampling": self.sampling,
            "q": float(self.q),
            "dmin_real_m": float(self.dmin_real),
            "scale": float(self.scale),
            "mass_fraction_resolved": float(self.mass_fraction_resolved),
            "source": self.source,
        }


def graded_from_curve(sieve_mm, percent_passing, *, dmin_mm: float = 4.75, scale: float = 1.0,
                      sampling: str = "mass-log", source: str = "curve") -> GradedSizes:
    """Resolved size specification from a mass percent-passing curve.

    Parameters
    ----------
    sieve_mm : (K,) sieve openings in mm, strictly descending, pan excluded.
    percent_passing : (K,) mass percent passing each sieve (0–100, non-increasing with
        decreasing sieve); the largest sieve must pass 100 % (it bounds the top size).
    dmin_mm : cut-off diameter (mm); finer material is lumped into the matrix.  Between two
        sieves the passing at ``dmin_mm`` is interpolated linearly in ``log d``.
    scale : factor multiplying the resolved diameters (> 0).
    sampling : ``"mass-log"``, ``"mass-linear"`` or ``"loguniform"`` (see module doc).
    source : label used in error messages (e.g. the file name).
    """
    s = np.asarray(sieve_mm, dtype=float).ravel()
    p = np.asarray(percent_passing, dtype=float).ravel()
    where = f"{source}: " if source else ""
    if s.size != p.size:
        raise SizeSpecError(f"{where}sieve_mm ({s.size}) and percent_passing ({p.size}) differ in length")
    if s.size < 2:
        raise SizeSpecError(f"{where}need at least 2 sieves, got {s.size}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(p))):
        raise SizeSpecError(f"{where}sieve_mm/percent_passing must be finite")
    if np.any(s <= 0):
        raise SizeSpecError(f"{where}sieve_mm: sizes must be positive (row {int(np.argmax(s <= 0))})")
    if np.any(np.diff(s) >= 0):
        raise SizeSpecError(f"{where}sieve_mm: must be strictly descending (row {int(np.argmax(np.diff(s) >= 0)) + 1})")
    if np.any(p < -1e-9) or np.any(p > 100 + 1e-9):
        raise SizeSpecError(f"{where}percent_passing: must lie in 0..100")
    if np.any(np.diff(p) > 1e-9):
        raise SizeSpecError(f"{where}percent_passing: must not increase towards finer sieves "
                            f"(row {int(np.argmax(np.diff(p) > 1e-9)) + 1})")
    if p[0] < 100 - 1e-6:
        raise SizeSpecError(f"{where}percent_passing at the largest sieve ({s[0]:g} mm) is {p[0]:g} %, "
                            f"must be 100 % to bound the top size (add the next larger sieve)")
    if not (np.isfinite(dmin_mm) and dmin_mm > 0):
        raise SizeSpecError(f"dmin_mm: must be a positive size, got {dmin_mm!r}", "dmin_mm")
    if not (np.isfinite(scale) and scale > 0):
        raise SizeSpecError(f"scale: must be positive, got {scale!r}", "scale")
    if sampling not in SAMPLING_EXPONENTS:
        raise SizeSpecError(f"sampling: must be one of {sorted(SAMPLING_EXPONENTS)}, got {sampling!r}", "sampling")
    if dmin_mm >= s[0]:
        raise SizeSpecError(f"dmin_mm={dmin_mm:g} mm is not below the largest sieve ({s[0]:g} mm) "
                            f"of {source or 'the gradation'}", "dmin_mm")
    if dmin_mm < s[-1]:
        raise SizeSpecError(f"dmin_mm={dmin_mm:g} mm is below the smallest sieve ({s[-1]:g} mm) "
                            f"of {source or 'the gradation'}: the pan's sizes are unknown", "dmin_mm")
    # ascending
    sa, pa = s[::-1], p[::-1]
    p_cut = float(np.interp(math.log(dmin_mm), np.log(sa), pa))
    resolved = (100.0 - p_cut) / 100.0
    if resolved <= 1e-9:
        raise SizeSpecError(f"{where}nothing is retained above the cut-off dmin_mm={dmin_mm:g} mm "
                            f"({p_cut:g} % passes it)")
    keep = sa > dmin_mm
    edges = np.concatenate([[dmin_mm], sa[keep]])
    pp = np.concatenate([[p_cut], pa[keep]])
    dm = np.diff(pp) / 100.0
    # drop the empty intervals at the top (100 % passing at both ends); inner empty
    # intervals (gap grading) keep a zero weight
    top = int(np.nonzero(dm > 0)[0].max()) + 1
    e, mass = edges[: top + 1], dm[:top]
    mass = mass / mass.sum()
    return GradedSizes(edges=e * 1e-3 * scale, mass_fractions=mass, q=SAMPLING_EXPONENTS[sampling],
                       mass_fraction_resolved=resolved, dmin_real=dmin_mm * 1e-3, scale=float(scale),
                       sampling=sampling, source=str(source))


def read_gradation_curve(path: str | os.PathLike):
    """``(sieve_mm, percent_passing, name)`` from a gradation stage file."""
    import stageio

    with stageio.read_stage(path, stage="gradation") as f:
        for key in ("sieve_mm", "percent_passing"):
            if key not in f:
                raise SizeSpecError(f"{path}: gradation stage file has no '{key}' dataset")
        s = np.asarray(f["sieve_mm"][...], dtype=float)
        p = np.asarray(f["percent_passing"][...], dtype=float)
        name = f.attrs.get("name", "")
    if isinstance(name, bytes):
        name = name.decode()
    return s, p, str(name)


def graded_from_gradation_file(path: str | os.PathLike, *, dmin_mm: float = 4.75, scale: float = 1.0,
                               sampling: str = "mass-log") -> GradedSizes:
    """:func:`graded_from_curve` applied to a gradation stage file (HDF5)."""
    s, p, _ = read_gradation_curve(path)
    return graded_from_curve(s, p, dmin_mm=dmin_mm, scale=scale, sampling=sampling, source=str(path))
