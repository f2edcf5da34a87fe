"""Fitting the CPM strength parameters on beam tests — the paper's way, clearly labelled a fit.

The calibrated model (:mod:`dem.calibration`, material tests only) predicts the beams.  This
module makes the two other modes the report needs:

* **fitted**: rescale the strength parameters so that the model reproduces the beams it is then
  run on (what the seed paper did; it shows the model *can* match, not that it predicts);
* **leave-one-out**: fit on some beams, then simulate the others (an honest check of a beam
  calibration).

It uses the model's structure instead of new searches: at fixed E, kT/kN, tanφ and relDuctility,
every stress of the CPM model scales with ε0 when σT scales with it (all strengths ∝ E·ε0;
checked by tests of :mod:`dem.calibration`), and the flexure test's default speed scales with ε0
too, so the test stays equally quasi-static.  One factor s = mean over the fitted beams of
R_experiment / R_predicted multiplies ε0 and σT; the refit is then verified by re-simulation.
"""
from __future__ import annotations

import json
from dataclasses import fields

import numpy as np
import pandas as pd

__all__ = ["BeamFitError", "strength_factor", "fit_stage"]


class BeamFitError(ValueError):
    """Bad input to the beam fit (names the file or beam)."""


def _experimental_R(experiments_csv) -> dict[str, float]:
    from dem.lab.audit import recomputed_flexure_table

    df = pd.read_csv(experiments_csv)
    t = recomputed_flexure_table(df)
    return {str(c): float(r) for c, r in zip(t["code"], t["flexural_strength_recomputed_MPa"])}


def _predicted_R(paths) -> list[float]:
    from dem.experiments.flexure import read_result

    out = []
    for p in paths:
        s = read_result(p)["summary"]
        if s["valid"]:
            out.append(float(s["flexural_strength_MPa"]))
    return out


def strength_factor(runs: dict[str, list[str]], experiments_csv, fit_on: list[str]) -> dict:
    """s = mean over ``fit_on`` beams of R_experiment (recomputed from load and dimensions) over the
    mean R of that beam's valid predicted runs.  ``runs``: beam code -> flexure stage files."""
    R_exp = _experimental_R(experiments_csv)
    per = {}
    for code in fit_on:
        if code not in R_exp:
            raise BeamFitError(f"{experiments_csv}: no beam {code!r} (have {', '.join(R_exp)})")
        pred = _predicted_R(runs.get(code, []))
        if not pred:
            raise BeamFitError(f"beam {code}: no valid (flexural) predicted run to fit on")
        per[code] = dict(R_experiment_MPa=R_exp[code], R_predicted_MPa=float(np.mean(pred)), n_runs=len(pred),
                         ratio=R_exp[code] / float(np.mean(pred)))
    s = float(np.mean([v["ratio"] for v in per.values()]))
    return dict(factor=s, per_beam=per)


def fit_stage(calibration_h5, runs: dict[str, list[str]], experiments_csv, fit_on: list[str], out_h5) -> dict:
    """Write a ``calibration`` stage file whose ``cpm_params`` are the calibrated ones with ε0 and σT
    multiplied by :func:`strength_factor`; attrs ``mode = "fitted on beams"`` and ``fitted_on``."""
    import stageio
    from dem.model.cpm import CpmParams

    with stageio.read_stage(calibration_h5, "calibration") as f:
        base = json.loads(f.attrs["cpm_params"])
    known = {f.name for f in fields(CpmParams)}
    base = {k: v for k, v in base.items() if k in known}
    fit = strength_factor(runs, experiments_csv, list(fit_on))
    new = dict(base, eps0=base["eps0"] * fit["factor"], sigma_t=base["sigma_t"] * fit["factor"])
    CpmParams(**new)  # validates
    inputs = [calibration_h5, experiments_csv] + [p for c in fit_on for p in runs.get(c, [])]
    with stageio.write_stage(out_h5, "calibration", params=dict(fit_on=list(fit_on)), inputs=inputs) as f:
        f.attrs["cpm_params"] = json.dumps(new)
        f.attrs["mode"] = "fitted on beams " + ", ".join(fit_on) + " (a fit, not a prediction)"
        f.attrs["fitted_on"] = json.dumps(list(fit_on))
        f.attrs["strength_factor"] = fit["factor"]
        f.attrs["per_beam"] = json.dumps(fit["per_beam"])
        f.attrs["base_calibration"] = str(calibration_h5)
    return dict(params=new, **fit)


def leave_one_out_markdown(experiments_csv, loo_runs: dict[str, dict[str, list[str]]]) -> str:
    """Table of leave-one-out results: ``loo_runs[code][fit_on_label] = [flexure files]`` for beams
    simulated with parameters fitted on other beams."""
    R_exp = _experimental_R(experiments_csv)
    lines = ["| beam | fitted on | R experiment (recomputed) [MPa] | DEM [MPa] (mean ± s.d., n) | error [%] |",
             "|---|---|---|---|---|"]
    for code in sorted(loo_runs):
        for label, paths in sorted(loo_runs[code].items()):
            r = _predicted_R(paths)
            if not r:
                lines.append(f"| {code} | {label} | {R_exp.get(code, float('nan')):.2f} | no valid run | — |")
                continue
            m, sd = float(np.mean(r)), float(np.std(r, ddof=1)) if len(r) > 1 else 0.0
            err = 100.0 * (m - R_exp[code]) / R_exp[code]
            lines.append(f"| {code} | {label} | {R_exp[code]:.2f} | {m:.2f} ± {sd:.2f} (n = {len(r)}) | {err:+.1f} |")
    return "\n".join(lines) + "\n"
