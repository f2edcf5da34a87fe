"""The time-step kernels of the bonded-sphere solver (numba; private to the package).

One step in YADE's engine order is described in :mod:`dem.model.simulation`, which owns the
state and calls :func:`_run_steps`.  Plain arrays in; no validation, no I/O.

* :func:`_contact_pass` — the geometry and force of every contact in a range (bonds or Verlet
  candidates), each writing its own row;
* :func:`_bond_pass2` — the same for cohesive bonds, two interleaved per iteration (generated
  from :func:`_contact_pass` by :func:`_interleaved_source`);
* :func:`_run_steps` — the step loop: rollers (:mod:`dem.kernels.roller`), contacts, the
  per-sphere sums in a fixed CSR order (bit-identical for any thread count), Newton/Cundall
  integration, the speed programs of prescribed groups and the Verlet-list rebuild test.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from dem.kernels.bond import _cpm_law
from dem.kernels.roller import _step_cylinders

# ----------------------------------------------------------------------------------------------
# kernels
# ----------------------------------------------------------------------------------------------
@numba.njit(cache=True, parallel=True, error_model="numpy")
def _contact_pass(ci, cj, pos, vel, angvel, rad, dt,
                  L0, refpd, area, nrm, eps_t, eps_tpl, eps_npl, eps_n, sig_n, kappa, omega,
                  w_n, w_pl, out, cohesive, active, use_f, f_eps0, f_c0,
                  E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft):
    """Geometry + CPM law + force row of every contact ``c`` (spheres ci[c], cj[c]); each
    iteration writes only its own rows, so the pass is race-free.  ``f_eps0[c]`` multiplies the
    contact's ε0 and εf, ``f_c0[c]`` its cohesion c0 (per-bond strength), read only when ``use_f``
    (without factors the law gets the material's scalars; factors of exactly 1 give the same
    bits either way, x·1.0 = x in IEEE arithmetic)."""
    for c in prange(ci.shape[0]):
        i = ci[c]
        j = cj[c]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        inv_d = 1.0 / d  # divisions are the costliest flops here: one per contact, then products
        n0 = dx * inv_d
        n1 = dy * inv_d
        n2 = dz * inv_d
        r1 = rad[i]
        r2 = rad[j]
        pd = r1 + r2 - d
        if not cohesive[c]:
            if active[c] == 0:
                if pd > 0.0:  # d < r1 + r2: the contact appears now (Ig2 + Ip2 + Law2::isFresh)
                    active[c] = 1
                    L0[c] = d
                    refpd[c] = r1 + r2 - d
                    nrm[c, 0] = n0
                    nrm[c, 1] = n1
                    nrm[c, 2] = n2
                    for k in range(3):
                        eps_t[c, k] = 0.0
                        eps_tpl[c, k] = 0.0
                    eps_npl[c] = 0.0
                    eps_n[c] = 0.0
                    sig_n[c] = 0.0
                    kappa[c] = 0.0
                    omega[c] = 1.0
                else:
                    for k in range(8):
                        out[c, k] = 0.0
                    continue
        # --- ScGeom::precompute: rotation of the tangent plane
        o0 = nrm[c, 0]
        o1 = nrm[c, 1]
        o2 = nrm[c, 2]
        ax0 = o1 * n2 - o2 * n1
        ax1 = o2 * n0 - o0 * n2
        ax2 = o0 * n1 - o1 * n0
        ang = dt * 0.5 * (o0 * (angvel[i, 0] + angvel[j, 0]) + o1 * (angvel[i, 1] + angvel[j, 1])
                          + o2 * (angvel[i, 2] + angvel[j, 2]))
        tw0 = ang * o0
        tw1 = ang * o1
        tw2 = ang * o2
        nrm[c, 0] = n0
        nrm[c, 1] = n1
        nrm[c, 2] = n2
        # relative velocity at the contact, avoidGranularRatcheting branch of ScGeom::getIncidentVel
        alpha = (r1 + r2) * inv_d  # (r1 + r2)/(r1 + r2 - pd), and r1 + r2 - pd = d
        w10 = angvel[i, 0]
        w11 = angvel[i, 1]
        w12 = angvel[i, 2]
        w20 = angvel[j, 0]
        w21 = angvel[j, 1]
        w22 = angvel[j, 2]
        # w2 x (-r2 n) - w1 x (r1 n)
        rv0 = (vel[j, 0] - vel[i, 0]) * alpha + (-r2) * (w21 * n2 - w22 * n1) - r1 * (w11 * n2 - w12 * n1)
        rv1 = (vel[j, 1] - vel[i, 1]) * alpha + (-r2) * (w22 * n0 - w20 * n2) - r1 * (w12 * n0 - w10 * n2)
        rv2 = (vel[j, 2] - vel[i, 2]) * alpha + (-r2) * (w20 * n1 - w21 * n0) - r1 * (w10 * n1 - w11 * n0)
        rvn = n0 * rv0 + n1 * rv1 + n2 * rv2
        rv0 = rv0 - rvn * n0
        rv1 = rv1 - rvn * n1
        rv2 = rv2 - rvn * n2
        # ScGeom::rotate(epsT)
        e0 = eps_t[c, 0]
        e1 = eps_t[c, 1]
        e2 = eps_t[c, 2]
        c0_ = e1 * ax2 - e2 * ax1
        c1_ = e2 * ax0 - e0 * ax2
        c2_ = e0 * ax1 - e1 * ax0
        e0 -= c0_
        e1 -= c1_
        e2 -= c2_
        c0_ = e1 * tw2 - e2 * tw1
        c1_ = e2 * tw0 - e0 * tw2
        c2_ = e0 * tw1 - e1 * tw0
        e0 -= c0_
        e1 -= c1_
        e2 -= c2_
        l0 = L0[c]
        inv_l0 = 1.0 / l0
        f_sh = dt * inv_l0
        e0 += rv0 * f_sh
        e1 += rv1 * f_sh
        e2 += rv2 * f_sh
        eps_t[c, 0] = e0
        eps_t[c, 1] = e1
        eps_t[c, 2] = e2
        en = (refpd[c] - pd) * inv_l0
        if use_f:  # per-bond strength (Simulation.set_bond_strength); a loop invariant
            fe = f_eps0[c]
            c0_c = c0 * f_c0[c]
            eps0_c = eps0 * fe
            epsf_c = epsf * fe
        else:
            c0_c = c0
            eps0_c = eps0
            epsf_c = epsf
        r = _cpm_law(en, e0, e1, e2, eps_tpl[c, 0], eps_tpl[c, 1], eps_tpl[c, 2], eps_npl[c],
                          kappa[c], omega[c], cohesive[c],
                          E, G, tan_phi, c0_c, eps0_c, epsf_c, eps_soft, rel_kn_soft)
        sn = r[0]
        a = area[c]
        # bookkeeping: work of the normal force (trapezoid) and plastic shear dissipation
        w_n[c] += 0.5 * (sig_n[c] + sn) * (en - eps_n[c]) * a * l0
        sig_n[c] = sn
        eps_n[c] = en
        eps_tpl[c, 0] = r[4]
        eps_tpl[c, 1] = r[5]
        eps_tpl[c, 2] = r[6]
        eps_npl[c] = r[7]
        kappa[c] = r[8]
        omega[c] = r[9]
        if r[10] > 0.0:
            w_pl[c] += math.sqrt(r[1] * r[1] + r[2] * r[2] + r[3] * r[3]) * r[10] * a * l0
        if (not cohesive[c]) and en > 0.0:  # non-cohesive contact in tension: erased in YADE
            active[c] = 0
            for k in range(8):
                out[c, k] = 0.0
            continue
        fn = sn * a
        fs0 = r[1] * a
        fs1 = r[2] * a
        fs2 = r[3] * a
        out[c, 0] = fn * n0 + fs0
        out[c, 1] = fn * n1 + fs1
        out[c, 2] = fn * n2 + fs2
        out[c, 3] = n1 * fs2 - n2 * fs1
        out[c, 4] = n2 * fs0 - n0 * fs2
        out[c, 5] = n0 * fs1 - n1 * fs0
        out[c, 6] = r1 - 0.5 * pd
        out[c, 7] = r2 - 0.5 * pd


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _bond_pass2(ci, cj, pos, vel, angvel, rad, dt,
                L0, refpd, area, nrm, eps_t, eps_tpl, eps_npl, eps_n, sig_n, kappa, omega,
                w_n, w_pl, out, cohesive, active, use_f, f_eps0, f_c0,
                E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft):
    """:func:`_contact_pass` for cohesive bonds only (always active), two bonds per iteration
    with their statements interleaved (the same operations, so bit-identical): the loop body is
    latency-bound, and two independent chains side by side keep the core busy.  Generated from
    :func:`_contact_pass` (the law is the same, one place); handles bonds 0 .. 2*(n//2)-1."""
    for q in prange(ci.shape[0] // 2):
        c_a = 2 * q
        c_b = 2 * q + 1
        i_a = ci[c_a]
        i_b = ci[c_b]
        j_a = cj[c_a]
        j_b = cj[c_b]
        dx_a = pos[j_a, 0] - pos[i_a, 0]
        dx_b = pos[j_b, 0] - pos[i_b, 0]
        dy_a = pos[j_a, 1] - pos[i_a, 1]
        dy_b = pos[j_b, 1] - pos[i_b, 1]
        dz_a = pos[j_a, 2] - pos[i_a, 2]
        dz_b = pos[j_b, 2] - pos[i_b, 2]
        d_a = math.sqrt(dx_a * dx_a + dy_a * dy_a + dz_a * dz_a)
        d_b = math.sqrt(dx_b * dx_b + dy_b * dy_b + dz_b * dz_b)
        inv_d_a = 1.0 / d_a
        inv_d_b = 1.0 / d_b
        n0_a = dx_a * inv_d_a
        n0_b = dx_b * inv_d_b
        n1_a = dy_a * inv_d_a
        n1_b = dy_b * inv_d_b
        n2_a = dz_a * inv_d_a
        n2_b = dz_b * inv_d_b
        r1_a = rad[i_a]
        r1_b = rad[i_b]
        r2_a = rad[j_a]
        r2_b = rad[j_b]
        pd_a = r1_a + r2_a - d_a
        pd_b = r1_b + r2_b - d_b
        o0_a = nrm[c_a, 0]
        o0_b = nrm[c_b, 0]
        o1_a = nrm[c_a, 1]
        o1_b = nrm[c_b, 1]
        o2_a = nrm[c_a, 2]
        o2_b = nrm[c_b, 2]
        ax0_a = o1_a * n2_a - o2_a * n1_a
        ax0_b = o1_b * n2_b - o2_b * n1_b
        ax1_a = o2_a * n0_a - o0_a * n2_a
        ax1_b = o2_b * n0_b - o0_b * n2_b
        ax2_a = o0_a * n1_a - o1_a * n0_a
        ax2_b = o0_b * n1_b - o1_b * n0_b
        ang_a = dt * 0.5 * (o0_a * (angvel[i_a, 0] + angvel[j_a, 0]) + o1_a * (angvel[i_a, 1] + angvel[j_a, 1]) + o2_a * (angvel[i_a, 2] + angvel[j_a, 2]))
        ang_b = dt * 0.5 * (o0_b * (angvel[i_b, 0] + angvel[j_b, 0]) + o1_b * (angvel[i_b, 1] + angvel[j_b, 1]) + o2_b * (angvel[i_b, 2] + angvel[j_b, 2]))
        tw0_a = ang_a * o0_a
        tw0_b = ang_b * o0_b
        tw1_a = ang_a * o1_a
        tw1_b = ang_b * o1_b
        tw2_a = ang_a * o2_a
        tw2_b = ang_b * o2_b
        nrm[c_a, 0] = n0_a
        nrm[c_b, 0] = n0_b
        nrm[c_a, 1] = n1_a
        nrm[c_b, 1] = n1_b
        nrm[c_a, 2] = n2_a
        nrm[c_b, 2] = n2_b
        alpha_a = (r1_a + r2_a) * inv_d_a
        alpha_b = (r1_b + r2_b) * inv_d_b
        w10_a = angvel[i_a, 0]
        w10_b = angvel[i_b, 0]
        w11_a = angvel[i_a, 1]
        w11_b = angvel[i_b, 1]
        w12_a = angvel[i_a, 2]
        w12_b = angvel[i_b, 2]
        w20_a = angvel[j_a, 0]
        w20_b = angvel[j_b, 0]
        w21_a = angvel[j_a, 1]
        w21_b = angvel[j_b, 1]
        w22_a = angvel[j_a, 2]
        w22_b = angvel[j_b, 2]
        rv0_a = (vel[j_a, 0] - vel[i_a, 0]) * alpha_a + -r2_a * (w21_a * n2_a - w22_a * n1_a) - r1_a * (w11_a * n2_a - w12_a * n1_a)
        rv0_b = (vel[j_b, 0] - vel[i_b, 0]) * alpha_b + -r2_b * (w21_b * n2_b - w22_b * n1_b) - r1_b * (w11_b * n2_b - w12_b * n1_b)
        rv1_a = (vel[j_a, 1] - vel[i_a, 1]) * alpha_a + -r2_a * (w22_a * n0_a - w20_a * n2_a) - r1_a * (w12_a * n0_a - w10_a * n2_a)
        rv1_b = (vel[j_b, 1] - vel[i_b, 1]) * alpha_b + -r2_b * (w22_b * n0_b - w20_b * n2_b) - r1_b * (w12_b * n0_b - w10_b * n2_b)
        rv2_a = (vel[j_a, 2] - vel[i_a, 2]) * alpha_a + -r2_a * (w20_a * n1_a - w21_a * n0_a) - r1_a * (w10_a * n1_a - w11_a * n0_a)
        rv2_b = (vel[j_b, 2] - vel[i_b, 2]) * alpha_b + -r2_b * (w20_b * n1_b - w21_b * n0_b) - r1_b * (w10_b * n1_b - w11_b * n0_b)
        rvn_a = n0_a * rv0_a + n1_a * rv1_a + n2_a * rv2_a
        rvn_b = n0_b * rv0_b + n1_b * rv1_b + n2_b * rv2_b
        rv0_a = rv0_a - rvn_a * n0_a
        rv0_b = rv0_b - rvn_b * n0_b
        rv1_a = rv1_a - rvn_a * n1_a
        rv1_b = rv1_b - rvn_b * n1_b
        rv2_a = rv2_a - rvn_a * n2_a
        rv2_b = rv2_b - rvn_b * n2_b
        e0_a = eps_t[c_a, 0]
        e0_b = eps_t[c_b, 0]
        e1_a = eps_t[c_a, 1]
        e1_b = eps_t[c_b, 1]
        e2_a = eps_t[c_a, 2]
        e2_b = eps_t[c_b, 2]
        c0__a = e1_a * ax2_a - e2_a * ax1_a
        c0__b = e1_b * ax2_b - e2_b * ax1_b
        c1__a = e2_a * ax0_a - e0_a * ax2_a
        c1__b = e2_b * ax0_b - e0_b * ax2_b
        c2__a = e0_a * ax1_a - e1_a * ax0_a
        c2__b = e0_b * ax1_b - e1_b * ax0_b
        e0_a -= c0__a
        e0_b -= c0__b
        e1_a -= c1__a
        e1_b -= c1__b
        e2_a -= c2__a
        e2_b -= c2__b
        c0__a = e1_a * tw2_a - e2_a * tw1_a
        c0__b = e1_b * tw2_b - e2_b * tw1_b
        c1__a = e2_a * tw0_a - e0_a * tw2_a
        c1__b = e2_b * tw0_b - e0_b * tw2_b
        c2__a = e0_a * tw1_a - e1_a * tw0_a
        c2__b = e0_b * tw1_b - e1_b * tw0_b
        e0_a -= c0__a
        e0_b -= c0__b
        e1_a -= c1__a
        e1_b -= c1__b
        e2_a -= c2__a
        e2_b -= c2__b
        l0_a = L0[c_a]
        l0_b = L0[c_b]
        inv_l0_a = 1.0 / l0_a
        inv_l0_b = 1.0 / l0_b
        f_sh_a = dt * inv_l0_a
        f_sh_b = dt * inv_l0_b
        e0_a += rv0_a * f_sh_a
        e0_b += rv0_b * f_sh_b
        e1_a += rv1_a * f_sh_a
        e1_b += rv1_b * f_sh_b
        e2_a += rv2_a * f_sh_a
        e2_b += rv2_b * f_sh_b
        eps_t[c_a, 0] = e0_a
        eps_t[c_b, 0] = e0_b
        eps_t[c_a, 1] = e1_a
        eps_t[c_b, 1] = e1_b
        eps_t[c_a, 2] = e2_a
        eps_t[c_b, 2] = e2_b
        en_a = (refpd[c_a] - pd_a) * inv_l0_a
        en_b = (refpd[c_b] - pd_b) * inv_l0_b
        if use_f:
            fe_a = f_eps0[c_a]
            c0_c_a = c0 * f_c0[c_a]
            eps0_c_a = eps0 * fe_a
            epsf_c_a = epsf * fe_a
        else:
            c0_c_a = c0
            eps0_c_a = eps0
            epsf_c_a = epsf
        if use_f:
            fe_b = f_eps0[c_b]
            c0_c_b = c0 * f_c0[c_b]
            eps0_c_b = eps0 * fe_b
            epsf_c_b = epsf * fe_b
        else:
            c0_c_b = c0
            eps0_c_b = eps0
            epsf_c_b = epsf
        r_a = _cpm_law(en_a, e0_a, e1_a, e2_a, eps_tpl[c_a, 0], eps_tpl[c_a, 1], eps_tpl[c_a, 2], eps_npl[c_a], kappa[c_a], omega[c_a], cohesive[c_a], E, G, tan_phi, c0_c_a, eps0_c_a, epsf_c_a, eps_soft, rel_kn_soft)
        r_b = _cpm_law(en_b, e0_b, e1_b, e2_b, eps_tpl[c_b, 0], eps_tpl[c_b, 1], eps_tpl[c_b, 2], eps_npl[c_b], kappa[c_b], omega[c_b], cohesive[c_b], E, G, tan_phi, c0_c_b, eps0_c_b, epsf_c_b, eps_soft, rel_kn_soft)
        sn_a = r_a[0]
        sn_b = r_b[0]
        a_a = area[c_a]
        a_b = area[c_b]
        w_n[c_a] += 0.5 * (sig_n[c_a] + sn_a) * (en_a - eps_n[c_a]) * a_a * l0_a
        w_n[c_b] += 0.5 * (sig_n[c_b] + sn_b) * (en_b - eps_n[c_b]) * a_b * l0_b
        sig_n[c_a] = sn_a
        sig_n[c_b] = sn_b
        eps_n[c_a] = en_a
        eps_n[c_b] = en_b
        eps_tpl[c_a, 0] = r_a[4]
        eps_tpl[c_b, 0] = r_b[4]
        eps_tpl[c_a, 1] = r_a[5]
        eps_tpl[c_b, 1] = r_b[5]
        eps_tpl[c_a, 2] = r_a[6]
        eps_tpl[c_b, 2] = r_b[6]
        eps_npl[c_a] = r_a[7]
        eps_npl[c_b] = r_b[7]
        kappa[c_a] = r_a[8]
        kappa[c_b] = r_b[8]
        omega[c_a] = r_a[9]
        omega[c_b] = r_b[9]
        if r_a[10] > 0.0:
            w_pl[c_a] += math.sqrt(r_a[1] * r_a[1] + r_a[2] * r_a[2] + r_a[3] * r_a[3]) * r_a[10] * a_a * l0_a
        if r_b[10] > 0.0:
            w_pl[c_b] += math.sqrt(r_b[1] * r_b[1] + r_b[2] * r_b[2] + r_b[3] * r_b[3]) * r_b[10] * a_b * l0_b
        fn_a = sn_a * a_a
        fn_b = sn_b * a_b
        fs0_a = r_a[1] * a_a
        fs0_b = r_b[1] * a_b
        fs1_a = r_a[2] * a_a
        fs1_b = r_b[2] * a_b
        fs2_a = r_a[3] * a_a
        fs2_b = r_b[3] * a_b
        out[c_a, 0] = fn_a * n0_a + fs0_a
        out[c_b, 0] = fn_b * n0_b + fs0_b
        out[c_a, 1] = fn_a * n1_a + fs1_a
        out[c_b, 1] = fn_b * n1_b + fs1_b
        out[c_a, 2] = fn_a * n2_a + fs2_a
        out[c_b, 2] = fn_b * n2_b + fs2_b
        out[c_a, 3] = n1_a * fs2_a - n2_a * fs1_a
        out[c_b, 3] = n1_b * fs2_b - n2_b * fs1_b
        out[c_a, 4] = n2_a * fs0_a - n0_a * fs2_a
        out[c_b, 4] = n2_b * fs0_b - n0_b * fs2_b
        out[c_a, 5] = n0_a * fs1_a - n1_a * fs0_a
        out[c_b, 5] = n0_b * fs1_b - n1_b * fs0_b
        out[c_a, 6] = r1_a - 0.5 * pd_a
        out[c_b, 6] = r1_b - 0.5 * pd_b
        out[c_a, 7] = r2_a - 0.5 * pd_a
        out[c_b, 7] = r2_b - 0.5 * pd_b

@numba.njit(cache=True, error_model="numpy")
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _run_steps(n_steps, step0, dt, damping, gravity,
               pos, vel, angvel, rad, inv_m, inv_i, mass, inertia, force, torque, ext_force, ext_torque,
               blocked, group_of, g_period, g_start, g_t, g_v, g_nt, g_dir,
               bi, bj, b_L0, b_refpd, b_area, b_nrm, b_et, b_etpl, b_enpl, b_en, b_sn, b_kappa, b_omega,
               b_wn, b_wpl, b_out, b_coh, b_act, b_usef, b_fe, b_fc, b_ptr, b_idx,
               ci, cj, c_L0, c_refpd, c_area, c_nrm, c_et, c_etpl, c_enpl, c_en, c_sn, c_kappa, c_omega,
               c_wn, c_wpl, c_out, c_coh, c_act, c_usef, c_fe, c_fc, c_ptr, c_idx,
               pos_ref, skin_half2, disp2, w_damp, w_ext,
               E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft,
               cy_tab, cy_kind, cy_inertia, cy_dir, cy_pt, cy_pv, cy_ptr, cy_idx, cy_shear, cy_out, cy_travel,
               cy_force, cy_torque):
    """Run up to ``n_steps`` steps; returns the number done (stops after a step that needs a
    Verlet rebuild)."""
    nb = bi.shape[0]
    nc = ci.shape[0]
    ns = pos.shape[0]
    ng = g_period.shape[0]
    ncy = cy_tab.shape[0]
    done = 0
    for it in range(n_steps):
        step = step0 + it
        # ---- rigid cylinders: their contact forces from the state at the start of the step,
        # then their own motion (dem.kernels.roller._step_cylinders)
        if ncy > 0:
            _step_cylinders(pos, vel, angvel, rad, cy_ptr, cy_idx, cy_tab, cy_kind, cy_inertia, cy_dir,
                                 cy_pt, cy_pv, step * dt, dt, cy_shear, cy_force, cy_torque, cy_out, cy_travel)
        # ---- contacts
        if nb > 1:  # bonds are all cohesive: the two-at-a-time kernel, the odd one after it
            _bond_pass2(bi, bj, pos, vel, angvel, rad, dt,
                        b_L0, b_refpd, b_area, b_nrm, b_et, b_etpl, b_enpl, b_en, b_sn, b_kappa, b_omega,
                        b_wn, b_wpl, b_out, b_coh, b_act, b_usef, b_fe, b_fc,
                        E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft)
        if nb % 2 == 1:
            k0 = nb - 1
            _contact_pass(bi[k0:], bj[k0:], pos, vel, angvel, rad, dt,
                          b_L0[k0:], b_refpd[k0:], b_area[k0:], b_nrm[k0:], b_et[k0:], b_etpl[k0:], b_enpl[k0:],
                          b_en[k0:], b_sn[k0:], b_kappa[k0:], b_omega[k0:], b_wn[k0:], b_wpl[k0:], b_out[k0:],
                          b_coh[k0:], b_act[k0:], b_usef, b_fe[k0:], b_fc[k0:], E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft)
        if nc > 0:
            _contact_pass(ci, cj, pos, vel, angvel, rad, dt,
                         c_L0, c_refpd, c_area, c_nrm, c_et, c_etpl, c_enpl, c_en, c_sn, c_kappa, c_omega,
                         c_wn, c_wpl, c_out, c_coh, c_act, c_usef, c_fe, c_fc,
                         E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft)
        # ---- spheres: gather (fixed order) + NewtonIntegrator
        for s in prange(ns):
            f0 = 0.0
            f1 = 0.0
            f2 = 0.0
            t0 = 0.0
            t1 = 0.0
            t2 = 0.0
            for k in range(b_ptr[s], b_ptr[s + 1]):
                e = b_idx[k]
                b = e >> 1
                if e & 1:
                    f0 -= b_out[b, 0]
                    f1 -= b_out[b, 1]
                    f2 -= b_out[b, 2]
                    arm = b_out[b, 7]
                else:
                    f0 += b_out[b, 0]
                    f1 += b_out[b, 1]
                    f2 += b_out[b, 2]
                    arm = b_out[b, 6]
                t0 += arm * b_out[b, 3]
                t1 += arm * b_out[b, 4]
                t2 += arm * b_out[b, 5]
            for k in range(c_ptr[s], c_ptr[s + 1]):
                e = c_idx[k]
                b = e >> 1
                if e & 1:
                    f0 -= c_out[b, 0]
                    f1 -= c_out[b, 1]
                    f2 -= c_out[b, 2]
                    arm = c_out[b, 7]
                else:
                    f0 += c_out[b, 0]
                    f1 += c_out[b, 1]
                    f2 += c_out[b, 2]
                    arm = c_out[b, 6]
                t0 += arm * c_out[b, 3]
                t1 += arm * c_out[b, 4]
                t2 += arm * c_out[b, 5]
            if ncy > 0:
                f0 += ext_force[s, 0] + cy_force[s, 0]
                f1 += ext_force[s, 1] + cy_force[s, 1]
                f2 += ext_force[s, 2] + cy_force[s, 2]
                t0 += ext_torque[s, 0] + cy_torque[s, 0]
                t1 += ext_torque[s, 1] + cy_torque[s, 1]
                t2 += ext_torque[s, 2] + cy_torque[s, 2]
            else:
                f0 += ext_force[s, 0]
                f1 += ext_force[s, 1]
                f2 += ext_force[s, 2]
                t0 += ext_torque[s, 0]
                t1 += ext_torque[s, 1]
                t2 += ext_torque[s, 2]
            force[s, 0] = f0
            force[s, 1] = f1
            force[s, 2] = f2
            torque[s, 0] = t0
            torque[s, 1] = t1
            torque[s, 2] = t2
            bl = blocked[s]
            im = inv_m[s]
            wd = 0.0
            we = 0.0
            for k in range(3):
                fk = f0 if k == 0 else (f1 if k == 1 else f2)
                v = vel[s, k]
                if (bl >> k) & 1:
                    we -= (fk + mass[s] * gravity[k]) * v * dt
                else:
                    acc = fk * im + gravity[k]
                    wd += abs(fk + mass[s] * gravity[k]) * abs(v)
                    acc *= 1.0 - damping * _sign(acc * (v + 0.5 * dt * acc))
                    vel[s, k] = v + dt * acc
            ii = inv_i[s]
            for k in range(3):
                tk = t0 if k == 0 else (t1 if k == 1 else t2)
                w = angvel[s, k]
                if (bl >> (k + 3)) & 1:
                    we -= tk * w * dt
                else:
                    acc = tk * ii
                    wd += abs(tk) * abs(w)
                    acc *= 1.0 - damping * _sign(acc * (w + 0.5 * dt * acc))
                    angvel[s, k] = w + dt * acc
            w_damp[s] += wd * damping * dt
            w_ext[s] += we
            q = 0.0
            for k in range(3):
                pos[s, k] += dt * vel[s, k]
                dd = pos[s, k] - pos_ref[s, k]
                q += dd * dd
            disp2[s] = q
        # ---- prescribed velocities (PyRunner after NewtonIntegrator, every g_period steps)
        for g in range(ng):
            p = g_period[g]
            if step >= g_start[g] and step % p == 0:
                t = step * dt
                m = g_nt[g]
                if t <= g_t[g, 0]:
                    sp = g_v[g, 0]
                elif t >= g_t[g, m - 1]:
                    sp = g_v[g, m - 1]
                else:
                    sp = g_v[g, m - 1]
                    for q in range(m - 1):
                        if t < g_t[g, q + 1]:
                            fr = (t - g_t[g, q]) / (g_t[g, q + 1] - g_t[g, q])
                            sp = g_v[g, q] + fr * (g_v[g, q + 1] - g_v[g, q])
                            break
                for s in range(ns):
                    if group_of[s] == g:
                        for k in range(3):
                            if (blocked[s] >> k) & 1:
                                vel[s, k] = sp * g_dir[g, k]
        done += 1
        mx = 0.0
        for s in range(ns):
            if disp2[s] > mx:
                mx = disp2[s]
        if mx > skin_half2:
            break
    return done


# ----------------------------------------------------------------------------------------------
# source generator of _bond_pass2 (tests/test_solver.py checks that the two are in sync)
# ----------------------------------------------------------------------------------------------
_BOND_PASS2_HEAD = '''@numba.njit(cache=True, parallel=True, error_model="numpy")
def _bond_pass2(ci, cj, pos, vel, angvel, rad, dt,
                L0, refpd, area, nrm, eps_t, eps_tpl, eps_npl, eps_n, sig_n, kappa, omega,
                w_n, w_pl, out, cohesive, active, use_f, f_eps0, f_c0,
                E, G, tan_phi, c0, eps0, epsf, eps_soft, rel_kn_soft):
    """:func:`_contact_pass` for cohesive bonds only (always active), two bonds per iteration
    with their statements interleaved (the same operations, so bit-identical): the loop body is
    latency-bound, and two independent chains side by side keep the core busy.  Generated from
    :func:`_contact_pass` (the law is the same, one place); handles bonds 0 .. 2*(n//2)-1."""
    for q in prange(ci.shape[0] // 2):
        c_a = 2 * q
        c_b = 2 * q + 1
'''


def _interleaved_source(module_source: str) -> str:
    """Source of :func:`_bond_pass2` made from :func:`_contact_pass` in ``module_source``: the
    loop body without the branches of non-cohesive contacts, each statement written for bond
    ``c_a`` and then for bond ``c_b`` (local names suffixed ``_a`` / ``_b``).  After editing
    :func:`_contact_pass`, paste ``_interleaved_source(open(dem.kernels.integrate.__file__).read())`` over
    :func:`_bond_pass2`."""
    import ast

    i = module_source.index("def _contact_pass")
    j = module_source.index("\n@numba.njit", i)
    loop = ast.parse(module_source[i:j]).body[0].body[1]
    body = []
    for st in loop.body:
        txt = ast.unparse(st)
        if txt.startswith("if not cohesive[c]") or "active[c] = 0" in txt:
            continue  # activation / erasure of non-cohesive contacts
        body.append(st)
    local = {"c"} | {n.id for st in body for n in ast.walk(st)
                     if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}

    class _Rename(ast.NodeTransformer):
        def __init__(self, suffix):
            self.suffix = suffix

        def visit_Name(self, node):
            if node.id in local:
                return ast.copy_location(ast.Name(id=node.id + self.suffix, ctx=node.ctx), node)
            return node

    lines = []
    for st in body:
        for suffix in ("_a", "_b"):
            t = _Rename(suffix).visit(ast.parse(ast.unparse(st)).body[0])
            lines.extend("        " + ln for ln in ast.unparse(t).split("\n"))
    return _BOND_PASS2_HEAD + "\n".join(lines) + "\n"
