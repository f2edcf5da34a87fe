"""The CPM bond law (dem.model.cpm) against analytic values and a slow plain-Python reference."""
import math

import numpy as np
import pytest

from dem.model.cpm import CpmError, CpmParams, bond_law, damage, residual_strength

P = CpmParams()  # the project's material: E 30 GPa, kT/kN 0.2, tanφ 0.8, c0 3.5 MPa, ε0 1e-4, 30


def mc2010_bilinear(w, GF, fctm):
    """fib MC2010 eqs. 5.1-31/5.1-32 (MC2020 14.6-31/14.6-32): σct(w) of cracked concrete."""
    w1 = GF / fctm
    if w <= w1:
        return fctm * (1 - 0.8 * w / w1)
    if w <= 5 * GF / fctm:
        return fctm * (0.25 - 0.05 * w / w1)
    return 0.0


def omega_analytic(kappa, p=P):
    """Seed paper eq. 3: ω = 1 - (ε0/κ) exp(-(κ - ε0)/εf) for κ > ε0; for ``softening="mc2010"``
    the ω that puts the bond on MC2010's curve, σ = (1 - ω) E κ = σct(κ - ε0) with ft = E ε0 and
    "GF" = ft εf (so w1 = εf)."""
    if kappa <= p.eps0:
        return 0.0
    ef = p.rel_ductility * p.eps0
    if p.softening == "mc2010":
        ft = p.young * p.eps0
        return 1.0 - mc2010_bilinear(kappa - p.eps0, ft * ef, ft) / (p.young * kappa)
    return 1.0 - p.eps0 / kappa * math.exp(-(kappa - p.eps0) / ef)


def reference_law(p, eps_n, eps_t, st, cohesive):
    """Slow, plain-Python transcription of Law2_ScGeom_CpmPhys_Cpm (public model), one bond."""
    E = p.young
    G = p.young * p.ktkn
    x = eps_n - st["eps_npl"]
    kappa = max(st["kappa"], max(x, 0.0))
    omega = omega_analytic(kappa, p) if cohesive else 1.0
    sig_n = (1.0 - (omega if x > 0 else 0.0)) * E * x
    eps_npl = st["eps_npl"]
    if p.eps_soft < 0 and x < p.eps_soft:
        soft = E * (p.eps_soft + p.rel_kn_soft * (x - p.eps_soft))
        if soft > sig_n:
            eps_npl += (sig_n - soft) / E
            sig_n = soft
    pl = list(st["eps_tpl"])
    s = [G * (eps_t[k] - pl[k]) for k in range(3)]
    ys = max(0.0, p.sigma_t * (1.0 - omega) - sig_n * p.tan_phi)
    norm = math.sqrt(sum(v * v for v in s))
    if norm > ys:
        scale = ys / norm
        s = [v * scale for v in s]
        pl = [pl[k] + s[k] * (1.0 - scale) / G for k in range(3)]
    return sig_n, s, dict(eps_tpl=pl, eps_npl=eps_npl, kappa=kappa, omega=omega)


def run_path(eps_path, shear=None, p=P):
    st = None
    out = []
    for k, e in enumerate(eps_path):
        et = np.zeros((1, 3)) if shear is None else np.asarray(shear[k], float).reshape(1, 3)
        sn, stt, st = bond_law(p, np.array([e]), et, st)
        out.append((sn[0], stt[0].copy(), st["kappa"][0], st["omega"][0]))
    return out


def test_tension_unload_reload_matches_eq_2_3():
    e0 = P.eps0
    up1 = np.linspace(0, 5 * e0, 60)
    down = np.linspace(5 * e0, -1 * e0, 40)
    up2 = np.linspace(-1 * e0, 40 * e0, 200)
    path = np.concatenate([up1, down, up2])
    res = run_path(path)
    kappa = 0.0
    for e, (sn, _, k, w) in zip(path, res):
        kappa = max(kappa, e)
        w_exp = omega_analytic(kappa)
        s_exp = (1 - (w_exp if e > 0 else 0.0)) * P.young * e
        assert k == pytest.approx(kappa, rel=1e-12, abs=0)
        assert w == pytest.approx(w_exp, rel=1e-10, abs=1e-15)
        assert sn == pytest.approx(s_exp, rel=1e-10, abs=1e-6)
    # unloading from κ = 5 ε0 follows the damaged secant σ = (1 - ω(5ε0)) E ε, and compression is undamaged
    w5 = omega_analytic(5 * e0)
    for e, (sn, *_rest) in zip(down, res[60:100]):
        if e > 0:
            assert sn / e == pytest.approx((1 - w5) * P.young, rel=1e-10)
        elif e < 0:
            assert sn / e == pytest.approx(P.young, rel=1e-12)
    # peak tensile stress of the exponential law is below E ε0 and occurs at κ > ε0; softening to ~0
    s = np.array([r[0] for r in res[100:]])
    assert s.max() < P.young * e0 * 1.0001
    # on the envelope σ = E ε0 exp(-(κ - ε0)/εf) (eq. 2-3 combined): at κ = 40 ε0
    assert res[-1][0] == pytest.approx(P.young * e0 * math.exp(-39 / 30), rel=1e-10)


def test_damage_function_values():
    assert damage(P, 0.5 * P.eps0) == 0.0
    assert damage(P, P.eps0) == pytest.approx(0.0, abs=1e-15)
    k = 7.3 * P.eps0
    assert damage(P, k) == pytest.approx(1 - 1 / 7.3 * math.exp(-6.3 / 30), rel=1e-14)
    assert residual_strength(P, 0.5 * P.eps0, 0.0) == 1.0
    assert residual_strength(P, k, damage(P, k)) == pytest.approx((1 - damage(P, k)) * 7.3, rel=1e-14)
    assert residual_strength(P, k, 1.0, cohesive=False) == 0.0


def test_shear_under_compression_flows_at_mohr_coulomb():
    eps_n = -3 * P.eps0
    sig_n = P.young * eps_n
    limit = P.sigma_t - sig_n * P.tan_phi  # ω = 0 in compression
    G = P.young * P.ktkn
    n = 300
    gam = np.linspace(0, 3 * limit / G, n)
    res = run_path(np.full(n, eps_n), shear=[(g, 0.0, 0.0) for g in gam])
    st = np.array([np.linalg.norm(r[1]) for r in res])
    elastic = gam * G < limit
    assert np.allclose(st[elastic], gam[elastic] * G, rtol=1e-12)
    assert np.allclose(st[gam * G > 1.01 * limit], limit, rtol=1e-12)
    assert np.all(st <= limit * (1 + 1e-12))
    # unloading the shear strain reverses the stress elastically from the yield surface
    st_state = None
    for g in gam:
        _, s1, st_state = bond_law(P, np.array([eps_n]), np.array([[g, 0, 0]]), st_state)
    _, s2, st_state = bond_law(P, np.array([eps_n]), np.array([[gam[-1] - 0.1 * limit / G, 0, 0]]), st_state)
    assert s2[0, 0] < s1[0, 0]


def test_shear_limit_shrinks_with_damage_in_tension():
    e0 = P.eps0
    G = P.young * P.ktkn
    # first open the bond to κ = 4 ε0 (damage ω(4ε0)), then hold a small tension and shear it
    st = None
    for e in np.linspace(0, 4 * e0, 50):
        _, _, st = bond_law(P, np.array([e]), np.zeros((1, 3)), st)
    w = omega_analytic(4 * e0)
    assert st["omega"][0] == pytest.approx(w, rel=1e-12)
    eps_n = 0.5 * e0
    sig_n = (1 - w) * P.young * eps_n
    limit = P.sigma_t * (1 - w) - sig_n * P.tan_phi
    assert 0 < limit < P.sigma_t
    for g in np.linspace(0, 5 * P.sigma_t / G, 200):
        sn, s, st = bond_law(P, np.array([eps_n]), np.array([[0, g, g]]), st)
    assert sn[0] == pytest.approx(sig_n, rel=1e-12)
    assert np.linalg.norm(s[0]) == pytest.approx(limit, rel=1e-12)
    # a non-cohesive contact has no cohesion: in tension no stress and no shear strength
    sn, s, _ = bond_law(P, np.array([e0]), np.array([[1e-3, 0, 0]]), None, cohesive=False)
    assert sn[0] == 0.0 and np.all(s == 0.0)
    # ... and in compression it is purely frictional
    sn, s, _ = bond_law(P, np.array([-e0]), np.array([[1e-3, 0, 0]]), None, cohesive=False)
    assert np.linalg.norm(s[0]) == pytest.approx(-sn[0] * P.tan_phi, rel=1e-12)


@pytest.mark.parametrize("soft,law", [(False, "exponential"), (True, "exponential"), (False, "mc2010")])
def test_kernel_matches_slow_reference_on_random_states(soft, law):
    rng = np.random.default_rng(7 + soft)
    p = CpmParams(eps_soft=-2e-3 if soft else 1.0, softening=law)
    n = 2000
    eps_n = rng.uniform(-4e-3, 3e-3, n)
    eps_t = rng.normal(0, 3e-4, (n, 3))
    state = dict(eps_tpl=rng.normal(0, 1e-4, (n, 3)), eps_npl=rng.uniform(-1e-4, 0, n) * soft,
                 kappa=rng.uniform(0, 2e-3, n), omega=np.zeros(n))
    state["omega"] = np.where(state["kappa"] < p.eps0, 0.0, damage(p, state["kappa"]))
    coh = rng.random(n) < 0.8
    state["omega"][~coh] = 1.0
    ref_in = [dict(eps_tpl=state["eps_tpl"][k].copy(), eps_npl=state["eps_npl"][k], kappa=state["kappa"][k],
                   omega=state["omega"][k]) for k in range(n)]
    sn, stt, st = bond_law(p, eps_n, eps_t, state, cohesive=coh)
    for k in range(n):
        rs, rt, rst = reference_law(p, eps_n[k], eps_t[k], ref_in[k], coh[k])
        assert sn[k] == pytest.approx(rs, rel=1e-12, abs=1e-9)
        assert np.allclose(stt[k], rt, rtol=1e-12, atol=1e-9)
        assert np.allclose(st["eps_tpl"][k], rst["eps_tpl"], rtol=1e-12, atol=1e-20)
        assert st["kappa"][k] == rst["kappa"]
        assert st["omega"][k] == pytest.approx(rst["omega"], rel=1e-12, abs=1e-15)
        assert st["eps_npl"][k] == pytest.approx(rst["eps_npl"], rel=1e-12, abs=1e-20)


def test_bad_parameters_are_refused():
    with pytest.raises(CpmError, match="young"):
        CpmParams(young=-1.0)
    with pytest.raises(CpmError, match="interaction_radius"):
        CpmParams(interaction_radius=0.5)
    with pytest.raises(CpmError, match="eps_t"):
        bond_law(P, np.zeros(2), np.zeros((3, 3)))
    with pytest.raises(CpmError, match="softening must be one of"):
        CpmParams(softening="bilinear")


PB = CpmParams(softening="mc2010", rel_ductility=12.0)


def test_mc2010_softening_follows_the_bilinear_curve_and_unloads_on_the_secant():
    """Monotonic tension past the curve's end (u = 5), then unloading and reloading: every stress
    on MC2010's curve (written from the code's w form above), the kink at u = 1 at 0.2 ft, zero
    stress beyond u = 5, and unloading on the damaged secant."""
    e0, ef = PB.eps0, PB.eps_f
    ft = PB.young * e0
    up = np.linspace(0, e0 + 6 * ef, 700)
    res = run_path(up, p=PB)
    for e, (sn, _, k, w) in zip(up, res):
        want = PB.young * e if e <= e0 else mc2010_bilinear(e - e0, ft * ef, ft)
        assert sn == pytest.approx(want, rel=1e-10, abs=1e-6 * ft)
    assert run_path([e0 + ef], p=PB)[0][0] == pytest.approx(0.2 * ft, rel=1e-12)
    assert run_path([e0 + 4 * ef], p=PB)[0][0] == pytest.approx(0.05 * ft, rel=1e-10)
    assert run_path([e0 + 5.01 * ef], p=PB)[0][0] == 0.0
    # unload from u = 2 along the secant, reload to the curve
    k2 = e0 + 2 * ef
    path = np.concatenate([np.linspace(0, k2, 100), np.linspace(k2, 0.2 * k2, 30), np.linspace(0.2 * k2, e0 + 3 * ef, 60)])
    out = run_path(path, p=PB)
    sec = mc2010_bilinear(2 * ef, ft * ef, ft) / k2
    for e, (sn, *_r) in zip(path[100:130], out[100:130]):
        assert sn == pytest.approx(sec * e, rel=1e-10)
    assert out[-1][0] == pytest.approx(mc2010_bilinear(3 * ef, ft * ef, ft), rel=1e-10)
    # the vectorised damage() agrees with the kernel
    kap = np.array([r[2] for r in res])
    np.testing.assert_allclose(damage(PB, kap), [r[3] for r in res], rtol=0, atol=1e-14)


@pytest.mark.parametrize("law", ["exponential", "mc2010"])
def test_both_softening_laws_dissipate_the_same_energy(law):
    """∫σ dε to full separation is ½ E ε0² + E ε0 εf for both laws (the MC2010 curve's area is
    ft·w1 = GF, as the exponential's is ft·εf), so relDuctility means the same energy."""
    p = CpmParams(softening=law, rel_ductility=12.0)
    e0, ef = p.eps0, p.eps_f
    path = np.concatenate([np.linspace(0, e0, 200, endpoint=False), np.linspace(e0, e0 + 40 * ef, 40001)])
    sig = np.array([r[0] for r in run_path(path, p=p)])
    work = float(np.sum(0.5 * (sig[1:] + sig[:-1]) * np.diff(path)))
    assert work == pytest.approx(0.5 * p.young * e0 ** 2 + p.young * e0 * ef, rel=2e-4)
