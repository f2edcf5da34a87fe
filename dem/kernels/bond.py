"""The CPM bond law as numba kernels: one contact's stresses and state from its strains.

Private to the package: plain floats and arrays in, no validation.  The physics, each choice
with its YADE source (``Ip2_CpmMat_CpmMat_CpmPhys``, ``Law2_ScGeom_CpmPhys_Cpm``,
``CpmPhys::funcG``), is described in :mod:`dem.model.cpm`, whose :func:`dem.model.cpm.bond_law`
is the validating wrapper.

Each term of the law is one small function, inlined where it is used (``inline="always"``:
numba inlines it before LLVM sees the loop, so a loop over bonds that calls it can be
vectorised):

* :func:`_strain_history` — x = εN − εNpl and the history κ ← max(κ, ⟨x⟩₊);
* :func:`_omega` — damage ω(κ) (``CpmPhys::funcG``, exponential; or fib MC2010's bilinear);
* :func:`_normal_stress`, :func:`_soft_stress` / :func:`_soft_on` (compressive softening),
  :func:`_shear_trial`, :func:`_yield_stress`, :func:`_shear_return` — the stresses;
* :func:`_needs_return` — whether a contact leaves the elastic trial (softening or slip), for the
  block kernel of :mod:`dem.kernels.bond_blocks`, which does the elastic trial of every bond in
  SIMD lanes and the rare returns one by one;
* :func:`_cpm_stresses` — the stresses with every return, and :func:`_cpm_law` — the whole law
  of one contact (history, damage, stresses), used by the contact pass of
  :mod:`dem.kernels.integrate` and by :func:`_bond_law_many`;
* :func:`_normal_work`, :func:`_slip_work`, :func:`_elastic_energy` — the energy bookkeeping.

The pieces do the same floating-point operations in the same order wherever they are used, so
the block kernel and the contact pass give the same bits (tests/test_solver.py).
"""
from __future__ import annotations

import math

import numba

_INLINE = dict(cache=True, error_model="numpy", inline="always")


#: softening laws of :func:`_omega` (``CpmParams.softening``): YADE's exponential, the default
SOFT_EXPONENTIAL = 0
#: fib MC2010's bilinear stress–crack-opening curve (:mod:`dem.model.cpm`)
SOFT_MC2010 = 1


@numba.njit(cache=True, error_model="numpy")
def _omega(kappa, eps0, epsf, law):
    """Damage ω(κ) for a strain history κ > 0.

    ``law`` :data:`SOFT_EXPONENTIAL`: ``CpmPhys::funcG`` with damLaw 1, the envelope
    σ = E ε0 exp(−(κ − ε0)/εf).  :data:`SOFT_MC2010`: the envelope σ = E ε0 s(u), u = (κ − ε0)/εf,
    s = 1 − 0.8 u (u ≤ 1), 0.25 − 0.05 u (1 < u ≤ 5), 0 beyond (fib MC2010's bilinear law with
    w/w1 → u; see :mod:`dem.model.cpm`).  Both dissipate ½ E ε0² + E ε0 εf per unit volume.
    """
    if kappa < eps0:
        return 0.0
    if law == SOFT_MC2010:
        u = (kappa - eps0) / epsf
        if u <= 1.0:
            s = 1.0 - 0.8 * u
        elif u <= 5.0:
            s = 0.25 - 0.05 * u
        else:
            return 1.0
        return 1.0 - (eps0 / kappa) * s
    return 1.0 - (eps0 / kappa) * math.exp(-(kappa - eps0) / epsf)


@numba.njit(**_INLINE)
def _strain_history(eps_n, eps_npl, kappa):
    """(x, κ', grew): x = εN − εNpl, κ' = max(κ, ⟨x⟩₊), grew = κ' > κ (then ω must be updated)."""
    x = eps_n - eps_npl
    p = x if x > 0.0 else 0.0
    grew = p > kappa
    return x, (p if grew else kappa), grew


@numba.njit(**_INLINE)
def _normal_stress(x, omega, E):
    """σN = (1 − ω) E x in tension, E x in compression (damage acts in tension only)."""
    return (1.0 - omega) * E * x if x > 0.0 else E * x


@numba.njit(**_INLINE)
def _soft_stress(x, E, eps_soft, rel_kn_soft):
    """The compressive softening branch E (εsoft + relKnSoft (x − εsoft))."""
    return E * (eps_soft + rel_kn_soft * (x - eps_soft))


@numba.njit(**_INLINE)
def _soft_on(x, sig_n, s_soft, eps_soft):
    """Softening applies: enabled (εsoft < 0), x beyond εsoft and the branch above σN."""
    return (eps_soft < 0.0) & (x < eps_soft) & (s_soft > sig_n)


@numba.njit(**_INLINE)
def _shear_trial(et0, et1, et2, pl0, pl1, pl2, G):
    """Trial shear stress G (εT − εTpl)."""
    return G * (et0 - pl0), G * (et1 - pl1), G * (et2 - pl2)


@numba.njit(**_INLINE)
def _yield_stress(sig_n, omega, c0, tan_phi):
    """Shear yield stress max(0, c0 (1 − ω) − σN tanφ)."""
    ys = c0 * (1.0 - omega) - sig_n * tan_phi
    return 0.0 if ys < 0.0 else ys


@numba.njit(**_INLINE)
def _shear_return(s0, s1, s2, pl0, pl1, pl2, ys, G):
    """YADE's return onto the yield surface: (σT, εTpl, |ΔεTpl|); unchanged inside it."""
    n2 = s0 * s0 + s1 * s1 + s2 * s2
    if n2 > ys * ys:
        scale = ys / math.sqrt(n2)
        s0 *= scale
        s1 *= scale
        s2 *= scale
        f = (1.0 - scale) / G
        d0 = s0 * f
        d1 = s1 * f
        d2 = s2 * f
        return s0, s1, s2, pl0 + d0, pl1 + d1, pl2 + d2, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    return s0, s1, s2, pl0, pl1, pl2, 0.0


@numba.njit(**_INLINE)
def _needs_return(x, sig_n, s0, s1, s2, omega, E, tan_phi, c0, eps_soft, rel_kn_soft):
    """True when the elastic trial (σN, σT) is not the law's answer: softening applies, or the
    trial shear stress is outside the yield surface (:func:`_cpm_stresses` is then needed)."""
    soft = _soft_on(x, sig_n, _soft_stress(x, E, eps_soft, rel_kn_soft), eps_soft)
    ys = _yield_stress(sig_n, omega, c0, tan_phi)
    return soft | (s0 * s0 + s1 * s1 + s2 * s2 > ys * ys)


@numba.njit(**_INLINE)
def _cpm_stresses(x, omega, et0, et1, et2, pl0, pl1, pl2, eps_npl, E, G, tan_phi, c0, eps_soft, rel_kn_soft):
    """Stresses and plastic state from x = εN − εNpl and ω: returns
    ``(σN, σT0, σT1, σT2, εTpl0, εTpl1, εTpl2, εNpl, |ΔεTpl|)``."""
    sig_n = _normal_stress(x, omega, E)
    s_soft = _soft_stress(x, E, eps_soft, rel_kn_soft)
    if _soft_on(x, sig_n, s_soft, eps_soft):
        eps_npl += (sig_n - s_soft) / E
        sig_n = s_soft
    s0, s1, s2 = _shear_trial(et0, et1, et2, pl0, pl1, pl2, G)
    ys = _yield_stress(sig_n, omega, c0, tan_phi)
    s0, s1, s2, pl0, pl1, pl2, dpl = _shear_return(s0, s1, s2, pl0, pl1, pl2, ys, G)
    return sig_n, s0, s1, s2, pl0, pl1, pl2, eps_npl, dpl


@numba.njit(cache=True, error_model="numpy")
def _cpm_law(eps_n, et0, et1, et2, pl0, pl1, pl2, eps_npl, kappa, omega, cohesive,
             E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft, soft_law):
    """One evaluation of the CPM law (``Law2_ScGeom_CpmPhys_Cpm::go``, public model).

    Inputs: normal strain, total shear strain (3), plastic shear strain (3), plastic normal
    strain, κ, ω, cohesive flag, material scalars, the softening law of :func:`_omega`.  Returns
    ``(sigma_n, st0, st1, st2, pl0, pl1, pl2, eps_npl, kappa, omega, dpl)`` where ``dpl`` is the
    norm of this call's plastic shear-strain increment (for the dissipation bookkeeping).
    ω is recomputed only when κ grows (it is a function of κ alone, so this is exact);
    non-cohesive contacts have ω = 1.
    """
    x, kappa, grew = _strain_history(eps_n, eps_npl, kappa)
    if cohesive:
        if grew:
            omega = _omega(kappa, eps0, epsf, soft_law)
    else:
        omega = 1.0
    sig_n, s0, s1, s2, pl0, pl1, pl2, eps_npl, dpl = _cpm_stresses(
        x, omega, et0, et1, et2, pl0, pl1, pl2, eps_npl, E, G, tan_phi, c0, eps_soft, rel_kn_soft)
    return sig_n, s0, s1, s2, pl0, pl1, pl2, eps_npl, kappa, omega, dpl


@numba.njit(cache=True, error_model="numpy")
def _bond_law_many(eps_n, eps_t, eps_tpl, eps_npl, kappa, omega, cohesive,
                   E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft, soft_law,
                   sig_n, sig_t):
    """Apply :func:`_cpm_law` to arrays in place (state arrays updated, stresses written)."""
    for k in range(eps_n.shape[0]):
        r = _cpm_law(eps_n[k], eps_t[k, 0], eps_t[k, 1], eps_t[k, 2],
                     eps_tpl[k, 0], eps_tpl[k, 1], eps_tpl[k, 2], eps_npl[k], kappa[k], omega[k],
                     cohesive[k], E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft, soft_law)
        sig_n[k] = r[0]
        sig_t[k, 0] = r[1]
        sig_t[k, 1] = r[2]
        sig_t[k, 2] = r[3]
        eps_tpl[k, 0] = r[4]
        eps_tpl[k, 1] = r[5]
        eps_tpl[k, 2] = r[6]
        eps_npl[k] = r[7]
        kappa[k] = r[8]
        omega[k] = r[9]


@numba.njit(**_INLINE)
def _normal_work(w_n, sig_old, sig_n, eps_n, eps_old, area, L0):
    """The work of the normal force so far [J], with this step's increment by the trapezoid rule."""
    return w_n + 0.5 * (sig_old + sig_n) * (eps_n - eps_old) * area * L0


@numba.njit(**_INLINE)
def _slip_work(w_pl, s0, s1, s2, dpl, area, L0):
    """The plastic shear dissipation so far [J], with this step's |σT| |ΔεTpl| A L0."""
    return w_pl + math.sqrt(s0 * s0 + s1 * s1 + s2 * s2) * dpl * area * L0


@numba.njit(**_INLINE)
def _elastic_energy(sig_n, eps_n, omega, area, L0, f0, f1, f2, n0, n1, n2, E, G):
    """YADE's elastic energy of one active contact, (normal, shear) [J]: ½ FN²/((1 − ω⁺) kN) with
    ω⁺ = ω in tension, 0 in compression (0 when fully damaged), and ½ |FS|²/kS, where
    kN = A E/L0, kS = A G/L0, FN = σN A and FS = f − FN n from the force row f."""
    kn = area * E / L0
    ks = area * G / L0
    fn = sig_n * area
    s0 = f0 - fn * n0
    s1 = f1 - fn * n1
    s2 = f2 - fn * n2
    soft = 1.0 - (omega if eps_n > 0 else 0.0)
    en = 0.5 * fn * fn / (soft * kn) if soft > 0 else 0.0
    return en, 0.5 * (s0 * s0 + s1 * s1 + s2 * s2) / ks
