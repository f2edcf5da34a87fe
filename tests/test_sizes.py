"""dem.geometry.sizes: mass-based sieve curve -> number-based DEM radii."""
import math

import numpy as np
import pytest
from scipy import integrate, stats

import stageio
from dem.geometry import sizes

# a two-interval curve with hand-computable answers: 50 % of the mass in 5-10 mm, 50 % in 10-20 mm
SIEVES = [20.0, 10.0, 5.0, 2.5]
PASSING = [100.0, 50.0, 0.0, 0.0]


def test_uniform_count_and_radii():
    u = sizes.UniformSizes(0.010)
    vol = 0.535 * 0.105 * 0.105
    r = u.sample_radii(vol, 0.58)
    v1 = math.pi / 6 * 0.010 ** 3
    assert r.size == round(0.58 * vol / v1) == 6534
    assert np.all(r == 0.005)
    assert u.ks(r) == 0.0
    assert u.ks(np.r_[r[:-1], 0.004]) == pytest.approx(1 / r.size)
    assert u.summary(vol, 0.58)["expected_count"] == pytest.approx(0.58 * vol / v1)


def test_uniform_rejects_nonpositive():
    with pytest.raises(sizes.SizeSpecError, match="diameter"):
        sizes.UniformSizes(-0.01)


def test_mass_fractions_and_resolved_fraction():
    g = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=5.0)
    np.testing.assert_allclose(g.edges, [0.005, 0.010, 0.020])
    np.testing.assert_allclose(g.mass_fractions, [0.5, 0.5])
    assert g.mass_fraction_resolved == pytest.approx(1.0)
    # cut-off at the geometric mean of 5 and 10 mm: semi-log interpolation gives 25 % passing
    g2 = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=math.sqrt(50.0))
    assert g2.mass_fraction_resolved == pytest.approx(0.75)
    np.testing.assert_allclose(g2.mass_fractions, [0.25 / 0.75, 0.5 / 0.75])
    assert g2.edges[0] == pytest.approx(math.sqrt(50.0) * 1e-3)


@pytest.mark.parametrize("sampling", ["mass-log", "mass-linear", "loguniform"])
def test_sample_honours_mass_curve(sampling):
    g = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=5.0, sampling=sampling)
    r = g.sample_radii(0.05, 0.6, np.random.default_rng(3))
    d = 2 * r
    v = d ** 3
    share_coarse = v[d > 0.010].sum() / v.sum()
    assert share_coarse == pytest.approx(0.5, abs=0.01)
    assert d.min() >= 0.005 - 1e-15 and d.max() <= 0.020 + 1e-15
    # total volume close to the request
    assert (math.pi / 6 * v.sum()) / 0.05 == pytest.approx(0.6, rel=0.01)
    # the sample's KS distance to its own target is small, to another q large
    assert g.ks(r) < 0.01
    other = {"mass-log": "loguniform", "mass-linear": "loguniform", "loguniform": "mass-log"}[sampling]
    g_other = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=5.0, sampling=other)
    assert g_other.ks(r) > 0.05


def test_ks_matches_scipy():
    g = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=5.0)
    d = 2 * np.random.default_rng(0).uniform(0.0025, 0.01, 300)
    assert sizes.ks_distance(d, g.cdf) == pytest.approx(stats.kstest(d, g.cdf).statistic, abs=1e-12)


@pytest.mark.parametrize("q", [1.0, 3.0, 4.0, 2.5])
def test_power_law_mean_volume_and_inverse(q):
    a, b = 4.75, 19.0
    num = integrate.quad(lambda x: x ** (3 - q), a, b)[0]
    den = integrate.quad(lambda x: x ** -q, a, b)[0]
    assert sizes._mean_d3(a, b, q) == pytest.approx(num / den, rel=1e-10)
    u = np.linspace(0, 1, 11)
    np.testing.assert_allclose(sizes._power_cdf(sizes._power_ppf(u, a, b, q), a, b, q), u, atol=1e-12)
    # CDF derivative ∝ d^-q
    x = np.array([5.0, 10.0])
    h = 1e-6
    dens = (sizes._power_cdf(x + h, a, b, q) - sizes._power_cdf(x - h, a, b, q)) / (2 * h)
    assert dens[1] / dens[0] == pytest.approx(2.0 ** -q, rel=1e-5)


def test_expected_count_matches_sample():
    g = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=5.0)
    n = g.sample_radii(0.2, 0.6, 1).size
    assert n == pytest.approx(g.expected_count(0.2, 0.6), rel=0.01)


def test_deterministic_and_seed_dependent():
    g = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=5.0)
    a = g.sample_radii(0.01, 0.6, np.random.default_rng(7))
    b = g.sample_radii(0.01, 0.6, np.random.default_rng(7))
    c = g.sample_radii(0.01, 0.6, np.random.default_rng(8))
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)
    assert np.all(np.diff(a) <= 0)  # descending


def test_scale_multiplies_diameters_not_cutoff():
    g = sizes.graded_from_curve(SIEVES, PASSING, dmin_mm=5.0, scale=2.0)
    np.testing.assert_allclose(g.edges, [0.010, 0.020, 0.040])
    assert g.mass_fraction_resolved == pytest.approx(1.0)


def test_top_empty_intervals_dropped():
    g = sizes.graded_from_curve([37.5, 25.0, 10.0, 5.0], [100, 100, 50, 0], dmin_mm=5.0)
    np.testing.assert_allclose(g.edges, [0.005, 0.010, 0.025])


@pytest.mark.parametrize("kw,sieves,passing,match", [
    ({"dmin_mm": 25.0}, SIEVES, PASSING, "not below the largest sieve"),
    ({"dmin_mm": 30.0}, SIEVES, PASSING, "not below the largest sieve"),
    ({"dmin_mm": 5.0}, [9.5, 4.75, 2.36], [100, 100, 50], "nothing is retained above the cut-off"),
    ({"dmin_mm": -1.0}, SIEVES, PASSING, "dmin_mm"),
    ({"dmin_mm": 1.0}, SIEVES, PASSING, "below the smallest sieve"),
    ({"scale": 0.0}, SIEVES, PASSING, "scale"),
    ({}, [20.0, 10.0, 5.0, 2.5], [95.0, 50.0, 0, 0], "must be 100"),
    ({}, [10.0, 20.0, 5.0, 2.5], [100.0, 100.0, 0, 0], "strictly descending"),
    ({}, [20.0, 10.0, 5.0, 2.5], [100.0, 50.0, 60.0, 0], "must not increase"),
    ({}, [20.0, 10.0, -5.0, 2.5], [100.0, 50.0, 0, 0], "positive"),
    ({}, [20.0, 10.0, 5.0], [100.0, 50.0], "differ in length"),
    ({"sampling": "bogus"}, SIEVES, PASSING, "sampling"),
])
def test_bad_curves(kw, sieves, passing, match):
    with pytest.raises(sizes.SizeSpecError, match=match):
        sizes.graded_from_curve(sieves, passing, **kw)


def test_read_gradation_stage_file(tmp_path):
    path = tmp_path / "grad.h5"
    with stageio.write_stage(path, "gradation", params={"x": 1}) as f:
        f["sieve_mm"] = np.array(SIEVES)
        f["percent_passing"] = np.array(PASSING)
        f.attrs["kind"] = "combined"
        f.attrs["name"] = "test mix"
    g = sizes.graded_from_gradation_file(path, dmin_mm=5.0)
    np.testing.assert_allclose(g.mass_fractions, [0.5, 0.5])
    s, p, name = sizes.read_gradation_curve(path)
    assert name == "test mix"
    with pytest.raises(sizes.SizeSpecError, match=str(path)):
        sizes.graded_from_gradation_file(path, dmin_mm=25.0)
    other = tmp_path / "other.h5"
    with stageio.write_stage(other, "packing") as f:
        f["radii"] = np.ones(2)
    with pytest.raises(stageio.StageFileError, match="expected a 'gradation'"):
        sizes.graded_from_gradation_file(other)
