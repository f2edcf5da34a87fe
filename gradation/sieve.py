"""ASTM C136 sieve analysis of one aggregate: reading the table, percentages, FM, sizes, limits.

Input: a CSV with the columns ``sieve_mm,retained_g`` (other columns ignored), one row per
sieve in order of decreasing opening, the last row's sieve ``pan``.  Optional companion
metadata ``FILE.yaml`` beside ``FILE.csv`` with the keys ``name``, ``kind`` (fine|coarse),
``original_mass_g``, ``c33`` (fine or a C33 Table 2 size number), ``crushed`` (IS 383
crushed-stone sand), ``fm_missing`` and free-text keys (``source``, ``reconstructed``, ...).
Arguments given to :func:`analyze` override the metadata.
"""
from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import standards as std

__all__ = ["GradationInputError", "MassLossError", "SieveTable", "GradationResult",
           "read_table", "analyze", "analyze_table", "FM_MISSING_MODES", "log_interp_passing"]

#: How to count fineness-modulus sieves missing from the table (see :func:`fineness_modulus`).
FM_MISSING_MODES = ("interpolate", "next-coarser", "next-finer", "zero")
_FM_ALIASES = {"as-next-coarser": "next-coarser", "as-next-finer": "next-finer"}
BASES = ("auto", "original", "sieved")
#: Default for the nominal maximum size: the smallest sieve with at most this cumulative
#: percent retained (see :func:`nominal_max_size`).
NMS_RETAINED_PERCENT = 5.0
_META_KEYS = {"name", "kind", "original_mass_g", "c33", "crushed", "fm_missing", "basis",
              "nms_retained_percent"}


class GradationInputError(ValueError):
    """Bad sieve data or metadata; the message names the file, row/line, column and rule."""


class MassLossError(GradationInputError):
    """The sieved masses differ from the original dry mass by more than ASTM C136 allows."""


@dataclass
class SieveTable:
    """A validated sieve table.  Sizes in mm (descending, pan excluded), masses in g."""

    path: Path | None
    sieve_mm: np.ndarray
    retained_g: np.ndarray
    pan_g: float
    meta: dict = field(default_factory=dict)
    meta_path: Path | None = None


@dataclass
class GradationResult:
    """Result of a sieve analysis.  Arrays run over ``sieve_mm`` (descending, pan excluded),
    percentages 0-100 of ``basis_mass_g``; full precision (round only for reporting)."""

    name: str
    kind: str                       # "fine" | "coarse" | "combined"
    sieve_mm: np.ndarray
    retained_g: np.ndarray
    percent_retained: np.ndarray
    cumulative_retained: np.ndarray
    percent_passing: np.ndarray
    pan_g: float
    pan_percent: float
    fineness_modulus: float | None
    max_size_mm: float | None
    nominal_max_size_mm: float | None
    source: str | None = None
    original_mass_g: float | None = None
    sieved_mass_g: float = 0.0
    basis: str = "sieved"           # mass the percentages are based on
    basis_mass_g: float = 0.0
    mass_loss_percent: float | None = None
    mass_loss_accepted: bool = False
    fm_missing_sieves: list[str] = field(default_factory=list)
    fm_method: str | None = None
    zone: str | None = None
    is383: dict | None = None
    c33: dict | None = None
    warnings: list[str] = field(default_factory=list)
    params: dict = field(default_factory=dict)

    def passing_at(self, size_mm: float) -> float:
        """Percent passing at any size (mm), log-linear between sieves (see log_interp_passing)."""
        return float(log_interp_passing(self.sieve_mm, self.percent_passing, np.array([size_mm]),
                                        pan_passing=None)[0])

    def summary(self) -> dict:
        """The JSON summary (what ``--json`` prints); values rounded for reporting."""
        from .report import summary_dict

        return summary_dict(self)


# ----------------------------------------------------------------------------- reading

def _meta_path(csv_path: Path) -> Path:
    return csv_path.with_suffix(".yaml")


def read_meta(csv_path: str | os.PathLike) -> tuple[dict, Path | None]:
    """Companion metadata of ``FILE.csv`` (``FILE.yaml``), ``({}, None)`` when absent."""
    import stageio

    p = _meta_path(Path(csv_path))
    if not p.exists() and not p.is_symlink():
        return {}, None
    try:
        meta = stageio.load_yaml(p, where=p) or {}
    except stageio.YamlError as exc:
        raise GradationInputError(str(exc)) from None
    if not isinstance(meta, dict):
        raise GradationInputError(f"{p}: metadata must be a mapping of keys to values")
    if "original_mass_g" in meta and meta["original_mass_g"] is not None:
        v = meta["original_mass_g"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise GradationInputError(f"{p}: key 'original_mass_g': must be a positive number, got {v!r}")
        if v > MAX_RETAINED_G:
            raise GradationInputError(f"{p}: key 'original_mass_g': {v!r} g is not a plausible sample mass "
                                      f"(at most {MAX_RETAINED_G:g} g)")
    if "kind" in meta and meta["kind"] not in ("fine", "coarse"):
        raise GradationInputError(f"{p}: key 'kind': must be 'fine' or 'coarse', got {meta['kind']!r}")
    return meta, p


#: largest sieve table read, bytes (a table has a few dozen rows)
MAX_TABLE_BYTES = 1 << 20
#: most mass on one sieve, g: 100 x the largest minimum test sample of ASTM C136 §7.4
#: (standards.COARSE_MIN_SAMPLE_KG, 300 kg for a 125 mm aggregate); more is refused as implausible,
#: which also keeps every sum over a table finite
MAX_RETAINED_G = 100.0 * 1000.0 * max(kg for _, kg in std.COARSE_MIN_SAMPLE_KG)


def _parse_number(text: str, where: str, col: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise GradationInputError(f"{where}, column '{col}': {text!r} is not a number") from None
    if not math.isfinite(v):
        raise GradationInputError(f"{where}, column '{col}': {text!r} is not a finite number")
    return v


def read_table(csv_path: str | os.PathLike) -> SieveTable:
    """Read and validate a sieve CSV (and its companion YAML).

    Rules (each refused with :class:`GradationInputError` naming file, line/data row, column):
    columns ``sieve_mm`` and ``retained_g`` present; at least one sieve row and a last row
    ``pan``; sieve sizes numbers that are ASTM E11 designations, strictly decreasing (ASTM C136
    §8.2 nests sieves in decreasing order), no duplicates; masses numeric, finite, >= 0.
    """
    import stageio

    path = Path(csv_path)
    if not path.exists() and not path.is_symlink():
        raise GradationInputError(f"{path}: no such file")
    try:
        text = stageio.read_text(path, max_bytes=MAX_TABLE_BYTES, what="CSV file")
    except stageio.YamlError as exc:
        raise GradationInputError(str(exc)) from None
    lines = text.splitlines()
    # skip blank lines and '#' comment lines, remember 1-based file line numbers
    content = [(i + 1, ln) for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
    if not content:
        raise GradationInputError(f"{path}: file is empty (expected a header 'sieve_mm,retained_g' and rows)")
    hdr_line, hdr = content[0]
    header = [h.strip().lower() for h in next(csv.reader([hdr]))]
    for col in ("sieve_mm", "retained_g"):
        if col not in header:
            raise GradationInputError(
                f"{path}: line {hdr_line}: missing column '{col}' (header must name 'sieve_mm' and "
                f"'retained_g', got {', '.join(repr(h) for h in header)})")
    i_s, i_m = header.index("sieve_mm"), header.index("retained_g")
    rows = content[1:]
    if not rows:
        raise GradationInputError(f"{path}: no data rows after the header (line {hdr_line})")

    sizes: list[float] = []
    masses: list[float] = []
    pan_g = None
    for k, (ln, raw) in enumerate(rows, start=1):
        where = f"{path}: line {ln} (data row {k})"
        try:
            cells = next(csv.reader([raw]))
        except csv.Error as exc:
            raise GradationInputError(f"{where}: not valid CSV ({exc})") from None
        if len(cells) <= max(i_s, i_m):
            raise GradationInputError(f"{where}: has {len(cells)} field(s), expected columns "
                                      f"'sieve_mm' and 'retained_g'")
        s_txt, m_txt = cells[i_s].strip(), cells[i_m].strip()
        if pan_g is not None:
            raise GradationInputError(f"{where}, column 'sieve_mm': row after the pan; the pan "
                                      f"must be the last row")
        m = _parse_number(m_txt, where, "retained_g")
        if m < 0:
            raise GradationInputError(f"{where}, column 'retained_g': negative mass {m_txt}")
        if m > MAX_RETAINED_G:
            raise GradationInputError(f"{where}, column 'retained_g': {m_txt} g is not a plausible mass "
                                      f"(at most {MAX_RETAINED_G:g} g on one sieve, 100 x ASTM C136 §7.4's largest sample)")
        if s_txt.lower() == "pan":
            pan_g = m
            continue
        s = _parse_number(s_txt, where, "sieve_mm")
        std_s = std.match_sieve(s) if s > 0 else None
        if std_s is None:
            near = " or ".join(std.sieve_key(x) for x in std.nearest_sieves(s))
            hint = f" (nearest: {near})" if near else ""
            raise GradationInputError(f"{where}, column 'sieve_mm': {s_txt} mm is not a standard "
                                      f"ASTM E11 sieve{hint}")
        if sizes and math.isclose(std_s, sizes[-1]):
            raise GradationInputError(f"{where}, column 'sieve_mm': duplicate sieve {s_txt} mm "
                                      f"(also on the previous row)")
        if sizes and std_s > sizes[-1]:
            raise GradationInputError(f"{where}, column 'sieve_mm': sieves out of order, {s_txt} mm "
                                      f"after {std.sieve_key(sizes[-1])} mm (rows must go from the "
                                      f"largest sieve down to the pan, ASTM C136 §8.2)")
        sizes.append(std_s)
        masses.append(m)
    if pan_g is None:
        ln = rows[-1][0]
        raise GradationInputError(f"{path}: line {ln} (data row {len(rows)}), column 'sieve_mm': "
                                  f"missing pan; the last row must be 'pan' with the mass passing "
                                  f"the finest sieve")
    if not sizes:
        raise GradationInputError(f"{path}: no sieve rows before the pan")
    meta, mp = read_meta(path)
    return SieveTable(path, np.array(sizes, float), np.array(masses, float), float(pan_g), meta, mp)


# ----------------------------------------------------------------------------- computations

def log_interp_passing(sieve_desc: np.ndarray, passing: np.ndarray, sizes: np.ndarray,
                       pan_passing: float | None = 0.0) -> np.ndarray:
    """Percent passing at ``sizes`` (mm) from a measured curve, linear in log10(size).

    ``sieve_desc`` descending (mm), ``passing`` in percent on those sieves.  Between two sieves:
    linear in log10(size).  Above the top sieve: 100 (exact when the top sieve passes 100 %;
    otherwise an assumption callers must flag).  Below the finest sieve: ``pan_passing`` when
    given, None keeps the finest sieve's passing (flat).
    """
    s = np.asarray(sieve_desc, float)[::-1]
    p = np.asarray(passing, float)[::-1]
    x = np.log10(np.asarray(sizes, float))
    out = np.interp(x, np.log10(s), p)
    out = np.where(np.asarray(sizes) > s[-1] * (1 + 1e-9), 100.0, out)
    below = np.asarray(sizes) < s[0] * (1 - 1e-9)
    if pan_passing is not None:
        out = np.where(below, pan_passing, out)
    return out


def max_size(sieve_desc: np.ndarray, retained: np.ndarray) -> float | None:
    """Maximum size (ASTM C125: the smallest sieve opening through which the entire amount is
    required to pass), read off a measured grading as the smallest sieve of the table that
    100 % passes: the sieve just above the coarsest sieve that retains material.  None when
    the top sieve retains material (the test shows no sieve that everything passed)."""
    nz = np.nonzero(retained > 0)[0]
    if len(nz) == 0:
        return float(sieve_desc[-1])
    first = nz[0]
    return float(sieve_desc[first - 1]) if first > 0 else None


def nominal_max_size(sieve_desc: np.ndarray, cumulative: np.ndarray,
                     limit_percent: float = NMS_RETAINED_PERCENT) -> float | None:
    """Nominal maximum size read off a measured grading.

    ASTM C125 defines it for specifications as "the smallest sieve opening through which the
    entire amount of the aggregate is permitted to pass", the specification allowing "a stated
    maximum proportion" to be retained on that sieve.  For a measured grading that proportion
    has to be chosen: here the smallest sieve whose cumulative retained is at most
    ``limit_percent`` (default 5 %: the 95-100 % band on the nominal sieve of C33 Table 2 size
    numbers 357, 467 and 57, and the seed paper's own 5 % criterion; Superpave uses 10 %).
    None when even the top sieve retains more.
    """
    ok = np.nonzero(cumulative <= limit_percent + 1e-9)[0]
    if len(ok) == 0 or ok[0] != 0:
        return None
    # cumulative is non-decreasing, so the qualifying sieves are a leading run
    run = ok[np.arange(len(ok)) == ok]
    return float(sieve_desc[run[-1]])


def fineness_modulus(sieve_desc: np.ndarray, cumulative: np.ndarray, passing: np.ndarray,
                     maxsize: float | None, mode: str | None = None, pan_percent: float = 0.0
                     ) -> tuple[float | None, list[str], str, list[str]]:
    """Fineness modulus per ASTM C136 §9.2 / C125: sum of cumulative % retained on the
    150 µm, 300 µm, 600 µm, 1.18, 2.36, 4.75, 9.5, 19.0, 37.5, 75, 150 mm sieves, / 100.

    FM sieves at or above the maximum size retain nothing and count 0 whether in the table or
    not.  Every FM sieve finer than the maximum size must be in the table (when the top sieve
    retains material, the nearest FM sieve above it is needed too).  Missing ones make the FM
    refused (None) unless ``mode`` says how to count them:

    ``"interpolate"``   percent passing log-linear in size between the neighbouring sieves
                        (not possible above the top or below the finest sieve: still refused);
    ``"next-coarser"``  the cumulative retained of the next coarser sieve in the table (0 above
                        the top) -- a lower bound;
    ``"next-finer"``    that of the next finer sieve (the pan's below the finest) -- an upper
                        bound;
    ``"zero"``          count them as 0 (the naive sum over the sieves present; a lower bound).

    Returns ``(fm, missing_keys, note, warnings)``.
    """
    warnings: list[str] = []
    if mode is not None:
        mode = _FM_ALIASES.get(mode, mode)
        if mode not in FM_MISSING_MODES:
            raise GradationInputError(f"fm_missing: unknown mode {mode!r}; use one of "
                                      f"{', '.join(FM_MISSING_MODES)}")
    top = float(sieve_desc[0])
    limit = maxsize if maxsize is not None else top
    present = {std.sieve_key(s): i for i, s in enumerate(sieve_desc)}
    terms = []
    missing = []
    for f in std.FM_SIEVES_MM:
        k = std.sieve_key(f)
        if k in present:
            terms.append(float(cumulative[present[k]]))
        elif f >= limit * (1 - 1e-9):
            if maxsize is None and not [g for g in std.FM_SIEVES_MM if top < g < f]:
                missing.append(k)  # nearest FM sieve above a top sieve that retains material
            else:
                terms.append(0.0)
        else:
            missing.append(k)
    if maxsize is None:
        warnings.append(f"the top sieve ({std.sieve_key(top)} mm) retains material: no sieve in the "
                        f"table passes 100 %, maximum size unknown")
    if not missing:
        return sum(terms) / 100.0, [], "all FM sieves present", warnings
    if mode is None:
        return None, missing, (f"fineness modulus refused: FM sieve(s) {', '.join(missing)} mm "
                               f"missing from the table (ASTM C136 §9.2); give fm_missing="
                               f"{'|'.join(FM_MISSING_MODES)} to count them"), warnings
    sizes_asc = np.asarray(sieve_desc, float)[::-1]
    cum_asc = np.asarray(cumulative, float)[::-1]
    refused = []
    for k in missing:
        f = float(k)
        coarser = sizes_asc > f
        finer = sizes_asc < f
        if mode == "zero":
            v = 0.0
        elif mode == "next-coarser":
            v = float(cum_asc[coarser][0]) if coarser.any() else 0.0
        elif mode == "next-finer":
            # below the finest sieve: everything retained above the pan, plus the pan
            v = float(cum_asc[finer][-1]) if finer.any() else float(cumulative[-1]) + pan_percent
        else:  # interpolate
            if not (coarser.any() and finer.any()):
                refused.append(k)
                continue
            p = log_interp_passing(sieve_desc, passing, np.array([f]))[0]
            v = 100.0 - float(p)
        terms.append(v)
    if refused:
        return None, missing, (f"fineness modulus refused: FM sieve(s) {', '.join(refused)} mm "
                               f"lie outside the table's sieve range and cannot be interpolated; "
                               f"use fm_missing=next-coarser|next-finer|zero"), warnings
    note = f"FM sieve(s) {', '.join(missing)} mm missing, counted by fm_missing='{mode}'"
    warnings.append(note)
    return sum(terms) / 100.0, missing, note, warnings


def _infer_kind(sieve_desc: np.ndarray, passing: np.ndarray) -> str:
    # ASTM C125: fine aggregate passes the 9.5 mm sieve and almost entirely passes 4.75 mm.
    # Taken here as >= 90 % passing 4.75 mm (the lowest 4.75 mm limit of IS 383 Table 9).
    p475, _ = std.passing_at(sieve_desc, passing, 4.75)
    if p475 is None:
        p475 = float(log_interp_passing(sieve_desc, passing, np.array([4.75]), pan_passing=0.0)[0])
    return "fine" if p475 >= 90.0 else "coarse"


def analyze_table(table: SieveTable, original_mass_g: float | None = None,
                  accept_mass_loss: bool = False, fm_missing: str | None = None,
                  c33: str | None = None, kind: str | None = None, basis: str | None = None,
                  nms_retained_percent: float | None = None, crushed: bool | None = None,
                  name: str | None = None) -> GradationResult:
    """Analyse a validated :class:`SieveTable`; see :func:`analyze` for the parameters."""
    meta = table.meta
    src = str(table.path) if table.path else "<table>"
    where_meta = str(table.meta_path) if table.meta_path else src

    def pick(arg, key, default=None):
        return arg if arg is not None else meta.get(key, default)

    original = pick(original_mass_g, "original_mass_g")
    if original is not None:
        original = float(original)
        if not math.isfinite(original) or original <= 0:
            raise GradationInputError(f"{src}: original mass must be a positive number, got {original}")
    fm_missing = pick(fm_missing, "fm_missing")
    c33 = pick(c33, "c33")
    kind = pick(kind, "kind")
    basis = pick(basis, "basis", "auto")
    nms_limit = float(pick(nms_retained_percent, "nms_retained_percent", NMS_RETAINED_PERCENT))
    crushed = bool(pick(crushed, "crushed", False))
    name = pick(name, "name") or (table.path.stem if table.path else "aggregate")
    if kind is not None and kind not in ("fine", "coarse"):
        raise GradationInputError(f"{src}: kind must be 'fine' or 'coarse', got {kind!r}")
    if basis not in BASES:
        raise GradationInputError(f"{src}: basis must be one of {', '.join(BASES)}, got {basis!r}")
    if fm_missing is not None and _FM_ALIASES.get(fm_missing, fm_missing) not in FM_MISSING_MODES:
        raise GradationInputError(f"{where_meta}: fm_missing: unknown mode {fm_missing!r}; use one "
                                  f"of {', '.join(FM_MISSING_MODES)}")
    if fm_missing is not None:
        fm_missing = _FM_ALIASES.get(fm_missing, fm_missing)
    if c33 is not None:
        try:
            std.c33_spec(str(c33))
        except KeyError as exc:
            raise GradationInputError(f"{where_meta}: c33: {exc.args[0]}") from None

    sieves, ret, pan = table.sieve_mm, table.retained_g, table.pan_g
    sieved = float(ret.sum() + pan)
    if sieved <= 0:
        raise GradationInputError(f"{src}, column 'retained_g': all masses are zero; nothing was sieved")
    warnings: list[str] = []
    loss = None
    accepted = False
    if original is not None:
        running = np.cumsum(np.append(ret, pan))
        over = np.nonzero(running > original * (1 + 1e-12))[0]
        if len(over):
            k = int(over[0]) + 1
            label = "pan" if k == len(running) else f"{std.sieve_key(sieves[k - 1])} mm"
            raise GradationInputError(
                f"{src}: data row {k} ({label}), column 'retained_g': retained masses reach "
                f"{running[over[0]]:.1f} g, more than the original dry mass {original:g} g")
        loss = (original - sieved) / original * 100.0
        if loss > std.MASS_LOSS_LIMIT_PERCENT + 1e-9:
            msg = (f"sieved masses sum to {sieved:.1f} g, {loss:.2f} % less than the original dry "
                   f"mass {original:g} g; ASTM C136 §8.7 allows {std.MASS_LOSS_LIMIT_PERCENT} %")
            if not accept_mass_loss:
                raise MassLossError(f"{src}, column 'retained_g': {msg} (accept_mass_loss / "
                                    f"--accept-mass-loss to report it anyway)")
            accepted = True
            warnings.append(f"MASS LOSS ACCEPTED: {msg}; per C136 §8.7 these results should not "
                            f"be used for acceptance purposes")
    use_original = basis == "original" or (basis == "auto" and original is not None)
    if use_original and original is None:
        raise GradationInputError(f"{src}: basis 'original' needs an original dry mass")
    basis_mass = original if use_original else sieved
    # ASTM C136 §9.1: percentages on the basis of the total mass of the initial dry sample.
    pr = ret / basis_mass * 100.0
    pan_pct = pan / basis_mass * 100.0
    cum = np.cumsum(pr)
    passing = np.clip(100.0 - cum, 0.0, 100.0)

    msize = max_size(sieves, ret)
    nms = nominal_max_size(sieves, cum, nms_limit)
    fm, fm_miss, fm_note, fm_warn = fineness_modulus(sieves, cum, passing, msize, fm_missing, pan_pct)
    warnings += fm_warn
    if fm is None:
        warnings.append(fm_note)
    if kind is None:
        kind = _infer_kind(sieves, passing)
        warnings.append(f"kind not given; inferred '{kind}' from the 4.75 mm passing")
    if c33 is None and kind == "fine":
        c33 = "fine"
    zone = is383 = None
    if kind == "fine":
        zone, is383 = std.is383_zone(sieves, passing, crushed=crushed)
        if zone is None:
            warnings.append("grading falls in no IS 383 zone (Table 9, with the cl. 4.3 allowance)")
    c33_res = std.check_c33(str(c33), sieves, passing, fm) if c33 is not None else None
    # ASTM C136 §7.3 / §7.4 minimum test-sample size
    m_sample = original if original is not None else sieved
    if kind == "fine" and m_sample < std.FINE_MIN_SAMPLE_G:
        warnings.append(f"test sample {m_sample:g} g is below the 300 g minimum of ASTM C136 §7.3")
    if kind == "coarse" and nms is not None:
        need = std.coarse_min_sample_g(nms)
        if need is not None and m_sample < need * (1 - 1e-9):
            warnings.append(f"test sample {m_sample:g} g is below the {need:g} g minimum of ASTM "
                            f"C136 §7.4 for a {std.sieve_key(nms)} mm nominal maximum size")
    params = {"original_mass_g": original, "accept_mass_loss": bool(accept_mass_loss),
              "fm_missing": fm_missing, "c33": None if c33 is None else str(c33), "kind": kind,
              "basis": basis, "nms_retained_percent": nms_limit, "crushed": crushed, "name": name}
    return GradationResult(
        name=str(name), kind=kind, sieve_mm=sieves.copy(), retained_g=ret.copy(),
        percent_retained=pr, cumulative_retained=cum, percent_passing=passing,
        pan_g=pan, pan_percent=pan_pct, fineness_modulus=fm, max_size_mm=msize,
        nominal_max_size_mm=nms, source=src, original_mass_g=original, sieved_mass_g=sieved,
        basis="original" if use_original else "sieved", basis_mass_g=basis_mass,
        mass_loss_percent=loss, mass_loss_accepted=accepted, fm_missing_sieves=fm_miss,
        fm_method=(fm_missing if fm_miss else None), zone=zone, is383=is383, c33=c33_res,
        warnings=warnings, params=params)


def analyze(csv_path: str | os.PathLike, original_mass_g: float | None = None,
            accept_mass_loss: bool = False, fm_missing: str | None = None,
            c33: str | None = None, **kw: Any) -> GradationResult:
    """ASTM C136 sieve analysis of the table in ``csv_path`` (and its companion ``.yaml``).

    Parameters (None: take the metadata's value, else the default)
    ----------
    original_mass_g : original dry sample mass, g.  Enables the C136 §8.7 0.3 % mass check and
        makes it the basis of the percentages (C136 §9.1, ``basis="auto"``).
    accept_mass_loss : report a mass difference above 0.3 % (flagged in ``warnings``) instead of
        refusing it with :class:`MassLossError`.
    fm_missing : how to count FM sieves missing from the table (:data:`FM_MISSING_MODES`);
        None refuses the FM (``fineness_modulus`` None, reason in ``warnings``).
    c33 : "fine" or a C33 Table 2 size number ("57", "467", ...); fine aggregate defaults to
        "fine", coarse to no check.
    kind : "fine" | "coarse" (default: metadata, else inferred from the 4.75 mm passing).
    basis : "auto" | "original" | "sieved" -- mass the percentages refer to.
    nms_retained_percent : threshold of :func:`nominal_max_size` (default 5).
    crushed : crushed-stone sand (IS 383 Table 9 note: 150 µm limit 20 %).
    name : label (default: metadata ``name``, else the file stem).

    Raises :class:`GradationInputError` on bad data (see :func:`read_table`).
    """
    return analyze_table(read_table(csv_path), original_mass_g=original_mass_g,
                         accept_mass_loss=accept_mass_loss, fm_missing=fm_missing, c33=c33, **kw)
