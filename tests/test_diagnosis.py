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


def test_small_budget_does_not_crash_a_refit_whose_quick_fit_spent_it(tmp_path):
    """The flaw's quick fit spends its grid of simulator calls before the optimiser starts; a budget
    smaller than that grid ends the refit (noted) instead of raising."""
    from dem.diagnosis.effects.flaw import Flaw

    generate(tmp_path / "f", make_batch(5), "flaw", "seed", seed=3)
    d = diagnose(tmp_path / "f", HingeSimulator(), budget=Flaw.QUICK_GRID - 2, candidates=["flaw"])
    fl = [c for c in d.candidates if c["name"] == "flaw"] if isinstance(d.candidates, list) else [d.candidates["flaw"]]
    assert fl and fl[0]["simulator_calls"] >= Flaw.QUICK_GRID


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


def test_align_leaves_out_the_post_peak_of_a_record_that_never_drops(tmp_path):
    """align(): a record cut after its peak while its load is still within 5 % of it (a test
    stopped at failure), has no post-peak branch to compare (locate.NO_DROP = 1 − 2·TAU_PEAK,
    0.886); the same record cut where it has dropped to 80 % keeps its post-peak samples."""
    from dem.diagnosis.locate import NO_DROP
    from dem.lab.records import write_record
    generate(tmp_path / "n", make_batch(3), None, "seed", seed=4)
    r = load_record(tmp_path / "n")
    cv = r.curve.columns()
    P = cv["load_N"]
    j = int(np.argmax(P))
    k = j
    while k + 1 < len(P) and P[k + 1] >= 0.95 * P[j]:
        k += 1
    n_stay = k + 1  # the peak and the samples after it still within 5 % of it
    after = np.arange(j, len(P))
    n_drop = int(after[np.argmax(P[after] < 0.8 * P[j])]) + 1
    assert n_stay >= j + 2 and n_drop > n_stay  # the generator's curve: a rounded peak, then a drop
    for name, n, kept in (("stay", n_stay, False), ("drop", n_drop, True)):
        write_record(tmp_path / name, id=name, specimen=r.specimen, setup=r.setup, material=r.material,
                     curve={k: v[:n] for k, v in cv.items()})
        al = align(load_record(tmp_path / name))
        lo = float(np.min(P[j:n]) / P[j])
        assert (lo > NO_DROP) != kept
        assert (len(al.post_x_m) > 0) == kept, (name, lo, len(al.post_x_m))
        assert any("no post-peak branch" in m for m in al.notes) != kept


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


def _cmp(segments, peak=(0.0, 0.0)):
    """A comparison-like object whose residual is the given curve segments then the peak block."""
    from types import SimpleNamespace as NS
    from dem.diagnosis.locate import PEAK_WEIGHT
    rise, post, defl = (np.asarray(s, float) for s in segments)
    tail = np.concatenate([np.full(PEAK_WEIGHT, peak[0]), np.full(PEAK_WEIGHT // 2, peak[1])])
    return NS(residual=np.concatenate([rise, post, defl, tail]), n_crosshead=len(rise), post_residual=post,
              crack_chi2=0.0, metrics={"rmse_N": 0.0, "peak_error_percent": 0.0})


def test_likelihood_with_gaussian_innovations_is_the_exact_ar1_gaussian():
    """neg2_log_lik with ν = ∞ against the dense form xᵀΣ⁻¹x, Σᵢⱼ = σ²ρ^|i−j| (no record noise),
    segment by segment with each segment's own σ and ρ, plus the peak observations with the
    rising σ."""
    import math
    from types import SimpleNamespace as NS
    from dem.diagnosis.fit import Discrepancy, neg2_log_lik
    rng = np.random.default_rng(3)
    segs = [rng.normal(size=40), rng.normal(size=25), rng.normal(size=30)]
    d = Discrepancy((0.02, 0.1, 0.05), (0.9, 0.5, 0.0), "test")
    al = NS(peak_N=1000.0, noise_N=0.0, discrepancy=d)
    want = 0.0
    for x, sd, rho in zip(segs, d.sd_rel, d.rho):
        i = np.arange(len(x))
        S = (sd * 1000.0) ** 2 * rho ** np.abs(i[:, None] - i[None, :])
        want += float(x @ np.linalg.solve(S, x))
    want += (3.0 ** 2 + 4.0 ** 2) / 20.0 ** 2
    assert neg2_log_lik(_cmp(segs, (3.0, 4.0)), al, nu=math.inf) == pytest.approx(want, rel=1e-10)


def test_likelihood_innovations_are_student_t():
    """The default likelihood against scipy's Student-t: each segment's −2 ln L is x₀²/σ² plus
    −2·Σ[ln t_ν(eᵢ/a) − ln t_ν(0)] of its innovations eᵢ = xᵢ − ρxᵢ₋₁, a t of ν = STUDENT_NU
    degrees of freedom of scale a = √((1 − ρ²)σ²); and a single step in a residual costs
    logarithmically, not quadratically (the reason for the heavy tails)."""
    import math
    from types import SimpleNamespace as NS
    from scipy.stats import t as student_t
    from dem.diagnosis.fit import STUDENT_NU, Discrepancy, neg2_log_lik
    rng = np.random.default_rng(5)
    segs = [rng.normal(size=40), rng.normal(size=25) * 50.0, rng.normal(size=30)]
    d = Discrepancy((0.02, 0.1, 0.05), (0.9, 0.5, 0.0), "test")
    al = NS(peak_N=1000.0, noise_N=0.0, discrepancy=d)
    nu = STUDENT_NU
    want = 0.0
    for x, sd, rho in zip(segs, d.sd_rel, d.rho):
        s2 = (sd * 1000.0) ** 2
        a = math.sqrt((1.0 - rho * rho) * s2)
        e = x[1:] - rho * x[:-1]
        want += x[0] ** 2 / s2 - 2.0 * float(np.sum(student_t.logpdf(e / a, nu) - student_t.logpdf(0.0, nu)))
    want += (3.0 ** 2 + 4.0 ** 2) / 20.0 ** 2
    assert neg2_log_lik(_cmp(segs, (3.0, 4.0)), al) == pytest.approx(want, rel=1e-10)
    # one step of 30 % of the peak in an otherwise perfect post-peak branch (s_δ 10 %, ρ 0.99)
    d2 = Discrepancy((0.02, 0.1, 0.05), (0.9, 0.99, 0.0), "test")
    al2 = NS(peak_N=1000.0, noise_N=0.0, discrepancy=d2)
    step = [np.zeros(40), np.r_[np.zeros(12), np.full(13, 300.0)], np.zeros(30)]
    gauss = neg2_log_lik(_cmp(step, (0.0, 0.0)), al2, nu=math.inf)
    robust = neg2_log_lik(_cmp(step, (0.0, 0.0)), al2)
    assert gauss == pytest.approx(300.0 ** 2 / ((1 - 0.99 ** 2) * 100.0 ** 2) + 12 * (300.0 * 0.01) ** 2
                                  / ((1 - 0.99 ** 2) * 100.0 ** 2), rel=1e-9)
    assert robust < 0.1 * gauss


def test_laplace_evidence_of_a_gaussian_likelihood_is_analytic():
    """A likelihood exp(−½·a·(u − u0)²) in one unit-cube coordinate with a flat prior: Z =
    ∫₀¹ L du = √(2π/a)·(Φ((1−u0)√a) − Φ(−u0√a)); Laplace gives √(2π/a) (exact for an interior
    Gaussian), and on a bound the cap at L_max keeps ln Z ≤ 0."""
    from math import erf, log, pi, sqrt
    from dem.diagnosis.effects import Param
    from dem.diagnosis.fit import CandidateFit, _laplace, log_evidence
    a = 400.0
    for u0, exact in ((0.4, True), (0.0, False)):
        g = lambda u: 0.5 * a * (float(u[0]) - u0) ** 2
        unc, logdet = _laplace([Param("p", 0.0, 1.0, 0.5)], np.array([u0]), g)
        c = CandidateFit("x", "material", {}, unc, 1, 0, 0.0, 1, 0.0, comparison=None, curve=None)
        c.log_lik, c.neg_log_prior, c.log_det_hessian, c.n_search = 0.0, 0.0, logdet, 1
        Phi = lambda z: 0.5 * (1 + erf(z / sqrt(2)))
        lz = log(sqrt(2 * pi / a) * (Phi((1 - u0) * sqrt(a)) - Phi(-u0 * sqrt(a))))
        if exact:
            assert log_evidence(c) == pytest.approx(lz, abs=1e-6)
            assert unc["p"] == pytest.approx(1 / sqrt(a), rel=1e-6)
        else:  # half the Gaussian inside the cube: Laplace overstates by ln 2, within the cap
            assert log_evidence(c) == pytest.approx(lz + log(2), abs=1e-3) and log_evidence(c) <= 0.0


def test_decide_by_bayes_factor_with_posterior_and_unexplained(F):
    """decide(): none below 2·ln B = TWO_LN_B_MIN, the largest evidence above it, unexplained when
    that one leaves a regime ≥ FLAG + 1 tolerances that it did not halve; the runner-up's Bayes
    factor and the tie below AMBIGUOUS_2LNB."""
    mm = _mismatches
    before = mm(peak=6.0, post_peak=1.0)
    base = _cand("baseline", 0, 0.0, before)
    a = _cand("flaw", 2, F.TWO_LN_B_MIN - 0.5, mm(peak=0.5, post_peak=1.0))
    b = _cand("softening", 2, 3.0, mm(peak=1.0, post_peak=1.0))
    for c in (a, b):
        c.log_evidence = c.delta_bic / 2
    eff, chosen, why = F.decide(before, base, [a, b], None)
    assert eff == "none" and chosen is None and "2·ln B" in why
    a.delta_bic, a.log_evidence = 40.0, 20.0
    eff, chosen, _ = F.decide(before, base, [a, b], None)
    assert eff == "flaw" and chosen is a and a.explains
    ru = F.runner_up(a, [a, b])
    assert ru["name"] == "softening" and ru["bic_gap"] == pytest.approx(37.0) and not ru["ambiguous"]
    assert ru["evidence_ratio"] == pytest.approx(math.exp(18.5))
    b.delta_bic = 36.0
    assert F.runner_up(a, [a, b])["ambiguous"]
    a.comparison = mm(peak=3.5, post_peak=1.0)  # 6 → 3.5: not halved, still ≥ FLAG + 1
    eff, chosen, why = F.decide(before, base, [a, b], None)
    assert eff == "unexplained" and chosen is a and "peak 3.5" in why
    a.comparison = mm(peak=2.9, post_peak=1.0)  # halved: explained as far as located
    assert F.decide(before, base, [a, b], None)[0] == "flaw"


def test_discrepancy_is_learned_from_the_references_per_segment():
    from dem.diagnosis.fit import CURVE_MODEL_ERROR, discrepancy_from_references
    x = np.sin(np.linspace(0, 3, 200))
    c1 = _cmp([100.0 * x, 500.0 * np.ones(50), np.zeros(30)])
    c2 = _cmp([-100.0 * x, -500.0 * np.ones(50), np.zeros(30)])
    d = discrepancy_from_references([c1, c2], [1000.0, 1000.0])
    assert d.sd_rel[1] == pytest.approx(0.5) and d.rho[1] == pytest.approx(1.0 - 0.005)  # clipped at RHO_MAX
    assert d.sd_rel[0] == pytest.approx(max(0.1 * math.sqrt(np.mean(x ** 2)), CURVE_MODEL_ERROR))
    assert d.sd_rel[2] == CURVE_MODEL_ERROR and "2 reference" in d.source


def test_the_references_mean_residual_is_the_shared_discrepancy():
    """With two references the discrepancy has a mean, their mean residual (what the calibrated
    model gets wrong on every normal specimen), and an sd about it with n/(n − 1); a record's
    residual is taken about that mean, with s² (1 + 1/n) for the mean's own error."""
    from types import SimpleNamespace as NS
    from dem.diagnosis.fit import (CURVE_MODEL_ERROR, N_GRID, N_GRID_DEFL, Discrepancy, discrepancy_from_references,
                                   neg2_log_lik)
    t = np.linspace(0.0, 1.0, N_GRID)
    shared = 80.0 * np.sin(3 * t)  # N, of a 1000 N peak: the model's error on every specimen alike
    own = 60.0 * np.cos(5 * t)     # one specimen's own deviation
    u = np.linspace(0.0, 2e-4, 50)
    post = np.full(50, 120.0)
    zeros = np.zeros(N_GRID_DEFL)
    c1 = _cmp([shared + own, post + 40.0, zeros + 10.0], (5.0, 2.0))
    c2 = _cmp([shared - own, post - 40.0, zeros - 10.0], (-5.0, 4.0))
    al = lambda d=None: NS(peak_N=1000.0, noise_N=0.0, post_x_m=u + 1e-3, x_half_m=1e-3, discrepancy=d)
    d = discrepancy_from_references([c1, c2], [1000.0, 1000.0], [al(), al()])
    mu = d.mean
    np.testing.assert_allclose(np.array(mu.rising) * 1000.0, shared, atol=1e-9)
    np.testing.assert_allclose(np.array(mu.post) * 1000.0, 120.0, atol=1e-9)
    np.testing.assert_allclose(mu.defl, 0.0, atol=1e-15)
    assert mu.peak == pytest.approx((0.0, 0.003)) and mu.n == 2
    assert d.sd_rel[0] == pytest.approx(math.sqrt(2.0 * np.mean(own ** 2)) / 1000.0)
    assert d.sd_rel[1] == pytest.approx(math.sqrt(2.0) * 0.04)
    assert d.sd_rel[2] == CURVE_MODEL_ERROR  # 1.4 %: below the floor
    # without the records' alignment there is no mean: the shared error is in the sd
    d0 = discrepancy_from_references([c1, c2], [1000.0, 1000.0])
    assert d0.mean is None and d0.sd_rel[1] == pytest.approx(math.sqrt(120.0 ** 2 + 40.0 ** 2) / 1000.0)
    # a record off by the shared error alone is no evidence against the model ...
    rec = _cmp([shared, post, zeros], (0.0, 3.0))
    assert neg2_log_lik(rec, al(d)) == pytest.approx(0.0, abs=1e-9)
    assert neg2_log_lik(rec, al(Discrepancy(d.sd_rel, d.rho, "no mean"))) > 5.0  # 9.0: the smooth error costs
    # ... and one off by more is the AR(1) form of the rest, with s² (1 + 1/2)
    e = np.random.default_rng(5).normal(size=N_GRID) * 30.0
    got = neg2_log_lik(_cmp([shared + e, post, zeros], (0.0, 3.0)), al(d))
    wide = Discrepancy(tuple(v * math.sqrt(1.5) for v in d.sd_rel), d.rho, "x")
    assert got == pytest.approx(neg2_log_lik(_cmp([e, 0 * post, zeros]), al(wide)), rel=1e-12)
    # one reference: its residual is as much its own scatter as shared, no mean
    assert discrepancy_from_references([c1], [1000.0], [al()]).mean is None


def test_the_governing_crack_is_the_one_outside_the_middle_third(tmp_path):
    """Every crack of cracks.csv is looked at: a fracture outside the middle third (ASTM C78) of at
    least a quarter of the depth is the crack compared, whatever the tallest says; a shallow one
    there is not."""
    from types import SimpleNamespace as NS
    from dem.diagnosis.simulator import governing_crack
    rec = lambda x, h: NS(cracks=NS(x_mm=np.array(x, float), height_mm=np.array(h, float)),
                          setup=NS(load_span_mm=150.0), specimen=NS(depth_mm=105.0))
    assert governing_crack(rec([-42.0, 120.0], [78.0, 43.0])) == 1
    assert governing_crack(rec([-42.0, 120.0], [78.0, 20.0])) == 0
    assert governing_crack(rec([10.0, -60.0], [50.0, 80.0])) == 1
    assert governing_crack(NS(cracks=None)) is None


def test_self_weight_is_in_every_baseline_and_not_a_candidate(tmp_path):
    """The baseline carries the beam's own weight (the record's density, else 24 kN/m³ / g) and
    self_weight is not diagnosed; a rate the references share is in the calibration too."""
    from dem.diagnosis.core import DEFAULT_DENSITY_KG_M3, shared_with_references
    b = make_batch(1)
    generate(tmp_path / "r0", b, None, "reference", seed=100)
    generate(tmp_path / "r1", b, None, "reference", seed=101)
    generate(tmp_path / "x", b, None, "seed", seed=8)
    rec = load_record(tmp_path / "x")
    cal = calibrate_references([load_record(tmp_path / "r0"), load_record(tmp_path / "r1")], HingeSimulator())
    inp, _, notes = baseline_input(rec, cal)
    rho = rec.material.density_kg_m3
    assert inp.effects["self_weight"]["density_kg_m3"] == (rho if rho is not None else DEFAULT_DENSITY_KG_M3)
    assert set(shared_with_references(rec, cal)) == {"self_weight", "rate_effect"}
    d = diagnose(tmp_path / "x", HingeSimulator(), references=[tmp_path / "r0", tmp_path / "r1"])
    assert "self_weight" not in {c["name"] for c in d.candidates}
    assert abs(sum(d.posterior.values()) - 1.0) < 1e-9 and set(d.posterior) >= {"none"}
