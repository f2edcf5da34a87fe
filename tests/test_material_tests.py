"""Virtual material tests (dem.experiments.material_tests): analytic lattice, exact scaling laws, ASTM C496
formula, stage file and CLI behaviour.  Small problems only; the YADE cross-check on the same
spheres is benchmarks/bench_material_yade.py."""
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from dem.experiments import material_tests
from dem.model.cpm import CpmParams


def cubic_lattice(nx, ny, nz, r=0.005):
    g = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    return (g * 2 * r + r).astype(float), np.full(len(g), r)


@pytest.fixture(scope="module")
def small_prism():
    p = material_tests.specimen("compression", {"diameter_mm": 5.0}, seed=3, dims=(0.03, 0.03, 0.06))
    return p.positions, p.radii


def test_split_strength_formula():
    # ASTM C496: T = 2P/(pi l d); P = 150 kN on a 150 x 300 mm cylinder -> 2.122 MPa (hand value)
    assert material_tests.split_strength(150e3, 0.150, 0.300) == pytest.approx(2.1221e6, rel=1e-4)
    with pytest.raises(material_tests.MaterialTestError):
        material_tests.split_strength(1.0, 0.0, 0.1)


def test_simple_cubic_lattice_E_and_nu():
    """Simple cubic lattice of touching spheres, bonds along the axes only (interaction radius
    1.2 < sqrt(2)): every column is a chain of bonds k = young*pi*r^2/(2r) over a cell section
    (2r)^2, so E = young*pi/4 exactly, and the lateral bonds are unloaded: nu = 0."""
    pos, rad = cubic_lattice(4, 4, 8)
    p = CpmParams(young=20e9, interaction_radius=1.2)
    r = material_tests.uniaxial_test(pos, rad, p, "elastic")
    assert r.n_bonds == 4 * 4 * 7 + 2 * (4 * 3 * 8)  # axial chains + lateral chains
    assert r.E == pytest.approx(math.pi / 4 * p.young, rel=2e-3)
    assert abs(r.nu) < 1e-3
    assert r.n_platen == (16, 16)


def test_elastic_E_proportional_to_young_exactly(small_prism):
    pos, rad = small_prism
    p = CpmParams()
    a = material_tests.uniaxial_test(pos, rad, p, "elastic")
    b = material_tests.uniaxial_test(pos, rad, replace(p, young=2 * p.young, sigma_t=2 * p.sigma_t), "elastic")
    assert a.steps == b.steps
    # similar runs in exact arithmetic (forces x2, dt / sqrt 2); in floating point dt is rounded and
    # the Cundall damping's sign switches on rounding-level differences, so the stresses agree to
    # ~1e-6 (measured: ratio 1.99999902 .. 2.00000262 along the curve, E ratio 2.0000013)
    assert b.E / a.E == pytest.approx(2.0, rel=1e-5)
    assert b.nu == pytest.approx(a.nu, rel=1e-5)  # same up to rounding (measured 1.9e-6 apart)
    # nu depends on ktkn: a stiffer shear spring lowers it (isotropic-assembly estimate (1-a)/(4+a))
    c = material_tests.uniaxial_test(pos, rad, replace(p, ktkn=0.4), "elastic")
    assert c.nu < a.nu - 0.02


def test_strength_scales_with_young_eps0(small_prism):
    pos, rad = small_prism
    p = CpmParams()
    a = material_tests.uniaxial_test(pos, rad, p, "tension")
    assert a.damaged_fraction > 0  # it cracked
    b = material_tests.uniaxial_test(pos, rad, replace(p, young=2 * p.young, sigma_t=2 * p.sigma_t), "tension")
    # same trajectory with doubled forces, up to rounding (dt differs by sqrt 2) grown by cracking
    assert b.peak_stress / a.peak_stress == pytest.approx(2.0, rel=1e-3)
    c = material_tests.uniaxial_test(pos, rad, replace(p, eps0=0.5 * p.eps0, sigma_t=0.5 * p.sigma_t), "tension")
    assert c.peak_stress / a.peak_stress == pytest.approx(0.5, rel=1e-2)   # up to geometric nonlinearity
    assert c.strain_at_peak / a.strain_at_peak == pytest.approx(0.5, rel=5e-2)


def test_compression_stronger_than_tension_and_split(small_prism):
    pos, rad = small_prism
    p = CpmParams()
    t = material_tests.uniaxial_test(pos, rad, p, "tension")
    c = material_tests.uniaxial_test(pos, rad, p, "compression")
    assert c.peak_stress > 4 * t.peak_stress
    assert c.E == pytest.approx(t.E, rel=0.05)
    d = material_tests.specimen("split", {"diameter_mm": 5.0}, seed=3, dims=(0.04, 0.02), solid_fraction=0.55)
    s = material_tests.splitting_test(d.positions, d.radii, p)
    assert s.ft_split == pytest.approx(material_tests.split_strength(s.peak_load, s.diameter, s.length))
    assert 0.3 * t.peak_stress < s.ft_split < 3 * t.peak_stress
    assert s.curve["load"][-1] < 0.6 * s.peak_load  # ran past the peak


def test_stage_roundtrip_and_bad_input(tmp_path):
    pos, rad = cubic_lattice(3, 3, 5)
    p = CpmParams(interaction_radius=1.2)
    r = material_tests.uniaxial_test(pos, rad, p, "elastic")
    out = tmp_path / "m.h5"
    material_tests.write_result(r, out, p)
    d = material_tests.read_result(out)
    assert d["test"] == "elastic" and d["result"]["E"] == pytest.approx(r.E)
    assert CpmParams(**d["cpm_params"]) == p
    assert np.allclose(d["curve"]["stress"], r.curve["stress"])
    with pytest.raises(material_tests.MaterialTestError, match="test"):
        material_tests.uniaxial_test(pos, rad, p, "shear")
    with pytest.raises(material_tests.MaterialTestError, match="rate"):
        material_tests.uniaxial_test(pos, rad, p, "tension", rate=-1.0)
    with pytest.raises(material_tests.MaterialTestError, match="unknown CPM"):
        material_tests.params_from_dict({"youngs": 1.0})


def test_cli_material(tmp_path, capsys):
    from dem.cli.material import build_parser

    ap = build_parser()
    out = tmp_path / "t.h5"
    a = ap.parse_args(["material", "elastic", "--packing-size", "5", "--dims-mm", "20", "20", "40",
                       "--out", str(out), "--json"])
    assert a.func(a) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["test"] == "elastic" and s["E"] > 0 and out.exists()
    bad = tmp_path / "bad.h5"
    for argv in (["material", "tension", "--packing-size=-1", "--out", str(bad)],
                 ["material", "tension", "--eps0=-1e-4", "--out", str(bad)],
                 ["material", "tension", "--dims-mm", "20", "20", "--out", str(bad)],
                 ["material", "tension", "--packing", str(tmp_path / "nope.h5"), "--out", str(bad)]):
        a = ap.parse_args(argv)
        assert a.func(a) == 2
        assert "error" in capsys.readouterr().err
        assert not bad.exists()
