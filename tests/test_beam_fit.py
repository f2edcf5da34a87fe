"""Fitting strength on beams: the factor, the stage file, and the scaling law it relies on."""
import json

import numpy as np
import pytest

import stageio
from dem.calibration import beam_fit
from dem.experiments import flexure
from dem.model.cpm import CpmParams
from dem.geometry.packing import Box, pack, size_spec, write_packing

CFG = dict(span_mm=180, support_diameter_mm=20, nose_diameter_mm=20, max_crosshead_mm=0.3)


def test_fit_factor_and_refit_by_resimulation(tmp_path):
    box = Box(0.24, 0.06, 0.06)
    pk = tmp_path / "pk.h5"
    write_packing(pk, pack(box, size_spec({"radius_mm": 5.0}), seed=2))
    cal = tmp_path / "cal.h5"
    with stageio.write_stage(cal, "calibration") as f:
        f.attrs["cpm_params"] = json.dumps(CpmParams().as_dict())
    run = tmp_path / "S1" / "uniform_seed1.h5"
    r0 = flexure.run_stage(pk, run, config=CFG, material_h5=cal)
    R0 = r0.strength.strength_Pa / 1e6
    # an "experiment" 20 % stronger than the model: P = 1.2 R0 b d^2 / L (third-point, C78)
    P = 1.2 * R0 * 1e6 * 0.06 * 0.06 ** 2 / 0.18
    csv = tmp_path / "beams.csv"
    csv.write_text("code,height_mm,width_mm,length_mm,span_mm,mass_kg,load_N,flexural_strength_MPa,"
                   f"dem_flexural_strength_MPa\nS1,60,60,240,180,,{P},,\n")
    out = tmp_path / "fit.h5"
    res = beam_fit.fit_stage(cal, {"S1": [str(run)]}, csv, ["S1"], out)
    assert res["factor"] == pytest.approx(1.2, rel=1e-9)
    a = stageio.stage_attrs(out, "calibration")
    p = json.loads(a["cpm_params"])
    assert p["eps0"] == pytest.approx(1.2e-4) and p["sigma_t"] == pytest.approx(1.2 * 3.5e6)
    assert p["young"] == CpmParams().young and "a fit, not a prediction" in a["mode"]
    # the scaling law the fit relies on: strengths scale with eps0 (sigma_t with it), re-simulated
    r1 = flexure.run_stage(pk, tmp_path / "S1" / "fit.h5", config=CFG, material_h5=out)
    assert r1.strength.strength_Pa / 1e6 == pytest.approx(1.2 * R0, rel=0.05)


def test_fit_refuses_unknown_beam_and_missing_runs(tmp_path):
    csv = tmp_path / "beams.csv"
    csv.write_text("code,height_mm,width_mm,length_mm,span_mm,mass_kg,load_N,flexural_strength_MPa,"
                   "dem_flexural_strength_MPa\nS1,60,60,240,180,,1000,,\n")
    with pytest.raises(beam_fit.BeamFitError, match="no beam 'X9'"):
        beam_fit.strength_factor({}, csv, ["X9"])
    with pytest.raises(beam_fit.BeamFitError, match="beam S1: no valid"):
        beam_fit.strength_factor({"S1": []}, csv, ["S1"])
