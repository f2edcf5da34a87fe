"""The gradation stage: analysis -> HDF5 stage file (via stageio), and its reader.

Layout of a gradation stage file (stage name "gradation"):

datasets (float64, one value per sieve, descending, pan excluded)
    ``sieve_mm``, ``retained_g``, ``percent_retained``, ``cumulative_retained``,
    ``percent_passing`` (percent 0-100 of the basis mass)
    combined files also: ``component_passing`` (n_components, n_sieves), ``masses_kg_m3``,
    ``mass_fractions``; there ``retained_g`` and ``pan_g`` are g per m³ of concrete.
root attributes
    ``kind`` ("fine" | "coarse" | "combined"), ``name``, ``fineness_modulus`` (nan if refused),
    ``max_size_mm``, ``nominal_max_size_mm`` (nan if undetermined), ``pan_g``, ``pan_percent``,
    ``mass_loss_percent``, ``original_mass_g`` (nan if none), ``sieved_mass_g``,
    ``basis_mass_g``, ``basis``, ``zone`` ("" if none), ``components`` (JSON list, combined),
    ``summary`` (JSON text of the CLI's ``--json`` dict), and stageio's provenance attributes.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Sequence

import numpy as np

import stageio

from .combine import CombinedGradation, combine
from .sieve import GradationResult, analyze, _meta_path

__all__ = ["STAGE", "write_result", "read_stage", "run_stage", "run_combined_stage"]

STAGE = "gradation"
_DATASETS = ("sieve_mm", "retained_g", "percent_retained", "cumulative_retained", "percent_passing")


def _nan(x):
    return float("nan") if x is None else float(x)


def _none(x):
    x = float(x)
    return None if math.isnan(x) else x


def write_result(res: GradationResult, out_h5: str | os.PathLike, params: dict,
                 inputs: Sequence[str | os.PathLike]) -> None:
    """Write ``res`` atomically as a gradation stage file (layout in the module docstring)."""
    summary = res.summary()
    with stageio.write_stage(out_h5, STAGE, params=params, inputs=list(inputs)) as f:
        for k in _DATASETS:
            f.create_dataset(k, data=np.asarray(getattr(res, k), dtype="f8"))
        a = f.attrs
        a["kind"] = res.kind
        a["name"] = res.name
        a["fineness_modulus"] = _nan(res.fineness_modulus)
        a["max_size_mm"] = _nan(res.max_size_mm)
        a["nominal_max_size_mm"] = _nan(res.nominal_max_size_mm)
        a["pan_g"] = float(res.pan_g)
        a["pan_percent"] = float(res.pan_percent)
        a["mass_loss_percent"] = _nan(res.mass_loss_percent)
        a["original_mass_g"] = _nan(res.original_mass_g)
        a["sieved_mass_g"] = float(res.sieved_mass_g)
        a["basis_mass_g"] = float(res.basis_mass_g)
        a["basis"] = res.basis
        a["zone"] = res.zone or ""
        a["summary"] = json.dumps(summary, sort_keys=True)
        if isinstance(res, CombinedGradation):
            f.create_dataset("component_passing", data=np.asarray(res.component_passing, "f8"))
            f.create_dataset("masses_kg_m3", data=np.asarray(res.masses_kg_m3, "f8"))
            f.create_dataset("mass_fractions", data=np.asarray(res.weights, "f8"))
            a["components"] = json.dumps(list(res.components))


def read_stage(path: str | os.PathLike) -> GradationResult:
    """Read a gradation stage file back into a GradationResult (CombinedGradation for
    kind "combined"); raises stageio.StageFileError for a wrong or incompatible file."""
    with stageio.read_stage(path, stage=STAGE) as f:
        try:
            res = _read_open(f)
        except KeyError as exc:
            raise stageio.StageFileError(f"{path}: gradation stage file lacks {exc}") from None
        except (TypeError, ValueError, AttributeError, OSError) as exc:
            raise stageio.StageFileError(f"{path}: gradation stage file with a wrongly typed or corrupted "
                                         f"entry ({' '.join(str(exc).split())})") from None
    _check_values(res, path)
    return res


def _check_values(res: GradationResult, path) -> None:
    """Refuse a gradation stage file whose curve is not one a sieve analysis gives."""
    s = np.asarray(res.sieve_mm, float)
    p = np.asarray(res.percent_passing, float)
    for name in _DATASETS:
        a = np.asarray(getattr(res, name), float)
        if a.ndim != 1 or a.shape != s.shape or s.size == 0:
            raise stageio.StageFileError(f"{path}: dataset '{name}' must be one value per sieve "
                                         f"({s.size} sieves), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise stageio.StageFileError(f"{path}: dataset '{name}' holds a NaN or infinite value")
    if np.any(s <= 0) or np.any(np.diff(s) >= 0):
        raise stageio.StageFileError(f"{path}: dataset 'sieve_mm' must be positive sizes in decreasing order")
    if np.any(p < -1e-9) or np.any(p > 100 + 1e-9) or np.any(np.diff(p) > 1e-9):
        raise stageio.StageFileError(f"{path}: dataset 'percent_passing' must be 0-100 %, not increasing "
                                     f"towards the finer sieves")
    if not math.isfinite(res.pan_g) or not math.isfinite(res.basis_mass_g) or res.basis_mass_g <= 0:
        raise stageio.StageFileError(f"{path}: attributes 'pan_g'/'basis_mass_g' must be finite, the basis positive")


def _read_open(f) -> GradationResult:
    d = {k: f[k][...].astype(float) for k in _DATASETS}
    a = f.attrs
    summ = json.loads(a["summary"])
    kw = dict(
        name=str(a["name"]), kind=str(a["kind"]), **d,
        pan_g=float(a["pan_g"]), pan_percent=float(a["pan_percent"]),
        fineness_modulus=_none(a["fineness_modulus"]), max_size_mm=_none(a["max_size_mm"]),
        nominal_max_size_mm=_none(a["nominal_max_size_mm"]), source=summ.get("source"),
        original_mass_g=_none(a["original_mass_g"]), sieved_mass_g=float(a["sieved_mass_g"]),
        basis=str(a["basis"]), basis_mass_g=float(a["basis_mass_g"]),
        mass_loss_percent=_none(a["mass_loss_percent"]),
        mass_loss_accepted=bool(summ.get("mass_loss_accepted", False)),
        fm_missing_sieves=list(summ.get("fm_missing_sieves", [])), fm_method=summ.get("fm_method"),
        zone=(str(a["zone"]) or None), is383=summ.get("is383"), c33=summ.get("c33"),
        warnings=list(summ.get("warnings", [])), params=json.loads(a["params"]))
    if kw["kind"] == "combined":
        return CombinedGradation(
            **kw, components=json.loads(a["components"]),
            masses_kg_m3=f["masses_kg_m3"][...].astype(float),
            weights=f["mass_fractions"][...].astype(float),
            component_passing=f["component_passing"][...].astype(float))
    return GradationResult(**kw)


def run_stage(csv_path: str | os.PathLike, out_h5: str | os.PathLike | None,
              plot_png: str | os.PathLike | None = None, **params) -> GradationResult:
    """Analyse ``csv_path`` (keyword ``params`` as for :func:`gradation.analyze`) and write the
    stage file ``out_h5`` (inputs hashed: the CSV and its companion YAML if present; None:
    no file) and, when ``plot_png`` is given, the gradation plot.  Nothing is written when
    the analysis raises."""
    res = analyze(csv_path, **params)
    meta = _meta_path(Path(csv_path))
    if out_h5 is not None:
        write_result(res, out_h5, params=res.params,
                     inputs=[csv_path] + ([meta] if meta.exists() else []))
    if plot_png is not None:
        from .plot import plot_curve

        plot_curve(res, plot_png)
    return res


def run_combined_stage(h5_paths: Sequence[str | os.PathLike], masses_kg_m3: Sequence[float],
                       out_h5: str | os.PathLike | None, plot_png: str | os.PathLike | None = None,
                       name: str = "combined") -> CombinedGradation:
    """Combine the gradation stage files ``h5_paths`` in the proportions ``masses_kg_m3``
    (kg per m³ of concrete) into the stage file ``out_h5`` (None: no file) and the plot
    ``plot_png`` (if given)."""
    results = [read_stage(p) for p in h5_paths]
    comb = combine(results, masses_kg_m3, name=name)
    if out_h5 is not None:
        write_result(comb, out_h5, params=comb.params, inputs=list(h5_paths))
    if plot_png is not None:
        from .plot import plot_curve

        plot_curve(comb, plot_png)
    return comb
