#!/usr/bin/env python3
"""Compare two runs of the workflow bit for bit, less what is a clock reading or a log.

    python .ci/compare_outputs.py DIR_A DIR_B        (each a Snakemake working directory)

Every file under DIR/results is compared; both runs must have the same set of files.

* HDF5 (.h5): the same groups and datasets; each dataset's dtype, shape and bytes identical
  (NaN == NaN: the bytes are compared, not the values); every attribute identical, except:
    - ``created_utc``: stageio's write time stamp;
    - the attributes named in TIMING_KEYS (``wall_s``, ``seconds``: the wall-clock time a stage
      measured of itself), and those keys at any depth inside an attribute or a string dataset
      that holds JSON;
    - in ``input_hashes`` (JSON {input path: sha256}), the sha256 of an input that is itself an
      HDF5 stage file: it hashes that file's time stamp and wall time.  The input paths and the
      hashes of every other input (code, data tables) are compared.
* The HTML report (.html): byte for byte once these are masked: ISO date-times (the report's
  and each stage file's write time), the sha256 shown beside an .h5 file (as above) or a .json
  result (it holds its run's wall times; the JSON itself is compared less those), every
  cell of a table column whose header names a wall time or a peak memory (RSS), and the
  "wall time N s" and "N s of wall time" phrases.
* JSON (.json): the parsed objects, less the timing keys (as above) at any depth.
* Snakemake's ``benchmark:`` tables (results/benchmarks/**): measurements of the run itself (wall
  time, memory, I/O): only their header lines are compared, so both runs measured the same columns.
* Everything else (CSV, Markdown, PNG, VTU/PVD ...) byte for byte, except results/logs/**: the
  rules' log files, a time stamp on every line and wall-clock times (not compared at all).

Prints one line per difference; exits 1 if any, else 0 and a one-line summary.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import h5py
import numpy as np

#: HDF5 attributes that are a write time stamp
TIME_ATTRS = {"created_utc"}
#: attribute names, and keys of a JSON record, that are wall-clock measurements (and any key
#: ending in ``_wall_s``, such as a list of per-run wall times)
TIMING_KEYS = {"wall_s", "seconds"}
#: folders (relative to the working directory) of log files: time stamps and wall times throughout
LOG_DIRS = ("results/logs/",)
#: folders of Snakemake benchmark tables: measurements of the run, compared by header line only
BENCH_DIRS = ("results/benchmarks/",)
_ISO_TIME = re.compile(rb"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(?:\.\d+)?(?:[+-]\d\d:\d\d|Z)?")
_H5_SHA = re.compile(rb"(\.(?:h5|json)</td>(?:<td>[^<]*</td>)*?<td>)[0-9a-f]{64}(?=</td>)")
_WALL_PHRASE = re.compile(rb"wall time [0-9.]+ s")
_WALL_TOTAL = re.compile(rb"[0-9][0-9.,]* s of wall time")
_TABLE = re.compile(rb"<table>.*?</table>", re.S)
_ROW = re.compile(rb"<tr>(.*?)</tr>", re.S)
_CELL = re.compile(rb"<t([hd])>(.*?)</t[hd]>", re.S)


def _mask_wall_columns(table: bytes) -> bytes:
    rows = _ROW.findall(table)
    if not rows:
        return table
    head = [c for kind, c in _CELL.findall(rows[0])]
    cols = {i for i, c in enumerate(head) if b"wall" in c.lower() or b"rss" in c.lower()}
    if not cols:
        return table

    def row(m):
        cells = list(_CELL.finditer(m.group(1)))
        body = m.group(1)
        for i in sorted(cols, reverse=True):
            if i < len(cells) and cells[i].group(1) == b"d":
                a, b = cells[i].span(2)
                body = body[:a] + b"(wall)" + body[b:]
        return b"<tr>" + body + b"</tr>"

    return _ROW.sub(row, table)


def mask_html(data: bytes) -> bytes:
    data = _H5_SHA.sub(rb"\1(sha256 of a result file)", data)
    data = _ISO_TIME.sub(b"(time)", data)
    data = _WALL_PHRASE.sub(b"wall time (wall) s", data)
    data = _WALL_TOTAL.sub(b"(wall) s of wall time", data)
    return _TABLE.sub(lambda m: _mask_wall_columns(m.group(0)), data)


def _is_timing(key) -> bool:
    return key in TIMING_KEYS or (isinstance(key, str) and key.endswith("_wall_s"))


def _strip_timing(obj):
    if isinstance(obj, dict):
        return {k: _strip_timing(v) for k, v in obj.items() if not _is_timing(k)}
    if isinstance(obj, list):
        return [_strip_timing(v) for v in obj]
    return obj


def _norm_text(s: str):
    """A JSON text less its timing keys (as a parsed object), or the text itself."""
    if s[:1] in "{[":
        try:
            return ("json", _strip_timing(json.loads(s)))
        except ValueError:
            pass
    return ("text", s)


def _norm_attr(v):
    if isinstance(v, bytes):
        v = v.decode("utf-8", "surrogateescape")
    if isinstance(v, str):
        return _norm_text(v)
    if isinstance(v, np.ndarray):
        if v.dtype.kind in "OSU":
            return ("strs", [_norm_attr(x) for x in v.ravel().tolist()], v.shape)
        return ("array", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, np.generic):
        return ("scalar", v.dtype.str, v.tobytes())
    return ("py", repr(v))


def _input_hashes(v):
    """``input_hashes`` less the hashes of HDF5 inputs (kept: every input's name)."""
    d = json.loads(v.decode() if isinstance(v, bytes) else v)
    return {k: (None if k.endswith(".h5") else h) for k, h in d.items()}


def _compare_attrs(where: str, a, b, out: list[str]) -> None:
    ka = {k for k in a.keys() if k not in TIME_ATTRS and not _is_timing(k)}
    kb = {k for k in b.keys() if k not in TIME_ATTRS and not _is_timing(k)}
    if ka != kb:
        out.append(f"{where}: attributes differ: only in A {sorted(ka - kb)}, only in B {sorted(kb - ka)}")
    for k in sorted(ka & kb):
        norm = _input_hashes if k == "input_hashes" else _norm_attr
        if norm(a[k]) != norm(b[k]):
            out.append(f"{where}: attribute {k!r} differs")


def _dataset_key(d: h5py.Dataset):
    if d.shape is None:  # empty dataspace
        return ("empty", d.dtype.str)
    v = d[()]
    if d.dtype.kind == "O" or h5py.check_string_dtype(d.dtype) is not None:
        flat = np.asarray(v, dtype=object).ravel().tolist()
        return ("strs", d.shape, [_norm_attr(x) for x in flat])
    if d.dtype.names:  # compound: field by field, string fields through _norm_attr
        arr = np.asarray(v)
        return ("compound", d.shape, [(n, _dataset_key_array(arr[n])) for n in d.dtype.names])
    return ("array", d.dtype.str, d.shape, np.ascontiguousarray(v).tobytes())


def _dataset_key_array(arr: np.ndarray):
    if arr.dtype.kind in "OSU":
        return [_norm_attr(x) for x in arr.ravel().tolist()]
    return (arr.dtype.str, np.ascontiguousarray(arr).tobytes())


def compare_h5(rel: str, pa: Path, pb: Path, out: list[str]) -> None:
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        names_a, names_b = [], []
        fa.visit(names_a.append)
        fb.visit(names_b.append)
        if set(names_a) != set(names_b):
            out.append(f"{rel}: objects differ: only in A {sorted(set(names_a) - set(names_b))}, "
                       f"only in B {sorted(set(names_b) - set(names_a))}")
        _compare_attrs(f"{rel}:/", fa.attrs, fb.attrs, out)
        for name in sorted(set(names_a) & set(names_b)):
            oa, ob = fa[name], fb[name]
            if type(oa) is not type(ob):
                out.append(f"{rel}:/{name}: a {type(oa).__name__} in A, a {type(ob).__name__} in B")
                continue
            _compare_attrs(f"{rel}:/{name}", oa.attrs, ob.attrs, out)
            if isinstance(oa, h5py.Dataset):
                if oa.dtype != ob.dtype or oa.shape != ob.shape:
                    out.append(f"{rel}:/{name}: dtype/shape {oa.dtype}{oa.shape} vs {ob.dtype}{ob.shape}")
                elif _dataset_key(oa) != _dataset_key(ob):
                    out.append(f"{rel}:/{name}: data differ")


def compare_file(rel: str, pa: Path, pb: Path, out: list[str]) -> None:
    if rel.endswith(".h5"):
        compare_h5(rel, pa, pb, out)
        return
    ba, bb = pa.read_bytes(), pb.read_bytes()
    if rel.startswith(BENCH_DIRS):
        ba, bb = ba.split(b"\n", 1)[0], bb.split(b"\n", 1)[0]
        if ba != bb:
            out.append(f"{rel}: benchmark columns differ ({ba!r} vs {bb!r})")
        return
    if rel.endswith(".json"):
        try:
            ja, jb = _strip_timing(json.loads(ba)), _strip_timing(json.loads(bb))
        except ValueError as exc:
            out.append(f"{rel}: not JSON ({exc})")
            return
        if ja != jb:
            out.append(f"{rel}: JSON differs (less timing keys)")
        return
    if rel.endswith(".html"):
        ba, bb = mask_html(ba), mask_html(bb)
    if ba != bb:
        out.append(f"{rel}: bytes differ ({len(ba)} vs {len(bb)} bytes)")


def files(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in (root / "results").rglob("*") if p.is_file()}


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    a, b = Path(argv[1]), Path(argv[2])
    fa, fb = files(a), files(b)
    out: list[str] = []
    if not fa:
        out.append(f"{a}/results: no files")
    for rel in sorted(fa ^ fb):
        out.append(f"{rel}: only in {'A' if rel in fa else 'B'}")
    common = sorted(fa & fb)
    skipped = [r for r in common if r.startswith(LOG_DIRS)]
    compared = [r for r in common if not r.startswith(LOG_DIRS)]
    for rel in compared:
        compare_file(rel, a / rel, b / rel, out)
    for line in out:
        print(f"DIFF {line}")
    if out:
        print(f"outputs differ: {len(out)} difference(s) in {len(compared)} files compared")
        return 1
    print(f"outputs identical: {len(compared)} files compared "
          f"({sum(r.endswith('.h5') for r in compared)} HDF5), {len(skipped)} log files not compared")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
