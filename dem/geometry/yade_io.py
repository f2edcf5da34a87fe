"""YADE's sphere text format (``SpherePack.save`` / ``SpherePack.load``).

The format, as YADE's ``SpherePack::toFile`` / ``fromFile`` write and read it:

* optional header lines ``##PERIODIC:: sx sy sz`` (periodic cell size) and
  ``##USER-DATA:: text``;
* one sphere a line: ``x y z r`` or ``x y z r clumpId`` (metres, whitespace separated);
  every sphere line has the same number of columns (4 or 5); ``clumpId`` −1 means not
  clumped (YADE 2023.02 writes the fifth column always, newer versions only when clumped).

We write with 17 significant digits so that a round trip keeps every float64 bit (YADE
itself writes the C++ stream default of 6 digits; it reads any precision).  Empty lines
are skipped, like YADE does.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

__all__ = ["YadeFormatError", "YadeSpheres", "read_spheres", "write_spheres", "packing_from_yade",
           "export_yade"]


class YadeFormatError(ValueError):
    """A YADE sphere file is malformed (names the file and line)."""


@dataclass
class YadeSpheres:
    """Contents of a YADE sphere file: positions (N, 3) m, radii (N,) m, clump_ids (N,) int
    or None (4-column file), cell_size (3,) m or None (non-periodic), user_data str."""

    positions: np.ndarray
    radii: np.ndarray
    clump_ids: np.ndarray | None = None
    cell_size: np.ndarray | None = None
    user_data: str = ""


def read_spheres(path: str | os.PathLike) -> YadeSpheres:
    """Read a ``SpherePack.save`` file."""
    path = os.fspath(path)
    try:
        fh = open(path, "r", encoding="utf-8")
    except OSError as exc:
        raise YadeFormatError(f"{path}: cannot read ({exc.strerror})") from None
    rows, clumps = [], []
    ncols = 0
    cell = None
    user = ""
    with fh:
        for lineno, line in enumerate(fh, start=1):
            if line.startswith("##USER-DATA:: "):
                user = line[14:].rstrip("\n")
                continue
            tok = line.split()
            if not tok:
                continue
            if tok[0] == "##PERIODIC::":
                if len(tok) != 4:
                    raise YadeFormatError(f"{path}:{lineno}: malformed ##PERIODIC:: line (needs 3 numbers)")
                try:
                    cell = np.array([float(t) for t in tok[1:]])
                except ValueError:
                    raise YadeFormatError(f"{path}:{lineno}: ##PERIODIC:: values are not numbers") from None
                continue
            if len(tok) not in (4, 5):
                raise YadeFormatError(f"{path}:{lineno}: line has {len(tok)} columns (must be 4 or 5: x y z r [clumpId])")
            if ncols == 0:
                ncols = len(tok)
            elif len(tok) != ncols:
                raise YadeFormatError(f"{path}:{lineno}: all lines must have the same number of columns "
                                      f"(previous had {ncols}, this one has {len(tok)})")
            try:
                x, y, z, r = (float(t) for t in tok[:4])
                if ncols == 5:
                    clumps.append(int(tok[4]))
            except ValueError:
                raise YadeFormatError(f"{path}:{lineno}: not numbers: {line.strip()!r}") from None
            if not all(math.isfinite(v) for v in (x, y, z, r)):
                raise YadeFormatError(f"{path}:{lineno}: non-finite value")
            if r <= 0:
                raise YadeFormatError(f"{path}:{lineno}: radius {r!r} must be positive")
            rows.append((x, y, z, r))
    if not rows:
        raise YadeFormatError(f"{path}: no spheres")
    a = np.array(rows, dtype=np.float64)
    return YadeSpheres(positions=a[:, :3].copy(), radii=a[:, 3].copy(),
                       clump_ids=np.array(clumps, dtype=np.int64) if ncols == 5 else None,
                       cell_size=cell, user_data=user)


def write_spheres(path: str | os.PathLike, positions, radii, clump_ids=None, cell_size=None,
                  user_data: str = "") -> None:
    """Write a ``SpherePack.load``-readable file (atomic: temp file + rename).

    positions (N, 3) m, radii (N,) m; clump_ids (N,) int or None (then 4 columns, as YADE
    writes an unclumped pack); cell_size (3,) m for a periodic pack; user_data one line.
    """
    from stageio import atomic_path

    pos = np.asarray(positions, np.float64)
    r = np.asarray(radii, np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3 or r.shape != (pos.shape[0],):
        raise ValueError(f"positions {pos.shape} and radii {r.shape}: need (N, 3) and (N,)")
    if "\n" in user_data:
        raise ValueError("user_data must not contain a newline")
    lines = []
    if cell_size is not None:
        c = np.asarray(cell_size, float)
        lines.append("##PERIODIC:: " + " ".join(repr(float(v)) for v in c))
    if user_data:
        lines.append("##USER-DATA:: " + user_data)
    fmt = "%.17g %.17g %.17g %.17g"
    if clump_ids is not None:
        cid = np.asarray(clump_ids, np.int64)
        lines.extend(fmt % (p[0], p[1], p[2], rr) + f" {int(c)}" for p, rr, c in zip(pos, r, cid))
    else:
        lines.extend(fmt % (p[0], p[1], p[2], rr) for p, rr in zip(pos, r))
    with atomic_path(path, suffix=".spheres.tmp") as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")


def export_yade(path, packing) -> None:
    """Write a :class:`dem.geometry.packing.Packing` as a YADE sphere file (4 columns, metres)."""
    write_spheres(path, packing.positions, packing.radii)


#: largest overlap of two spheres, as a fraction of the smaller radius: a dense packing overlaps by
#: about 1e-3 of a radius (results of dem.geometry.packing: 5e-4); half a radius is two spheres
#: in one place
MAX_OVERLAP_FRACTION = 0.5
#: largest gap from a sphere to its nearest neighbour, in diameters of that sphere: the spheres of
#: a packing touch (or nearly); one this far from every other is not part of the specimen
MAX_GAP_DIAMETERS = 2.0


def _check_plausible(path, pos: np.ndarray, r: np.ndarray) -> None:
    """Refuse a sphere file with two spheres in one place (overlap beyond MAX_OVERLAP_FRACTION of the
    smaller radius) or a sphere apart from all others (gap beyond MAX_GAP_DIAMETERS diameters)."""
    n = len(r)
    if n < 2:
        return
    from scipy.spatial import cKDTree

    tree = cKDTree(pos)
    rmax = float(r.max())
    for i, j in sorted(tree.query_pairs(2.0 * rmax)):
        d = float(np.linalg.norm(pos[i] - pos[j]))
        if r[i] + r[j] - d > MAX_OVERLAP_FRACTION * min(r[i], r[j]):
            raise YadeFormatError(f"{path}: spheres {i} and {j} (counted from 0) overlap by "
                                  f"{r[i] + r[j] - d:.4g} m, more than {MAX_OVERLAP_FRACTION:g} of the smaller "
                                  f"radius {min(r[i], r[j]):.4g} m: two spheres in one place")
    dist, idx = tree.query(pos, k=2)
    gap = dist[:, 1] - r - r[idx[:, 1]]
    far = gap > MAX_GAP_DIAMETERS * 2.0 * r
    if np.any(far):
        i = int(np.argmax(far))
        raise YadeFormatError(f"{path}: sphere {i} (x={pos[i].tolist()} m, r={r[i]:.4g} m) is {gap[i]:.4g} m from its "
                              f"nearest neighbour, more than {MAX_GAP_DIAMETERS:g} diameters: not part of the packed specimen")


def packing_from_yade(path, shape=None):
    """A :class:`dem.geometry.packing.Packing` from a YADE sphere file.

    shape : the container (``Box``...) or None to infer the tight bounding box of the
        spheres (``min(x - r)`` … ``max(x + r)``).  Spheres outside a given shape (by more
        than 1e-9 m) are an error naming the first such line.
    """
    from dem.geometry.packing import Box, Packing, packing_metrics

    ys = read_spheres(path)
    if ys.clump_ids is not None and np.any(ys.clump_ids >= 0):
        raise YadeFormatError(f"{path}: clumped spheres are not supported (clumpId >= 0 present)")
    pos, r = ys.positions, ys.radii
    inferred = shape is None
    if inferred:
        lo = (pos - r[:, None]).min(axis=0)
        hi = (pos + r[:, None]).max(axis=0)
        shape = Box(*(hi - lo), origin=tuple(lo))
    else:
        bad = ~shape.contains(pos, r, tol=1e-9)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise YadeFormatError(f"{path}: sphere {i} (x={pos[i].tolist()}, r={r[i]:g}) is outside the "
                                  f"container {shape.to_dict()}")
    _check_plausible(path, pos, r)
    m = packing_metrics(pos, r, shape)
    m["seconds"] = 0.0
    return Packing(positions=pos, radii=r, shape=shape, seed=None, metrics=m,
                   params={"source": "yade", "yade_file": os.fspath(path), "shape": shape.to_dict(),
                           "shape_inferred": bool(inferred)})
