"""dem.diagnosis: the surrogate's physics and each candidate effect's apply/transform, against
closed-form values (beam tables, fib MC2010 formulas, statics) or directional checks."""
import math

import numpy as np
import pytest

from dem.diagnosis import effects
from dem.diagnosis.hinge import (HingeSimulator, expected_min_normal, rate_factors, self_weight_moment,
                                 softening_curve)
from dem.diagnosis.simulator import SimInput, measure

E, NU, FT, GF = 30e9, 0.2, 3.0e6, 120.0


def beam(**kw):
    d = dict(length_m=0.50, width_m=0.1, depth_m=0.1, span_m=0.45, load_span_m=0.15, rate_m_per_s=1.5e-6)
    d.update(kw)
    return SimInput(**d, material={"E_Pa": E, "nu": NU, "ft_Pa": FT, "GF_N_per_m": GF, "density_kg_m3": 2400.0})


@pytest.fixture(scope="module")
def sim():
    return HingeSimulator()


@pytest.fixture(scope="module")
def base(sim):
    return sim.simulate(beam())


def k0(c, channel="crosshead_m"):
    x = getattr(c, channel)
    return c.load_N[3] / x[3]


def timoshenko_lp_stiffness(inp):
    """Independent: two loads P/2 at a; bending (Roark) + shear with Cowper's k."""
    b, d, L, a = inp.width_m, inp.depth_m, inp.span_m, inp.shear_span_m
    I, A = b * d**3 / 12, b * d
    G = E / (2 * (1 + NU))
    k = 10 * (1 + NU) / (12 + 11 * NU)
    per_P = 0.5 * a * a * (3 * L - 4 * a) / (6 * E * I) + 0.5 * a / (k * G * A)
    return 1.0 / per_P


def test_elastic_stiffness_is_timoshenko(base):
    assert k0(base) == pytest.approx(timoshenko_lp_stiffness(beam()), rel=1e-6)


def test_peak_moment_matches_cohesive_size_effect(base):
    # modulus of rupture / ft of a 100 mm beam: fib MC2010 eq. 5.1-7 gives 1/αfl = 1.64; the hinge
    # model with bilinear MC2010 softening must land near it (independent empirical relation)
    mor = base.peak_load_N * 0.45 / (0.1 * 0.1**2)
    h = 100.0**0.7
    ratio_mc = (1 + 0.06 * h) / (0.06 * h)
    assert mor / FT == pytest.approx(ratio_mc, rel=0.15)


@pytest.mark.parametrize("shape", ["linear", "bilinear", "hordijk"])
def test_softening_curves_dissipate_GF(shape):
    wc, phi = softening_curve(shape, FT, GF, 0.2)
    w = np.linspace(0, wc, 20001)
    assert np.trapezoid(FT * phi(w / wc), w) == pytest.approx(GF, rel=0.01)
    assert phi(0.0) == pytest.approx(1.0) and phi(1.0) == pytest.approx(0.0, abs=1e-3)


def test_mc2010_bilinear_kink():
    wc, phi = softening_curve("bilinear", FT, GF, 0.2)
    assert wc == pytest.approx(5 * GF / FT)  # MC2010: wc = 5 GF/ft
    assert phi((GF / FT) / wc) == pytest.approx(0.2)  # σ1 = 0.2 ft at w1 = GF/ft


def test_compliance_adds_P_over_k_exactly(base):
    C = 2e-8
    m0 = measure(base, 1.5e-6, 0.0)
    m1 = effects.get("compliance").transform(m0, {"compliance_m_per_N": C})
    # on the rising branch (no snap-back trimming there) the crosshead grows by exactly C·P
    j = int(np.argmax(m0.load_N))
    P1 = m1.load_N[: j]
    x_expect = np.interp(P1, m0.load_N[:j], m0.crosshead_m[:j]) + C * P1
    assert np.allclose(m1.crosshead_m[:j], x_expect, rtol=1e-9, atol=1e-12)
    # the net deflection does not see the machine
    assert np.allclose(m1.deflection_m[:j], m0.deflection_m[:j])
    assert m1.time_s[-1] > m0.time_s[-1]


def test_self_weight_moment_and_peak_shift(sim, base):
    inp = beam(length_m=0.45)  # no overhang: M(0) = w L²/8
    w = 2400.0 * 9.80665 * 0.1 * 0.1
    assert float(self_weight_moment(inp, 0.0, 2400.0)) == pytest.approx(w * 0.45**2 / 8, rel=1e-12)
    # with an overhang o the mid-span moment drops by w·o²/2
    assert float(self_weight_moment(beam(), 0.0, 2400.0)) == pytest.approx(w * 0.45**2 / 8 - w * 0.025**2 / 2)
    # the section fails at the same moment: the test load at peak drops by exactly 2·M_sw/a
    inp_sw = effects.get("self_weight").apply(inp, {"density_kg_m3": 2400.0})
    b0, b1 = sim.simulate(inp), sim.simulate(inp_sw)
    dP = 2 * w * 0.45**2 / 8 / inp.shear_span_m
    assert b0.peak_load_N - b1.peak_load_N == pytest.approx(dP, rel=0.02)


def test_roller_friction_stiffer_and_stronger(sim, base):
    mu = 0.3
    c = sim.simulate(effects.get("roller_friction").apply(beam(), {"mu": mu}))
    inp = beam()
    a, L, d = inp.shear_span_m, inp.span_m, inp.depth_m
    I = 0.1 * 0.1**3 / 12
    # elastic: hogging moment μ·P/2·d/2 over the span removes Mh·a(L−a)/(2EI) from the load point
    per_P = 1 / timoshenko_lp_stiffness(inp) - mu * 0.5 * 0.5 * d * a * (L - a) / (2 * E * I)
    assert k0(c) == pytest.approx(1 / per_P, rel=1e-6)
    # strength: at least the lever effect a/(a − μd/2) (the compression adds more)
    assert c.peak_load_N / base.peak_load_N >= a / (a - mu * d / 2) * 0.999


def test_surface_damage_softer_and_weaker(sim, base):
    e = effects.get("surface_damage")
    c = sim.simulate(e.apply(beam(), {"thickness_m": 0.02, "damage": 0.6}))
    assert k0(c) < k0(base) and k0(c, "deflection_m") < k0(base, "deflection_m")
    assert c.peak_load_N < base.peak_load_N
    c0 = sim.simulate(e.apply(beam(), {"thickness_m": 0.02, "damage": 0.0}))
    assert c0.peak_load_N == pytest.approx(base.peak_load_N, rel=1e-9)


def test_flaw_sets_the_crack_and_lowers_the_peak(sim, base):
    e = effects.get("flaw")
    c = sim.simulate(e.apply(beam(), {"depth_m": 0.03, "x_m": 0.05}))
    assert c.crack_x_m == pytest.approx(0.05) and c.peak_load_N < base.peak_load_N
    # a shallow flaw near a support (moment 0.3 of the zone's) cannot win: the crack stays central
    c2 = sim.simulate(e.apply(beam(), {"depth_m": 0.005, "x_m": 0.19}))
    assert c2.crack_x_m == 0.0 and c2.peak_load_N == pytest.approx(base.peak_load_N, rel=1e-9)


def test_strength_scatter_weakest_link(sim, base):
    assert expected_min_normal(1) == 0.0
    assert expected_min_normal(2) == pytest.approx(-1 / math.sqrt(math.pi), rel=0.06)  # exact E[min of 2]
    e = effects.get("strength_scatter")
    c0 = sim.simulate(e.apply(beam(), {"cov": 0.0}))
    assert c0.peak_load_N == pytest.approx(base.peak_load_N, rel=1e-9)
    c = sim.simulate(e.apply(beam(), {"cov": 0.2}))
    assert c.peak_load_N < base.peak_load_N
    # random fields: weakest link -> mean peak below the homogeneous beam, cracks mostly in the zone
    pk, xs = [], []
    for s in range(12):
        inp = beam()
        inp.seed = s
        r = sim.simulate(inp.with_effect("strength_scatter", {"cov": 0.15, "mode": "random", "corr_length_m": 0.05}))
        pk.append(r.peak_load_N)
        xs.append(r.crack_x_m)
    assert np.mean(pk) < base.peak_load_N
    assert np.mean(np.abs(xs) <= 0.075 + 0.02) >= 0.75
    assert np.std(xs) > 0.005


def test_rate_effect_mc2010(sim, base):
    assert rate_factors(1e-6) == (1.0, 1.0)
    fft, fE = rate_factors(1e-2)
    assert fft == pytest.approx((1e4) ** 0.018) and fE == pytest.approx((1e-2 / 30e-6) ** 0.026)
    c = sim.simulate(beam().with_effect("rate_effect", {"strain_rate_per_s": 1e-2}))
    assert c.peak_load_N > base.peak_load_N and k0(c) > k0(base)
    # the elastic slope scales with E (bending and shear both ∝ E)
    assert k0(c) == pytest.approx(k0(base) * fE, rel=1e-6)


def test_softening_effect_changes_post_peak(sim, base):
    c = sim.simulate(effects.get("softening").apply(beam(), {"GF_factor": 2.0, "sigma1_ratio": 0.2}))

    def post_area(cur):
        j = int(np.argmax(cur.load_N))
        return np.trapezoid(cur.load_N[j:], cur.deflection_m[j:])
    assert post_area(c) > 1.5 * post_area(base)
    assert c.peak_load_N > base.peak_load_N  # more ductile -> less size effect -> higher MOR


def test_every_effect_has_bounds_and_kind():
    inp = beam()
    for name, e in effects.REGISTRY.items():
        assert e.enters in effects.ENTERS
        for p in e.params(inp, None):
            assert p.lo <= p.default <= p.hi
            assert p.from_unit(p.to_unit(p.default)) == pytest.approx(p.default, rel=1e-9, abs=1e-15)
    assert set(effects.names()) >= {"compliance", "roller_friction", "strength_scatter", "flaw", "surface_damage",
                               "rate_effect", "self_weight", "softening"}


@pytest.mark.parametrize("c", [(3.0, 6.93), (2.5, 6.0), (3.5, 8.0)])
def test_hordijk_constants_keep_GF(c):
    wc, phi = softening_curve("hordijk", FT, GF, 0.2, hordijk_c=c)
    w = np.linspace(0, wc, 40001)
    assert np.trapezoid(FT * phi(w / wc), w) == pytest.approx(GF, rel=2e-3)
    assert phi(0.0) == pytest.approx(1.0) and phi(1.0) == pytest.approx(0.0, abs=1e-9)
    if c == (3.0, 6.93):
        assert wc == pytest.approx(5.136 * GF / FT)  # Hordijk (1991)


def test_self_weight_density_is_the_records():
    """With a density (or a mass) in the record the effect has no fitted parameter."""
    from types import SimpleNamespace as NS
    e = effects.get("self_weight")
    rec = NS(material=NS(density_kg_m3=2380.0), specimen=NS(mass_kg=None, length_mm=500, width_mm=100, depth_mm=100))
    assert e.params(beam(), rec) == [] and e.fixed(beam(), rec) == {"density_kg_m3": 2380.0}
    rec2 = NS(material=NS(density_kg_m3=None), specimen=NS(mass_kg=12.0, length_mm=500, width_mm=100, depth_mm=100))
    assert e.fixed(beam(), rec2)["density_kg_m3"] == pytest.approx(12.0 / 0.005)  # m / V
    assert len(e.params(beam(), None)) == 1  # no record: fitted


def test_generator_effect_size_compliance_is_springs_in_series(tmp_path):
    """The benchmark's effect size of an extra compliance ΔC: measured initial stiffness
    k' = 1/(1/k + ΔC) (springs in series), the peak load unchanged."""
    from benchmarks.synth import LAB_COMPLIANCE, generate, make_batch
    t = generate(tmp_path / "r", make_batch(5), "compliance", "seed", seed=3, params={"factor": 2.0})
    es = t["effect_size"]
    assert abs(es["peak_change_percent"]) < 0.5
    # the normal specimen's measured stiffness k (beam + lab compliance) is what the record would show
    inp = beam(length_m=0.504, width_m=0.105, depth_m=0.105, span_m=0.45, load_span_m=0.15)
    # independent estimate of k: Timoshenko load-point compliance + the lab's, within the generator's
    # scatter (E ±3 %, hinge pre-cracking below 45 % of the peak is nil); compare the ratio loosely
    E_rec = float(__import__("yaml").safe_load((tmp_path / "r" / "record.yaml").read_text())["material"]["E_GPa"]) * 1e9
    inp.material["E_Pa"] = E_rec
    from dem.diagnosis.hinge import elastic_compliance
    Cb = elastic_compliance(inp)[0] + LAB_COMPLIANCE
    expect = 100.0 * (Cb / (Cb + 2.0 * LAB_COMPLIANCE) - 1.0)
    assert es["stiffness_change_percent"] == pytest.approx(expect, abs=3.0)
    assert es["detectable"]


def test_strength_scatter_prior_is_lognormal_about_mc2010():
    """MC2010: fctk,0.05 = 0.7 fctm -> cov = 0.3/1.645 = 0.18; one log-sd (0.5) above it costs 1."""
    e = effects.get("strength_scatter")
    assert e.COV_PRIOR == pytest.approx(0.3 / 1.645, abs=0.003)
    assert e.prior_penalty({"cov": 0.1}) == 0.0 and e.prior_penalty({"cov": e.COV_PRIOR}) == 0.0
    assert e.prior_penalty({"cov": e.COV_PRIOR * math.exp(0.5)}) == pytest.approx(1.0)
    assert e.prior_penalty({"cov": e.COV_PRIOR * math.exp(1.0)}) == pytest.approx(4.0)
    assert effects.get("flaw").prior_penalty({"depth_m": 0.02}) == 0.0  # flat prior inside the bounds


def test_self_weight_post_peak_reaches_zero_load_not_truncated(sim):
    """A slender beam whose own weight moment is a good part of its capacity: after the peak the
    weight alone carries the crack on, the machine cannot pull, the record reads zero load while
    the crosshead keeps going (the curve must not stop at the peak).  Independent value: before
    the peak the elastic slope is the beam's without the weight (the test is zeroed with it in
    place), and the far post-peak of the baseline minus the weight's constant share 2·M_sw/a
    is negative, so the load there is exactly 0."""
    inp = beam(length_m=1.2, span_m=1.2, load_span_m=0.4, depth_m=0.1)
    rho = 2400.0
    inp_sw = effects.get("self_weight").apply(inp, {"density_kg_m3": rho})
    b0, b1 = sim.simulate(inp), sim.simulate(inp_sw)
    j1 = int(np.argmax(b1.load_N))
    assert b1.crosshead_m[-1] > 2.0 * b1.crosshead_m[j1]  # the softening branch is there
    assert np.all(b1.load_N >= 0.0)
    w = rho * 9.80665 * inp.width_m * inp.depth_m
    dP = 2 * float(self_weight_moment(inp, 0.0, rho)) / inp.shear_span_m
    assert dP == pytest.approx(2 * w * 1.2**2 / 8 / inp.shear_span_m)
    tail0 = float(b0.load_N[-1])
    assert tail0 - dP < 0 and b1.load_N[-1] == 0.0
    assert k0(b1) == pytest.approx(k0(b0), rel=0.02)


def test_strength_scatter_outside_zone_penalty():
    """A weakest-link crack outside the constant-moment zone needs ft(x)/ft_mean <= m·(1 + cov·z_n)
    (m the moment ratio there): penalty z² − z_n² with z that standard-normal deviate — computed
    here with scipy.stats from the numbers, 0 inside the zone, huge for a near-zero scatter
    (then the crack's place is a flaw's signature, not scatter's)."""
    from scipy.stats import norm
    S = effects.get("strength_scatter")
    assert S.outside_penalty(0.2, 1.0, 3.0) == 0.0
    zn = norm.ppf(0.625 / 3.25)
    z = (0.7 * (1 + 0.2 * zn) - 1) / 0.2
    assert S.outside_penalty(0.2, 0.7, 3.0) == pytest.approx(z * z - zn * zn, rel=1e-9)
    assert S.outside_penalty(0.01, 0.7, 3.0) > 500.0
    # more scatter makes a far crack less unlikely
    assert S.outside_penalty(0.4, 0.7, 3.0) < S.outside_penalty(0.2, 0.7, 3.0)
    # fixed(): the record's crack at x outside the middle third gives m = (L/2 − |x|)/a
    inp = beam()

    class _R:
        class cracks:
            x_mm = np.array([-130.0])
            height_mm = None
    f = S.fixed(inp, _R)
    a = inp.shear_span_m
    assert f["moment_ratio"] == pytest.approx((0.5 * inp.span_m - 0.130) / a)
    assert S.prior_penalty({"cov": 0.18, **f}) > 0.0


def test_significance_softening_beyond_twice_the_GF_scatter():
    """softening counts only with GF off by more than twice its normal log-scatter 0.3 (fib
    MC2010 eq. 5.1-9): GF_factor outside [e^-0.6, e^0.6] = [0.549, 1.822]."""
    s = effects.get("softening")
    lo, hi = math.exp(-0.6), math.exp(0.6)
    assert not s.significant({"GF_factor": lo * 1.01, "sigma1_ratio": 0.4})[0]
    assert s.significant({"GF_factor": lo * 0.99, "sigma1_ratio": 0.2})[0]
    assert not s.significant({"GF_factor": hi * 0.99})[0] and s.significant({"GF_factor": hi * 1.01})[0]
    assert not s.significant({"GF_factor": 1.0, "sigma1_ratio": 0.05})[0]  # a shape change alone


def test_significance_rate_effect_mc2010_dif_beyond_twice_astm_c78_scatter():
    """rate_effect counts only when MC2010's DIF on ft, (ε̇/1e-6 s⁻¹)^0.018, exceeds 1 + 2·5.7 %:
    ε̇ > 1e-6·1.114^(1/0.018) ≈ 4.0e-4 s⁻¹ (a quasi-static test, ~1e-5 s⁻¹, gives 4 %)."""
    r = effects.get("rate_effect")
    eps_min = 1e-6 * (1 + 2 * 0.057) ** (1 / 0.018)
    assert eps_min == pytest.approx(4.0e-4, rel=0.03)
    assert not r.significant({"strain_rate_per_s": 1e-5})[0]
    assert not r.significant({"strain_rate_per_s": 0.97 * eps_min})[0]
    assert r.significant({"strain_rate_per_s": 1.03 * eps_min})[0]


def test_significance_compliance_beyond_twice_the_seating_scatter():
    """An extra compliance counts beyond twice the test-to-test scatter of the normal one
    (max(10 %, the references' scatter) × C0); with no calibrated C0 any positive one does."""
    from types import SimpleNamespace as NS
    c = effects.get("compliance")
    al = NS(normal_compliance_m_per_N=1e-8, compliance_rel_sd=0.0)
    assert not c.significant({"compliance_m_per_N": 1.9e-9}, al)[0]
    assert c.significant({"compliance_m_per_N": 2.1e-9}, al)[0]
    al.compliance_rel_sd = 0.2  # the references scatter more: 2 × 0.2 × C0 = 4e-9
    assert not c.significant({"compliance_m_per_N": 3.9e-9}, al)[0]
    assert c.significant({"compliance_m_per_N": 1e-10}, NS(normal_compliance_m_per_N=0.0, compliance_rel_sd=0.0))[0]


def test_strength_scatter_cov_bound_is_where_sections_lose_all_strength():
    """cov <= 0.5: a Gaussian strength field with cov 0.5 has Φ(−2) = 2.28 % of its sections at
    zero strength (beyond that it describes a cracked material: a flaw)."""
    s = effects.get("strength_scatter")
    p = s.params(beam(), None)[0]
    assert p.name == "cov" and p.hi == 0.5
    assert 0.5 * (1 + math.erf(-1.0 / p.hi / math.sqrt(2))) == pytest.approx(0.02275, abs=1e-4)


def test_self_weight_significance_is_its_statics():
    """The self weight counts when the test-load drop it causes, 2·M_sw/a with M_sw = ρ·g·b·d·L²/8,
    exceeds twice ASTM C78's 5.7 % of the peak; with the record's density and such a size it is
    predicted by the record (tested even with no flagged regime)."""
    from types import SimpleNamespace as NS
    from dem.diagnosis.effects.self_weight import SelfWeight
    from dem.model.constants import G_STANDARD
    e = effects.get("self_weight")
    # slender: span 1.8 m, load span 0.6 m, 100 x 80 mm, peak 1600 N
    al = NS(span_m=1.8, load_span_m=0.6, width_m=0.1, depth_m=0.08, peak_N=1600.0)
    w = 2400.0 * G_STANDARD * 0.1 * 0.08
    f = SelfWeight.load_drop_fraction(2400.0, 1.8, 0.6, 0.1, 0.08, 1600.0)
    assert f == pytest.approx(2 * (w * 1.8**2 / 8) / 0.6 / 1600.0, rel=1e-12)
    assert f > 2 * 0.057 and e.significant({"density_kg_m3": 2400.0}, al)[0]
    assert not e.significant({"density_kg_m3": 2400.0}, NS(**{**vars(al), "peak_N": 4000.0}))[0]
    # the seed's beam (450 mm span, 105 mm square, ~20 kN): 0.6 % — not significant
    seed = NS(span_m=0.45, load_span_m=0.15, width_m=0.105, depth_m=0.105, peak_N=20e3)
    assert not e.significant({"density_kg_m3": 2400.0}, seed)[0]
    inp = beam(length_m=1.9, width_m=0.1, depth_m=0.08, span_m=1.8, load_span_m=0.6)
    rec = NS(material=NS(density_kg_m3=2400.0), specimen=NS(mass_kg=None), peak_load_N=1600.0)
    assert e.predicted(inp, rec)
    assert not e.predicted(inp, NS(material=NS(density_kg_m3=None), specimen=NS(mass_kg=None), peak_load_N=1600.0))
    assert not e.predicted(beam(), NS(material=NS(density_kg_m3=2400.0), specimen=NS(mass_kg=None),
                                      peak_load_N=20e3))


def test_rate_effect_is_predicted_only_beyond_quasi_static_rates():
    """At a lab's quasi-static crosshead rate (~0.002 mm/s) MC2010's gain is a few % (not
    predicted); at 30 mm/s it exceeds twice ASTM C78's scatter and the record predicts it."""
    r = effects.get("rate_effect")
    slow, fast = beam(rate_m_per_s=2e-6), beam(rate_m_per_s=30e-3)
    assert not r.predicted(slow, None) and r.predicted(fast, None)


def test_flaw_quick_fit_finds_the_depth_where_the_crack_jumps_to_the_flaw():
    """(Stand-in simulator.)  Score of a flaw away from mid-span: flat below the depth a* at which the flawed section
    governs (crack stays at mid-span, crack-position misfit), rising above it (the peak drops):
    the optimum is just above a*, which the grid (step 0.066·d) steps over and the bisection
    finds to within step/2^QUICK_BISECT."""
    from types import SimpleNamespace as NS
    from dem.diagnosis.effects.flaw import Flaw
    f, d, a_star, x = Flaw(), 0.1, 0.0190, -0.13
    inp = beam(depth_m=d)

    def curve(p):
        moved = p["depth_m"] >= a_star
        r = np.full(50, 100.0 + (3000.0 * (p["depth_m"] - a_star) if moved else 0.0))
        return moved, r

    ctx = NS(base_input=inp, record=None,
             comparison=lambda eff, p: NS(residual=curve(p)[1], crack_chi2=0.0 if curve(p)[0] else 26.0),
             measured=lambda eff, p: NS(crack_x_m=x if curve(p)[0] else 0.0))
    f.fixed = lambda inp_, rec: {"x_m": x}
    out = f.quick_fit(ctx)
    step = (0.5 - 0.04) / (Flaw.QUICK_GRID - 1) * d
    assert a_star <= out["depth_m"] <= a_star + step / 2 ** Flaw.QUICK_BISECT
    # without the bisection the grid's first point past a* is the answer: far above it
    Flaw.QUICK_BISECT, nb = 0, Flaw.QUICK_BISECT
    try:
        g = Flaw()
        g.fixed = f.fixed
        assert g.quick_fit(ctx)["depth_m"] > a_star + step / 4
    finally:
        Flaw.QUICK_BISECT = nb


def test_flaw_at_a_support_is_no_flaw_and_no_division_by_zero(tmp_path):
    """A flaw fitted onto a support (its bound, |x| = L/2) sits where the moment is zero: the
    beam cracks at mid-span as without it, and the hinge divides by no zero lever (the
    RuntimeWarnings are errors here)."""
    import warnings

    from dem.diagnosis import HingeSimulator
    from dem.diagnosis.simulator import SimInput
    from benchmarks.synth import generate, make_batch
    from dem.lab.records import load_record
    generate(tmp_path / "r", make_batch(1), None, "seed", seed=1)
    inp = SimInput.from_record(load_record(tmp_path / "r"))
    sim = HingeSimulator()
    base = sim.simulate(inp)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        c = sim.simulate(inp.with_effect("flaw", {"x_m": 0.5 * inp.span_m, "depth_m": 0.03}))
    assert c.crack_x_m == 0.0 and float(c.load_N.max()) == pytest.approx(float(base.load_N.max()), rel=1e-6)
