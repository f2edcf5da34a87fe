"""The flexure test on a small beam: failure mode, ASTM C78 strength, gauges, rate check, stage file."""
import json
import subprocess
import sys

import numpy as np
import pytest

from dem.experiments import flexure
from dem.model.cpm import CpmParams
from dem.geometry.packing import Box, pack, size_spec

# a 240 x 60 x 60 mm beam of 10 mm spheres, 180 mm span (= 3 x depth, as ASTM C78)
BOX = Box(0.24, 0.06, 0.06)
CFG = dict(span_mm=180, support_diameter_mm=20, nose_diameter_mm=20, max_crosshead_mm=0.5)


@pytest.fixture(scope="module")
def beam():
    return pack(BOX, size_spec({"radius_mm": 5.0}), seed=3)


@pytest.fixture(scope="module")
def result(beam):
    return flexure.run_flexure(beam.positions, beam.radii, CpmParams(), flexure.FlexureConfig(**CFG),
                               box=BOX.bounds(), progress=False)


def test_small_beam_fails_by_a_flexural_crack(result):
    s = result.summary()
    assert s["failure_mode"] == "flexural" and s["valid"]
    assert result.validity.max_kappa_rel_at_peak >= 1.0
    # the main crack is in the constant-moment zone (or just outside it), and high
    assert abs(result.crack.x_m) < 0.5 * 0.060 + 0.05 * 0.180
    assert result.crack.height_fraction > 0.5
    # the run went past the peak and the load dropped
    assert result.curve["load_N"][-1] < 0.5 * result.peak_load_N
    # the crack height grows over time (monotone within the snapshots)
    assert np.all(np.diff(result.crack_height_m) >= -1e-12)
    assert s["quasi_static"]


def test_strength_follows_astm_c78_from_peak_and_geometry(result):
    P, L, b, d = result.peak_load_N, 0.180, 0.06, 0.06
    x = abs(result.crack.x_m)
    if x <= 0.030:
        expected = P * L / (b * d * d)  # third-point loading, fracture in the middle third
    else:
        expected = 3 * P * (L / 2 - x) / (b * d * d)
    assert result.strength.strength_Pa == pytest.approx(expected, rel=1e-12)


def test_load_is_balanced_by_the_supports(result):
    c = result.curve
    ip = int(np.argmax(c["load_N"]))
    # quasi-static: the support reactions carry the applied load near the peak
    assert c["support_N"][ip] == pytest.approx(c["load_N"][ip], rel=0.1)
    # net deflection (yoke) is smaller than the crosshead travel, which includes bearing indentation
    assert 0 < c["deflection_m"][ip] < c["crosshead_m"][ip]
    # external work covers what is stored and dissipated
    e = {k: c[k][-1] for k in ("external_J", "elastic_J", "kinetic_J", "damage_J", "plastic_J", "damping_J")}
    stored = e["elastic_J"] + e["kinetic_J"] + e["damage_J"] + e["plastic_J"] + e["damping_J"]
    assert stored == pytest.approx(e["external_J"], rel=0.25)


@pytest.mark.slow
def test_halving_the_rate_changes_the_peak_little(beam, result):
    slow = flexure.run_flexure(beam.positions, beam.radii, CpmParams(),
                               flexure.FlexureConfig(**CFG, rate_mm_per_s=25.0), box=BOX.bounds(), progress=False)
    assert slow.peak_load_N == pytest.approx(result.peak_load_N, rel=0.05)
    assert slow.quasi_static_ratio < result.quasi_static_ratio


def test_an_energy_blow_up_is_caught_named_and_rerun_with_half_the_time_step(beam, monkeypatch):
    """A time step 1.28 x the P-wave step (dt_safety 0.8 on a P-wave estimate made 1.6 x too
    large) blows the beam apart at once: kinetic energy far above the work put in.  Without
    reruns the run reports mode "unstable" and is invalid; with one it is run again at
    dt_safety 0.4 (0.64 x the true P-wave step) and fails by a flexural crack."""
    import dem.model.simulation as simulation

    true_step = simulation.pwave_time_step
    monkeypatch.setattr(simulation, "pwave_time_step", lambda *a: 1.6 * true_step(*a))
    cfg = dict(CFG, max_crosshead_mm=0.3)
    bad = flexure.run_flexure(beam.positions, beam.radii, CpmParams(), flexure.FlexureConfig(**cfg, unstable_reruns=0),
                              box=BOX.bounds(), progress=False)
    s = bad.summary()
    assert s["failure_mode"] == "unstable" and not s["valid"] and s["reruns"] == []
    assert s["validity_reasons"][0].startswith("numerical instability: kinetic energy")
    ok = flexure.run_flexure(beam.positions, beam.radii, CpmParams(), flexure.FlexureConfig(**cfg, unstable_reruns=1),
                             box=BOX.bounds(), progress=False)
    s = ok.summary()
    assert s["failure_mode"] == "flexural" and s["valid"]
    assert s["dt_safety"] == 0.4 and len(s["reruns"]) == 1 and "dt_safety 0.8: numerical instability" in s["reruns"][0]


@pytest.mark.parametrize("bad", [True, -1, 7, 1.5, "2"])
def test_unstable_reruns_must_be_a_small_integer(bad):
    with pytest.raises(flexure.FlexureError, match="unstable_reruns must be an integer in \\[0, 6\\]"):
        flexure.FlexureConfig(unstable_reruns=bad)


def test_a_stable_run_is_not_rerun(result):
    assert result.reruns == [] and result.config["dt_safety"] == 0.8
    c = result.curve
    assert np.max(c["kinetic_J"] / np.maximum(c["external_J"], 1e-9)) < 1.0


def test_runs_are_deterministic(beam):
    cfg = flexure.FlexureConfig(**{**CFG, "max_crosshead_mm": 0.02})
    a = flexure.run_flexure(beam.positions, beam.radii, CpmParams(), cfg, box=BOX.bounds(), progress=False)
    b = flexure.run_flexure(beam.positions, beam.radii, CpmParams(), cfg, box=BOX.bounds(), progress=False)
    np.testing.assert_array_equal(a.curve["load_N"], b.curve["load_N"])
    np.testing.assert_array_equal(a.positions, b.positions)


def test_glued_mode_runs_and_reports(beam):
    cfg = flexure.FlexureConfig(**{**CFG, "loading": "glued", "max_crosshead_mm": 0.3})
    r = flexure.run_flexure(beam.positions, beam.radii, CpmParams(), cfg, box=BOX.bounds(), progress=False)
    assert r.peak_load_N > 0 and r.bearings["n_load_spheres"] > 0
    assert r.summary()["failure_mode"] in ("flexural", "bearing", "no_crack")


@pytest.mark.parametrize("bad, field", [({"span_mm": -1}, "span_mm"), ({"loading": "plates"}, "loading"),
                                        ({"load_span_mm": 500}, "load_span_mm"), ({"colour": 1}, "colour")])
def test_bad_config_names_the_field(bad, field):
    with pytest.raises(flexure.FlexureError, match=field):
        flexure.config_from_dict({**CFG, **bad})


def test_span_longer_than_beam_is_refused(beam):
    with pytest.raises(flexure.FlexureError, match="span_mm"):
        flexure.run_flexure(beam.positions, beam.radii, CpmParams(), flexure.FlexureConfig(span_mm=300),
                            box=BOX.bounds(), progress=False)


def test_stage_file_and_cli(tmp_path, beam):
    from dem.geometry.packing import write_packing

    pk = tmp_path / "pk.h5"
    write_packing(pk, beam)
    cfg = tmp_path / "c.yaml"
    cfg.write_text("flexure:\n" + "".join(f"  {k}: {v}\n" for k, v in {**CFG, "max_crosshead_mm": 0.3}.items()))
    out = tmp_path / "fx.h5"
    proc = subprocess.run([sys.executable, "-m", "dem", "flexure", "--packing", str(pk), "--config", str(cfg),
                           "--out", str(out), "--plots", str(tmp_path / "p"), "--vtk", str(tmp_path / "vtk"),
                           "--json"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    s = json.loads(proc.stdout)
    for k in ("peak_load_N", "flexural_strength_MPa", "deflection_at_peak_mm", "crack_x_mm", "steps", "wall_s"):
        assert k in s
    back = flexure.read_result(out)
    assert back["summary"]["peak_load_N"] == pytest.approx(s["peak_load_N"])
    assert back["curve"]["load_N"].max() == pytest.approx(s["peak_load_N"])
    assert (tmp_path / "p_load.png").stat().st_size > 1000 and (tmp_path / "vtk" / "beam.pvd").exists()
    # a bad config: exit 2, nothing written
    bad = tmp_path / "bad.yaml"
    bad.write_text("flexure:\n  span_mm: -5\n")
    out2 = tmp_path / "fx2.h5"
    proc = subprocess.run([sys.executable, "-m", "dem", "flexure", "--packing", str(pk), "--config", str(bad),
                           "--out", str(out2)], capture_output=True, text=True)
    assert proc.returncode == 2 and "span_mm" in proc.stderr and not out2.exists()


def test_elastic_stiffness_matches_timoshenko_beam_theory(beam, result):
    """Net mid-span stiffness (yoke) against Timoshenko beam theory with the packing's own
    macroscopic E and nu, measured by a virtual elastic compression test of a prism packed the
    same way (10 mm spheres, same solid fraction).  Two loads P/2 at a = (L - Ls)/2 from the
    supports:  delta = (P/2) a (3L^2 - 4a^2) / (24 E I) + (P/2) a / (k G A),
    k = 10(1 + nu)/(12 + 11 nu) (Cowper, rectangle).  Measured 2 % apart (seed 3); tolerance 10 %,
    for a beam only six spheres deep and a prism of a different packing."""
    from dem.experiments import material_tests
    from dem.experiments.analysis import prepeak_slope

    pr = material_tests.specimen("compression", {"diameter_mm": 10.0}, 3, dims=(0.06, 0.06, 0.12))
    el = material_tests.uniaxial_test(pr.positions, pr.radii, CpmParams(), test="elastic")
    E, nu = el.E, el.nu
    L, b, d = 0.180, 0.06, 0.06
    a = (L - L / 3) / 2
    inertia, area = b * d ** 3 / 12, b * d
    G, k = E / (2 * (1 + nu)), 10 * (1 + nu) / (12 + 11 * nu)
    compliance = a * (3 * L ** 2 - 4 * a ** 2) / (48 * E * inertia) + a / (2 * k * G * area)
    measured = prepeak_slope(result.curve["deflection_m"], result.curve["load_N"], 0.1, 0.4)
    assert measured * compliance == pytest.approx(1.0, rel=0.10)


def test_2d_mode_keeps_one_layer_in_plane():
    box = Box(0.24, 0.01, 0.06)
    layer = pack(box, size_spec({"radius_mm": 5.0}), seed=1, solid_fraction=0.5)
    assert np.ptp(layer.positions[:, 1]) == 0.0
    r = flexure.run_flexure(layer.positions, layer.radii, CpmParams(), flexure.FlexureConfig(**CFG, dim="2d"),
                            box=box.bounds(), progress=False)
    assert np.ptp(r.positions[:, 1]) == 0.0  # nothing left the plane
    assert r.summary()["failure_mode"] == "flexural"


def test_2d_mode_refuses_a_3d_packing(beam):
    with pytest.raises(flexure.FlexureError, match="single layer"):
        flexure.run_flexure(beam.positions, beam.radii, CpmParams(), flexure.FlexureConfig(**CFG, dim="2d"),
                            box=BOX.bounds(), progress=False)


def test_default_rate_scales_with_crack_strain_and_wave_speed():
    assert flexure.auto_rate_mm_per_s(CpmParams()) == pytest.approx(50.0)  # YADE's 0.05 m/s
    assert flexure.auto_rate_mm_per_s(CpmParams(eps0=5e-5)) == pytest.approx(25.0)
    assert flexure.auto_rate_mm_per_s(CpmParams(young=7.5e9)) == pytest.approx(25.0)  # c halves


def _eb_strain_per_deflection(span, load_span, depth, notch=0.0):
    """Textbook Euler-Bernoulli: bottom strain (at the net section) per mid-span deflection, P = 1."""
    EI = 1.0
    if load_span == 0:  # centre point load: M = PS/4, delta = PS^3/(48 EI)
        M, delta = span / 4.0, span ** 3 / (48.0 * EI)
    else:  # two loads P/2 at a = (S - Ls)/2: M = Pa/2, delta = (P/2) a (3S^2 - 4a^2)/(24 EI)
        a = 0.5 * (span - load_span)
        M, delta = a / 2.0, 0.5 * a * (3 * span ** 2 - 4 * a ** 2) / (24.0 * EI)
    eps = M * (depth / 2.0) / EI * (depth / (depth - notch)) ** 2
    return eps / delta


def test_default_rate_keeps_every_beam_as_quasi_static_as_the_peer_beam():
    p = CpmParams()
    # the peer beam (third-point, no notch) and any third-point beam of another size: unchanged, exactly
    assert flexure.auto_rate_mm_per_s(p, 450.0, 150.0, 105.0) == flexure.auto_rate_mm_per_s(p)
    assert flexure.auto_rate_mm_per_s(p, 120.0, None, 30.0) == flexure.auto_rate_mm_per_s(p)
    # against the textbook deflections: the time to crack onset, in units of the fundamental period
    # T1 ~ S^2/(c D), stays the peer beam's: v * S^2 (eps/delta) / D the same for every beam
    ref = flexure.auto_rate_mm_per_s(p) * 450.0 ** 2 * _eb_strain_per_deflection(450.0, 150.0, 105.0) / 105.0
    for S, Ls, D, a in ((202.4, 0.0, 93.0, 27.9), (469.0, 0.0, 215.0, 65.0), (300.0, 0.0, 100.0, 0.0),
                        (400.0, 200.0, 100.0, 0.0), (180.0, 0.0, 60.0, 20.0)):
        v = flexure.auto_rate_mm_per_s(p, S, Ls, D, a)
        assert v * S ** 2 * _eb_strain_per_deflection(S, Ls, D, a) / D == pytest.approx(ref, rel=1e-12)
    # centre loading: 108/23 over 6; a notch at a/D = 0.3 multiplies that by (1 - 0.3)^2 = 0.49
    assert flexure.rate_geometry_factor(300.0, 0.0, 100.0) == pytest.approx(108.0 / 23.0 / 6.0, rel=1e-12)
    assert flexure.rate_geometry_factor(300.0, 0.0, 100.0, 30.0) == pytest.approx(108.0 / 23.0 / 6.0 * 0.49,
                                                                                  rel=1e-12)
    with pytest.raises(ValueError, match="depth_mm"):
        flexure.auto_rate_mm_per_s(p, 300.0)
