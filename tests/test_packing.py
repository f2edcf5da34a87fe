"""dem.kernels.cells, dem.geometry.packing and the `pack` command line, on small containers."""
import argparse
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

import stageio
from dem.kernels import cells
import dem.cli.pack
from dem.geometry import packing
from dem.geometry.sizes import UniformSizes, graded_from_curve

SIEVES = [20.0, 10.0, 5.0, 2.5]
PASSING = [100.0, 50.0, 0.0, 0.0]


def naive_overlap(pos, r):
    """Largest overlap / smaller radius, O(N²), independent of the cell list."""
    i, j = np.triu_indices(r.size, 1)
    d = np.linalg.norm(pos[i] - pos[j], axis=1)
    return float(max(0.0, np.max((r[i] + r[j] - d) / np.minimum(r[i], r[j]))))


# ------------------------------------------------------------------ cell list vs naive
@pytest.mark.parametrize("n,factor,skin,poly", [(400, 1.0, 0.0, False), (400, 1.5, 0.0, True),
                                                  (300, 1.0, 0.02, True), (2, 1.0, 0.0, False)])
def test_pairs_match_naive(n, factor, skin, poly):
    rng = np.random.default_rng(n)
    pos = rng.random((n, 3)) * [2.0, 1.0, 0.5]
    r = rng.uniform(0.01, 0.08, n) if poly else np.full(n, 0.05)
    got = cells.neighbour_pairs(pos, r, factor=factor, skin=skin)
    ref = cells.neighbour_pairs_naive(pos, r, factor=factor, skin=skin)
    assert got.shape[0] > 0 or n == 2
    np.testing.assert_array_equal(got, ref)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(0, 60), seed=st.integers(0, 2**31), factor=st.sampled_from([1.0, 1.5]),
       spread=st.floats(0.01, 3.0))
def test_pairs_property(n, seed, factor, spread):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3)) * spread
    r = rng.uniform(0.001, 0.2, n)
    np.testing.assert_array_equal(cells.neighbour_pairs(pos, r, factor=factor),
                                  cells.neighbour_pairs_naive(pos, r, factor=factor))


def test_pairs_points_and_degenerate():
    rng = np.random.default_rng(1)
    pos = rng.random((200, 3))
    np.testing.assert_array_equal(cells.neighbour_pairs(pos, None, skin=0.1),
                                  cells.neighbour_pairs_naive(pos, None, skin=0.1))
    # all in one spot, and on a line (one-cell-thick grid)
    same = np.zeros((5, 3))
    assert cells.neighbour_pairs(same, 0.1).shape == (10, 2)
    line = np.c_[np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)]
    np.testing.assert_array_equal(cells.neighbour_pairs(line, 0.011), cells.neighbour_pairs_naive(line, 0.011))
    assert cells.neighbour_pairs(np.zeros((1, 3)), 1.0).shape == (0, 2)
    with pytest.raises(ValueError, match="positions"):
        cells.neighbour_pairs(np.zeros((3, 2)), 1.0)


# ------------------------------------------------------------------ packing
@pytest.fixture(scope="module")
def small_uniform():
    box = packing.Box(0.12, 0.06, 0.06)
    return packing.pack(box, UniformSizes(0.010), seed=5, solid_fraction=0.52)


def test_uniform_packing_bounds(small_uniform):
    p = small_uniform
    box = p.shape
    n_exp = round(0.52 * box.volume / (math.pi / 6 * 0.010 ** 3))
    assert p.n == n_exp - p.metrics["n_removed"]
    assert np.all(p.radii == 0.005)
    # independent checks: overlap by O(N²), walls by hand
    assert naive_overlap(p.positions, p.radii) < 1e-3
    assert p.metrics["max_overlap_rel"] == pytest.approx(naive_overlap(p.positions, p.radii), abs=1e-12)
    lo, hi = box.bounds()
    assert np.all(p.positions - p.radii[:, None] >= lo - 1e-12)
    assert np.all(p.positions + p.radii[:, None] <= hi + 1e-12)
    vol = np.sum(4 / 3 * np.pi * p.radii ** 3)
    assert p.metrics["solid_fraction"] == pytest.approx(vol / (0.12 * 0.06 * 0.06))
    assert p.metrics["n_outside"] == 0


def test_bond_count_matches_naive(small_uniform):
    p = small_uniform
    i, j = np.triu_indices(p.n, 1)
    d = np.linalg.norm(p.positions[i] - p.positions[j], axis=1)
    n_bonds = int(np.sum(d < 1.5 * (p.radii[i] + p.radii[j])))
    assert p.metrics["n_bonds"] == n_bonds
    assert p.metrics["mean_bonds_per_sphere"] == pytest.approx(2 * n_bonds / p.n)


def test_deterministic(small_uniform):
    q = packing.pack(small_uniform.shape, UniformSizes(0.010), seed=5, solid_fraction=0.52)
    np.testing.assert_array_equal(q.positions, small_uniform.positions)
    np.testing.assert_array_equal(q.radii, small_uniform.radii)
    other = packing.pack(small_uniform.shape, UniformSizes(0.010), seed=6, solid_fraction=0.52)
    assert not np.array_equal(other.positions, small_uniform.positions)


def test_graded_packing_and_ks():
    g = graded_from_curve(SIEVES, PASSING, dmin_mm=5.0)
    box = packing.Box(0.10, 0.06, 0.06)
    p = packing.pack(box, g, seed=2, solid_fraction=0.55)
    assert naive_overlap(p.positions, p.radii) < 1e-3
    assert np.all(box.contains(p.positions, p.radii, tol=1e-12))
    ks_ref = stats.kstest(2 * p.radii, g.cdf).statistic
    assert p.metrics["ks_distance"] == pytest.approx(ks_ref, abs=1e-12)
    assert p.metrics["ks_distance"] < 0.05
    assert p.metrics["solid_fraction"] == pytest.approx(0.55, abs=0.02)
    assert p.metrics["mass_fraction_resolved"] == pytest.approx(1.0)


def test_cylinder_container():
    cyl = packing.Cylinder(radius=0.03, height=0.06)
    p = packing.pack(cyl, UniformSizes(0.010), seed=1, solid_fraction=0.45)
    assert naive_overlap(p.positions, p.radii) < 1e-3
    rho = np.hypot(p.positions[:, 0] - 0.03, p.positions[:, 1] - 0.03)
    assert np.all(rho + p.radii <= 0.03 + 1e-12)
    assert np.all((p.positions[:, 2] >= p.radii - 1e-12) & (p.positions[:, 2] + p.radii <= 0.06 + 1e-12))
    assert p.metrics["solid_fraction"] == pytest.approx(p.n * math.pi / 6 * 1e-6 / (math.pi * 0.03 ** 2 * 0.06))


def test_above_jamming_removes_spheres():
    # 5 x 5 x 5 diameters of hard walls cannot hold 0.58: spheres are removed, bound still met
    p = packing.pack(packing.Box(0.05, 0.05, 0.05), UniformSizes(0.010), seed=0, solid_fraction=0.58,
                max_steps=3000, max_removed_frac=0.5)
    assert p.metrics["n_removed"] > 0
    assert naive_overlap(p.positions, p.radii) < 1e-3
    with pytest.raises(packing.PackingError, match="lower the target"):
        packing.pack(packing.Box(0.05, 0.05, 0.05), UniformSizes(0.010), seed=0, solid_fraction=0.70,
                max_steps=500, max_removed_frac=0.01)


def test_explicit_radii():
    r = np.r_[np.full(20, 0.006), np.full(40, 0.004)]
    p = packing.pack(packing.Box(0.06, 0.06, 0.06), r, seed=3)
    np.testing.assert_array_equal(np.sort(p.radii), np.sort(r))
    assert naive_overlap(p.positions, p.radii) < 1e-3


@pytest.mark.parametrize("kw,match", [
    ({"sizes": UniformSizes(0.2)}, "larger than the container"),
    ({"sizes": np.array([0.01, -0.01])}, "positive"),
    ({"seed": -1}, "seed"),
    ({"solid_fraction": 0.95}, "solid_fraction"),
])
def test_pack_bad_input(kw, match):
    args = {"shape": packing.Box(0.1, 0.1, 0.1), "sizes": UniformSizes(0.01), "seed": 0}
    args.update({k: v for k, v in kw.items() if k in args})
    extra = {k: v for k, v in kw.items() if k not in args}
    with pytest.raises(packing.PackingError, match=match):
        packing.pack(args["shape"], args["sizes"], args["seed"], **extra)
    with pytest.raises(packing.PackingError, match="width"):
        packing.Box(0.1, -0.1, 0.1)


def test_shape_geometry():
    b = packing.Box(0.3, 0.2, 0.1, origin=(1.0, 0.0, 0.0))
    assert b.volume == pytest.approx(0.006)
    pts = np.array([[1.05, 0.1, 0.05], [0.99, 0.1, 0.05]])
    np.testing.assert_allclose(b.wall_distance(pts), [0.05, -0.01])
    assert b.contains(pts, 0.04).tolist() == [True, False]
    assert np.all(b.contains(b.project(pts, 0.04), 0.04, tol=1e-15))
    assert packing.shape_from_dict(b.to_dict()) == b
    c = packing.Cylinder(0.05, 0.1)
    assert c.volume == pytest.approx(math.pi * 0.05 ** 2 * 0.1)
    assert packing.shape_from_dict(c.to_dict()) == c
    q = c.project(np.array([[0.2, 0.05, 0.05]]), 0.01)
    np.testing.assert_allclose(q, [[0.09, 0.05, 0.05]])


# ------------------------------------------------------------------ stage file
def _gradation_file(path):
    with stageio.write_stage(path, "gradation", params={}) as f:
        f["sieve_mm"] = np.array(SIEVES)
        f["percent_passing"] = np.array(PASSING)
        f.attrs["kind"] = "combined"
        f.attrs["name"] = "test"
    return path


def test_run_stage_and_read(tmp_path):
    grad = _gradation_file(tmp_path / "grad.h5")
    out = tmp_path / "pack.h5"
    p = packing.run_stage(out, {"length_mm": 100, "width_mm": 60, "depth_mm": 60}, {"dmin_mm": 5.0}, seed=4,
                     gradation_h5=grad, solid_fraction=0.5)
    attrs = stageio.stage_attrs(out, "packing")
    assert attrs["stage"] == "packing"
    assert str(grad) in attrs["input_hashes"]
    assert attrs["input_hashes"][str(grad)] == stageio.file_sha256(grad)
    assert attrs["seed"] == 4
    assert attrs["n_spheres"] == p.n
    assert json.loads(attrs["metrics"])["solid_fraction"] == pytest.approx(attrs["solid_fraction"])
    assert json.loads(attrs["shape"])["length_m"] == pytest.approx(0.1)
    assert attrs["params"]["sizes"]["kind"] == "graded"
    q = packing.read_packing(out)
    np.testing.assert_array_equal(q.positions, p.positions)
    np.testing.assert_array_equal(q.radii, p.radii)
    assert q.shape == p.shape and q.seed == 4


def test_run_stage_bad_input_writes_nothing(tmp_path):
    grad = _gradation_file(tmp_path / "grad.h5")
    out = tmp_path / "pack.h5"
    with pytest.raises(ValueError, match="dmin_mm"):
        packing.run_stage(out, {"length_mm": 100, "width_mm": 60, "depth_mm": 60}, {"dmin_mm": 30.0}, 1, grad)
    with pytest.raises(ValueError, match="radius_mm"):
        packing.run_stage(out, {"length_mm": 100, "width_mm": 60, "depth_mm": 60}, {"radius_mm": -2}, 1)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [grad]


# ------------------------------------------------------------------ command line
def cli(argv):
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd")
    dem.cli.pack.register(sub)
    args = ap.parse_args(["pack"] + argv)
    return args.func(args)


def test_cli_uniform_json_and_yade_export(tmp_path, capsys):
    out, ys = tmp_path / "u.h5", tmp_path / "u.spheres"
    rc = cli(["--length-mm", "80", "--width-mm", "50", "--depth-mm", "50", "--radius-mm", "5",
              "--solid-fraction", "0.5", "--seed", "2", "--out", str(out), "--json", "--export-yade", str(ys)])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("n_spheres", "solid_fraction", "max_overlap_rel", "mean_bonds_per_sphere", "seconds", "ks_distance",
              "mass_fraction_resolved"):
        assert k in d
    p = packing.read_packing(out)
    assert d["n_spheres"] == p.n and d["max_overlap_rel"] < 1e-3
    # import back from the YADE file: same spheres
    out2 = tmp_path / "y.h5"
    rc = cli(["--from-yade", str(ys), "--length-mm", "80", "--width-mm", "50", "--depth-mm", "50",
              "--out", str(out2)])
    assert rc == 0
    assert "spheres" in capsys.readouterr().out
    q = packing.read_packing(out2)
    np.testing.assert_array_equal(q.positions, p.positions)
    np.testing.assert_array_equal(q.radii, p.radii)
    assert q.metrics["solid_fraction"] == pytest.approx(p.metrics["solid_fraction"])


def test_cli_graded(tmp_path, capsys):
    grad = _gradation_file(tmp_path / "grad.h5")
    out = tmp_path / "g.h5"
    rc = cli(["--length-mm", "100", "--width-mm", "60", "--depth-mm", "60", "--gradation", str(grad),
              "--solid-fraction", "0.5", "--seed", "1", "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "KS distance" in text and "mass fraction resolved 1.000" in text
    assert packing.read_packing(out).n > 0


@pytest.mark.parametrize("argv,opt", [
    (["--radius-mm", "60"], "--radius-mm"),
    (["--radius-mm", "-5"], "--radius-mm"),
    (["--length-mm", "-100"], "--length-mm"),
    (["--gradation", "GRAD", "--dmin-mm", "25"], "--dmin-mm"),
    (["--gradation", "GRAD", "--dmin-mm", "-1"], "--dmin-mm"),
    (["--gradation", "NOTHING"], "--gradation"),
    (["--gradation", "GRAD", "--scale", "0"], "--scale"),
    (["--from-yade", "missing.spheres"], "--from-yade"),
    (["--radius-mm", "5", "--seed", "-3"], "--seed"),
])
def test_cli_bad_input(tmp_path, capsys, argv, opt):
    grad = _gradation_file(tmp_path / "grad.h5")
    nothing = tmp_path / "nothing.h5"
    with stageio.write_stage(nothing, "gradation") as f:
        f["sieve_mm"] = np.array([9.5, 4.75, 2.36])
        f["percent_passing"] = np.array([100.0, 100.0, 40.0])
    argv = [str(grad) if a == "GRAD" else str(nothing) if a == "NOTHING" else a for a in argv]
    out = tmp_path / "x.h5"
    rc = cli(argv + ["--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("error: " + opt), err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()
