"""ASTM C78 strength rules, main-crack location and the validity check (hand-computed values)."""
import numpy as np
import pytest

from dem.experiments.analysis import check_validity, flexural_strength, locate_main_crack


def test_third_point_inside_middle_third_is_PL_over_bd2():
    # seed Table 2, beam L1: 14660 N, 450 mm span, 105 x 105 mm -> 14660*0.45/(0.105*0.105**2)
    r = flexural_strength(14660, 0.450, 0.105, 0.105, 0.150, fracture_x_m=0.02)
    assert r.formula == "middle_third" and r.valid
    assert r.strength_Pa == pytest.approx(6_597.0 / 1.157625 * 1e3, rel=1e-12)  # 5.699 MPa
    assert r.strength_Pa / 1e6 == pytest.approx(5.70, abs=0.005)


def test_outside_middle_third_within_5_percent_uses_3Pa():
    # fracture 10 mm outside the 150 mm load span on a 450 mm span (5 % = 22.5 mm):
    # x = 75 + 10 = 85 mm from mid-span, a' = 225 - 85 = 140 mm; R = 3*P*a'/(b d^2)
    r = flexural_strength(10000, 0.450, 0.1, 0.1, 0.150, fracture_x_m=-0.085)
    assert r.formula == "outside_middle_third" and r.valid
    assert r.strength_Pa == pytest.approx(3 * 10000 * 0.140 / (0.1 * 0.01), rel=1e-12)  # 4.2 MPa


def test_far_outside_is_discarded():
    r = flexural_strength(10000, 0.450, 0.1, 0.1, 0.150, fracture_x_m=0.1)  # 25 mm > 22.5 mm outside
    assert not r.valid and r.formula == "not_valid"


def test_centre_point_and_general_four_point():
    assert flexural_strength(1000, 0.3, 0.1, 0.1, 0.0).strength_Pa == pytest.approx(1.5 * 1000 * 0.3 / 1e-3)
    # load span 100 mm on 300 mm span: shear span a = 100 mm, R = 3 P a / (b d^2)
    r = flexural_strength(1000, 0.3, 0.1, 0.1, 0.1)
    assert r.strength_Pa == pytest.approx(3 * 1000 * 0.1 / 1e-3)


@pytest.mark.parametrize("bad", [dict(peak_load_N=-1), dict(span_m=0), dict(load_span_m=0.5)])
def test_bad_arguments_are_refused(bad):
    kw = dict(peak_load_N=1000, span_m=0.45, width_m=0.1, depth_m=0.1, load_span_m=0.15) | bad
    with pytest.raises(ValueError, match=list(bad)[0]):
        flexural_strength(**kw)


def test_locate_main_crack_finds_band_and_height():
    rng = np.random.default_rng(0)
    x = rng.uniform(-0.2, 0.2, 5000)
    z = rng.uniform(0.0, 0.1, 5000)
    open_ = (np.abs(x - 0.031) < 0.006) & (z < 0.07)
    c = locate_main_crack(x, z, open_, bottom_z_m=0.0, depth_m=0.1, bin_m=0.01)
    assert c.found
    assert c.x_m == pytest.approx(0.031, abs=0.003)
    assert c.height_m == pytest.approx(0.07, abs=0.003)
    none = locate_main_crack(x, z, np.zeros_like(open_), 0.0, 0.1, 0.01)
    assert not none.found and np.isnan(none.x_m)


def test_validity_flags_punching_without_cracked_bonds():
    crack = locate_main_crack(np.array([0.0]), np.array([0.0]), np.array([False]), 0.0, 0.1, 0.01)
    v = check_validity(crack, 0.96, np.array([-0.225, -0.075, 0.075, 0.225]), 0.01, None, None)
    assert not v.valid and v.mode == "bearing"
    assert "0.96" in v.reasons[0]


def test_validity_accepts_flexural_crack_and_flags_crack_at_support():
    x = np.linspace(-0.2, 0.2, 401)
    z = np.tile(np.linspace(0, 0.1, 11), 41)[:401]
    open_ = (np.abs(x) < 0.01) & (z < 0.08)
    crack = locate_main_crack(x, z, open_, 0.0, 0.1, 0.01)
    bearings = np.array([-0.225, -0.075, 0.075, 0.225])
    ok = check_validity(crack, 25.0, bearings, 0.01, first_crack_x_m=0.0, first_crack_z_rel=0.0)
    assert ok.valid and ok.mode == "flexural"
    bad = check_validity(crack, 25.0, bearings, 0.01, first_crack_x_m=0.222, first_crack_z_rel=0.5)
    assert not bad.valid and bad.mode == "bearing" and bad.crack_start_near_bearing


def test_validity_an_unstable_run_is_never_flexural_whatever_its_crack():
    """After a blow-up every bond reads as open: the crack map looks like a perfect flexural crack."""
    x = np.linspace(-0.2, 0.2, 401)
    z = np.tile(np.linspace(0, 0.1, 11), 41)[:401]
    crack = locate_main_crack(x, z, (np.abs(x) < 0.01) & (z < 0.08), 0.0, 0.1, 0.01)
    bearings = np.array([-0.225, -0.075, 0.075, 0.225])
    why = "numerical instability: kinetic energy 5.67 J exceeded twice the work put in (2.19 J)"
    v = check_validity(crack, 25.0, bearings, 0.01, 0.0, 0.0, instability=why)
    assert not v.valid and v.mode == "unstable" and v.reasons == [why]
    assert check_validity(crack, 25.0, bearings, 0.01, 0.0, 0.0).mode == "flexural"


def test_validity_a_local_crack_under_a_bearing_that_the_beam_carried_on_past_is_no_failure():
    """A first macro-crack under a loading nose at 46 % of the peak, then a full-depth flexural crack
    30 mm away in the middle third: seating damage under a coarse particle, the run is valid (with a
    note); the same crack opening at 95 % of the peak, or where the main crack then runs, is a
    bearing failure."""
    x = np.linspace(-0.2, 0.2, 401)
    z = np.tile(np.linspace(0, 0.1, 11), 41)[:401]
    open_ = (np.abs(x - 0.045) < 0.01) & (z < 0.08)
    crack = locate_main_crack(x, z, open_, 0.0, 0.1, 0.01)
    bearings = np.array([-0.225, -0.075, 0.075, 0.225])
    ok = check_validity(crack, 25.0, bearings, 0.015, 0.077, 0.95, first_crack_load_fraction=0.46)
    assert ok.valid and ok.mode == "flexural" and not ok.crack_start_near_bearing
    assert ok.reasons and ok.reasons[0].startswith("note:") and "46 %" in ok.reasons[0]
    late = check_validity(crack, 25.0, bearings, 0.015, 0.077, 0.95, first_crack_load_fraction=0.95)
    assert not late.valid and late.mode == "bearing"
    there = check_validity(crack, 25.0, bearings, 0.015, 0.050, 0.95, first_crack_load_fraction=0.46)
    assert there.valid  # 50 mm: not within 15 mm of a bearing at all
    crack2 = locate_main_crack(x, z, (np.abs(x - 0.065) < 0.01) & (z < 0.08), 0.0, 0.1, 0.01)
    same = check_validity(crack2, 25.0, bearings, 0.015, 0.070, 0.95, first_crack_load_fraction=0.46)
    assert not same.valid and same.mode == "bearing"  # the main crack runs from where it opened
