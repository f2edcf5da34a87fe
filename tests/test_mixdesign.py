"""dem.model.concrete against hand-computed values of the cited relations."""

from pathlib import Path

import pytest

from dem.model import concrete

SEED_MASSES = {"portland_pozzolan_cement": 396.0, "fine_aggregate": 744.0, "coarse_aggregate": 1707.0, "water": 181.0}
SEED_SG = {"portland_pozzolan_cement": 3.15, "fine_aggregate": 2.65, "coarse_aggregate": 2.65, "water": 1.0}


def test_water_cement_ratio_seed():
    assert concrete.water_cement_ratio(181, 396) == pytest.approx(0.457070707, rel=1e-8)


def test_abrams_calibrated_on_seed_reproduces_base_and_slope():
    law = concrete.seed_abrams_law()
    # A = 25.13 * 7**(181/396): ln 7 * 0.4570707 = 0.889418 -> e^ = 2.433713 -> A = 61.159
    assert law.A_MPa == pytest.approx(61.159, abs=2e-3)
    assert law.fc_MPa(181 / 396) == pytest.approx(25.13, rel=1e-12)
    # w/c 0.40: 7**0.4 = 2.177906 -> 61.159/2.177906 = 28.081 MPa
    assert law.fc_MPa(0.40) == pytest.approx(28.081, abs=2e-3)
    assert law.wc_for_fc(28.081) == pytest.approx(0.40, abs=1e-4)


def test_abrams_two_point_fit_recovers_constants():
    truth = concrete.AbramsLaw(96.0, 7.0)
    law = concrete.AbramsLaw.fit_two_points(truth.fc_MPa(0.4), 0.4, truth.fc_MPa(0.6), 0.6)
    assert law.A_MPa == pytest.approx(96.0, rel=1e-10) and law.B == pytest.approx(7.0, rel=1e-10)
    with pytest.raises(ValueError):
        concrete.AbramsLaw(50.0, 0.9)  # strength rising with w/c


def test_mc2010_tensile_strength_both_branches():
    # fcm 25.13 -> fck 17.13; 17.13**(2/3) = 6.64515 -> 0.3 * = 1.99354
    assert concrete.fctm_MPa(25.13) == pytest.approx(1.99354, abs=1e-4)
    # fcm 68 -> fck 60 > C50: 2.12 ln(1 + 6.8) = 2.12 * 2.054124 = 4.35474
    assert concrete.fctm_MPa(68.0) == pytest.approx(4.35474, abs=1e-4)
    with pytest.raises(ValueError):
        concrete.fctm_MPa(7.0)  # fck <= 0


def test_mc2010_flexural_size_factor():
    # 105**0.7 = e^(0.7*4.653960) = e^3.257772 = 25.99148 ; 0.06 * = 1.559489 ; alpha = 1.559489/2.559489 = 0.609298
    assert concrete.flexural_size_factor(105) == pytest.approx(0.609298, abs=1e-5)
    assert concrete.fct_fl_MPa(2.0, 105) == pytest.approx(2.0 / 0.609298, rel=1e-5)
    # deep beams: alpha_fl -> 1, flexural strength -> axial strength
    assert concrete.flexural_size_factor(1e7) > 0.999


def test_mc2010_modulus_fracture_energy_splitting():
    # 21.5 * (2.513)**(1/3) = 21.5 * 1.359549 = 29.2303
    assert concrete.eci_GPa(25.13) == pytest.approx(29.2303, abs=1e-3)
    # basalt alpha_E 1.2, fcm 38: 21.5*1.2*3.8**(1/3) = 25.8*1.560491 = 40.2607
    assert concrete.eci_GPa(38.0, "basalt") == pytest.approx(40.2607, abs=1e-3)
    # alpha_i = 0.8 + 0.2*25.13/88 = 0.857114
    assert concrete.ec_GPa(25.13) == pytest.approx(0.857114 * 29.2303, abs=1e-3)
    assert concrete.ec_GPa(100.0) == pytest.approx(concrete.eci_GPa(100.0))  # alpha_i capped at 1
    # 73 * 25.13**0.18 = 73 * 1.786636 = 130.424 N/m
    assert concrete.fracture_energy_N_per_m(25.13) == pytest.approx(130.424, abs=1e-2)
    assert concrete.fct_from_splitting_MPa(2.86) == 2.86  # alpha_sp = 1.0
    with pytest.raises(ValueError):
        concrete.eci_GPa(30, "granite-ish")


def test_absolute_volume_flags_seed_mix():
    v = concrete.absolute_volume(SEED_MASSES, SEED_SG)
    # 396/3150 + 744/2650 + 1707/2650 + 181/1000 = 0.125714 + 0.280755 + 0.644151 + 0.181 = 1.231620
    assert v.total_m3 == pytest.approx(1.231620, abs=1e-6)
    assert v.mass_sum_kg_m3 == 3028.0
    assert not v.ok and "+23.2 %" in v.note


def test_absolute_volume_accepts_proportioned_mix():
    # 350/3150 + 175/1000 + 700/2650 + 0.02 air = 0.570261 -> coarse fills 0.429739 m3 = 1138.81 kg
    masses = {"cement": 350, "water": 175, "fine": 700, "coarse": 1138.81}
    sg = {"cement": 3.15, "water": 1.0, "fine": 2.65, "coarse": 2.65}
    v = concrete.absolute_volume(masses, sg, air_percent=2.0)
    assert v.total_m3 == pytest.approx(1.0, abs=1e-5) and v.ok and v.note == ""
    # 3 % too much coarse aggregate by volume is outside the +-2 % tolerance
    masses["coarse"] += 0.03 * 2650
    assert not concrete.absolute_volume(masses, sg, air_percent=2.0).ok
    with pytest.raises(ValueError, match="specific gravity"):
        concrete.absolute_volume({"cement": 350, "slag": 50}, {"cement": 3.15})


def test_mix_targets_seed_base_mix():
    t = concrete.mix_targets(396, 181, concrete.seed_abrams_law(), masses_kg_m3=SEED_MASSES, specific_gravities=SEED_SG)
    assert t.fc_MPa == pytest.approx(25.13)
    assert t.ft_split_MPa == pytest.approx(1.99354, abs=1e-4)
    assert t.fct_fl_MPa == pytest.approx(1.99354 / 0.609298, abs=1e-3)
    assert t.E_GPa == pytest.approx(29.2303, abs=1e-3)
    assert t.volume is not None and not t.volume.ok
    assert set(t.relations) >= {"fc_MPa", "fctm_MPa", "E_GPa", "GF_N_per_m"}
    # lower w/c -> stronger and stiffer, by the same relations
    t2 = concrete.mix_targets(396, 0.40 * 396, concrete.seed_abrams_law())
    assert t2.fc_MPa == pytest.approx(28.081, abs=2e-3)
    assert t2.fctm_MPa == pytest.approx(0.3 * (28.081 - 8) ** (2 / 3), abs=1e-3)


def test_read_mix_csv_seed_and_errors(tmp_path):
    df = concrete.read_mix_csv(Path(__file__).resolve().parents[1] / "data" / "seed" / "mix.csv")
    masses = dict(zip(df["material"], df["kg_per_m3"]))
    assert concrete.ingredient_kg_m3(masses, "cement") == 396 and concrete.ingredient_kg_m3(masses, "water") == 181
    bad = tmp_path / "mix.csv"
    bad.write_text("material,kg_per_m3\ncement,396\nwater,abc\n")
    with pytest.raises(ValueError, match=r"mix.csv: line 3: column 'kg_per_m3'"):
        concrete.read_mix_csv(bad)
    bad.write_text("material,kg\ncement,396\n")
    with pytest.raises(ValueError, match="missing column 'kg_per_m3'"):
        concrete.read_mix_csv(bad)


# ------------------------------------------------------------------ dem.mix.whatif (issue 8): mix table,
# targets, scaled parameters
from dem.mix import whatif  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
MIXES = REPO / "data" / "mixes.csv"
MATERIAL = REPO / "data" / "seed" / "material.yaml"


def test_shipped_mix_table():
    m = whatif.read_mixes(MIXES, root=REPO)
    assert list(m) == ["base", "wc040", "wc050", "coarse_sand", "coarse19"]
    assert m["base"].wc == pytest.approx(181 / 396)
    assert m["wc040"].wc == pytest.approx(0.40, abs=1e-12) and m["wc050"].wc == pytest.approx(0.50, abs=1e-12)
    # seed Table 1: 396 + 181 + 744 + 1707 = 3028 kg; absolute volume 1.231620 m3 (hand sum above)
    v = whatif.mix_volume(m["base"])
    assert v.mass_sum_kg_m3 == 3028.0 and v.total_m3 == pytest.approx(1.231620, abs=1e-6) and not v.ok
    # the w/c variants trade cement for sand at equal absolute volume (ACI 211.1 way):
    # 452.5/3150 + 0.181 + 696.5/2650 + 1707/2650 = 0.143651 + 0.181 + 0.262830 + 0.644151 = 1.231632
    assert whatif.mix_volume(m["wc040"]).total_m3 == pytest.approx(1.231632, abs=2e-6)
    assert whatif.mix_volume(m["wc050"]).total_m3 == pytest.approx(v.total_m3, abs=2e-5)
    assert m["coarse_sand"].fine_sieve.endswith("fine_coarse_sand.csv")
    assert Path(m["coarse_sand"].fine_sieve).is_file()
    assert m["coarse19"].coarse_sieve.endswith("coarse_no67.csv")


def test_psd_difference_of_two_known_distributions():
    import numpy as np

    from dem.geometry.sizes import GradedSizes

    a = GradedSizes(edges=np.array([4.75e-3, 9.5e-3, 19e-3]), mass_fractions=np.array([0.5, 0.5]), q=4.0,
                    mass_fraction_resolved=1.0, dmin_real=4.75e-3)
    b = GradedSizes(edges=a.edges, mass_fractions=np.array([0.6, 0.4]), q=4.0, mass_fraction_resolved=1.0,
                    dmin_real=4.75e-3)
    assert whatif.psd_difference_pp(a, a) == 0.0
    assert whatif.psd_difference_pp(a, b) == pytest.approx(10.0, abs=1e-12)  # at 9.5 mm: 60 % vs 50 %
    c = GradedSizes(edges=np.array([4.75e-3, 9.5e-3, 12.5e-3]), mass_fractions=np.array([0.5, 0.5]), q=4.0,
                    mass_fraction_resolved=1.0, dmin_real=4.75e-3)
    # at 12.5 mm: c is complete (100 %), a has 50 % + 50 % * ln(12.5/9.5)/ln(19/9.5) (log-linear inside)
    import math
    assert whatif.psd_difference_pp(a, c) == pytest.approx(100 * (0.5 - 0.5 * math.log(12.5 / 9.5) / math.log(2)),
                                                           rel=1e-12)


def test_grading_groups_of_the_shipped_mixes():
    """The w/c what-ifs move a little sand (ACI 211.1): their resolved sizes stay within the sieve
    analysis's repeatability of the base's and share its packing; the coarser sand (more of it
    retained on 4.75 mm) and the 19 mm coarse aggregate do not."""
    import numpy as np

    import gradation

    m = whatif.read_mixes(MIXES, root=REPO)
    g = whatif.grading_groups(m, "base")
    assert g == {"base": "base", "wc040": "base", "wc050": "base", "coarse_sand": "coarse_sand",
                 "coarse19": "coarse19"}
    # independent: the resolved mass above 4.75 mm by hand from the two sieve analyses -- fraction of
    # the resolved mass in 4.75-9.5 mm = (F r_F + C r_C) / (F R_F + C R_C), r = % retained between
    # 4.75 and 9.5 mm, R = % retained above 4.75 mm
    def share(mix):
        out = []
        for agg, kg in ((mix.fine_sieve, mix.fine_kg_m3), (mix.coarse_sieve, mix.coarse_kg_m3)):
            res = gradation.analyze(agg)
            pp = dict(zip(np.round(res.sieve_mm, 3), res.percent_passing))
            out.append((kg * (pp.get(9.5, 100.0) - pp[4.75]), kg * (100.0 - pp[4.75])))
        return sum(o[0] for o in out) / sum(o[1] for o in out)

    d = 100 * abs(share(m["wc040"]) - share(m["base"]))
    assert d < whatif.GRADING_TOL_PP
    a, b = whatif.resolved_sizes(m["wc040"]), whatif.resolved_sizes(m["base"])
    assert whatif.psd_difference_pp(a, b) == pytest.approx(d, rel=1e-9)  # the largest gap is at 9.5 mm
    assert whatif.resolved_sizes(m["coarse19"]).d_max == pytest.approx(0.025)


HEADER = "name,cement_kg_m3,water_kg_m3,fine_kg_m3,coarse_kg_m3,fine_sieve,coarse_sieve"
ROW = "base,396,181,744,1707,data/aggregates/fine.csv,data/aggregates/coarse.csv"


@pytest.mark.parametrize("text, match", [
    ("name,cement_kg_m3\nbase,396\n", r"missing column 'water_kg_m3'"),
    (HEADER + ",colour\n" + ROW + ",red\n", r"unknown column\(s\) \['colour'\]"),
    (HEADER + "\n", "no mix rows"),
    (HEADER + "\n" + ROW + "\n" + ROW.replace("181", "abc") .replace("base", "b2") + "\n",
     r"line 3 \(mix 'b2'\): column 'water_kg_m3': 'abc' is not a number"),
    (HEADER + "\n" + ROW.replace(",396,", ",0.396,") + "\n", r"line 2 \(mix 'base'\): column 'cement_kg_m3': 0.396 outside"),
    (HEADER + "\n" + ROW + "\n" + ROW + "\n", r"line 3 \(mix 'base'\): column 'name': mix 'base' listed twice"),
    (HEADER + "\n" + ROW.replace("base", "my mix") + "\n", r"line 2: column 'name': 'my mix' must be"),
    (HEADER + "\n" + ROW.replace("fine.csv", "nope.csv") + "\n", r"column 'fine_sieve': sieve table .*nope.csv not found"),
    (HEADER + ",air_percent\n" + ROW + ",35\n", r"column 'air_percent': 35 outside"),
])
def test_mix_table_errors_name_file_line_column(tmp_path, text, match):
    p = tmp_path / "mixes.csv"
    p.write_text(text)
    with pytest.raises(whatif.MixTableError, match=match) as e:
        whatif.read_mixes(p, root=REPO)
    assert str(p) in str(e.value)


def test_mix_targets_anchored_on_the_base_mix():
    m = whatif.read_mixes(MIXES, root=REPO)
    mat = {"E": 30e9, "nu": 0.2, "fc": 25.13e6, "ft_split": 2.86e6}
    base = whatif.mix_targets_dict(m["base"], m["base"], mat)
    assert base["targets"] == pytest.approx(mat)  # the base mix reproduces the calibration's targets
    t = whatif.mix_targets_dict(m["wc040"], m["base"], mat)
    # Abrams (B = 7, A on 25.13 MPa at 181/396): 28.0817 MPa at 0.40 (see above);
    # MC2010 5.1-3a ratio ((28.0817-8)/(25.13-8))^(2/3) = (1.172312)^(2/3) = 1.111804
    # MC2010 5.1-21 ratio (28.0817/25.13)^(1/3) = (1.117457)^(1/3) = 1.037712
    assert t["targets"]["fc"] == pytest.approx(28.0817e6, rel=2e-5)
    assert t["ratios"]["ft_split"] == pytest.approx(1.111804, abs=2e-5)
    assert t["targets"]["ft_split"] == pytest.approx(2.86e6 * 1.111804, rel=2e-5)
    assert t["targets"]["E"] == pytest.approx(30e9 * 1.037712, rel=2e-5)
    assert t["targets"]["nu"] == 0.2
    # GF (MC2010 5.1-9) ratio (1.117457)^0.18 = 1.020191
    assert t["ratios"]["GF"] == pytest.approx(1.020191, abs=2e-5)
    assert not t["volume_ok"] and "+23.2 %" in t["volume_note"]
    # unanchored: the relations' own values (fctm(28.0817) = 0.3 * 20.0817^(2/3) = 0.3 * 7.38811 = 2.21643)
    a = whatif.mix_targets_dict(m["wc040"], m["base"], mat, anchor="none")
    assert a["targets"]["ft_split"] == pytest.approx(2.21643e6, rel=2e-5)
    with pytest.raises(whatif.MixTableError, match="anchor"):
        whatif.mix_targets_dict(m["wc040"], m["base"], mat, anchor="sideways")


def _calibration():
    from dem.model.cpm import CpmParams

    p = CpmParams(young=21.7e9, ktkn=0.218, eps0=5.5e-5, sigma_t=1.3955e6, tan_phi=0.896)
    achieved = {"E": 30.0002e9, "nu": 0.2008, "fc": 20.67e6, "ft_split": 2.8604e6}
    slopes = {"lever": "tan_phi", "dlnR_dlntanphi": 0.1368, "dnu_dktkn": -0.2586, "E_per_young": 1.38}
    return dict(params=p, achieved=achieved, slopes=slopes)


def test_scaled_params_follow_the_exact_scaling_laws():
    m = whatif.read_mixes(MIXES, root=REPO)
    mat = {"E": 30e9, "nu": 0.2, "fc": 25.13e6, "ft_split": 2.86e6}
    cal = _calibration()
    p0 = cal["params"]
    pb, ib = whatif.scaled_params(cal, whatif.mix_targets_dict(m["base"], m["base"], mat))
    assert pb.young == pytest.approx(p0.young, rel=1e-12) and pb.eps0 == pytest.approx(p0.eps0, rel=1e-12)
    t = whatif.mix_targets_dict(m["wc040"], m["base"], mat)
    p, info = whatif.scaled_params(cal, t)
    rE, rft = t["ratios"]["E"], t["ratios"]["ft_split"]
    assert p.young / p0.young == pytest.approx(rE, rel=1e-12)  # young ∝ E
    assert (p.young * p.eps0) / (p0.young * p0.eps0) == pytest.approx(rft, rel=1e-12)  # young·eps0 ∝ ft
    s = lambda q: q.sigma_t / (q.young * q.eps0)  # noqa: E731
    assert s(p) == pytest.approx(s(p0), rel=1e-12)
    assert (p.ktkn, p.tan_phi, p.rel_ductility) == (p0.ktkn, p0.tan_phi, p0.rel_ductility)
    # the model keeps its fc/ft (20.67/2.8604): fc 20.67 * 1.111804 = 22.981 MPa against 28.08 targeted
    assert info["fc_model_MPa"] == pytest.approx(20.67 * 1.111804, rel=2e-5)
    assert info["fc_model_rel_error"] == pytest.approx(22.9809 / 28.0817 - 1, abs=1e-4)
    # model GF ∝ ft²/E: 1.111804² / 1.037712 = 1.191185, against MC2010's 1.020191
    assert info["GF_ratio_model"] == pytest.approx(1.191185, abs=2e-5)
    # follow: the fc/ft change of the mix (1.117457/1.111804 = 1.005085) through the calibration's
    # slope; the uniform model's 0.137 is refused by dem.calibration as out of reach, a lever of
    # slope 0.5 (s) takes s x 1.005085^(1/0.5) = 1.010196
    from dem.calibration import CalibrationError

    with pytest.raises(CalibrationError, match="out of the model's reach"):
        whatif.scaled_params(cal, t, fc_ratio="follow")
    cal_s = dict(cal, slopes={"lever": "s", "dlnR_dls": 0.5, "dlnR_dlns": 0.5, "dnu_dktkn": -0.2586})
    pf, _ = whatif.scaled_params(cal_s, t, fc_ratio="follow")
    assert s(pf) / s(p0) == pytest.approx(1.010196, rel=1e-5)
    with pytest.raises(whatif.MixTableError, match="fc_ratio"):
        whatif.scaled_params(cal, t, fc_ratio="guess")


def test_targets_and_params_stage_files(tmp_path):
    import json

    import stageio
    from dem.calibration import Targets, write_calibration

    m = whatif.read_mixes(MIXES, root=REPO)
    cal = _calibration()
    cal_h5 = tmp_path / "cal.h5"
    write_calibration(cal_h5, dict(cal, rel_error={}, converged=False, runs=9, history=[]),
                      Targets(), None, {"seeds": [1]})
    th5 = tmp_path / "targets.h5"
    res = whatif.run_targets_stage(th5, m["wc050"].to_dict(), m["base"], MATERIAL)
    a = stageio.stage_attrs(th5, whatif.STAGE_TARGETS)
    assert a["params"]["mix"]["water_kg_m3"] == 181 and "fine_sieve" not in a["params"]["mix"]
    assert whatif.read_targets(th5)["targets"] == pytest.approx(res["targets"])
    ph5 = tmp_path / "params.h5"
    whatif.run_params_stage(ph5, th5, cal_h5)
    d = whatif.read_params(ph5)
    # readable by dem.experiments.flexure.run_stage as material_h5 (attr cpm_params, CpmParams fields)
    from dem.model.cpm import CpmParams

    assert json.loads(stageio.stage_attrs(ph5, whatif.STAGE_PARAMS)["cpm_params"]) == d["cpm_params"]
    q = CpmParams(**d["cpm_params"])
    assert q.young / cal["params"].young == pytest.approx(res["ratios"]["E"], rel=1e-12)
    with pytest.raises(whatif.MixTableError):
        whatif.run_params_stage(tmp_path / "p2.h5", th5, tmp_path / "missing.h5")
    assert not (tmp_path / "p2.h5").exists()
