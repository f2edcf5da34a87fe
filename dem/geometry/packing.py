"""Dense random sphere packings inside a container shape (the beam box, later prisms, cylinders).

Method (deterministic for a seed; serial numba kernels):

1. The radii come from a size specification (:mod:`dem.geometry.sizes`) for a *target* solid
   fraction of the container, or are given explicitly.
2. The centres are placed uniformly at random inside the container (each sphere's centre
   inside the container shrunk by its radius), with the radii reduced by a factor
   ``grow_from`` (default 0.6).
3. Radius growth with overlap relaxation: the radii grow geometrically back to full size in
   ``n_growth`` stages; after each stage the harmonic overlap energy
   ``E = ½ Σ_pairs δ_ij² + ½ Σ_walls δ_iw²`` (δ: overlap of two spheres, penetration of a
   sphere into a hard wall) is minimised with FIRE (Bitzek et al., PRL 97, 170201, 2006),
   over a Verlet neighbour list built from a cell list (:mod:`dem.kernels.cells`).  Intermediate
   stages are relaxed loosely, the last one until the largest overlap is below
   ``tol_inner`` (a fraction of ``tol``) of the smaller radius.
4. If the last stage stalls (the target is above the jamming density of this container),
   the spheres with the largest overlap are removed a few at a time and the relaxation
   continues; the count removed is reported (``n_removed``) and the size distribution's
   Kolmogorov–Smirnov distance tells how far it drifted.
5. Centres are finally clamped inside the walls (moves < ``tol_inner`` · r) and the metrics
   are measured independently of the relaxation (a fresh cell-list pair search).

Units: metres inside; the kernels work in lengths normalised by the mean radius.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import numba
import numpy as np

from dem.kernels import cells
from dem.kernels.cells import _pairs_into as _cell_pairs_into
from dem.geometry.sizes import GradedSizes, SizeSpecError, UniformSizes

__all__ = [
    "PackingError",
    "Box",
    "Cylinder",
    "shape_from_dict",
    "Packing",
    "pack",
    "packing_metrics",
    "run_stage",
    "size_spec",
    "read_packing",
    "write_packing",
    "DEFAULT_SOLID_FRACTION",
    "CPM_INTERACTION_FACTOR",
]

#: interaction radius factor of YADE's CPM bonds (pairs within 1.5 (r1 + r2))
CPM_INTERACTION_FACTOR = 1.5

#: default target solid fractions (measured to pack without removals in the 535×105×105 mm
#: beam, see benchmarks/bench_packing.py)
DEFAULT_SOLID_FRACTION = {"uniform": 0.58, "graded": 0.63}

BOX, CYLINDER = 0, 1


class PackingError(ValueError):
    """The packing cannot be made with the given shape, sizes or options."""


# --------------------------------------------------------------------------- shapes
@dataclass(frozen=True)
class Box:
    """Axis-aligned box ``origin + [0, length] × [0, width] × [0, depth]`` (m).

    ``length`` runs along x (the beam axis), ``width`` along y, ``depth`` along z (vertical).
    """

    length: float
    width: float
    depth: float
    origin: tuple = (0.0, 0.0, 0.0)
    kind: str = field(default="box", init=False)

    def __post_init__(self):
        for name in ("length", "width", "depth"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise PackingError(f"box {name}: must be a positive length, got {v!r} m")
            object.__setattr__(self, name, float(v))
        object.__setattr__(self, "origin", tuple(float(x) for x in self.origin))

    code = BOX

    @property
    def volume(self) -> float:
        return self.length * self.width * self.depth

    @property
    def min_extent(self) -> float:
        """Smallest inner dimension (m): no sphere diameter may exceed it."""
        return min(self.length, self.width, self.depth)

    def bounds(self):
        lo = np.asarray(self.origin, float)
        return lo, lo + np.array([self.length, self.width, self.depth])

    def params(self) -> np.ndarray:
        lo, hi = self.bounds()
        return np.concatenate([lo, hi])

    def wall_distance(self, points) -> np.ndarray:
        """Distance of each point to the nearest wall (m), negative outside."""
        p = np.asarray(points, float)
        lo, hi = self.bounds()
        return np.minimum(p - lo, hi - p).min(axis=-1)

    def contains(self, points, radii=0.0, tol: float = 0.0) -> np.ndarray:
        """True where the sphere (centre, radius) lies inside the box (within ``tol`` m)."""
        return self.wall_distance(points) >= np.asarray(radii, float) - tol

    def project(self, points, radii=0.0) -> np.ndarray:
        """Closest centres for which the spheres lie inside the box."""
        p = np.asarray(points, float)
        r = np.asarray(radii, float)[..., None] if np.ndim(radii) else float(radii)
        lo, hi = self.bounds()
        return np.clip(p, lo + r, hi - r)

    def sample_centres(self, rng, radii) -> np.ndarray:
        r = np.asarray(radii, float)[:, None]
        lo, hi = self.bounds()
        return lo + r + rng.random((r.shape[0], 3)) * (hi - lo - 2 * r)

    def to_dict(self) -> dict:
        return {"kind": "box", "length_m": self.length, "width_m": self.width, "depth_m": self.depth,
                "origin_m": list(self.origin)}


@dataclass(frozen=True)
class Cylinder:
    """Upright cylinder of ``radius`` and ``height`` (m); axis along z through
    ``origin + (radius, radius, 0)``, base at ``origin`` z."""

    radius: float
    height: float
    origin: tuple = (0.0, 0.0, 0.0)
    kind: str = field(default="cylinder", init=False)

    def __post_init__(self):
        for name in ("radius", "height"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise PackingError(f"cylinder {name}: must be a positive length, got {v!r} m")
            object.__setattr__(self, name, float(v))
        object.__setattr__(self, "origin", tuple(float(x) for x in self.origin))

    code = CYLINDER

    @property
    def volume(self) -> float:
        return math.pi * self.radius ** 2 * self.height

    @property
    def min_extent(self) -> float:
        return min(2 * self.radius, self.height)

    def _axis(self):
        o = np.asarray(self.origin, float)
        return o[0] + self.radius, o[1] + self.radius, o[2], o[2] + self.height

    def bounds(self):
        lo = np.asarray(self.origin, float)
        return lo, lo + np.array([2 * self.radius, 2 * self.radius, self.height])

    def params(self) -> np.ndarray:
        cx, cy, z0, z1 = self._axis()
        return np.array([cx, cy, z0, z1, self.radius, 0.0])

    def wall_distance(self, points) -> np.ndarray:
        p = np.asarray(points, float)
        cx, cy, z0, z1 = self._axis()
        rho = np.hypot(p[..., 0] - cx, p[..., 1] - cy)
        return np.minimum(np.minimum(self.radius - rho, p[..., 2] - z0), z1 - p[..., 2])

    def contains(self, points, radii=0.0, tol: float = 0.0) -> np.ndarray:
        return self.wall_distance(points) >= np.asarray(radii, float) - tol

    def project(self, points, radii=0.0) -> np.ndarray:
        p = np.array(points, float)
        r = np.broadcast_to(np.asarray(radii, float), p.shape[:-1])
        cx, cy, z0, z1 = self._axis()
        dx, dy = p[..., 0] - cx, p[..., 1] - cy
        rho = np.hypot(dx, dy)
        lim = np.maximum(self.radius - r, 0.0)
        f = np.where(rho > lim, lim / np.maximum(rho, 1e-300), 1.0)
        p[..., 0] = cx + dx * f
        p[..., 1] = cy + dy * f
        p[..., 2] = np.clip(p[..., 2], z0 + r, z1 - r)
        return p

    def sample_centres(self, rng, radii) -> np.ndarray:
        r = np.asarray(radii, float)
        cx, cy, z0, z1 = self._axis()
        # area-uniform point in the disc of radius R - r
        rho = (self.radius - r) * np.sqrt(rng.random(r.size))
        phi = 2 * math.pi * rng.random(r.size)
        z = z0 + r + rng.random(r.size) * (self.height - 2 * r)
        return np.stack([cx + rho * np.cos(phi), cy + rho * np.sin(phi), z], axis=1)

    def to_dict(self) -> dict:
        return {"kind": "cylinder", "radius_m": self.radius, "height_m": self.height,
                "origin_m": list(self.origin)}


def shape_from_dict(d: Mapping[str, Any]):
    """Inverse of ``shape.to_dict()``."""
    kind = d.get("kind")
    if kind == "box":
        return Box(float(d["length_m"]), float(d["width_m"]), float(d["depth_m"]), tuple(d.get("origin_m", (0, 0, 0))))
    if kind == "cylinder":
        return Cylinder(float(d["radius_m"]), float(d["height_m"]), tuple(d.get("origin_m", (0, 0, 0))))
    raise PackingError(f"shape kind: unknown {kind!r} (expected 'box' or 'cylinder')")


# --------------------------------------------------------------------------- kernels
@numba.njit(cache=True)
def _wall_pen(code, sp, x, y, z, r, g):
    """Penetrations of one sphere into the walls; adds the restoring force to g (3,) and
    returns the largest penetration."""
    m = 0.0
    if code == 0:
        for a in range(3):
            c = x if a == 0 else (y if a == 1 else z)
            p = sp[a] + r - c
            if p > 0.0:
                g[a] += p
                if p > m:
                    m = p
            p = c + r - sp[3 + a]
            if p > 0.0:
                g[a] -= p
                if p > m:
                    m = p
    else:
        dx = x - sp[0]
        dy = y - sp[1]
        rho = math.sqrt(dx * dx + dy * dy)
        p = rho + r - sp[4]
        if p > 0.0 and rho > 0.0:
            g[0] -= p * dx / rho
            g[1] -= p * dy / rho
            if p > m:
                m = p
        p = sp[2] + r - z
        if p > 0.0:
            g[2] += p
            if p > m:
                m = p
        p = z + r - sp[3]
        if p > 0.0:
            g[2] -= p
            if p > m:
                m = p
    return m


@numba.njit(cache=True)
def _forces(pos, rad, pairs, code, sp, f, ovsum):
    """Overlap forces (unit stiffness) into f; returns (max pair overlap / smaller radius,
    max wall penetration / smallest radius of all spheres)."""
    n = pos.shape[0]
    for i in range(n):
        f[i, 0] = 0.0
        f[i, 1] = 0.0
        f[i, 2] = 0.0
        ovsum[i] = 0.0
    mp = 0.0
    for k in range(pairs.shape[0]):
        i = pairs[k, 0]
        j = pairs[k, 1]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        s = rad[i] + rad[j]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= s * s:
            continue
        d = math.sqrt(d2)
        ov = s - d
        if d > 1e-12 * s:
            nx = dx / d
            ny = dy / d
            nz = dz / d
        else:  # coincident centres: a fixed, index-determined direction
            nx = 1.0 if i < j else -1.0
            ny = 0.0
            nz = 0.0
        f[i, 0] -= ov * nx
        f[i, 1] -= ov * ny
        f[i, 2] -= ov * nz
        f[j, 0] += ov * nx
        f[j, 1] += ov * ny
        f[j, 2] += ov * nz
        ovsum[i] += ov
        ovsum[j] += ov
        rm = rad[i] if rad[i] < rad[j] else rad[j]
        if ov / rm > mp:
            mp = ov / rm
    mw = 0.0
    rmin = rad[0]
    for i in range(n):
        if rad[i] < rmin:
            rmin = rad[i]
    g = np.zeros(3)
    for i in range(n):
        g[0] = 0.0
        g[1] = 0.0
        g[2] = 0.0
        p = _wall_pen(code, sp, pos[i, 0], pos[i, 1], pos[i, 2], rad[i], g)
        if p > 0.0:
            f[i, 0] += g[0]
            f[i, 1] += g[1]
            f[i, 2] += g[2]
            ovsum[i] += p
            if p / rmin > mw:  # absolute, in units of the smallest radius: the final
                mw = p / rmin  # clamp then moves no sphere into a small one by more
    return mp, mw


@numba.njit(cache=True)
def _fire(pos, rad, code, sp, lo, hi, cell, skin, tol, max_steps, dt_max, max_move, stall_window):
    """FIRE minimisation of the overlap energy until max overlap/r < tol.

    Stops early when the largest overlap has not fallen below 0.7 of its value one
    ``stall_window`` steps before (0: never).

    pos is updated in place.  Returns (steps, max pair overlap rel, max wall pen rel,
    rebuilds, ovsum per sphere).
    """
    n = pos.shape[0]
    ncell = np.empty(3, np.int64)
    for a in range(3):
        e = hi[a] - lo[a]
        c = int(math.ceil(e / cell))
        ncell[a] = c if c > 0 else 1
    buf = np.empty((8 * n + 16, 2), np.int64)
    buf, m = _cell_pairs_into(pos, rad, lo, cell, ncell, 1.0, skin, buf)
    pairs = buf[:m]
    ref = pos.copy()
    v = np.zeros_like(pos)
    f = np.zeros_like(pos)
    ovsum = np.zeros(n)
    dt = 0.1 * dt_max
    alpha = 0.1
    npos = 0
    half2 = (0.5 * skin) ** 2
    rebuilds = 1
    mp = 0.0
    mw = 0.0
    step = 0
    prev = np.inf
    while step < max_steps:
        mp, mw = _forces(pos, rad, pairs, code, sp, f, ovsum)
        if mp < tol and mw < tol:
            break
        if stall_window > 0 and step > 0 and step % stall_window == 0:
            worst = mp if mp > mw else mw
            if worst > 0.7 * prev:  # no real progress over a window: jammed
                break
            prev = worst
        pw = 0.0
        fn = 0.0
        vn = 0.0
        for i in range(n):
            for a in range(3):
                pw += f[i, a] * v[i, a]
                fn += f[i, a] * f[i, a]
                vn += v[i, a] * v[i, a]
        fn = math.sqrt(fn)
        vn = math.sqrt(vn)
        if pw > 0.0:
            if fn > 0.0:
                c1 = 1.0 - alpha
                c2 = alpha * vn / fn
                for i in range(n):
                    for a in range(3):
                        v[i, a] = c1 * v[i, a] + c2 * f[i, a]
            if npos > 5:
                dt = min(dt * 1.1, dt_max)
                alpha *= 0.99
            npos += 1
        else:
            for i in range(n):
                for a in range(3):
                    v[i, a] = 0.0
            dt *= 0.5
            alpha = 0.1
            npos = 0
        maxd2 = 0.0
        for i in range(n):
            mx = 0.0
            for a in range(3):
                v[i, a] += dt * f[i, a]
                mx += (dt * v[i, a]) ** 2
            sc = 1.0
            if mx > max_move * max_move:
                sc = max_move / math.sqrt(mx)
            d2 = 0.0
            for a in range(3):
                pos[i, a] += sc * dt * v[i, a]
                d2 += (pos[i, a] - ref[i, a]) ** 2
            if d2 > maxd2:
                maxd2 = d2
        if maxd2 > half2:
            buf, m = _cell_pairs_into(pos, rad, lo, cell, ncell, 1.0, skin, buf)
            pairs = buf[:m]
            for i in range(n):
                for a in range(3):
                    ref[i, a] = pos[i, a]
            rebuilds += 1
        step += 1
    return step, mp, mw, rebuilds, ovsum


# --------------------------------------------------------------------------- packing
@dataclass
class Packing:
    """A sphere packing.

    positions : (N, 3) float, centres (m).
    radii : (N,) float, radii (m).
    shape : the container (``Box``/``Cylinder``).
    seed : the seed that made it (None for imported packings).
    metrics : dict of measured figures (see :func:`packing_metrics`).
    params : how it was made (size spec, options), JSON-serialisable.
    """

    positions: np.ndarray
    radii: np.ndarray
    shape: Any
    seed: int | None = None
    metrics: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.radii.size)


def packing_metrics(positions, radii, shape, size_spec=None) -> dict:
    """Measured figures of a packing (independent pair search).

    n_spheres, solid_fraction (sphere volume / shape volume), max_overlap_rel (largest
    overlap / smaller radius), max_wall_penetration_rel, n_outside (spheres not inside the
    shape within 1e-9 m), n_bonds and mean_bonds_per_sphere (pairs within
    1.5 (r1 + r2), counted once; mean degree 2·pairs/N), ks_distance (vs. the size spec,
    if given), d_min_m, d_max_m.
    """
    pos = np.asarray(positions, float)
    r = np.asarray(radii, float)
    n = r.size
    out: dict[str, Any] = {"n_spheres": int(n)}
    out["solid_fraction"] = float(np.sum(4.0 / 3.0 * math.pi * r ** 3) / shape.volume)
    if n >= 2:
        lo, hi = shape.bounds()
        pairs = cells.neighbour_pairs(pos, r, factor=1.0, lo=lo, hi=hi)
        if pairs.shape[0]:
            i, j = pairs[:, 0], pairs[:, 1]
            d = np.linalg.norm(pos[i] - pos[j], axis=1)
            out["max_overlap_rel"] = float(np.max((r[i] + r[j] - d) / np.minimum(r[i], r[j])))
        else:
            out["max_overlap_rel"] = 0.0
        bonds = cells.neighbour_pairs(pos, r, factor=CPM_INTERACTION_FACTOR, lo=lo, hi=hi)
        out["n_bonds"] = int(bonds.shape[0])
        out["mean_bonds_per_sphere"] = float(2.0 * bonds.shape[0] / n)
    else:
        out.update(max_overlap_rel=0.0, n_bonds=0, mean_bonds_per_sphere=0.0)
    out["max_overlap_rel"] = max(out["max_overlap_rel"], 0.0)
    if n:
        wd = shape.wall_distance(pos) - r
        out["max_wall_penetration_rel"] = float(max(0.0, np.max(-wd / r)))
        out["n_outside"] = int(np.sum(wd < -1e-9))
        out["d_min_m"] = float(2 * r.min())
        out["d_max_m"] = float(2 * r.max())
    if size_spec is not None:
        out["ks_distance"] = float(size_spec.ks(r))
        out["mass_fraction_resolved"] = float(size_spec.mass_fraction_resolved)
    return out


def default_solid_fraction(spec) -> float:
    """The solid fraction a packing of ``spec`` aims at by default (:data:`DEFAULT_SOLID_FRACTION`)."""
    return DEFAULT_SOLID_FRACTION["uniform" if isinstance(spec, UniformSizes) else "graded"]


def pack(shape, sizes, seed: int = 0, *, solid_fraction: float | None = None, tol: float = 1e-3,
         grow_from: float = 0.6, n_growth: int = 6, max_steps: int = 20000,
         max_removed_frac: float = 0.05, max_spheres: int = 2_000_000, skin: float = 0.3,
         stall_window: int = 2000,
         verbose: bool = False) -> Packing:
    """Dense random packing of spheres in ``shape``.

    Parameters
    ----------
    shape : ``Box`` or ``Cylinder`` (m).
    sizes : ``UniformSizes``/``GradedSizes`` (radii drawn for ``solid_fraction`` of the
        shape's volume) or an (N,) array of radii (m) packed as given.
    seed : integer seed of ``numpy.random.default_rng``; same seed, same packing.
    solid_fraction : target solid fraction for a size spec (default
        ``DEFAULT_SOLID_FRACTION``: 0.58 uniform, 0.63 graded).
    tol : required bound on the largest overlap / smaller radius (and wall penetration /
        radius) of the result.
    grow_from, n_growth : initial radius factor and number of growth stages.
    max_steps : FIRE steps allowed per stage before spheres are removed (last stage).
    stall_window : in the last stage, spheres are also removed when the largest overlap
        fell by less than 30 % over this many steps (0: only after ``max_steps``).
    max_removed_frac : give up (``PackingError``) beyond this fraction of removed spheres.
    max_spheres : refuse (``PackingError``) size specs implying more spheres than this.
    skin : Verlet-list skin in units of the mean radius (a tuning knob: speed only).

    Returns
    -------
    Packing with metrics (see :func:`packing_metrics`) plus ``seconds``, ``steps``,
    ``n_removed``, ``target_solid_fraction``.
    """
    t0 = time.perf_counter()
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise PackingError(f"seed: must be a non-negative integer, got {seed!r}")
    if not (0 < tol < 0.5):
        raise PackingError(f"tol: must be in (0, 0.5), got {tol!r}")
    rng = np.random.default_rng(int(seed))
    spec = sizes if isinstance(sizes, (UniformSizes, GradedSizes)) else None
    radii, phi = _radii_to_pack(shape, sizes, spec, solid_fraction, max_spheres, rng)
    radii = radii[np.argsort(-radii, kind="stable")]
    n0 = radii.size
    pos, radii, steps, rebuilds, n_removed = _relax(shape, radii, rng, tol, grow_from, n_growth, max_steps,
                                                   max_removed_frac, skin, stall_window, phi, verbose)
    positions = shape.project(pos, radii)
    metrics = packing_metrics(positions, radii, shape, spec)
    if metrics["max_overlap_rel"] >= tol or metrics["n_outside"]:  # pragma: no cover - guard of the contract
        raise PackingError(f"relaxation ended with overlap {metrics['max_overlap_rel']:.2e} / "
                           f"{metrics['n_outside']} spheres outside; report this with the seed {seed}")
    metrics.update(seconds=time.perf_counter() - t0, steps=int(steps), neighbour_rebuilds=int(rebuilds),
                   n_removed=int(n_removed), target_solid_fraction=float(phi))
    params = {"shape": shape.to_dict(), "seed": int(seed), "tol": tol, "grow_from": grow_from,
              "n_growth": n_growth, "max_steps": max_steps,
              "sizes": spec.describe() if spec is not None else {"kind": "explicit", "n": int(n0)},
              "size_summary": spec.summary(shape.volume, phi) if spec is not None else None,
              "target_solid_fraction": float(phi)}
    return Packing(positions=positions, radii=radii, shape=shape, seed=int(seed), metrics=metrics, params=params)


def _radii_to_pack(shape, sizes, spec, solid_fraction, max_spheres, rng):
    """(radii [m], solid fraction) to pack: drawn from the size spec for the target solid
    fraction of the shape's volume, or the given radii; validated against the container."""
    if spec is not None:
        phi = default_solid_fraction(spec) if solid_fraction is None else float(solid_fraction)
        if not (0 < phi < 0.9):
            raise PackingError(f"solid_fraction: must be in (0, 0.9), got {phi!r}")
        if spec.d_max > shape.min_extent:
            raise PackingError(f"sphere diameter {spec.d_max * 1e3:g} mm is larger than the container's "
                               f"smallest dimension {shape.min_extent * 1e3:g} mm")
        n_exp = spec.expected_count(shape.volume, phi)
        if n_exp > max_spheres:
            raise PackingError(f"the size spec implies {n_exp:.3g} spheres (> max_spheres={max_spheres}); "
                               f"raise the cut-off diameter or the scale")
        radii = spec.sample_radii(shape.volume, phi, rng)
    else:
        radii = np.asarray(sizes, dtype=float).ravel().copy()
        phi = float(np.sum(4 / 3 * math.pi * radii ** 3) / shape.volume)
        if np.any(~np.isfinite(radii)) or np.any(radii <= 0):
            raise PackingError("radii: must be positive and finite")
        if radii.size and 2 * radii.max() > shape.min_extent:
            raise PackingError(f"sphere diameter {2e3 * radii.max():g} mm is larger than the container's "
                               f"smallest dimension {shape.min_extent * 1e3:g} mm")
    if radii.size == 0:
        raise PackingError("no spheres to pack (the container is too small for the size spec)")
    if phi >= 0.9:
        raise PackingError(f"solid fraction {phi:.3f} cannot be packed")
    return radii, phi


def _relax(shape, radii, rng, tol, grow_from, n_growth, max_steps, max_removed_frac, skin, stall_window, phi,
           verbose):
    """Grow the spheres (sorted large to small) from ``grow_from`` of their size in ``n_growth``
    FIRE stages (in units of the mean radius); in the last stage, where the overlap stalls above
    ``tol``, remove the most overlapped spheres.  Returns (positions [m] before projection into
    the shape, the radii kept [m], FIRE steps, neighbour-list rebuilds, spheres removed)."""
    n0 = radii.size
    rref = float(np.mean(radii))
    lo, hi = shape.bounds()
    sp = shape.params() / rref
    lo_n, hi_n = lo / rref, hi / rref
    rad_n = radii / rref
    rmin = float(rad_n.min())
    idx = np.arange(n0)
    pos = shape.sample_centres(rng, radii * grow_from) / rref
    tol_inner = 0.3 * tol
    skin = float(skin)
    max_move = 0.1 * rmin
    steps = 0
    rebuilds = 0
    n_removed = 0
    facs = grow_from ** (1.0 - np.arange(1, n_growth + 1) / n_growth) if n_growth > 0 else np.array([1.0])
    for k, fac in enumerate(facs):
        last = k == len(facs) - 1
        r_k = rad_n * fac
        stage_tol = tol_inner if last else 0.05
        while True:
            cell = cells.cell_size_for(r_k, 1.0, skin)
            nstep, mp, mw, nreb, ovsum = _fire(pos, r_k, shape.code, sp, lo_n, hi_n, cell, skin, stage_tol,
                                               max_steps, 0.2, max_move, stall_window if last else 0)
            steps += nstep
            rebuilds += nreb
            if verbose:
                print(f"stage {k} fac {fac:.3f}: {nstep} steps, max overlap {mp:.2e}, wall {mw:.2e}, N={r_k.size}")
            if (mp < stage_tol and mw < stage_tol) or not last:
                break
            # stalled above jamming: remove the most overlapped spheres
            m = max(1, int(math.ceil(0.002 * r_k.size)))
            n_removed += m
            if n_removed > max_removed_frac * n0:
                raise PackingError(f"cannot pack {n0} spheres at solid fraction {phi:.3f} in this container "
                                   f"(removed {n_removed} without reaching overlap < {tol:g}); "
                                   f"lower the target solid fraction")
            worst = np.argsort(-ovsum / r_k, kind="stable")[:m]
            keep = np.ones(r_k.size, bool)
            keep[worst] = False
            pos, r_k, rad_n, idx = np.ascontiguousarray(pos[keep]), r_k[keep], rad_n[keep], idx[keep]
    return pos * rref, radii[idx], steps, rebuilds, n_removed


# --------------------------------------------------------------------------- stage files
STAGE = "packing"


def _shape_arg(shape):
    if isinstance(shape, (Box, Cylinder)):
        return shape
    if isinstance(shape, Mapping):
        d = dict(shape)
        if "kind" in d:
            return shape_from_dict(d)
        if {"length_mm", "width_mm", "depth_mm"} <= d.keys():
            return Box(float(d["length_mm"]) * 1e-3, float(d["width_mm"]) * 1e-3, float(d["depth_mm"]) * 1e-3)
        if {"length_m", "width_m", "depth_m"} <= d.keys():
            return Box(float(d["length_m"]), float(d["width_m"]), float(d["depth_m"]))
    raise PackingError(f"shape: expected a Box/Cylinder or a dict with length_mm, width_mm, depth_mm; got {shape!r}")


def size_spec(sizes, gradation_h5=None):
    """A size spec from ``UniformSizes``/``GradedSizes`` or a dict:
    ``{"radius_mm": R}`` (or ``{"diameter_mm": D}``) for uniform spheres, or
    ``{"dmin_mm": 4.75, "scale": 1.0, "sampling": "mass-log"}`` with ``gradation_h5``."""
    from dem.geometry.sizes import graded_from_gradation_file

    if isinstance(sizes, (UniformSizes, GradedSizes)):
        return sizes
    if isinstance(sizes, Mapping):
        d = dict(sizes)
        if "radius_mm" in d and d["radius_mm"] is not None:
            r = float(d["radius_mm"])
            if not (np.isfinite(r) and r > 0):
                raise SizeSpecError(f"radius_mm: must be a positive size, got {d['radius_mm']!r}")
            return UniformSizes(2e-3 * r)
        if "diameter_mm" in d and d["diameter_mm"] is not None:
            return UniformSizes(1e-3 * float(d["diameter_mm"]))
        if gradation_h5 is None:
            raise SizeSpecError("sizes: a graded size spec needs a gradation stage file (gradation_h5)")
        return graded_from_gradation_file(gradation_h5, dmin_mm=float(d.get("dmin_mm", 4.75)),
                                          scale=float(d.get("scale", 1.0)),
                                          sampling=str(d.get("sampling", "mass-log")))
    raise SizeSpecError(f"sizes: expected a size spec or a dict, got {sizes!r}")


def write_packing(out_h5, packing: Packing, inputs=()) -> None:
    """Write a packing stage file (atomic): datasets ``positions`` (N, 3) m and ``radii``
    (N,) m; attributes ``shape`` (JSON), ``shape_kind``, ``bounds_m`` (lo, hi), ``seed``
    (-1 when unknown), ``metrics`` (JSON) and each scalar metric as its own attribute."""
    import stageio

    params = dict(packing.params)
    params.setdefault("shape", packing.shape.to_dict())
    params.setdefault("seed", packing.seed)
    with stageio.write_stage(out_h5, STAGE, params=params, inputs=[str(p) for p in inputs]) as f:
        f.create_dataset("positions", data=np.asarray(packing.positions, np.float64))
        f.create_dataset("radii", data=np.asarray(packing.radii, np.float64))
        f["positions"].attrs["unit"] = "m"
        f["radii"].attrs["unit"] = "m"
        f.attrs["shape"] = json.dumps(packing.shape.to_dict(), sort_keys=True)
        f.attrs["shape_kind"] = packing.shape.kind
        lo, hi = packing.shape.bounds()
        f.attrs["bounds_m"] = np.concatenate([lo, hi])
        f.attrs["seed"] = -1 if packing.seed is None else int(packing.seed)
        f.attrs["metrics"] = json.dumps(stageio._jsonable(packing.metrics), sort_keys=True)
        for k, v in packing.metrics.items():
            if isinstance(v, (bool, int, float, np.integer, np.floating, str)):
                f.attrs[k] = v


def read_packing(path) -> Packing:
    """Read a packing stage file written by :func:`write_packing`."""
    import stageio

    with stageio.read_stage(path, stage=STAGE) as f:
        for key in ("positions", "radii"):
            if key not in f:
                raise stageio.StageFileError(f"{path}: packing stage file has no '{key}' dataset")
        pos = np.asarray(f["positions"][...], np.float64)
        rad = np.asarray(f["radii"][...], np.float64)
        shape = shape_from_dict(json.loads(f.attrs["shape"]))
        seed = int(f.attrs.get("seed", -1))
        metrics = json.loads(f.attrs.get("metrics", "{}"))
        params = json.loads(f.attrs.get("params", "{}"))
    if pos.ndim != 2 or pos.shape[1] != 3 or rad.shape != (pos.shape[0],):
        raise stageio.StageFileError(f"{path}: positions {pos.shape} / radii {rad.shape} do not match")
    return Packing(positions=pos, radii=rad, shape=shape, seed=None if seed < 0 else seed,
                   metrics=metrics, params=params)


def run_stage(out_h5, shape, sizes, seed: int = 0, gradation_h5=None, **pack_kwargs) -> Packing:
    """The packing stage: pack and write ``out_h5`` (nothing is written on bad input).

    shape : ``Box``/``Cylinder`` or ``{"length_mm", "width_mm", "depth_mm"}``.
    sizes : a size spec or a dict (see :func:`size_spec`); graded specs read ``gradation_h5``.
    seed : packing seed.  ``pack_kwargs`` go to :func:`pack` (e.g. ``solid_fraction``).
    """
    shape = _shape_arg(shape)
    spec = size_spec(sizes, gradation_h5)
    p = pack(shape, spec, seed, **pack_kwargs)
    if gradation_h5 is not None and isinstance(spec, GradedSizes):
        p.params["gradation_file"] = str(gradation_h5)
    write_packing(out_h5, p, inputs=[gradation_h5] if gradation_h5 is not None and isinstance(spec, GradedSizes) else [])
    return p
