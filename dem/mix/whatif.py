"""Mix-design what-ifs: from a mix table to a flexural-strength prediction per mix.

A what-if is one row of a mix table (``data/mixes.csv``).  Four stages, each a plain function
writing one HDF5 stage file with :mod:`stageio`:

1. **targets** (:func:`run_targets_stage`, stage ``mix_targets``): the mix's material targets by
   the relations of :mod:`dem.model.concrete` — fcm by Abrams' law with A calibrated on the *base mix*
   (its w/c and the base material's measured fc), fctm, Eci and GF by fib MC2010 — and the
   absolute-volume check of the mix (a mix far from 1 m³ is flagged, not refused).

   ``anchor="base"`` (default): the base material's measured values (``data/seed/material.yaml``:
   E, ν, fc, ft,split, the calibration's targets) are kept for the base mix and a what-if moves
   them by the *ratios* of the cited relations, e.g. ft,split = ft,split,base ·
   fctm(fcm)/fctm(fcm,base), E = E_base · Eci(fcm)/Eci(fcm,base).  This is how Abrams' A is treated
   too (calibrated on the base mix, slope from the literature): the base mix reproduces the
   calibration's targets exactly, so the what-if changes only what the mix changes.
   ``anchor="none"``: the relations' absolute values (ft,split = fctm/αsp, E = Eci).

2. **parameters** (:func:`run_params_stage`, stage ``mix_params``): the calibrated CPM parameters
   of the packing model (a ``calibration`` stage file) mapped to the mix's targets by
   :func:`dem.calibration.scale_params` — no DEM run.  The map starts from what the calibration
   *achieved* (not from its targets), so it is exact: young ∝ E, young·ε0 ∝ ft,split.  The
   fc/ft,split ratio: ``fc_ratio="keep"`` (default) keeps the calibrated model's ratio (the model
   cannot move it much: see dem.calibration, d ln R/d ln tanφ ≈ 0.14 on the uniform 10 mm
   model) and reports the fc the model then has; ``"follow"`` applies the mix's *change* of the
   target ratio through the calibration's slope (first order).  GF is not a calibrated parameter:
   the model's fracture energy at fixed relDuctility scales as σt·εf ∝ ft²/E, reported beside the
   MC2010 target ratio.

3. **beams**: the four-point flexure of the base specimen's beam (dimensions and span of a row of
   the experimental specimens table, packings shared with the prediction of that specimen) with
   the mix's parameters, one run per packing seed — :func:`dem.experiments.flexure.run_stage` with the
   parameters file as ``material_h5``.

   Packing models: ``uniform`` (the seed's 10 mm spheres: one packing and one calibration for every
   mix, so a gradation change cannot change the beam) and ``graded`` (spheres from the mix's
   combined sieve curve above ``dmin_mm``, :func:`resolved_sizes`).  With ``graded``, mixes whose
   resolved size distributions agree within :data:`GRADING_TOL_PP` (:func:`psd_difference_pp`)
   share a *grading* (:func:`grading_groups`): its beam packings and its calibration on material
   specimens sized 3 x the top sphere (:func:`dem.experiments.material_tests.specimen_dims_for`).  The base
   grading is calibrated by the full search, every other grading by
   :func:`dem.calibration.transfer` from it (3 DEM runs per correction), and the mix's parameters
   are then scaled from its grading's calibration as above.  The relations of step 1 give the same
   material targets for every aggregate (Abrams and MC2010 depend on w/c and fc only), so a
   gradation what-if acts through the particle structure of the beam against that of the material
   specimens: the size effect the DEM resolves, not a change of the concrete's strength.

4. **sweep** (:func:`run_sweep_stage`, stage ``mix_sweep``): per mix the mean ± sample standard
   deviation of the flexural strength over the seeds (valid runs — flexural failure — only), the
   similarity expectation R_base · ft,split/ft,split,base (every stress of the CPM model scales
   with young·ε0 when the loading rate is scaled with the material, as dem.experiments.flexure does), a CSV,
   a markdown table and a PNG: R against w/c (mixes of the base gradation) and against the
   combined fineness modulus (mixes of the base w/c), each with the ±1 s.d. band.

Units: SI inside (Pa, m); MPa, GPa, kg/m³, mm in the table columns, names carry the unit.

Public API: :class:`Mix`, :class:`MixTableError`, :func:`read_mixes`, :func:`mix_volume`,
:func:`mix_targets_dict`, :func:`run_targets_stage`, :func:`read_targets`, :func:`scaled_params`,
:func:`run_params_stage`, :func:`read_params`, :func:`beam_stats`, :func:`sweep_rows`,
:func:`run_sweep_stage`, :func:`read_sweep`; graded packings: :func:`combined_gradation`,
:func:`resolved_sizes`, :func:`psd_difference_pp`, :func:`grading_groups`, :data:`GRADING_TOL_PP`.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from dem.model import concrete

__all__ = ["Mix", "MixTableError", "read_mixes", "mix_volume", "mix_targets_dict", "run_targets_stage",
           "read_targets", "grading_groups_of_curves", "scaled_params", "run_params_stage", "read_params", "beam_stats", "sweep_rows",
           "run_sweep_stage", "read_sweep", "STAGE_TARGETS", "STAGE_PARAMS", "STAGE_SWEEP", "ANCHORS",
           "FC_RATIO_MODES", "REQUIRED_COLUMNS", "OPTIONAL_COLUMNS", "MODELS", "GRADING_TOL_PP",
           "combined_gradation", "resolved_sizes", "psd_difference_pp", "grading_groups"]

STAGE_TARGETS = "mix_targets"
STAGE_PARAMS = "mix_params"
STAGE_SWEEP = "mix_sweep"
ANCHORS = ("base", "none")
FC_RATIO_MODES = ("keep", "follow")

#: columns every mix table has (contents in kg per m³ of concrete, sieve tables as CSV paths)
REQUIRED_COLUMNS = ("name", "cement_kg_m3", "water_kg_m3", "fine_kg_m3", "coarse_kg_m3", "fine_sieve",
                    "coarse_sieve")
#: optional columns and their defaults: air content (% of the concrete volume), specific gravities
#: (those of data/seed/mix.csv: assumed typical values, the paper gives none), free notes
OPTIONAL_COLUMNS = {"air_percent": 0.0, "sg_cement": 3.15, "sg_fine": 2.65, "sg_coarse": 2.65, "notes": ""}
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")
# plausible ranges (kg/m³ of concrete): wide enough for any structural concrete, narrow enough to
# catch a unit slip (g, lb/yd³ ...)
_RANGES = {"cement_kg_m3": (50.0, 1200.0), "water_kg_m3": (50.0, 400.0), "fine_kg_m3": (0.0, 2500.0),
           "coarse_kg_m3": (0.0, 2500.0), "air_percent": (0.0, 20.0), "sg_cement": (2.0, 3.5),
           "sg_fine": (1.5, 3.5), "sg_coarse": (1.5, 3.5)}


class MixTableError(ValueError):
    """A bad mix table or what-if input; the message names the file, row and column and the rule."""


@dataclass(frozen=True)
class Mix:
    """One mix (kg per m³ of concrete; sieve tables as paths; air in % of the volume)."""

    name: str
    cement_kg_m3: float
    water_kg_m3: float
    fine_kg_m3: float
    coarse_kg_m3: float
    fine_sieve: str = ""   # "" where only the proportions matter (the targets stage)
    coarse_sieve: str = ""
    air_percent: float = 0.0
    sg_cement: float = 3.15
    sg_fine: float = 2.65
    sg_coarse: float = 2.65
    notes: str = ""

    @property
    def wc(self) -> float:
        """w/c by mass."""
        return concrete.water_cement_ratio(self.water_kg_m3, self.cement_kg_m3)

    def masses(self) -> dict[str, float]:
        return {"cement": self.cement_kg_m3, "water": self.water_kg_m3, "fine": self.fine_kg_m3,
                "coarse": self.coarse_kg_m3}

    def specific_gravities(self) -> dict[str, float]:
        return {"cement": self.sg_cement, "water": 1.0, "fine": self.sg_fine, "coarse": self.sg_coarse}

    def proportions(self) -> dict:
        """What the material targets depend on (no sieve tables, no notes)."""
        d = asdict(self)
        for k in ("fine_sieve", "coarse_sieve", "notes"):
            d.pop(k)
        return d

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping) -> "Mix":
        known = {f.name for f in fields(cls)}
        bad = sorted(set(d) - known)
        if bad:
            raise MixTableError(f"mix: unknown field(s) {', '.join(bad)}")
        return cls(**dict(d))


def read_mixes(path, root=None, check_files: bool = True) -> dict[str, Mix]:
    """Read and validate a mix table (CSV, one row per mix; see :data:`REQUIRED_COLUMNS`,
    :data:`OPTIONAL_COLUMNS`).  Sieve paths are taken relative to ``root`` (default: the current
    folder) unless absolute, and returned resolved.

    Rules (each refused with :class:`MixTableError` naming the file, the row (line number) and the
    column): every required column present, no unknown column; names unique and made of letters,
    digits, ``_`` and ``-`` (they become folder names); contents numbers inside plausible ranges
    (cement 50–1200, water 50–400, aggregates 0–2500 kg/m³, air 0–20 %, specific gravities
    cement 2–3.5, aggregates 1.5–3.5); sieve tables that exist (``check_files``); at least one row.
    """
    import stageio

    path = Path(path)
    if not path.exists() and not path.is_symlink():
        raise MixTableError(f"{path}: mix table not found")
    try:
        text = stageio.read_text(path, max_bytes=1 << 20, what="mix table (CSV)")
    except stageio.YamlError as exc:
        raise MixTableError(str(exc)) from None
    if max((len(ln) for ln in text.splitlines()), default=0) > 10_000:
        raise MixTableError(f"{path}: a line longer than 10000 characters: not a mix table")
    rows = list(csv.DictReader(io.StringIO(text)))
    header = next(csv.reader(io.StringIO(text)), [])
    header = [h.strip() for h in header]
    for col in REQUIRED_COLUMNS:
        if col not in header:
            raise MixTableError(f"{path}: missing column {col!r} (have {header}; need {list(REQUIRED_COLUMNS)})")
    unknown = [h for h in header if h not in REQUIRED_COLUMNS and h not in OPTIONAL_COLUMNS]
    if unknown:
        raise MixTableError(f"{path}: unknown column(s) {unknown} (known: {list(REQUIRED_COLUMNS) + list(OPTIONAL_COLUMNS)})")
    if not rows:
        raise MixTableError(f"{path}: no mix rows")
    root = Path(root) if root is not None else Path.cwd()
    out: dict[str, Mix] = {}
    for i, raw in enumerate(rows):
        line = i + 2
        r = {(k or "").strip(): (v or "").strip() if isinstance(v, str) else v for k, v in raw.items()}
        if None in raw:
            raise MixTableError(f"{path}: line {line}: more fields than columns")
        name = r.get("name", "")
        where = f"{path}: line {line} (mix {name!r})"
        if not _NAME_RE.match(name):
            raise MixTableError(f"{path}: line {line}: column 'name': {name!r} must be letters, digits, '_' or '-' "
                                "(it names the result folder results/mix~NAME)")
        if name in out:
            raise MixTableError(f"{where}: column 'name': mix {name!r} listed twice")
        vals: dict = {"name": name}
        for col, (lo, hi) in _RANGES.items():
            s = r.get(col, "")
            if s == "" or s is None:
                if col in OPTIONAL_COLUMNS:
                    vals[col] = OPTIONAL_COLUMNS[col]
                    continue
                raise MixTableError(f"{where}: column {col!r} is empty")
            try:
                v = float(s)
            except ValueError:
                raise MixTableError(f"{where}: column {col!r}: {s!r} is not a number") from None
            if not (math.isfinite(v) and lo <= v <= hi):
                raise MixTableError(f"{where}: column {col!r}: {v:g} outside the plausible range {lo:g}..{hi:g}")
            vals[col] = v
        for col in ("fine_sieve", "coarse_sieve"):
            s = r.get(col, "")
            if not s:
                raise MixTableError(f"{where}: column {col!r} is empty (a sieve table CSV path)")
            p = Path(s) if os.path.isabs(s) else root / s
            if check_files and not p.is_file():
                raise MixTableError(f"{where}: column {col!r}: sieve table {p} not found")
            vals[col] = str(p)
        vals["notes"] = r.get("notes", "") or ""
        out[name] = Mix(**vals)
    return out


# ------------------------------------------------------------------------------ graded packings
#: mixes share a graded packing (and its calibration) when the mass distributions of their resolved
#: DEM sizes differ by less than this, in percentage points of the cumulative mass at any size: the
#: smallest single-operator standard deviation of a coarse-aggregate sieve analysis's percent passing
#: in ASTM C136/C136M-14 Table 2 (0.27-0.32 % at the ends of the curve) -- a difference a repeated
#: sieve analysis of the same aggregate would show is no different aggregate.
GRADING_TOL_PP = 0.3
MODELS = ("uniform", "graded")
def combined_gradation(mix: Mix):
    """The mix's combined gradation (``gradation.combine`` of its two sieve analyses in the
    proportions fine_kg_m3 : coarse_kg_m3), computed in memory from the sieve tables."""
    import gradation
    from gradation.combine import combine

    try:
        fine = gradation.analyze(mix.fine_sieve)
        coarse = gradation.analyze(mix.coarse_sieve)
    except ValueError as exc:
        raise MixTableError(f"mix {mix.name!r}: {exc}") from None
    return combine([fine, coarse], [mix.fine_kg_m3, mix.coarse_kg_m3], name=f"{mix.name} combined")


def resolved_sizes(mix: Mix, dmin_mm: float = 4.75, scale: float = 1.0, sampling: str = "mass-log"):
    """The graded DEM size specification of ``mix`` (:func:`dem.geometry.sizes.graded_from_curve` of its
    combined gradation above ``dmin_mm``; finer material is matrix)."""
    from dem.geometry.sizes import graded_from_curve

    c = combined_gradation(mix)
    return graded_from_curve(c.sieve_mm, c.percent_passing, dmin_mm=dmin_mm, scale=scale, sampling=sampling,
                             source=f"mix {mix.name!r}")


def psd_difference_pp(a, b) -> float:
    """Largest difference (percentage points) between the cumulative mass distributions of two
    :class:`dem.geometry.sizes.GradedSizes`, over the union of their interval edges (exact for the
    piecewise distributions: between edges both are monotone in the same intervals)."""
    def cdf(g, d):
        e = np.asarray(g.edges, float)
        c = np.concatenate([[0.0], np.cumsum(g.mass_fractions)])
        return np.interp(np.log(d), np.log(e), c, left=0.0, right=1.0)

    d = np.unique(np.concatenate([a.edges, b.edges]))
    return float(100.0 * np.max(np.abs(cdf(a, d) - cdf(b, d))))


def grading_groups(mixes: Mapping[str, Mix], base: str, dmin_mm: float = 4.75, scale: float = 1.0,
                   tol_pp: float = GRADING_TOL_PP) -> dict[str, str]:
    """Which mixes share a graded packing: ``{mix: representative}``.  The base mix represents its
    own group; every other mix (in table order) joins the first representative whose resolved size
    distribution is within ``tol_pp`` (:func:`psd_difference_pp`) of its own, or represents a new
    group.  A w/c change that moves a little sand (the ACI 211.1 way) keeps the base packing; a
    different coarse aggregate gets its own."""
    if base not in mixes:
        raise MixTableError(f"grading groups: base mix {base!r} is not a mix ({', '.join(mixes)})")
    specs = {n: resolved_sizes(m, dmin_mm, scale) for n, m in mixes.items()}
    return _group(specs, base, tol_pp)


def grading_groups_of_curves(curves: Mapping[str, tuple], base: str, dmin_mm: float = 4.75,
                             scale: float = 1.0, tol_pp: float = GRADING_TOL_PP) -> dict[str, str]:
    """:func:`grading_groups` from the mixes' combined gradations already computed:
    ``curves = {mix: (sieve_mm, percent_passing)}`` (sieves descending, mm; percent 0-100), in
    table order, e.g. read from the mixes' combined gradation stage files."""
    from dem.geometry.sizes import graded_from_curve

    if base not in curves:
        raise MixTableError(f"grading groups: base mix {base!r} is not a mix ({', '.join(curves)})")
    specs = {n: graded_from_curve(np.asarray(s, float), np.asarray(p, float), dmin_mm=dmin_mm, scale=scale,
                                  sampling="mass-log", source=f"mix {n!r}")
             for n, (s, p) in curves.items()}
    return _group(specs, base, tol_pp)


def _group(specs, base, tol_pp):
    reps = [base]
    out = {base: base}
    for n in specs:
        if n == base:
            continue
        for r in reps:
            if psd_difference_pp(specs[n], specs[r]) < tol_pp:
                out[n] = r
                break
        else:
            reps.append(n)
            out[n] = n
    return out


def mix_volume(mix: Mix, tolerance: float = concrete.VOLUME_TOLERANCE) -> concrete.MixVolume:
    """Absolute volume of the mix's masses (ACI 211.1 absolute-volume method, see dem.model.concrete)."""
    return concrete.absolute_volume(mix.masses(), mix.specific_gravities(), mix.air_percent, tolerance)


def _material_yaml(path) -> dict:
    from dem.calibration import targets_from_yaml

    try:
        t = targets_from_yaml(path)
    except ValueError as exc:
        raise MixTableError(str(exc)) from None
    return dict(E=t.E, nu=t.nu, fc=t.fc, ft_split=t.ft_split)


def mix_targets_dict(mix: Mix, base: Mix, base_material: Mapping[str, float], depth_mm: float = 105.0,
                     anchor: str = "base", abrams_B: float = concrete.ABRAMS_B_TYPICAL, alpha_E: float = 1.0) -> dict:
    """Material targets of ``mix`` (see the module docstring).

    base_material : the base mix's measured values, SI (``E`` Pa, ``nu``, ``fc`` Pa, ``ft_split`` Pa),
        e.g. data/seed/material.yaml; its fc calibrates Abrams' A at the base mix's w/c.
    depth_mm : beam depth for MC2010's flexural size factor (reported fct,fl only).
    Returns a dict: ``targets`` (SI, the calibration's keys), ``base_targets`` (SI), ``mc2010`` and
    ``mc2010_base`` (absolute relation values, MPa/GPa/N/m), ``ratios``, ``volume``, ``wc``,
    ``abrams``, ``relations``, ``anchor``.
    """
    if anchor not in ANCHORS:
        raise MixTableError(f"anchor: expected one of {ANCHORS}, got {anchor!r}")
    for k in ("E", "nu", "fc", "ft_split"):
        if k not in base_material:
            raise MixTableError(f"base material: field {k!r} missing")
    fc_base_MPa = float(base_material["fc"]) / 1e6
    law = concrete.AbramsLaw.calibrate(fc_base_MPa, base.wc, B=abrams_B,
                                 source=f"A calibrated on the base mix {base.name!r}: fc = {fc_base_MPa:g} MPa at "
                                        f"w/c = {base.wc:.4f}, B = {abrams_B:g}")
    vol = mix_volume(mix)
    t = concrete.mix_targets(mix.cement_kg_m3, mix.water_kg_m3, law, depth_mm=depth_mm, alpha_E=alpha_E,
                       poisson=float(base_material["nu"]))
    tb = concrete.mix_targets(base.cement_kg_m3, base.water_kg_m3, law, depth_mm=depth_mm, alpha_E=alpha_E,
                        poisson=float(base_material["nu"]))
    ratios = dict(fc=t.fc_MPa / tb.fc_MPa, ft_split=t.ft_split_MPa / tb.ft_split_MPa, E=t.E_GPa / tb.E_GPa,
                  GF=t.GF_N_per_m / tb.GF_N_per_m, fct_fl=t.fct_fl_MPa / tb.fct_fl_MPa)
    base_t = {k: float(base_material[k]) for k in ("E", "nu", "fc", "ft_split")}
    if anchor == "base":
        targets = dict(E=base_t["E"] * ratios["E"], nu=base_t["nu"], fc=t.fc_MPa * 1e6,
                       ft_split=base_t["ft_split"] * ratios["ft_split"])
        how = ("anchored on the base mix: the base material's measured E and ft,split moved by the MC2010 "
               "ratios Eci(fcm)/Eci(fcm,base) and fctm(fcm)/fctm(fcm,base); fc by Abrams' law (A calibrated "
               "on the base mix)")
    else:
        targets = dict(E=t.E_GPa * 1e9, nu=t.poisson, fc=t.fc_MPa * 1e6, ft_split=t.ft_split_MPa * 1e6)
        base_t = dict(E=tb.E_GPa * 1e9, nu=tb.poisson, fc=tb.fc_MPa * 1e6, ft_split=tb.ft_split_MPa * 1e6)
        how = "absolute values of the relations (ft,split = fctm/alpha_sp, E = Eci)"
    mc = {k: v for k, v in t.to_dict().items() if k not in ("volume", "relations")}
    mcb = {k: v for k, v in tb.to_dict().items() if k not in ("volume", "relations")}
    return dict(mix=mix.name, wc=mix.wc, base_mix=base.name, base_wc=base.wc, anchor=anchor, anchor_note=how,
                targets=targets, base_targets=base_t, GF_N_per_m=t.GF_N_per_m, mc2010=mc, mc2010_base=mcb,
                ratios=ratios, volume=vol.to_dict(), volume_ok=bool(vol.ok), volume_note=vol.note,
                abrams=dict(A_MPa=law.A_MPa, B=law.B, source=law.source), relations=dict(t.relations),
                depth_mm=float(depth_mm))


def _J(o) -> str:
    import stageio

    return json.dumps(stageio._jsonable(o), sort_keys=True)


def run_targets_stage(out_h5, mix: Mix | Mapping, base: Mix | Mapping, material_yaml, depth_mm: float = 105.0,
                      anchor: str = "base", abrams_B: float = concrete.ABRAMS_B_TYPICAL, alpha_E: float = 1.0,
                      log=None) -> dict:
    """The ``mix_targets`` stage: write ``out_h5`` (attrs ``result`` JSON of :func:`mix_targets_dict`,
    ``targets`` JSON SI, ``volume_ok``) and return the dict.  A mix whose absolute volume is off
    1 m³ by more than ±2 % is flagged in ``volume_note`` (and the log), not refused: the seed's
    own base mix is such a mix (3,028 kg of ingredients, 1.23 m³)."""
    import stageio

    mix = mix if isinstance(mix, Mix) else Mix.from_dict(mix)
    base = base if isinstance(base, Mix) else Mix.from_dict(base)
    mat = _material_yaml(material_yaml)
    res = mix_targets_dict(mix, base, mat, depth_mm=depth_mm, anchor=anchor, abrams_B=abrams_B, alpha_E=alpha_E)
    if log and not res["volume_ok"]:
        log(f"mix {mix.name!r}: {res['volume_note']} (flagged; the targets depend on w/c only, used as given)")
    params = dict(mix=mix.proportions(), base=base.proportions(), depth_mm=float(depth_mm), anchor=anchor,
                  abrams_B=float(abrams_B), alpha_E=float(alpha_E))
    with stageio.write_stage(out_h5, STAGE_TARGETS, params=params, inputs=[str(material_yaml)]) as f:
        f.attrs["result"] = _J(res)
        f.attrs["targets"] = _J(res["targets"])
        f.attrs["volume_ok"] = bool(res["volume_ok"])
        f.attrs["mix"] = mix.name
    return res


def read_targets(path) -> dict:
    """Read a ``mix_targets`` stage file (the dict of :func:`mix_targets_dict`)."""
    import stageio

    with stageio.read_stage(path, STAGE_TARGETS) as f:
        return json.loads(f.attrs["result"])


def scaled_params(calibration: Mapping, targets: Mapping, fc_ratio: str = "keep"):
    """The calibrated parameters mapped to a mix's targets (no DEM run).

    calibration : :func:`dem.calibration.read_calibration`'s dict (``params``, ``achieved``, ``slopes``).
    targets : :func:`mix_targets_dict`'s dict (``targets`` and ``base_targets``, SI).
    Returns ``(CpmParams, info)``; info holds ``from`` (the calibration's achieved values), ``to``
    (what the scaled model reaches: exact for E, ν, ft,split and, with ``keep``, fc), the model's fc
    against the mix's fc target, and the model's fracture-energy ratio against MC2010's.
    """
    from dem.calibration import Targets, scale_params

    if fc_ratio not in FC_RATIO_MODES:
        raise MixTableError(f"fc_ratio: expected one of {FC_RATIO_MODES}, got {fc_ratio!r}")
    a = calibration["achieved"]
    frm = Targets(E=float(a["E"]), nu=float(a["nu"]), fc=float(a["fc"]), ft_split=float(a["ft_split"]))
    t, b = targets["targets"], targets["base_targets"]
    rE, rft = t["E"] / b["E"], t["ft_split"] / b["ft_split"]
    ft_to = frm.ft_split * rft
    if fc_ratio == "keep":
        fc_to = frm.fc * rft  # the model's fc/ft,split kept
    else:
        fc_to = frm.fc * (t["fc"] / b["fc"])  # the mix's change of fc followed (first order in the ratio)
    to = Targets(E=frm.E * rE, nu=frm.nu, fc=fc_to, ft_split=ft_to)
    p = scale_params(calibration["params"], frm, to, calibration.get("slopes"))
    gf_model = rft ** 2 / rE  # sigma_t * eps_f at fixed relDuctility and s
    info = {"from": frm.as_dict(), "to": to.as_dict(), "fc_ratio": fc_ratio,
            "fc_model_MPa": to.fc / 1e6, "fc_target_MPa": t["fc"] / 1e6,
            "fc_model_rel_error": to.fc / t["fc"] - 1.0,
            "E_ratio": rE, "ft_split_ratio": rft, "GF_ratio_model": gf_model,
            "GF_ratio_target": targets["ratios"]["GF"],
            "note": ("fc/ft,split of the calibrated model kept (the model cannot reach the target ratio; "
                     "see the calibration's note)") if fc_ratio == "keep" else
                    "fc/ft,split change of the mix applied through the calibration's slope (first order)"}
    return p, info


def run_params_stage(out_h5, targets_h5, calibration_h5, fc_ratio: str = "keep") -> dict:
    """The ``mix_params`` stage: attrs ``cpm_params`` (JSON of the CpmParams fields, SI: readable as
    ``material_h5`` by dem.experiments.flexure.run_stage), ``scaling`` (JSON info of :func:`scaled_params`)."""
    import stageio

    from dem.calibration import read_calibration

    tg = read_targets(targets_h5)
    try:
        cal = read_calibration(calibration_h5)
    except stageio.StageFileError as exc:
        raise MixTableError(str(exc)) from None
    p, info = scaled_params(cal, tg, fc_ratio)
    info["mix"] = tg["mix"]
    with stageio.write_stage(out_h5, STAGE_PARAMS, params=dict(fc_ratio=fc_ratio),
                             inputs=[str(targets_h5), str(calibration_h5)]) as f:
        f.attrs["cpm_params"] = _J(p.as_dict())
        f.attrs["base_cpm_params"] = _J(cal["params"].as_dict())
        f.attrs["scaling"] = _J(info)
        f.attrs["mix"] = tg["mix"]
    return dict(params=p, **info)


def read_params(path) -> dict:
    """Read a ``mix_params`` stage file: ``cpm_params``, ``base_cpm_params``, ``scaling``."""
    import stageio

    with stageio.read_stage(path, STAGE_PARAMS) as f:
        return {k: json.loads(f.attrs[k]) for k in ("cpm_params", "base_cpm_params", "scaling")}


# ---------------------------------------------------------------------------------- beams, sweep
def beam_stats(flexure_h5s: Iterable) -> dict:
    """Flexural strength over packing seeds: ``per_seed`` rows (file, R MPa, peak kN, valid, mode),
    ``n``, ``n_valid``, ``mean_MPa`` and ``sd_MPa`` (sample s.d., ddof 1; 0 for one run) over the
    valid runs (a flexural crack, ASTM C78 middle third), NaN when none is valid."""
    from dem.experiments.flexure import read_result

    rows = []
    for p in flexure_h5s:
        s = read_result(p)["summary"]
        rows.append(dict(file=str(p), R_MPa=float(s["flexural_strength_MPa"]), peak_kN=float(s["peak_load_N"]) / 1e3,
                         valid=bool(s["valid"]), mode=str(s.get("failure_mode")), wall_s=float(s.get("wall_s", 0.0))))
    v = np.array([r["R_MPa"] for r in rows if r["valid"]], float)
    mean = float(v.mean()) if v.size else float("nan")
    sd = float(v.std(ddof=1)) if v.size > 1 else (0.0 if v.size == 1 else float("nan"))
    return dict(per_seed=rows, n=len(rows), n_valid=int(v.size), mean_MPa=mean, sd_MPa=sd)


def _gradation_fm(path) -> float:
    import stageio

    a = stageio.stage_attrs(path, "gradation")
    v = a.get("fineness_modulus")
    return float(v) if v is not None else float("nan")


def _aggregates_key(*gradation_h5) -> str:
    """Which sieve tables a mix's aggregates come from: the SHA-256 of the CSV inputs of its
    per-aggregate gradation stage files (equal keys: the same aggregates, whatever the proportions)."""
    import stageio

    shas = []
    for p in gradation_h5:
        if p:
            h = stageio.stage_attrs(p, "gradation").get("input_hashes", {})
            shas += [v for k, v in sorted(h.items()) if str(k).endswith(".csv")]
    return ",".join(shas)


def sweep_rows(entries: Iterable[Mapping], base: str) -> list[dict]:
    """One row per mix from ``entries`` = [{name, targets (h5), params (h5), beams [h5...],
    gradation (combined h5), fine, coarse (the aggregates' h5)}...]; ``base`` names the base mix
    (its mean R anchors the similarity expectation R_base·ft,split/ft,split,base)."""
    rows = []
    for e in entries:
        tg = read_targets(e["targets"])
        sc = read_params(e["params"])["scaling"]
        st = beam_stats(e["beams"])
        row = dict(mix=e["name"], wc=tg["wc"], fm_combined=_gradation_fm(e["gradation"]),
                   fm_fine=_gradation_fm(e["fine"]) if e.get("fine") else float("nan"),
                   fc_target_MPa=tg["targets"]["fc"] / 1e6, fc_model_MPa=sc["fc_model_MPa"],
                   ft_split_MPa=tg["targets"]["ft_split"] / 1e6, E_GPa=tg["targets"]["E"] / 1e9,
                   GF_N_per_m=tg["GF_N_per_m"], GF_ratio_target=sc["GF_ratio_target"],
                   GF_ratio_model=sc["GF_ratio_model"], ft_ratio=sc["ft_split_ratio"],
                   fct_fl_mc2010_MPa=tg["mc2010"]["fct_fl_MPa"] * (tg["targets"]["ft_split"] / 1e6)
                   / tg["mc2010"]["ft_split_MPa"],
                   volume_m3=tg["volume"]["total_m3"], volume_ok=tg["volume_ok"],
                   R_mean_MPa=st["mean_MPa"], R_sd_MPa=st["sd_MPa"], n=st["n"], n_valid=st["n_valid"],
                   R_seeds_MPa=[r["R_MPa"] for r in st["per_seed"]],
                   modes=sorted({r["mode"] for r in st["per_seed"]}),
                   aggregates=_aggregates_key(e.get("fine"), e.get("coarse")),
                   model=str(e.get("model", "")), grading=str(e.get("grading", "")))
        rows.append(row)
    names = [r["mix"] for r in rows]
    if base not in names:
        raise MixTableError(f"sweep: base mix {base!r} is not among the mixes {names}")
    rb = rows[names.index(base)]
    for r in rows:
        r["R_similarity_MPa"] = rb["R_mean_MPa"] * r["ft_ratio"] / rb["ft_ratio"]
        r["R_vs_similarity"] = r["R_mean_MPa"] / r["R_similarity_MPa"] - 1.0 if r["R_similarity_MPa"] else float("nan")
        r["R_change_vs_base"] = r["R_mean_MPa"] / rb["R_mean_MPa"] - 1.0
        r["same_aggregates_as_base"] = bool(r["aggregates"] == rb["aggregates"])
        r["same_wc_as_base"] = bool(abs(r["wc"] - rb["wc"]) < 1e-9)
    return rows


_CSV_COLS = ["mix", "model", "grading", "wc", "fm_fine", "fm_combined", "fc_target_MPa", "fc_model_MPa", "ft_split_MPa", "E_GPa",
             "GF_N_per_m", "GF_ratio_target", "GF_ratio_model", "volume_m3", "volume_ok", "n", "n_valid",
             "R_mean_MPa", "R_sd_MPa", "R_similarity_MPa", "R_vs_similarity", "R_change_vs_base",
             "fct_fl_mc2010_MPa", "modes", "R_seeds_MPa"]


def _fmt(v, nd=3):
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        return "—" if not math.isfinite(v) else f"{v:.{nd}f}"
    if isinstance(v, list):
        return " ".join(_fmt(x, nd) for x in v)
    return str(v)


def sweep_markdown(rows: list[dict], base: str) -> str:
    """The sweep as a markdown table (strength mean ± s.d. over valid seeds)."""
    model = rows[0].get("model", "") if rows else ""
    out = [f"# Mix what-ifs: flexural strength (ASTM C78) of the base specimen's beam, base mix `{base}`"
           + (f", packing model `{model}`" if model else ""), "",
           "| mix | grading | w/c | FM fine | FM combined | fc target MPa | fc model MPa | ft,split MPa | E GPa | GF N/m | "
           "abs. volume m³ | R DEM MPa (mean ± s.d., valid/n) | R similarity MPa | DEM vs similarity | change vs base |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        vol = f"{r['volume_m3']:.3f}" + ("" if r["volume_ok"] else " (flagged)")
        out.append(f"| {r['mix']} | {r.get('grading') or '—'} | {r['wc']:.3f} | {_fmt(r['fm_fine'], 2)} | {_fmt(r['fm_combined'], 2)} | "
                   f"{r['fc_target_MPa']:.2f} | {r['fc_model_MPa']:.2f} | {r['ft_split_MPa']:.3f} | {r['E_GPa']:.2f} | "
                   f"{r['GF_N_per_m']:.1f} | {vol} | {_fmt(r['R_mean_MPa'], 3)} ± {_fmt(r['R_sd_MPa'], 3)} "
                   f"({r['n_valid']}/{r['n']}) | {_fmt(r['R_similarity_MPa'], 3)} | "
                   f"{100 * r['R_vs_similarity']:+.2f} % | {100 * r['R_change_vs_base']:+.2f} % |")
    out += ["", "R DEM: valid runs only (a flexural crack in the middle third); R similarity = R_base · "
            "ft,split/ft,split,base, what the CPM model's stress scaling predicts; fc model: the fc the scaled "
            "model has (the calibrated fc/ft,split ratio kept). A mix whose absolute volume is off 1 m³ by more "
            "than 2 % is flagged, not refused. grading: the mix whose graded packing and calibration the row uses "
            "(graded model: mixes whose resolved size distributions agree within "
            f"{GRADING_TOL_PP:g} percentage points share one); the similarity expectation holds within one grading only."]
    return "\n".join(out) + "\n"


def _plot(rows: list[dict], out_png) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import stageio

    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.0))
    for ax, key, xlabel, sel in ((axes[0], "wc", "w/c (by mass)", "same_aggregates_as_base"),
                                 (axes[1], "fm_combined", "fineness modulus of the combined aggregate", "same_wc_as_base")):
        rs = sorted([r for r in rows if r[sel]], key=lambda r: r[key])
        x = np.array([r[key] for r in rs], float)
        m = np.array([r["R_mean_MPa"] for r in rs], float)
        s = np.array([r["R_sd_MPa"] for r in rs], float)
        if len(rs) > 1:
            ax.fill_between(x, m - s, m + s, color="tab:blue", alpha=0.25, label="DEM ± 1 s.d. (packing seeds)")
        ax.errorbar(x, m, yerr=s, fmt="o-", color="tab:blue", capsize=4, label="DEM mean")
        ax.plot(x, [r["R_similarity_MPa"] for r in rs], "k--", lw=1, label="similarity R_base·ft/ft_base")
        for r in rs:
            ax.annotate(r["mix"], (r[key], r["R_mean_MPa"]), textcoords="offset points", xytext=(4, 6), fontsize=8)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("flexural strength R (MPa)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title("against w/c (mixes of the base aggregates)", fontsize=9)
    axes[1].set_title("against the gradation (mixes of the base w/c)", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    stageio.atomic_write_bytes(out_png, buf.getvalue())


def run_sweep_stage(out_h5, entries: list[Mapping], base: str, out_csv=None, out_md=None, out_png=None) -> list[dict]:
    """The ``mix_sweep`` stage: :func:`sweep_rows`, written as ``out_h5`` (attr ``rows`` JSON,
    ``base``), a CSV, a markdown table and a PNG (R against w/c and against the combined FM)."""
    import stageio

    entries = list(entries)
    rows = sweep_rows(entries, base)
    inputs = [str(p) for e in entries for p in [e["targets"], e["params"], *e["beams"]]]
    with stageio.write_stage(out_h5, STAGE_SWEEP, params=dict(base=base, mixes=[e["name"] for e in entries]),
                             inputs=inputs) as f:
        f.attrs["rows"] = _J(rows)
        f.attrs["base"] = base
        f.attrs["markdown"] = sweep_markdown(rows, base)
    if out_csv:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(_CSV_COLS)
        for r in rows:
            w.writerow([(" ".join(f"{x:.4f}" for x in r[c]) if isinstance(r[c], list) and c == "R_seeds_MPa"
                         else ";".join(r[c]) if isinstance(r[c], list) else
                         (f"{r[c]:.6g}" if isinstance(r[c], float) else r[c])) for c in _CSV_COLS])
        stageio.atomic_write_bytes(out_csv, buf.getvalue().encode())
    if out_md:
        stageio.atomic_write_bytes(out_md, sweep_markdown(rows, base).encode())
    if out_png:
        _plot(rows, out_png)
    return rows


def read_sweep(path) -> dict:
    """Read a ``mix_sweep`` stage file: ``rows``, ``base``, ``markdown``."""
    import stageio

    with stageio.read_stage(path, STAGE_SWEEP) as f:
        return dict(rows=json.loads(f.attrs["rows"]), base=str(f.attrs["base"]), markdown=str(f.attrs["markdown"]))
