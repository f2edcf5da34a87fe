"""ParaView-readable particle output: one ``.vtu`` per frame plus a ``.pvd`` time series.

Spheres are written as VTK_VERTEX cells with point data (radius, displacement, damage, ...);
in ParaView use the "Point Gaussian" representation scaled by ``radius``.  Arrays are
base64-encoded binary inside the XML (VTK XML format, ``format="binary"``, UInt32 headers).
"""
from __future__ import annotations

import base64
import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from stageio import atomic_write_bytes

__all__ = ["write_vtu", "write_pvd"]

_VTK_TYPES = {np.dtype("float64"): "Float64", np.dtype("float32"): "Float32",
              np.dtype("int32"): "Int32", np.dtype("int64"): "Int64", np.dtype("uint8"): "UInt8"}


def _b64(a: np.ndarray) -> str:
    raw = np.ascontiguousarray(a).tobytes()
    return base64.b64encode(np.uint32(len(raw)).tobytes() + raw).decode("ascii")


def _data_array(name: str, a: np.ndarray) -> str:
    a = np.asarray(a)
    if a.dtype not in _VTK_TYPES:
        a = a.astype(np.float64)
    ncomp = 1 if a.ndim == 1 else a.shape[1]
    return (f'<DataArray type="{_VTK_TYPES[a.dtype]}" Name="{name}" NumberOfComponents="{ncomp}" '
            f'format="binary">{_b64(a)}</DataArray>')


def write_vtu(path: str | os.PathLike, positions: np.ndarray, point_data: Mapping[str, np.ndarray]) -> Path:
    """Write particles to a VTK XML UnstructuredGrid file.

    Parameters
    ----------
    positions : (N, 3) sphere centres (the unit of the file is the caller's; we write metres).
    point_data : name -> (N,) or (N, k) array per sphere (e.g. ``radius``, ``displacement``, ``damage``).
    """
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"write_vtu: positions must be (N, 3), got {pos.shape}")
    n = pos.shape[0]
    for k, v in point_data.items():
        if np.asarray(v).shape[0] != n:
            raise ValueError(f"write_vtu: point_data[{k!r}] has {np.asarray(v).shape[0]} rows, expected {n}")
    conn = np.arange(n, dtype=np.int64)
    offs = np.arange(1, n + 1, dtype=np.int64)
    types = np.full(n, 1, dtype=np.uint8)  # VTK_VERTEX
    pd = "".join(_data_array(k, v) for k, v in point_data.items())
    xml = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt32">'
        f'<UnstructuredGrid><Piece NumberOfPoints="{n}" NumberOfCells="{n}">'
        f"<PointData>{pd}</PointData>"
        f"<Points>{_data_array('Points', pos)}</Points>"
        f"<Cells>{_data_array('connectivity', conn)}{_data_array('offsets', offs)}{_data_array('types', types)}</Cells>"
        "</Piece></UnstructuredGrid></VTKFile>\n"
    )
    atomic_write_bytes(path, xml.encode("ascii"))
    return Path(path)


def write_pvd(path: str | os.PathLike, frames: Sequence[tuple[float, str]]) -> Path:
    """Write a ParaView collection listing ``(time, vtu_file_relative_to_pvd)`` frames."""
    items = "".join(f'<DataSet timestep="{t:.9g}" part="0" file="{f}"/>' for t, f in frames)
    xml = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">'
           f"<Collection>{items}</Collection></VTKFile>\n")
    atomic_write_bytes(path, xml.encode("ascii"))
    return Path(path)
