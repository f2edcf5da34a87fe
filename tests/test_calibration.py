"""Calibration (dem.calibration): a tiny specimen reaches known targets within a loose tolerance in
few runs; scale_params follows the exact scaling laws; stage file and bad-input behaviour."""
import json
from dataclasses import replace

import h5py
import pytest

from dem import calibration
from dem.experiments import material_tests
from dem.model.cpm import CpmParams


@pytest.fixture(scope="module")
def tiny():
    pr = material_tests.specimen("compression", {"diameter_mm": 5.0}, seed=3, dims=(0.03, 0.03, 0.06))
    dk = material_tests.specimen("split", {"diameter_mm": 5.0}, seed=3, dims=(0.04, 0.02), solid_fraction=0.55)
    return (pr.positions, pr.radii), (dk.positions, dk.radii)


def _measure(tiny, p):
    c = calibration.Calibrator(*tiny)
    e = c.elastic(p)
    k = c.compression(p)
    s = c.split(p)
    return calibration.Targets(E=e.E, nu=e.nu, fc=k.peak_stress, ft_split=s.ft_split)


def test_calibration_recovers_targets_of_a_known_material(tiny):
    base = CpmParams()
    truth = CpmParams(young=20e9, ktkn=0.26, eps0=1.3e-4, sigma_t=base.sigma_t / (base.young * base.eps0) * 20e9 * 1.3e-4)
    t = _measure(tiny, truth)  # independent: targets made by the DEM with known parameters
    cal = calibration.Calibrator(*tiny)
    res = calibration.calibrate(cal, t, base, tol=0.03)
    assert res["runs"] <= 16
    for k in ("E", "nu", "fc", "ft_split"):
        assert abs(res["rel_error"][k]) <= 0.03, (k, res["rel_error"])
    assert res["converged"]
    # E and nu pin young and ktkn: they come back close to the truth
    assert res["params"].ktkn == pytest.approx(truth.ktkn, rel=0.08)
    assert res["params"].young == pytest.approx(truth.young, rel=0.05)


def test_scale_params_exact_laws(tiny):
    p = CpmParams(young=25e9, ktkn=0.22, eps0=1.1e-4, sigma_t=3.1e6)
    f = calibration.Targets(E=30e9, nu=0.2, fc=25e6, ft_split=2.9e6)
    assert calibration.scale_params(p, f, f) == p
    t = calibration.Targets(E=36e9, nu=0.2, fc=30e6, ft_split=3.48e6)  # E x1.2, strengths x1.2
    q = calibration.scale_params(p, f, t)
    assert q.young == pytest.approx(1.2 * p.young)
    assert q.eps0 == pytest.approx(p.eps0)
    assert q.sigma_t == pytest.approx(1.2 * p.sigma_t)
    # the DEM agrees: strengths scale by 1.2 (split run on the tiny disc)
    a = material_tests.splitting_test(*tiny[1], p)
    b = material_tests.splitting_test(*tiny[1], q)
    assert b.ft_split / a.ft_split == pytest.approx(1.2, rel=2e-3)
    with pytest.raises(calibration.CalibrationError, match="slopes"):
        calibration.scale_params(p, f, replace(t, nu=0.25))
    q2 = calibration.scale_params(p, f, replace(t, nu=0.19), slopes={"dnu_dktkn": -0.25})
    assert q2.ktkn == pytest.approx(0.22 + 0.04)


def test_targets_yaml_and_errors(tmp_path):
    t = calibration.targets_from_yaml("data/seed/material.yaml")
    assert t == calibration.Targets(E=30e9, nu=0.2, fc=25.13e6, ft_split=2.86e6)
    bad = tmp_path / "m.yaml"
    bad.write_text("E_GPa: 30\npoisson: 0.2\nfc_MPa: 25\n")
    with pytest.raises(calibration.CalibrationError, match="ft_split_MPa"):
        calibration.targets_from_yaml(bad)
    bad.write_text("E_GPa: 30\npoisson: 0.7\nfc_MPa: 25\nft_split_MPa: 3\n")
    with pytest.raises(calibration.CalibrationError, match="nu"):
        calibration.targets_from_yaml(bad)


def test_stage_file_readable_by_flexure(tmp_path):
    p = CpmParams(young=21e9, ktkn=0.22)
    res = dict(params=p, achieved=dict(E=1.0, nu=0.2, fc=2.0, ft_split=3.0), rel_error=dict(E=0.0),
               converged=True, runs=7, slopes={"lever": "tan_phi"}, history=[], curves={})
    out = tmp_path / "cal.h5"
    calibration.write_calibration(out, res, calibration.Targets(), {"runs": 3, "per_seed": [{"seed": 2}]}, {"seeds": [1, 2]})
    with h5py.File(out) as f:
        assert CpmParams(**json.loads(f.attrs["cpm_params"])) == p  # what the flexure stage does
    d = calibration.read_calibration(out)
    assert d["params"] == p and d["runs"] == 7 and d["runs_uncertainty"] == 3


def test_cli_calibrate_bad_input(tmp_path, capsys):
    from dem.cli.material import build_parser

    ap = build_parser()
    out = tmp_path / "c.h5"
    bad = tmp_path / "m.yaml"
    bad.write_text("E_GPa: thirty\npoisson: 0.2\nfc_MPa: 25\nft_split_MPa: 3\n")
    for argv in (["calibrate", "--targets", str(tmp_path / "none.yaml"), "--out", str(out)],
                 ["calibrate", "--targets", str(bad), "--out", str(out)],
                 ["calibrate", "--targets", "data/seed/material.yaml", "--seeds", "1", "1", "--out", str(out)],
                 ["calibrate", "--targets", "data/seed/material.yaml", "--out", str(tmp_path / "c.txt")],
                 ["calibrate", "--targets", "data/seed/material.yaml", "--out", str(out),
                  "--gradation", str(tmp_path / "none.h5")],
                 ["calibrate", "--targets", "data/seed/material.yaml", "--out", str(out),
                  "--transfer-from", str(tmp_path / "none.h5")],
                 ["calibrate", "--targets", "data/seed/material.yaml", "--out", str(out), "--dmin-mm", "-1"]):
        a = ap.parse_args(argv)
        assert a.func(a) == 2
        err = capsys.readouterr().err
        assert "error" in err
        assert not out.exists()


def test_scale_params_refuses_a_ratio_the_lever_cannot_reach_and_keeps_it_on_request():
    p = CpmParams(young=25e9, ktkn=0.22, eps0=1.1e-4, sigma_t=3.1e6)
    f = calibration.Targets(E=30e9, nu=0.2, fc=25e6, ft_split=2.9e6)
    t = calibration.Targets(E=30e9, nu=0.2, fc=30e6, ft_split=2.9e6)  # fc/ft up by 20 %
    weak = {"lever": "tan_phi", "dlnR_dlntanphi": 0.05}
    with pytest.raises(calibration.CalibrationError, match="out of the model's reach"):
        calibration.scale_params(p, f, t, slopes=weak)
    q = calibration.scale_params(p, f, t, slopes=weak, ratio="keep")
    assert q == p  # same E and ft_split: nothing to change when the ratio is kept
    strong = {"lever": "tan_phi", "dlnR_dlntanphi": 2.0}
    q = calibration.scale_params(p, f, t, slopes=strong)
    assert q.tan_phi == pytest.approx(p.tan_phi * 1.2 ** 0.5)


def test_calibrator_platens_and_end_restraint_raises_compressive_strength(tiny):
    with pytest.raises(calibration.CalibrationError, match="platens"):
        calibration.Calibrator(*tiny, platens="glued")
    p = CpmParams()
    free = calibration.Calibrator(*tiny, platens="free").compression(p)
    fixed = calibration.Calibrator(*tiny, platens="fixed").compression(p)
    assert free.platen_restraint == "free" and fixed.platen_restraint == "fixed"
    # end friction confines the specimen ends: a restrained specimen is stronger (Neville, end restraint)
    assert fixed.peak_stress > 1.05 * free.peak_stress
    with pytest.raises(material_tests.MaterialTestError, match="platen_restraint"):
        material_tests.uniaxial_test(*tiny[0], p, "compression", platen_restraint="sticky")


def test_transfer_undoes_a_pure_rescaling_in_one_correction(tiny):
    """transfer() starting from parameters off the truth by factors the scaling laws cover exactly
    (young x1.5, eps0 x0.7 with s kept) lands back on the truth after one correction: E ∝ young,
    ft,split ∝ young·eps0 (independent expectation: the truth's own measurement).  E scales exactly;
    the strengths of this 471-sphere prism and disc only approximately: the time step scales by
    1/sqrt(1.5), rounded, and the compressive peak of so small a specimen moves by a few per cent
    on rounding-level differences (measured with numba 0.68 / numpy 2.4: ft,split x1.0511, fc
    x1.0806 against the exact 1.05, so fc/ft,split is off by 2.8 %).  The tolerance of the transfer
    is therefore 4 % here: within it, nu and fc/ft,split need no correction."""
    truth = CpmParams(young=20e9, ktkn=0.24, eps0=1.2e-4, sigma_t=0.5 * 20e9 * 1.2e-4)
    t = _measure(tiny, truth)
    off = replace(truth, young=1.5 * truth.young, eps0=0.7 * truth.eps0, sigma_t=0.5 * 1.5 * truth.young * 0.7 * truth.eps0)
    cal = calibration.Calibrator(*tiny)
    res = calibration.transfer(cal, t, off, slopes={"dnu_dktkn": -0.3, "lever": "s", "dlnR_dlns": 0.5}, tol=0.04)
    assert res["mode"] == "transfer"
    assert res["runs"] == 6  # one measurement, one correction, one measurement that is within tol
    assert res["converged"], res["rel_error"]
    assert res["params"].young == pytest.approx(truth.young, rel=1e-5)
    assert res["params"].ktkn == truth.ktkn and res["params"].sigma_t / (res["params"].young * res["params"].eps0) \
        == pytest.approx(0.5, rel=1e-12)  # nu and fc/ft,split were within tol: ktkn and s untouched
    assert res["params"].eps0 == pytest.approx(truth.eps0, rel=5e-3)
    assert abs(res["rel_error"]["E"]) < 1e-5 and abs(res["rel_error"]["nu"]) < 1e-5
    for k in ("fc", "ft_split"):
        assert abs(res["rel_error"][k]) < 0.015, (k, res["rel_error"])


def test_graded_calibration_stage_sizes_specimens_by_the_top_size(tmp_path):
    from dem.geometry.sizes import GradedSizes
    import numpy as np

    g = GradedSizes(edges=np.array([0.00475, 0.0095, 0.0375]), mass_fractions=np.array([0.4, 0.6]), q=4.0,
                    mass_fraction_resolved=0.7, dmin_real=0.00475)
    assert material_tests.specimen_dims_for(g) == ((0.15, 0.15, 0.3), (0.15, 0.075))  # 3 x 37.5 = 112.5 -> 150 mm
    g2 = replace(g, edges=np.array([0.00475, 0.0095, 0.025]))
    assert material_tests.specimen_dims_for(g2)[0] == (0.1, 0.1, 0.2)  # 3 x 25 = 75 -> 100 mm
    with pytest.raises(material_tests.MaterialTestError, match="3 x the top size"):
        material_tests.specimen_dims_for(replace(g, edges=np.array([0.00475, 0.0095, 0.12])))
