"""Cell lists for spheres in an axis-aligned box: build them, and find neighbour pairs.

Generic helper shared by the packing and (optionally) the DEM solver.

Kernels (private, numba, plain arrays, serial and deterministic):

``_build_cells(pos, lo, cell, ncell)``
    counting sort of the sphere indices by cell; returns ``(start, order)`` such
    that the spheres of cell ``c`` are ``order[start[c]:start[c + 1]]``, in
    ascending index order.
``_pairs(pos, rad, lo, cell, ncell, factor, skin)``
    all pairs ``i < j`` with ``|x_i - x_j| < factor * (r_i + r_j) + skin``;
    returned as an ``(M, 2)`` int64 array in a fixed, data-determined order.  Any cell
    size works (each sphere searches as many cells as its reach needs);
    ``_pairs_into`` fills a reusable buffer instead.

Public wrapper: :func:`neighbour_pairs` validates, chooses the cell size and
returns the pairs sorted lexicographically.  The slow reference used by the tests
is :func:`neighbour_pairs_naive` (O(N²)).
"""
from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["neighbour_pairs", "neighbour_pairs_naive", "grid_for", "cell_size_for"]


@numba.njit(cache=True)
def _cell_index(p0, p1, p2, lo, cell, ncell):
    """Flat cell index of a point; points outside the grid are clamped to the border cells."""
    i0 = int(np.floor((p0 - lo[0]) / cell))
    i1 = int(np.floor((p1 - lo[1]) / cell))
    i2 = int(np.floor((p2 - lo[2]) / cell))
    if i0 < 0:
        i0 = 0
    elif i0 >= ncell[0]:
        i0 = ncell[0] - 1
    if i1 < 0:
        i1 = 0
    elif i1 >= ncell[1]:
        i1 = ncell[1] - 1
    if i2 < 0:
        i2 = 0
    elif i2 >= ncell[2]:
        i2 = ncell[2] - 1
    return (i0 * ncell[1] + i1) * ncell[2] + i2


@numba.njit(cache=True)
def _build_cells(pos, lo, cell, ncell):
    n = pos.shape[0]
    nc = ncell[0] * ncell[1] * ncell[2]
    cid = np.empty(n, np.int64)
    count = np.zeros(nc + 1, np.int64)
    for i in range(n):
        c = _cell_index(pos[i, 0], pos[i, 1], pos[i, 2], lo, cell, ncell)
        cid[i] = c
        count[c + 1] += 1
    start = np.empty(nc + 1, np.int64)
    start[0] = 0
    for c in range(nc):
        start[c + 1] = start[c] + count[c + 1]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):  # ascending i -> ascending order inside each cell
        c = cid[i]
        order[fill[c]] = i
        fill[c] += 1
    return start, order, cid


@numba.njit(cache=True)
def _pairs_fill(pos, rad, cell, ncell, factor, skin, start, order, cid, out):
    """All pairs i < j within ``factor*(r_i + r_j) + skin`` into ``out`` (as many as fit).

    Returns the number of pairs found (may exceed ``len(out)``: then call again with a
    larger buffer).  Sphere i searches the cells within ``factor*(r_i + max_{j>i} r_j) +
    skin``, so a few large spheres do not force large cells on everyone.
    """
    n = pos.shape[0]
    cap = out.shape[0]
    suf = np.zeros(n + 1)  # suf[i] = max(rad[i:]) ; the partners of i are j > i
    for i in range(n - 1, -1, -1):
        suf[i] = rad[i] if rad[i] > suf[i + 1] else suf[i + 1]
    m = 0
    for i in range(n):
        reach = factor * (rad[i] + suf[i + 1]) + skin
        rg = int(math.ceil(reach / cell))
        if rg < 1:
            rg = 1
        c = cid[i]
        c2 = c % ncell[2]
        c1 = (c // ncell[2]) % ncell[1]
        c0 = c // (ncell[2] * ncell[1])
        for a0 in range(max(0, c0 - rg), min(ncell[0], c0 + rg + 1)):
            for a1 in range(max(0, c1 - rg), min(ncell[1], c1 + rg + 1)):
                for a2 in range(max(0, c2 - rg), min(ncell[2], c2 + rg + 1)):
                    cc = (a0 * ncell[1] + a1) * ncell[2] + a2
                    for k in range(start[cc], start[cc + 1]):
                        j = order[k]
                        if j <= i:
                            continue
                        dx = pos[j, 0] - pos[i, 0]
                        dy = pos[j, 1] - pos[i, 1]
                        dz = pos[j, 2] - pos[i, 2]
                        lim = factor * (rad[i] + rad[j]) + skin
                        if dx * dx + dy * dy + dz * dz < lim * lim:
                            if m < cap:
                                out[m, 0] = i
                                out[m, 1] = j
                            m += 1
    return m


@numba.njit(cache=True)
def _pairs_into(pos, rad, lo, cell, ncell, factor, skin, buf):
    """Pairs into a reusable buffer: returns ``(buf, m)``, ``buf`` grown when too small."""
    start, order, cid = _build_cells(pos, lo, cell, ncell)
    m = _pairs_fill(pos, rad, cell, ncell, factor, skin, start, order, cid, buf)
    if m > buf.shape[0]:
        buf = np.empty((m + m // 4 + 16, 2), np.int64)
        m = _pairs_fill(pos, rad, cell, ncell, factor, skin, start, order, cid, buf)
    return buf, m


@numba.njit(cache=True)
def _pairs(pos, rad, lo, cell, ncell, factor, skin):
    buf = np.empty((8 * pos.shape[0] + 16, 2), np.int64)
    buf, m = _pairs_into(pos, rad, lo, cell, ncell, factor, skin, buf)
    return buf[:m].copy()


def cell_size_for(radii, factor: float = 1.0, skin: float = 0.0) -> float:
    """A good cell size: the contact distance of two median spheres (plus skin)."""
    r = np.asarray(radii, float)
    return max(2.0 * factor * float(np.median(r)) + skin, 1e-12) if r.size else 1.0


def grid_for(lo, hi, cell_size, max_cells: int = 1 << 24):
    """Cell grid covering the box ``[lo, hi]``: ``(lo, cell, ncell)`` as plain arrays.

    ``cell`` is at least ``cell_size`` (enlarged if the grid would exceed ``max_cells``).
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    ext = np.maximum(hi - lo, 1e-300)
    cell = float(cell_size)
    while True:
        ncell = np.maximum(1, np.ceil(ext / cell)).astype(np.int64)
        if int(np.prod(ncell)) <= max_cells:
            break
        cell *= 1.25
    return lo, cell, ncell


def _validate(positions, radii):
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"positions: expected an (N, 3) array, got shape {pos.shape}")
    if radii is None:
        rad = np.zeros(pos.shape[0])
    else:
        rad = np.ascontiguousarray(np.broadcast_to(np.asarray(radii, dtype=np.float64), (pos.shape[0],)))
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rad))):
        raise ValueError("positions/radii: must be finite")
    if np.any(rad < 0):
        raise ValueError("radii: must be >= 0")
    return pos, rad


def neighbour_pairs(positions, radii=None, *, factor: float = 1.0, skin: float = 0.0,
                    lo=None, hi=None) -> np.ndarray:
    """All pairs ``(i, j)``, ``i < j``, with centre distance ``< factor*(r_i + r_j) + skin``.

    Parameters
    ----------
    positions : (N, 3) float, sphere centres (any length unit, e.g. m).
    radii : (N,) float or scalar or None (points: then ``skin`` is the cutoff).
    factor : multiplier of the radius sum (1.0: touching/overlapping; 1.5: CPM
        interaction radius).
    skin : extra absolute distance added to the cutoff (same unit as positions).
    lo, hi : optional corners of the box holding the centres (default: their bounding box).

    Returns
    -------
    (M, 2) int64 array, sorted by ``i`` then ``j``.  Each pair appears once.
    """
    pos, rad = _validate(positions, radii)
    if factor < 0 or skin < 0:
        raise ValueError("factor and skin must be >= 0")
    n = pos.shape[0]
    if n < 2:
        return np.empty((0, 2), np.int64)
    lo = pos.min(axis=0) if lo is None else np.minimum(np.asarray(lo, float), pos.min(axis=0))
    hi = pos.max(axis=0) if hi is None else np.maximum(np.asarray(hi, float), pos.max(axis=0))
    cut = cell_size_for(rad, factor, skin)
    if cut <= 1e-12:
        cut = float(np.max(hi - lo)) + 1.0
    lo_, cell, ncell = grid_for(lo, hi, cut, max_cells=max(64, 8 * n))
    out = _pairs(pos, rad, lo_, cell, ncell, float(factor), float(skin))
    if out.shape[0]:
        out = out[np.lexsort((out[:, 1], out[:, 0]))]
    return out


def neighbour_pairs_naive(positions, radii=None, *, factor: float = 1.0, skin: float = 0.0) -> np.ndarray:
    """O(N²) reference of :func:`neighbour_pairs` (for tests only)."""
    pos, rad = _validate(positions, radii)
    n = pos.shape[0]
    i, j = np.triu_indices(n, k=1)
    d = np.linalg.norm(pos[i] - pos[j], axis=1)
    keep = d < factor * (rad[i] + rad[j]) + skin
    return np.stack([i[keep], j[keep]], axis=1).astype(np.int64)
