"""The CPM bond law as numba kernels: one contact's stresses and state from its strains.

Private to the package: plain floats and arrays in, no validation.  The physics, each choice
with its YADE source (``Ip2_CpmMat_CpmMat_CpmPhys``, ``Law2_ScGeom_CpmPhys_Cpm``,
``CpmPhys::funcG``), is described in :mod:`dem.model.cpm`, whose :func:`dem.model.cpm.bond_law`
is the validating wrapper.  Used by :mod:`dem.kernels.integrate` (every bond, every step).
"""
from __future__ import annotations

import math

import numba

@numba.njit(cache=True, error_model="numpy")
def _omega(kappa, eps0, epsf):
    """Damage ω(κ), ``CpmPhys::funcG`` with damLaw 1 (exponential)."""
    if kappa < eps0:
        return 0.0
    return 1.0 - (eps0 / kappa) * math.exp(-(kappa - eps0) / epsf)


@numba.njit(cache=True, error_model="numpy")
def _cpm_law(eps_n, et0, et1, et2, pl0, pl1, pl2, eps_npl, kappa, omega, cohesive,
             E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft):
    """One evaluation of the CPM law (``Law2_ScGeom_CpmPhys_Cpm::go``, public model).

    Inputs: normal strain, total shear strain (3), plastic shear strain (3), plastic normal
    strain, κ, ω, cohesive flag, material scalars.  Returns
    ``(sigma_n, st0, st1, st2, pl0, pl1, pl2, eps_npl, kappa, omega, dpl)`` where ``dpl`` is the
    norm of this call's plastic shear-strain increment (for the dissipation bookkeeping).
    ω is recomputed only when κ grows (it is a function of κ alone, so this is exact).
    """
    x = eps_n - eps_npl
    pos = x if x > 0.0 else 0.0
    if cohesive:
        if pos > kappa:
            kappa = pos
            omega = _omega(kappa, eps0, epsf)
    else:
        if pos > kappa:
            kappa = pos
        omega = 1.0
    if x > 0.0:
        sig_n = (1.0 - omega) * E * x
    else:
        sig_n = E * x
    if eps_soft < 0.0 and x < eps_soft:
        s_soft = E * (eps_soft + rel_kn_soft * (x - eps_soft))
        if s_soft > sig_n:
            eps_npl += (sig_n - s_soft) / E
            sig_n = s_soft
    s0 = G * (et0 - pl0)
    s1 = G * (et1 - pl1)
    s2 = G * (et2 - pl2)
    ys = c0 * (1.0 - omega) - sig_n * tan_phi
    if ys < 0.0:
        ys = 0.0
    n2 = s0 * s0 + s1 * s1 + s2 * s2
    dpl = 0.0
    if n2 > ys * ys:
        scale = ys / math.sqrt(n2)
        s0 *= scale
        s1 *= scale
        s2 *= scale
        f = (1.0 - scale) / G
        d0 = s0 * f
        d1 = s1 * f
        d2 = s2 * f
        pl0 += d0
        pl1 += d1
        pl2 += d2
        dpl = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    return sig_n, s0, s1, s2, pl0, pl1, pl2, eps_npl, kappa, omega, dpl


@numba.njit(cache=True, error_model="numpy")
def _bond_law_many(eps_n, eps_t, eps_tpl, eps_npl, kappa, omega, cohesive,
                   E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft,
                   sig_n, sig_t):
    """Apply :func:`_cpm_law` to arrays in place (state arrays updated, stresses written)."""
    for k in range(eps_n.shape[0]):
        r = _cpm_law(eps_n[k], eps_t[k, 0], eps_t[k, 1], eps_t[k, 2],
                     eps_tpl[k, 0], eps_tpl[k, 1], eps_tpl[k, 2], eps_npl[k], kappa[k], omega[k],
                     cohesive[k], E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft)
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
