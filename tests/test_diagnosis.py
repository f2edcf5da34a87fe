"""dem.diagnosis end to end: locate on a pure compliance change, diagnose concealed surrogate
records (richer generator than the baseline: benchmarks.synth), a null record, the CLI."""
import json
import math

import numpy as np
import pytest

from dem.diagnosis import HingeSimulator, diagnose
from dem.diagnosis.core import baseline_input, calibrate_references
from dem.diagnosis.fit import Evaluator
from dem.diagnosis.locate import align, compare, locate
from dem.diagnosis.simulator import SimInput
from benchmarks.synth import LAB_COMPLIANCE, generate, make_batch
from dem.lab.records import load_record


@pytest.fixture(scope="module")
def batch_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("diag")
    b = make_batch(1)
    refs = [generate(d / f"ref{i}", b, None, "reference", seed=100 + i) for i in range(2)]
    return d, b, [d / "ref0", d / "ref1"]


def test_locate_pure_compliance_flags_stiffness_not_peak(batch_dir):
    d, b, refs = batch_dir
    generate(d / "c", b, "compliance", "seed", seed=7, params={"factor": 2.0})
    rec = load_record(d / "c")
    cal = calibrate_references([load_record(r) for r in refs], HingeSimulator())
    inp, C0, _ = baseline_input(rec, cal)
    al = align(rec)
    ev = Evaluator(rec, al, HingeSimulator(), inp, C0)
    mm = {m.regime: m for m in locate(al, compare(al, ev.baseline_curve))}
    assert mm["initial_stiffness"].flagged and mm["initial_stiffness"].value > 0  # model stiffer than record
    assert not mm["initial_stiffness_net"].flagged  # the yoke does not see the machine
    # the machine does not change the peak: the same specimen without the extra compliance has
    # the same peak mismatch (whatever the specimen's own scatter makes it)
    generate(d / "c0", b, None, "seed", seed=7)
    rec0 = load_record(d / "c0")
    al0 = align(rec0)
    ev0 = Evaluator(rec0, al0, HingeSimulator(), baseline_input(rec0, cal)[0], C0)
    mm0 = {m.regime: m for m in locate(al0, compare(al0, ev0.baseline_curve))}
    assert mm["peak"].value == pytest.approx(mm0["peak"].value, abs=2.0)  # sampling of the peak
    assert not mm0["initial_stiffness"].flagged


# seeds: specimen 7 of batch 1 is a 3-sigma weak normal specimen of the richer generator (peak
# 17 % below the batch's prediction, its own strength field), which the diagnosis rightly flags:
# the null and surface-damage cases use ordinary specimens (8, 10)
@pytest.mark.parametrize("effect,batch,seed,geometry,params", [
    (None, 1, 8, "seed", None),
    ("compliance", 1, 7, "seed", None),
    ("flaw", 2, 3, "seed", {"depth_rel": 0.3, "x_rel": 0.6}),  # a deep flaw outside the middle third
    ("surface_damage", 1, 10, "seed", None),
])
def test_diagnose_names_concealed_effect(tmp_path, effect, batch, seed, geometry, params):
    b = make_batch(batch)
    refs = []
    for i in range(2):
        generate(tmp_path / f"ref{i}", b, None, "reference", seed=100 + i)
        refs.append(tmp_path / f"ref{i}")
    truth = generate(tmp_path / "r", b, effect, geometry, seed=seed, params=params)
    d = diagnose(tmp_path / "r", HingeSimulator(), references=refs, budget=30)
    assert d.effect == (effect or "none"), (d.reason, d.candidates)
    if effect == "flaw":  # the improvement is the crack position (the curve may fit as well as before)
        assert d.fit_after["crack_position_error_mm"] < d.fit_before["crack_position_error_mm"]
    elif effect is not None:
        assert d.fit_after["rmse_N"] < d.fit_before["rmse_N"]
    if effect == "compliance":
        c = d.parameters["compliance_m_per_N"]["value"]
        assert c == pytest.approx(truth["params"]["compliance_m_per_N"], rel=0.35)
    if effect == "flaw":
        assert d.parameters["x_m"]["value"] == pytest.approx(truth["params"]["x_m"], abs=0.015)
    js = json.loads(d.to_json())
    for k in ("effect", "parameters", "mismatch", "fit_before", "fit_after", "candidates"):
        assert k in js
    assert "rmse_N" in js["fit_before"] and "peak_error_percent" in js["fit_after"]


def test_cli_json_and_plot(batch_dir, tmp_path, capsys):
    from dem.cli.diagnose import main
    d, b, refs = batch_dir
    generate(d / "n", b, "compliance", "seed", seed=5)
    png = tmp_path / "f.png"
    rc = main([str(d / "n"), "--reference", str(refs[0]), "--reference", str(refs[1]), "--json",
               "--plot", str(png), "--budget", "10"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["effect"] == "compliance"
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_cli_malformed_record_exit_2_names_file(batch_dir, tmp_path, capsys):
    from dem.cli.diagnose import main
    d, b, refs = batch_dir
    generate(tmp_path / "bad", b, None, "seed", seed=1)
    f = tmp_path / "bad" / "curve.csv"
    lines = f.read_text().splitlines()
    parts = lines[5].split(",")
    parts[1] = "nan"
    lines[5] = ",".join(parts)
    f.write_text("\n".join(lines) + "\n")
    png = tmp_path / "never.png"
    rc = main([str(tmp_path / "bad"), "--plot", str(png)])
    err = capsys.readouterr().err
    assert rc == 2 and "curve.csv" in err and "line 6" in err
    assert not png.exists()


def test_cli_unknown_simulator_exit_2(batch_dir, capsys):
    # (the DEM simulator is wired now, and a DEM diagnosis is a benchmark-sized run: an unknown
    # name checks the error path)
    from dem.cli.diagnose import main
    d, b, refs = batch_dir
    with pytest.raises(SystemExit) as e:
        main([str(refs[0]), "--simulator", "no_such_simulator"])
    assert e.value.code == 2 and "no_such_simulator" in capsys.readouterr().err


def test_allowance_from_references_rms_with_small_sample_inflation():
    """Independent arithmetic: peak errors +6 % and −6 % on two references -> rms √2·6 % = 8.49 %,
    beyond the specimen scatter 5.7 %: √(8.49² − 5.7²) = 6.29 %; a regime the references fit
    better than the floor keeps the floor; no references -> the stated defaults."""
    from types import SimpleNamespace as NS
    from dem.diagnosis.locate import Allowance

    def cmp(pe, se, pre_rms, pk):
        n = 10
        res = np.full(n, pre_rms)
        return NS(metrics={"peak_error_percent": pe, "stiffness_error_percent": se, "peak_displacement_error_percent": 1.0},
                  residual=res, n_crosshead=n, post_residual=np.zeros(0))
    pk = 1000.0
    al = NS(peak_N=pk, masks={"pre_peak": np.ones(10, bool)}, depth_m=0.1)
    a = Allowance.from_references([cmp(6.0, 0.1, 70.0, pk), cmp(-6.0, -0.1, 70.0, pk)], [al, al])
    assert a.peak == pytest.approx(math.sqrt(2 * 0.06**2 - 0.057**2))
    assert a.stiffness == Allowance.FLOORS["stiffness"]
    assert a.pre_peak == pytest.approx(math.sqrt(2 * 0.07**2 - 0.057**2))
    assert a.peak_displacement == Allowance.FLOORS["peak_displacement"]  # 1 % < the 10 % scatter
    assert "2 reference" in a.source
    d = Allowance.from_references([], [])
    assert d.source == "default" and d.peak == 0.04


def test_runner_up_evidence_ratio():
    from types import SimpleNamespace as NS
    from dem.diagnosis.fit import runner_up
    a = NS(name="flaw", delta_bic=40.0, explains=True, params={"depth_m": 0.01})
    b = NS(name="strength_scatter", delta_bic=37.0, explains=True, params={"cov": 0.2})
    c = NS(name="softening", delta_bic=60.0, explains=False, params={})  # does not explain: no rival
    ru = runner_up(a, [a, b, c])
    assert ru["name"] == "strength_scatter" and ru["bic_gap"] == pytest.approx(3.0)
    assert ru["evidence_ratio"] == pytest.approx(math.exp(1.5)) and ru["ambiguous"]
    b.delta_bic = 20.0
    assert not runner_up(a, [a, b, c])["ambiguous"]
    assert runner_up(None, [a, b]) is None
    # a chosen one that won by a rule, not by the BIC (a rival flags a regime the baseline had
    # right): a rival far ahead is no tie, one just ahead is
    b.delta_bic = 135.0
    ru = runner_up(a, [a, b, c])
    assert ru["bic_gap"] == pytest.approx(-95.0) and not ru["ambiguous"] and ru["not_told_apart"] == []
    b.delta_bic = 42.0
    assert runner_up(a, [a, b, c])["ambiguous"]


def _mismatches(**sev):
    """Located mismatches by regime with the given severities (flagged at >= FLAG)."""
    from dem.diagnosis.locate import FLAG, Mismatch
    return [Mismatch(r, v, flagged=v >= FLAG) for r, v in sev.items()]


@pytest.fixture
def F(monkeypatch):
    """dem.diagnosis.fit with locate() taking a candidate's "comparison" as its located mismatch
    (the decide() tests give each candidate its mismatch after the fit directly)."""
    import dem.diagnosis.fit as fit
    monkeypatch.setattr(fit, "locate", lambda al, after: after)
    return fit


def _cand(name, k, dbic, after):
    from dem.diagnosis.fit import CandidateFit
    c = CandidateFit(name, "material", {}, {}, k, 0, 1.0, 10, 0.0, comparison=after, curve=None)
    c.delta_bic = dbic
    return c


def test_decide_prefers_a_zero_parameter_prediction_and_needs_a_resolved_flag(F):
    """decide(): (1) a candidate that leaves every (marginal) flag where it was explains nothing;
    (2) a prediction with no free parameter within AMBIGUOUS_BIC_GAP of a fitted best one is the
    answer, outside that gap the better fit is."""
    mm = _mismatches
    before = mm(post_peak=2.7, peak=1.5)
    base = _cand("baseline", 0, 0.0, before)
    stays = _cand("surface_damage", 2, 40.0, mm(post_peak=2.2, peak=1.0))  # marginal flag not resolved
    sw = _cand("self_weight", 0, 35.0, mm(post_peak=1.0, peak=1.2))
    eff, chosen, _ = F.decide(before, base, [stays, sw], None)
    assert not stays.explains and sw.explains and eff == "self_weight"
    soft = _cand("softening", 2, 35.0 + F.AMBIGUOUS_BIC_GAP - 1.0, mm(post_peak=0.5, peak=0.5))
    soft.params = {"GF_factor": 0.4, "sigma1_ratio": 0.2}  # beyond the normal scatter of GF
    assert F.decide(before, base, [soft, sw], None)[0] == "self_weight"
    # outside the gap the better fit wins — unless the zero-parameter one is a known load that
    # leaves nothing flagged (test_decide_known_load_first_then_the_better_fit): here it leaves
    # the post-peak marginal flag (2.1)
    sw.comparison = mm(post_peak=2.1, peak=1.2)
    soft.delta_bic = 35.0 + F.AMBIGUOUS_BIC_GAP + 1.0
    assert F.decide(before, base, [soft, sw], None)[0] == "softening"
    # nothing resolved by anyone: with marginal flags only (< FLAG + 1) none, with a clear one unexplained
    eff, _, why = F.decide(before, base, [stays], None)
    assert eff == "none" and "marginal" in why
    before = mm(post_peak=3.5, peak=1.5)
    assert F.decide(before, _cand("baseline", 0, 0.0, before), [stays], None)[0] == "unexplained"
    # a marginal flag that a candidate resolves with a decisive gain is not waved away
    fix = _cand("surface_damage", 2, 40.0, mm(post_peak=1.0, peak=1.0))
    fix.comparison = mm(post_peak=1.0, peak=1.0)
    before = mm(post_peak=2.7, peak=1.5)
    assert F.decide(before, _cand("baseline", 0, 0.0, before), [fix], None)[0] == "surface_damage"


def test_small_budget_does_not_crash_a_refit_whose_quick_fit_spent_it(tmp_path):
    """The flaw's quick fit spends its grid of simulator calls before the optimiser starts; a budget
    smaller than that grid ends the refit (noted) instead of raising."""
    from dem.diagnosis.effects.flaw import Flaw

    generate(tmp_path / "f", make_batch(5), "flaw", "seed", seed=3)
    d = diagnose(tmp_path / "f", HingeSimulator(), budget=Flaw.QUICK_GRID - 2, candidates=["flaw"])
    fl = [c for c in d.candidates if c["name"] == "flaw"] if isinstance(d.candidates, list) else [d.candidates["flaw"]]
    assert fl and fl[0]["simulator_calls"] >= Flaw.QUICK_GRID


def test_decide_known_load_first_then_the_better_fit(F):
    """A known load (self_weight with the record's density, k = 0) that leaves every regime within
    tolerance and moves each flag by at least KNOWN_LOAD_MOVE is the answer even when a fitted
    rival scores better (what it gains beyond that is model error); one that leaves a flag, or
    moves it by less (a load too small to matter), is not."""
    mm = _mismatches
    before = mm(peak=3.6, post_peak=2.4)
    base = _cand("baseline", 0, 0.0, before)
    soft = _cand("softening", 2, 285.0, mm(peak=0.1, post_peak=0.1))
    soft.params = {"GF_factor": 0.27, "sigma1_ratio": 0.2}  # beyond GF's normal scatter
    sw = _cand("self_weight", 0, 263.0, mm(peak=1.1, post_peak=0.7))
    eff, chosen, why = F.decide(before, base, [soft, sw], None)
    assert eff == "self_weight" and chosen is sw and "known" in why
    # a known load that leaves only a marginal flag (post-peak 2.1 < FLAG + 1): still the answer
    sw2 = _cand("self_weight", 0, 263.0, mm(peak=1.1, post_peak=2.1))
    soft.explains = False
    eff, _, why = F.decide(before, base, [soft, sw2], None)
    assert eff == "self_weight" and "only marginal flags" in why
    # one that leaves a clear flag (a peak 10 tolerances off brought to 3.5): the better fit
    before2 = mm(peak=10.0, post_peak=2.4)
    sw4 = _cand("self_weight", 0, 263.0, mm(peak=3.5, post_peak=0.7))
    soft.explains = False
    assert F.decide(before2, _cand("baseline", 0, 0.0, before2), [soft, sw4], None)[0] == "softening"
    # a known load too small to matter (each flag moved by < 1 tolerance) is not the answer
    before = mm(post_peak=2.06)
    soft = _cand("softening", 2, 195.0, mm(post_peak=0.1))
    soft.params = {"GF_factor": 0.43, "sigma1_ratio": 0.3}
    sw3 = _cand("self_weight", 0, 15.5, mm(post_peak=1.95))
    assert F.decide(before, _cand("baseline", 0, 0.0, before), [soft, sw3], None)[0] == "softening"


def test_decide_none_when_an_effect_within_normal_variation_reproduces_the_mismatch(F):
    """A softening fit whose GF is within twice its normal scatter (|ln GF_factor| < 2·0.3) is the
    baseline's own parameter moved within its uncertainty: when it explains the flags at least as
    well as any significant candidate the answer is none; a significant candidate that scores
    better is named."""
    mm = _mismatches
    before = mm(post_peak=2.7, crack_height=3.1)
    base = _cand("baseline", 0, 0.0, before)
    soft = _cand("softening", 2, 30.0, mm(post_peak=0.1, crack_height=0.5))
    soft.params = {"GF_factor": 0.757, "sigma1_ratio": 0.265}
    eff, chosen, why = F.decide(before, base, [soft], None)
    assert eff == "none" and chosen is None and "normal variation" in why and not soft.explains
    # a significant rival that scores worse than the normal-variation fit: still none
    flaw = _cand("flaw", 2, 20.0, mm(post_peak=0.5, crack_height=0.5))
    assert F.decide(before, base, [soft, flaw], None)[0] == "none"
    # ... that scores better: named
    flaw.delta_bic = 40.0
    assert F.decide(before, base, [soft, flaw], None)[0] == "flaw"


def test_diagnose_names_self_weight_on_a_slender_beam_by_its_statics(tmp_path):
    """A slender beam (span 1.8 m, depth 80 mm) whose record states its density: the diagnosis
    names self_weight, and its (zero-parameter) prediction lowers the baseline's peak by exactly
    what statics gives, 2·M_sw/a, M_sw = w/2·(L²/4 − x²) − w·o²/2 at the hinge, w = ρ·g·b·d."""
    from dem.model.constants import G_STANDARD
    b = make_batch(2)
    for i in range(2):
        generate(tmp_path / f"ref{i}", b, None, "reference", seed=100 + i)
    generate(tmp_path / "sw", b, "self_weight", "slender", seed=2)
    d = diagnose(tmp_path / "sw", HingeSimulator(), references=[tmp_path / "ref0", tmp_path / "ref1"])
    assert d.effect == "self_weight"
    rec = load_record(tmp_path / "sw")
    rho = rec.material.density_kg_m3
    # nothing fitted: the density is the record's own
    assert d.parameters == {"density_kg_m3": {"value": rho, "uncertainty": 0.0, "at_bound": False}}
    sw = next(c for c in d.candidates if c["name"] == "self_weight")
    assert sw["predicted"] is True and sw["k"] == 0
    L, Lt, a = 1.8, 1.9, (1.8 - 0.6) / 2
    w = rho * G_STANDARD * 0.100 * 0.080
    x = d._base_curve.crack_x_m
    M = 0.5 * w * (L * L / 4 - x * x) - 0.5 * w * ((Lt - L) / 2) ** 2
    dP = float(d._base_curve.load_N.max() - d._best_curve.load_N.max())
    assert dP == pytest.approx(2 * M / a, rel=0.03)


def test_decide_with_nothing_flagged_tests_only_what_the_record_predicts(F):
    """No regime flagged: a fitted effect is never the answer, however much it gains (normal
    variation); an effect the record predicts (stated density / loading rate) is, when it gains
    more than DELTA_BIC_MIN, moves a regime one tolerance towards the record and flags nothing."""
    mm = _mismatches
    before = mm(peak=1.7, post_peak=1.1)
    base = _cand("baseline", 0, 0.0, before)
    fitted = _cand("strength_scatter", 1, 50.0, mm(peak=0.1, post_peak=0.5))
    assert F.decide(before, base, [fitted], None)[0] == "none"
    sw = _cand("self_weight", 0, 47.0, mm(peak=0.6, post_peak=1.0))
    sw.predicted = True
    eff, chosen, why = F.decide(before, base, [fitted, sw], None)
    assert eff == "self_weight" and chosen is sw and "predicts" in why
    sw.delta_bic = F.DELTA_BIC_MIN - 1.0  # not decisive
    assert F.decide(before, base, [fitted, sw], None)[0] == "none"
    sw.delta_bic = 47.0
    sw.comparison = mm(peak=0.9, post_peak=2.3)  # it flags the post-peak
    assert F.decide(before, base, [sw], None)[0] == "none"
    sw.comparison = mm(peak=1.0, post_peak=1.0)  # moves nothing by a tolerance
    assert F.decide(before, base, [sw], None)[0] == "none"
    # a regime pushed up a little but staying within WORSE_FLOOR is not made wrong (a rate
    # effect stiffens the beam by its DIF on E) ...
    rate = _cand("rate_effect", 1, 46.7, mm(peak=0.2, post_peak=1.0, initial_stiffness=1.09))
    rate.predicted, rate.params = True, {"strain_rate_per_s": 1e-3}
    before2 = mm(peak=1.9, post_peak=1.1, initial_stiffness=0.56)
    assert F.decide(before2, _cand("baseline", 0, 0.0, before2), [rate], None)[0] == "rate_effect"
    # ... one pushed beyond it is
    rate.comparison = mm(peak=0.2, post_peak=1.0, initial_stiffness=1.7)
    assert F.decide(before2, _cand("baseline", 0, 0.0, before2), [rate], None)[0] == "none"


def test_diagnose_tests_the_predicted_self_weight_on_a_null_slender_beam(tmp_path):
    """A slender beam made WITHOUT self weight whose record states its density: the predicted self
    weight is tried even when nothing is flagged, and rejected (it lowers the peak the record did
    not lose): the answer is none, and no fitted candidate was tried."""
    b = make_batch(2)
    for i in range(2):
        generate(tmp_path / f"ref{i}", b, None, "reference", seed=100 + i)
    generate(tmp_path / "n", b, None, "slender", seed=4)
    d = diagnose(tmp_path / "n", HingeSimulator(), references=[tmp_path / "ref0", tmp_path / "ref1"])
    assert d.effect == "none" and not d.mismatch
    assert [c["name"] for c in d.candidates] == ["self_weight"]
    assert d.candidates[0]["delta_bic"] < 0


def test_decide_names_a_candidate_that_removes_most_of_a_large_mismatch(F):
    """When no candidate removes every flag, the best significant one that removes at least
    PARTLY_EXPLAINED (80 %) of the mismatch beyond one tolerance, Σ max(0, s − 1)², is named
    (with the fraction and what is left in the reason); one that removes less (but at least
    HALF_EXPLAINED, 50 %) only when no other significant candidate comes within AMBIGUOUS_BIC_GAP
    of it (:func:`_dominant_partial`); else unexplained."""
    mm = _mismatches
    before = mm(peak=9.0, pre_peak=8.0, post_peak=3.7)  # excess 64 + 49 + 7.29 = 120.29
    base = _cand("baseline", 0, 0.0, before)
    half = _cand("softening", 2, 600.0, mm(peak=6.0, pre_peak=5.0, post_peak=1.0))  # 25 + 16: 66 % removed
    half.params = {"GF_factor": 0.3}
    eff, chosen, why = F.decide(before, base, [half], None)
    assert eff == "softening" and "removes 66%" in why and "partial" in why and "left: peak, pre_peak" in why
    rival = _cand("surface_damage", 2, 596.0, mm(peak=7.0, pre_peak=6.0, post_peak=1.0))  # 4 BIC behind: a tie
    rival.params = {"thickness_m": 0.02, "damage": 0.7}
    assert F.decide(before, base, [half, rival], None)[0] == "unexplained"
    third = _cand("softening", 2, 600.0, mm(peak=7.5, pre_peak=6.5, post_peak=1.0))  # 48 % removed: too little
    third.params = {"GF_factor": 0.3}
    assert F.decide(before, base, [third], None)[0] == "unexplained"
    # with only marginal flags, a candidate that removes half of them is not named (none, the marginal rule)
    marg = mm(peak=2.6, pre_peak=2.4)
    m_half = _cand("softening", 2, 8.0, mm(peak=2.1, pre_peak=1.9))
    m_half.params = {"GF_factor": 0.3}
    assert F.decide(marg, _cand("baseline", 0, 0.0, marg), [m_half], None)[0] == "none"
    most = _cand("flaw", 2, 400.0, mm(peak=1.0, pre_peak=1.0, post_peak=2.2, peak_displacement=4.1))
    eff, chosen, why = F.decide(before, base, [half, most], None)
    assert eff == "flaw" and chosen is most
    assert f"{1 - (1.2 ** 2 + 3.1 ** 2) / 120.29:.0%}" in why and "post_peak, peak_displacement" in why
    # one within the normal variation (GF within twice its scatter) is not named, however much it removes
    normal = _cand("softening", 2, 900.0, mm(peak=1.0, pre_peak=1.0, post_peak=2.2))
    normal.params = {"GF_factor": 0.9}
    assert F.decide(before, base, [normal], None)[0] == "unexplained"


def _refs_stating_E(tmp_path, batch, factor):
    """Two normal reference records whose record.yaml states ``factor`` × their batch's E."""
    import yaml
    refs = []
    for i in range(2):
        p = tmp_path / f"ref{i}"
        generate(p, batch, None, "reference", seed=300 + i)
        y = yaml.safe_load((p / "record.yaml").read_text())
        y["material"]["E_GPa"] = round(factor * y["material"]["E_GPa"], 3)
        (p / "record.yaml").write_text(yaml.safe_dump(y, sort_keys=False))
        refs.append(load_record(p))
    return refs


def test_references_measure_the_flexural_to_stated_modulus_ratio(tmp_path):
    """Companions whose stated E is 25 % above what their beams show (a cylinder's E, or another
    simulator's) give E_factor = 1/1.25 from the net deflection's slope, and the baseline of a
    record uses its stated E times it; without a deflection channel the ratio is not measured."""
    import pandas as pd
    b = make_batch(6)
    refs = _refs_stating_E(tmp_path, b, 1.25)
    sim = HingeSimulator()
    cal = calibrate_references(refs, sim)
    assert cal.E_factor == pytest.approx(1 / 1.25, rel=0.05)
    inp, _, notes = baseline_input(refs[0], cal)
    assert inp.material["E_Pa"] == pytest.approx(refs[0].material.E_GPa * 1e9 * cal.E_factor)
    assert "flexural-to-stated" in notes[0]
    # the same references without their deflection channel: not measured
    for i in range(2):
        p = tmp_path / f"nod{i}"
        generate(p, b, None, "reference", seed=300 + i)
        c = pd.read_csv(p / "curve.csv")
        c.drop(columns=["deflection_mm"]).to_csv(p / "curve.csv", index=False)
    assert calibrate_references([load_record(tmp_path / f"nod{i}") for i in range(2)], sim).E_factor == 1.0


def test_a_modulus_ratio_within_specimen_scatter_is_not_applied(tmp_path):
    """Stated E 3 % above the beams' (within 2·5 %/√2 = 7 % of a two-specimen mean): E_factor 1."""
    refs = _refs_stating_E(tmp_path, make_batch(6), 1.03)
    assert calibrate_references(refs, HingeSimulator()).E_factor == 1.0


def test_without_references_a_lab_compliance_does_not_hide_another_effect(tmp_path):
    """No companions, no stated compliance: the baseline's machine is rigid, so the lab's ordinary
    compliance in the crosshead is a mismatch.  Restrained rollers on top of it: compliance alone
    leaves the peak flagged, so the fitted compliance is taken as the lab's and the rest diagnosed
    on top of it — roller_friction, with the compliance in the notes.  A record whose only
    mismatch is the compliance keeps that answer."""
    b = make_batch(3)
    generate(tmp_path / "rf", b, "roller_friction", "seed", seed=5, params={"mu": 0.5})
    d = diagnose(tmp_path / "rf", HingeSimulator())
    assert d.effect == "roller_friction"
    assert any("crosshead compliance" in n and "taken as the lab's" in n for n in d.notes)
    assert not any("given by the user" in n or "machine taken as rigid" in n for n in d.notes)
    generate(tmp_path / "c", b, "compliance", "seed", seed=5, params={"factor": 2.0})
    assert diagnose(tmp_path / "c", HingeSimulator()).effect == "compliance"


def test_cli_reference_list_form_and_a_missing_record(batch_dir, tmp_path, capsys):
    """`--reference A B` (the issue's form) and `--reference A --reference B` give the same list; a
    list that swallowed RECORD_DIR is a clear error (exit 2), not a traceback."""
    from dem.cli.diagnose import build_parser, main
    d, b, refs = batch_dir
    p = build_parser()
    a1 = p.parse_args(["rec", "--reference", str(refs[0]), str(refs[1])])
    a2 = p.parse_args(["rec", "--reference", str(refs[0]), "--reference", str(refs[1])])
    assert a1.reference == a2.reference == [str(refs[0]), str(refs[1])] and a1.record == "rec"
    rc = main(["--reference", str(refs[0]), str(refs[1])])
    err = capsys.readouterr().err
    assert rc == 2 and "RECORD_DIR is missing" in err and "put RECORD_DIR first" in err


def test_decide_a_clear_flag_halved_but_still_far_off_is_not_explained(F):
    """A regime 14 tolerances off brought to 7 is not explained (EXPLAINED_MAX); brought to 3.9 it
    is (with the other flag resolved)."""
    mm = _mismatches
    before = mm(peak=14.0, post_peak=3.0)
    base = _cand("baseline", 0, 0.0, before)
    half = _cand("flaw", 2, 600.0, mm(peak=7.0, post_peak=1.0))
    F.decide(before, base, [half], None)
    assert not half.explains
    near = _cand("flaw", 2, 600.0, mm(peak=F.EXPLAINED_MAX - 0.1, post_peak=1.0))
    F.decide(before, base, [near], None)
    assert near.explains


def test_decide_a_fit_that_changes_the_model_by_less_than_a_tolerance_is_normal_variation(monkeypatch):
    """A marginal net-stiffness flag (2.22 tolerances: model 11.1 % stiffer, tolerance 5 %) that a
    fitted effect resolves by moving the model 0.95 tolerance (to 6.35 %) is within a normal
    specimen's variation: none (own_change < MIN_OWN_CHANGE); a fit that moves it by 2 tolerances
    is named."""
    import dem.diagnosis.fit as F
    from dem.diagnosis.locate import FLAG, Mismatch
    monkeypatch.setattr(F, "locate", lambda al, after: after)

    def net(v):
        return [Mismatch("initial_stiffness_net", abs(v) / 5.0, v, "%", flagged=abs(v) / 5.0 >= FLAG),
                Mismatch("peak", 0.3, 1.5, "%")]
    before = net(11.1)
    base = _cand("baseline", 0, 0.0, before)
    small = _cand("surface_damage", 2, 27.7, net(6.35))
    eff, chosen, why = F.decide(before, base, [small], None)
    assert small.change["initial_stiffness_net"] == pytest.approx(0.95)
    assert eff == "none" and chosen is None and "normal variation" in why and not small.explains
    big = _cand("surface_damage", 2, 27.7, net(1.1))
    assert F.decide(before, base, [big], None)[0] == "surface_damage" and big.change["initial_stiffness_net"] == pytest.approx(2.0)


def test_decide_known_load_when_the_better_rival_leaves_the_same_flags(F):
    """No candidate removes every flag (the stiffness is off by the specimen's own modulus): the
    flaw removes 86 % of the mismatch and scores better, but what the known self weight leaves
    (the stiffness) the flaw leaves too — the self weight is the answer.  When the known load
    leaves a flag the rival resolves, the rival is."""
    mm = _mismatches
    before = mm(initial_stiffness=3.3, peak=6.46)
    base = _cand("baseline", 0, 0.0, before)
    flaw = _cand("flaw", 2, 299.5, mm(initial_stiffness=3.2, peak=1.0))
    sw = _cand("self_weight", 0, 233.5, mm(initial_stiffness=3.3, peak=1.1))
    eff, chosen, why = F.decide(before, base, [flaw, sw], None)
    assert eff == "self_weight" and chosen is sw and "flaw leaves too" in why
    sw_left = _cand("self_weight", 0, 233.5, mm(initial_stiffness=3.3, peak=2.5))
    flaw.note = ""
    assert F.decide(before, base, [flaw, sw_left], None)[0] == "flaw"


def test_align_envelope_constant_deflection_and_a_short_curve(tmp_path):
    """align(): an unloading/reloading cycle before the peak is left out (the envelope is
    compared: the aligned rising branch matches the record without the cycle); a constant
    deflection channel (an unconnected yoke) is not used; a 12-sample curve aligns without a
    seating-toe estimate instead of raising."""
    from dem.lab.records import write_record
    generate(tmp_path / "n", make_batch(3), None, "seed", seed=4)
    r = load_record(tmp_path / "n")
    al0 = align(r)
    cv = r.curve.columns()
    t, P, x = cv["time_s"], cv["load_N"], cv["crosshead_mm"]
    i = int(np.searchsorted(P[: int(np.argmax(P))], 0.6 * P.max()))
    # unload to 20 % and reload along a stiffer line, 40 samples, inserted at sample i
    k = np.linspace(0, 1, 20)
    xu = x[i] - (x[i] - x[i - 30]) * np.concatenate([k, k[::-1]])
    Pu = P[i] * (1 - 0.8 * np.concatenate([k, k[::-1]]))
    tt = np.concatenate([t[: i + 1], t[i] + np.linspace(0.01, 0.9, 40) * (t[i + 1] - t[i]), t[i + 1:]])
    cyc = dict(cv, time_s=tt, load_N=np.concatenate([P[: i + 1], Pu, P[i + 1:]]),
               crosshead_mm=np.concatenate([x[: i + 1], xu, x[i + 1:]]),
               deflection_mm=np.zeros(len(tt)))
    write_record(tmp_path / "c", id="c", specimen=r.specimen, setup=r.setup, material=r.material, curve=cyc)
    al = align(load_record(tmp_path / "c"))
    assert any("behind its maximum" in n for n in al.notes)
    np.testing.assert_allclose(al.grid_load_N, np.interp(al.grid_m, al0.grid_m, al0.grid_load_N), atol=0.05 * al0.peak_N)
    assert al.peak_N == pytest.approx(al0.peak_N) and al.x_peak_m == pytest.approx(al0.x_peak_m, rel=0.02)
    assert al.deflection_m is None and any("constant" in n for n in al.notes)
    j = np.linspace(0, len(t) - 1, 12).round().astype(int)
    short = {kk: v[j] for kk, v in cv.items()}
    write_record(tmp_path / "s", id="s", specimen=r.specimen, setup=r.setup, material=r.material, curve=short)
    als = align(load_record(tmp_path / "s"))
    assert als.peak_N > 0 and len(als.grid_m) > 0


def test_decide_prefers_an_explaining_effect_the_record_predicts(F):
    """A record loaded far above the quasi-static rate: the rate effect it predicts explains the
    higher peak, and a fitted roller friction explains it too with a better BIC — the predicted
    one is the answer; when the rate effect does not explain the flags, roller friction is."""
    mm = _mismatches
    before = mm(peak=3.14, pre_peak=1.3)
    base = _cand("baseline", 0, 0.0, before)
    roller = _cand("roller_friction", 1, 335.7, mm(peak=0.87, pre_peak=0.2))
    rate = _cand("rate_effect", 1, 325.4, mm(peak=1.13, pre_peak=0.3))
    rate.params = {"strain_rate_per_s": 1e-3}  # MC2010 DIF 1.13 on ft: beyond 2 × 5.7 %
    rate.predicted = True
    eff, chosen, why = F.decide(before, base, [roller, rate], None)
    assert eff == "rate_effect" and chosen is rate and "predicts" in why
    rate2 = _cand("rate_effect", 1, 325.4, mm(peak=2.5, pre_peak=0.3))
    rate2.params, rate2.predicted = dict(rate.params), True
    assert F.decide(before, base, [roller, rate2], None)[0] == "roller_friction"


def test_cli_json_stdout_carries_only_the_json(batch_dir, capfd, monkeypatch):
    """With --json, whatever the computation writes to file descriptor 1 (LAPACK prints its
    'DLASCL' complaints there) goes to stderr: stdout parses as JSON."""
    import os

    import dem.diagnosis.core as core
    from dem.cli.diagnose import main
    d, b, refs = batch_dir
    real = core.diagnose

    def noisy(*a, **k):
        os.write(1, b" ** On entry to DLASCL parameter number 4 had an illegal value\n")
        print("a stray print")
        return real(*a, **k)
    monkeypatch.setattr(core, "diagnose", noisy)
    rc = main([str(refs[0]), "--reference", str(refs[0]), str(refs[1]), "--json", "--budget", "5",
               "--effects", "compliance"])
    out, err = capfd.readouterr()
    assert rc == 0, err
    assert out.lstrip().startswith("{"), out[:200]
    assert json.loads(out)["effect"] in ("none", "compliance")
    assert "DLASCL" in err and "a stray print" in err


def test_decide_prefers_an_explanation_that_flags_nothing_new_then_one_that_leaves_nothing(F):
    """Of two explaining candidates, one that flags a regime the baseline had within tolerance
    (a notch that makes the net stiffness too soft) loses to one that does not, whatever its BIC;
    of two that add nothing, one that leaves a marginal flag loses to one that leaves none."""
    mm = _mismatches
    before = mm(peak=9.9, post_peak=6.4, initial_stiffness_net=0.6)
    base = _cand("baseline", 0, 0.0, before)
    flaw = _cand("flaw", 2, 919.0, mm(peak=1.5, post_peak=1.4, initial_stiffness_net=2.9))
    scat = _cand("strength_scatter", 1, 824.0, mm(peak=1.9, post_peak=2.7, initial_stiffness_net=0.6))
    eff, chosen, why = F.decide(before, base, [flaw, scat], None)
    assert flaw.explains and scat.explains  # both pass the explaining rule (marginal flags allowed)
    assert eff == "strength_scatter" and "initial_stiffness_net 2.90" in why
    # nobody clean of new flags: the better BIC stays
    scat.comparison = mm(peak=1.9, post_peak=2.7, initial_stiffness_net=2.2)
    assert F.decide(before, base, [flaw, scat], None)[0] == "flaw"
    # a flag left where the baseline had it against none left: the clean one
    before = mm(peak=6.6, initial_stiffness_net=2.95, pre_peak=2.3)
    base = _cand("baseline", 0, 0.0, before)
    surf = _cand("surface_damage", 2, 340.6, mm(peak=1.7, initial_stiffness_net=2.3, pre_peak=0.4))
    flaw = _cand("flaw", 2, 332.7, mm(peak=0.6, initial_stiffness_net=0.1, pre_peak=1.0))
    eff, chosen, why = F.decide(before, base, [surf, flaw], None)
    assert eff == "flaw" and "leaves initial_stiffness_net 2.30 flagged" in why
    # and with no rival the one that leaves a marginal flag is still the answer
    assert F.decide(before, base, [surf], None)[0] == "surface_damage"


def test_strength_scatter_reports_the_cracked_section_and_a_weakest_link_cov_uncertainty():
    """strength_scatter's report: the cracked section's ft = ft·(1 + cov·z_n) (what the hinge's
    "expected" mode applies), and cov with the weakest-link spread σ_n/|z_n| added — checked
    against a Monte Carlo of the smallest of n standard normals."""
    from dem.diagnosis.effects.strength_scatter import StrengthScatter, min_normal_sd
    from dem.diagnosis.hinge import expected_min_normal

    rng = np.random.default_rng(0)
    for n in (1, 3, 10):
        mc = rng.standard_normal((200_000, n)).min(axis=1)
        assert min_normal_sd(n) == pytest.approx(mc.std(), rel=0.01)
    inp = SimInput(0.5, 0.1, 0.1, 0.45, 0.15, 1e-6, material={"E_Pa": 30e9, "ft_Pa": 3e6, "GF_N_per_m": 120.0})
    eff = StrengthScatter()
    p = {"cov": 0.2, "n_sections": 3.0, "moment_ratio": 1.0, "x_m": 0.01}
    rep = eff.report(p, {"cov": 0.01}, inp)
    zn = expected_min_normal(3.0)
    assert rep["weakest_section_ft_Pa"]["value"] == pytest.approx(3e6 * (1 + 0.2 * zn))
    assert rep["weakest_section_ft_Pa"]["derived"]
    assert rep["cov"]["uncertainty"] == pytest.approx(math.hypot(0.01, 0.2 * min_normal_sd(3.0) / abs(zn)))
    assert rep["cov"]["uncertainty"] > 0.5 * 0.2  # one specimen: cov known to within about ±90 %
    # the hinge applies the same factor to the section it cracks
    c = HingeSimulator().simulate(eff.apply(inp, p))
    assert c.info["crack_ft_factor"] == pytest.approx(eff.local_factor(p))


def test_band_slope_deming_is_right_for_noisy_and_for_smooth_finely_sampled_displacements():
    """The record's stiffness (Deming regression, errors in both channels): with a noisy
    displacement it is not diluted like least squares; with a smooth, finely sampled one (a fine
    encoder, an interpolating logger: δ·sxx ≫ spp) the root does not cancel to 0 (it did, and
    the stiffness error divided by it) but tends to least squares."""
    from dem.diagnosis.locate import _band_slope
    rng = np.random.default_rng(3)
    k_true = 1.0e8  # N/m
    x = np.linspace(0.0, 2.0e-4, 4000)
    P = k_true * x + rng.normal(0.0, 30.0, x.size)
    # smooth displacement, 4000 samples in the band's range: (before, the slope came out as 0)
    k, se = _band_slope(x + rng.normal(0.0, 1e-16, x.size), P, float(P.max()))
    assert k == pytest.approx(k_true, rel=0.01) and 0 < se < 0.01 * k_true
    # noisy displacement (σ_x = 10 µm against the band's 50 µm span): Deming stays unbiased, least
    # squares is diluted by var(x_true) / (var(x_true) + σ_x²) ≈ 0.68
    xn = x + rng.normal(0.0, 1e-5, x.size)
    k_d, _ = _band_slope(xn, P, float(P.max()))
    sel = (P >= 0.2 * P.max()) & (P <= 0.45 * P.max())
    k_ols = np.polyfit(xn[sel], P[sel], 1)[0]
    assert k_d == pytest.approx(k_true, rel=0.05)
    assert k_ols < 0.8 * k_true
