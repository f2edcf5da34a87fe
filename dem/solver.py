"""Explicit DEM solver for bonded spheres with YADE's CPM law (numba, deterministic, parallel).

What one step does, in YADE's engine order (``ForceResetter``, collider, ``InteractionLoop``
[``Ig2_Sphere_Sphere_ScGeom`` + ``Ip2_CpmMat_CpmMat_CpmPhys`` + ``Law2_ScGeom_CpmPhys_Cpm``],
``NewtonIntegrator``, periodic engines):

0. rigid cylinders, when :meth:`Simulation.set_cylinders` gave some (rollers, loading noses;
   axes along y): their contact forces on their candidate spheres from the state at the start
   of the step (the law lives in :mod:`dem.cylinder`, :func:`dem.cylinder._step_cylinders`),
   kept in a per-sphere array added in step 2, then their spins (free: integrated with their
   inertia; or locked) and their axes (fixed, or moving at a prescribed speed) advance;
1. contacts (one pass over bonds, one over Verlet candidate pairs, ``prange``): geometry as
   ``Ig2_Sphere_Sphere_ScGeom::go`` / ``ScGeom::precompute`` with the default
   ``avoidGranularRatcheting = True``:
   normal n = (x2 - x1)/d, penetration depth pd = r1 + r2 - d,
   contact point x1 + (r1 - pd/2) n,
   shear-strain rotation ``ScGeom::rotate``: εT -= εT × (n_old × n); εT -= εT × (½ dt (n_old·(ω1+ω2)) n_old),
   relative velocity α (v2 - v1) - r2 ω2 × n - r1 ω1 × n with α = (r1 + r2)/(r1 + r2 - pd), its
   tangential part times dt is the shear increment, εT += Δu/L0;
   then the CPM law (:func:`dem.cpm._cpm_law`) and the force f = σN A n + σT A, which acts
   +f on sphere 1 and -f on sphere 2 at the contact point (``Shop::applyForceAtContactPoint``):
   torques (x_c - x1) × f and (x2 - x_c) × f, both = arm · (n × σT A).
   Each contact writes its force, n × Fs and both arms into its own row (no atomics).
2. spheres (``prange`` over spheres): each sphere sums its contacts through a fixed CSR list in a
   fixed order — the result is bit-identical for any number of threads — then
   ``NewtonIntegrator::action``: a = F/m (+ g), blocked DOFs get a = 0 (their velocity is
   prescribed), Cundall non-viscous damping ``cundallDamp2nd``
   a_k *= 1 - λ sign(a_k (v_k + ½ dt a_k)), v += dt a, x += dt v (leap-frog), the same for
   rotations with I = 2/5 m r² (spheres: the spherical integrator).
3. periodic updates of prescribed velocities (:mod:`dem.boundary`), like YADE's ``PyRunner`` after
   ``NewtonIntegrator``.

Contacts between spheres that were not bonded at the start are non-cohesive CPM contacts
(``isCohesive = false`` because they appear after ``cohesiveThresholdIter``): they are found in a
Verlet list (pairs closer than r1 + r2 + skin, built with the cell list of :mod:`dem._cells`,
rebuilt when a sphere has moved more than skin/2 since the last build), become active when
d < r1 + r2 with L0 = d at that step (YADE takes ``refLength`` at the first evaluation), are
compression-only and frictional (ω = 1) and are switched off as soon as εN > 0 (YADE erases
them: ``Law2_ScGeom_CpmPhys_Cpm::go`` returns false).

Time step: ``PWaveTimeStep`` = min over spheres of r / sqrt(E/ρ); ``dt = dt_safety × that``.
A time step above the P-wave limit is refused with :class:`TimeStepError`.

Speed (measured, reference beam, 1 thread): the contact pass is compute/latency-bound, not
memory-bound: on the first 3,000 bonds alone (1.1 MB of state, in L2) it costs the same
~32 ns per bond as on all 30,358 (11 MB); its long dependency chain (sqrt, division, two
rotations, the law) leaves the core idle.  Bonds therefore go through :func:`_bond_pass2`,
the same statements for two bonds interleaved (generated from :func:`_contact_pass` by
:func:`_interleaved_source`, bit-identical).  LLVM's FMA contraction (``fastmath={"contract"}``)
would save another ~10 % but changes round-off (the reference beam's peak moves by 0.11 %),
so it is not used.

Per-bond strength (heterogeneity, flaws, pre-damage): :meth:`Simulation.set_bond_strength` gives
each bond a factor on ε0 (and εf) and one on the cohesion c0, :meth:`Simulation.set_bond_damage`
an initial damage; the kernels read the factors only once some were set (``use_f``), so a run
without them passes the material's scalars to the law and gives the same bits as before (reference beam peak
20,210.087145820296 N and 10,901 steps before and after).

Public API: :class:`Simulation`; errors :class:`SolverError`, :class:`TimeStepError`.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from dem import cpm as _cpm
from dem import cylinder as _cyl
from dem._cells import neighbour_pairs

__all__ = ["Simulation", "SolverError", "TimeStepError", "pwave_time_step"]


class SolverError(ValueError):
    """Invalid input to the solver."""


class TimeStepError(SolverError):
    """Requested time step above the stability limit."""


def pwave_time_step(radii, young, density) -> float:
    """YADE's ``PWaveTimeStep()``: min over spheres of r / sqrt(E/ρ) [s]."""
    return float(np.min(radii) / math.sqrt(young / density))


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
    (without factors the law gets the material's scalars, as before; factors of exactly 1 give
    the same bits either way, x·1.0 = x in IEEE arithmetic)."""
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
        r = _cpm._cpm_law(en, e0, e1, e2, eps_tpl[c, 0], eps_tpl[c, 1], eps_tpl[c, 2], eps_npl[c],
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
        r_a = _cpm._cpm_law(en_a, e0_a, e1_a, e2_a, eps_tpl[c_a, 0], eps_tpl[c_a, 1], eps_tpl[c_a, 2], eps_npl[c_a], kappa[c_a], omega[c_a], cohesive[c_a], E, G, tan_phi, c0_c_a, eps0_c_a, epsf_c_a, eps_soft, rel_kn_soft)
        r_b = _cpm._cpm_law(en_b, e0_b, e1_b, e2_b, eps_tpl[c_b, 0], eps_tpl[c_b, 1], eps_tpl[c_b, 2], eps_npl[c_b], kappa[c_b], omega[c_b], cohesive[c_b], E, G, tan_phi, c0_c_b, eps0_c_b, epsf_c_b, eps_soft, rel_kn_soft)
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
        # then their own motion (dem.cylinder._step_cylinders)
        if ncy > 0:
            _cyl._step_cylinders(pos, vel, angvel, rad, cy_ptr, cy_idx, cy_tab, cy_kind, cy_inertia, cy_dir,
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
    :func:`_contact_pass`, paste ``_interleaved_source(open(dem.solver.__file__).read())`` over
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


# ----------------------------------------------------------------------------------------------
# contact sets
# ----------------------------------------------------------------------------------------------
class _ContactSet:
    """Structure-of-arrays storage of contacts (bonds or Verlet candidates), internal indices."""

    def __init__(self, i, j, pos, rad, cohesive: bool, n_spheres: int):
        m = i.shape[0]
        self.i = np.ascontiguousarray(i, dtype=np.int64)
        self.j = np.ascontiguousarray(j, dtype=np.int64)
        dvec = pos[self.j] - pos[self.i]
        d = np.sqrt(np.einsum("ij,ij->i", dvec, dvec)) if m else np.zeros(0)
        self.L0 = d.copy()
        self.refpd = rad[self.i] + rad[self.j] - d
        self.area = math.pi * np.minimum(rad[self.i], rad[self.j]) ** 2
        self.nrm = dvec / d[:, None] if m else np.zeros((0, 3))
        self.nrm = np.ascontiguousarray(self.nrm)
        self.eps_t = np.zeros((m, 3))
        self.eps_tpl = np.zeros((m, 3))
        self.eps_npl = np.zeros(m)
        self.eps_n = np.zeros(m)
        self.sig_n = np.zeros(m)
        self.kappa = np.zeros(m)
        self.omega = np.zeros(m) if cohesive else np.ones(m)
        self.w_n = np.zeros(m)
        self.w_pl = np.zeros(m)
        self.out = np.zeros((m, 8))
        self.cohesive = np.full(m, cohesive, dtype=np.bool_)
        self.active = np.full(m, 1 if cohesive else 0, dtype=np.int8)
        # per-contact strength factors on (ε0, εf) and c0 (Simulation.set_bond_strength); 1 = the material's
        self.f_eps0 = np.ones(m)
        self.f_c0 = np.ones(m)
        self.use_f = False  # True once factors were set: the kernels read them
        # CSR: sphere -> entries 2*c + side (side 0: sphere is i, 1: sphere is j)
        sph = np.concatenate([self.i, self.j])
        ent = np.concatenate([2 * np.arange(m, dtype=np.int64), 2 * np.arange(m, dtype=np.int64) + 1])
        order = np.argsort(sph, kind="stable")
        self.idx = np.ascontiguousarray(ent[order])
        self.ptr = np.zeros(n_spheres + 1, dtype=np.int64)
        np.cumsum(np.bincount(sph, minlength=n_spheres), out=self.ptr[1:])

    def __len__(self):
        return self.i.shape[0]

    def args(self):
        return (self.i, self.j, self.L0, self.refpd, self.area, self.nrm, self.eps_t, self.eps_tpl,
                self.eps_npl, self.eps_n, self.sig_n, self.kappa, self.omega, self.w_n, self.w_pl,
                self.out, self.cohesive, self.active, self.use_f, self.f_eps0, self.f_c0, self.ptr, self.idx)

    _STATE = ("L0", "refpd", "nrm", "eps_t", "eps_tpl", "eps_npl", "eps_n", "sig_n", "kappa", "omega",
              "w_n", "w_pl", "out", "active")

    def carry_from(self, old: "_ContactSet", n_spheres: int):
        """Copy the state of ``old``'s active contacts into matching pairs of this set; returns the
        number of active contacts that had no match (dropped)."""
        if len(old) == 0:
            return 0
        act = np.nonzero(old.active)[0]
        if act.size == 0:
            return 0
        if len(self) == 0:
            return int(act.size)
        key_new = self.i * n_spheres + self.j
        key_old = old.i[act] * n_spheres + old.j[act]
        pos = np.searchsorted(key_new, key_old)
        ok = (pos < key_new.size)
        ok[ok] = key_new[pos[ok]] == key_old[ok]
        # an active contact is within r1 + r2 < cutoff, unless its spheres flew apart by more than
        # the skin in one step (fragments after an unstable post-peak failure): then the spheres
        # have separated, a non-cohesive contact would be switched off anyway (εN > 0), so it is
        # dropped and counted (``Simulation.n_contacts_dropped``) instead of stopping the run
        for name in self._STATE:
            getattr(self, name)[pos[ok]] = getattr(old, name)[act[ok]]
        return int(np.count_nonzero(~ok))


# ----------------------------------------------------------------------------------------------
# public class
# ----------------------------------------------------------------------------------------------
class Simulation:
    """State and time stepping of a CPM sphere assembly (SI units).

    Parameters
    ----------
    positions : (n, 3) sphere centres [m]; radii : (n,) radii [m]
    params : :class:`dem.cpm.CpmParams`
    damping : Cundall local non-viscous damping λ (YADE ``NewtonIntegrator.damping``, default 0.2)
    dt_safety : dt = dt_safety × P-wave step (YADE script: 0.8); ignored when ``dt`` is given
    dt : explicit time step [s]; refused (:class:`TimeStepError`) above the P-wave limit
    skin : Verlet skin for non-cohesive contacts [m] (default 0.2 × min radius)
    gravity : (3,) [m/s²] (default zero, as YADE's NewtonIntegrator)
    threads : numba threads for the kernels (default: numba's current setting)
    sort : reorder spheres internally by cell for memory locality (public arrays keep the
        caller's order)

    Bonds (cohesive contacts) are made once, here, between spheres closer than
    ``params.interaction_radius * (r1 + r2)``.  All public arrays are in the caller's sphere
    order; bond arrays are in the order of :attr:`bond_pairs`.
    """

    def __init__(self, positions, radii, params: _cpm.CpmParams | None = None, *, damping: float = 0.2,
                 dt_safety: float = 0.8, dt: float | None = None, skin: float | None = None,
                 gravity=(0.0, 0.0, 0.0), threads: int | None = None, sort: bool = True):
        params = _cpm.CpmParams() if params is None else params
        if not isinstance(params, _cpm.CpmParams):
            raise SolverError("params must be a dem.cpm.CpmParams")
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 1:
            raise SolverError(f"positions: expected an (n, 3) array with n >= 1, got shape {pos.shape}")
        n = pos.shape[0]
        rad = np.asarray(radii, dtype=np.float64)
        if rad.ndim == 0:
            rad = np.full(n, float(rad))
        if rad.shape != (n,):
            raise SolverError(f"radii: expected shape ({n},), got {rad.shape}")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rad))):
            bad = int(np.nonzero(~(np.isfinite(pos).all(axis=1) & np.isfinite(rad)))[0][0])
            raise SolverError(f"sphere {bad}: non-finite position or radius")
        if np.any(rad <= 0):
            bad = int(np.nonzero(rad <= 0)[0][0])
            raise SolverError(f"sphere {bad}: radius must be > 0, got {rad[bad]!r}")
        if not (0.0 <= damping < 1.0):
            raise SolverError(f"damping must be in [0, 1), got {damping!r}")
        self.params = params
        self.damping = float(damping)
        self.gravity = np.asarray(gravity, dtype=np.float64).reshape(3)
        self.threads = threads
        self.dt_critical = pwave_time_step(rad, params.young, params.density)
        if dt is None:
            if not (0.0 < dt_safety <= 1.0):
                raise TimeStepError(f"dt_safety must be in (0, 1] (1 = P-wave stability limit), got {dt_safety!r}")
            dt = dt_safety * self.dt_critical
        self.set_dt(dt)

        # internal order: by cell (z-major lexicographic), for locality
        if sort and n > 1:
            cell = 2.0 * params.interaction_radius * float(rad.max())
            q = np.floor((pos - pos.min(axis=0)) / cell).astype(np.int64)
            self._perm = np.lexsort((pos[:, 0], q[:, 0], q[:, 1], q[:, 2]))
        else:
            self._perm = np.arange(n)
        self._inv = np.empty(n, dtype=np.int64)
        self._inv[self._perm] = np.arange(n)
        self.n = n
        self.pos = np.ascontiguousarray(pos[self._perm])
        self.rad = np.ascontiguousarray(rad[self._perm])
        self.vel = np.zeros((n, 3))
        self.angvel = np.zeros((n, 3))
        self.mass = 4.0 / 3.0 * math.pi * self.rad ** 3 * params.density
        self.inertia = 0.4 * self.mass * self.rad ** 2
        self.inv_m = 1.0 / self.mass
        self.inv_i = 1.0 / self.inertia
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.ext_force = np.zeros((n, 3))
        self.ext_torque = np.zeros((n, 3))
        self.blocked = np.zeros(n, dtype=np.int8)
        self.group_of = np.full(n, -1, dtype=np.int64)
        self._groups: list = []
        self._pack_groups()
        self.w_damp = np.zeros(n)
        self.w_ext = np.zeros(n)
        self.step_count = 0

        pairs = neighbour_pairs(self.pos, self.rad, factor=params.interaction_radius)
        self.bonds = _ContactSet(pairs[:, 0], pairs[:, 1], self.pos, self.rad, True, n)
        self._bond_keys = self.bonds.i * n + self.bonds.j  # sorted (pairs are lexicographic)
        self.skin = 0.2 * float(self.rad.min()) if skin is None else float(skin)
        if not self.skin > 0:
            raise SolverError(f"skin must be > 0, got {skin!r}")
        self.n_verlet_builds = 0
        self.n_contacts_dropped = 0
        self._clear_cylinders()
        self.cands = _ContactSet(np.zeros(0, np.int64), np.zeros(0, np.int64), self.pos, self.rad, False, n)
        self._rebuild_verlet()

    # ---------------------------------------------------------------- setup helpers
    def set_dt(self, dt: float):
        """Set the time step [s]; refused above the P-wave stability limit."""
        dt = float(dt)
        if not (dt > 0 and math.isfinite(dt)):
            raise TimeStepError(f"time step must be a finite number > 0, got {dt!r}")
        if dt > self.dt_critical:
            raise TimeStepError(
                f"time step {dt:.6g} s is above the stability limit {self.dt_critical:.6g} s "
                f"(P-wave criterion min r/sqrt(E/rho)); use dt_safety <= 1 (YADE scripts use 0.8)")
        self.dt = dt

    def _rebuild_verlet(self):
        p = neighbour_pairs(self.pos, self.rad, factor=1.0, skin=self.skin)
        if p.shape[0]:
            keys = p[:, 0] * self.n + p[:, 1]
            p = p[~np.isin(keys, self._bond_keys)]
        new = _ContactSet(p[:, 0], p[:, 1], self.pos, self.rad, False, self.n)
        self.n_contacts_dropped += new.carry_from(self.cands, self.n)
        self.cands = new
        self.pos_ref = self.pos.copy()
        self.disp2 = np.zeros(self.n)
        self.n_verlet_builds += 1

    # ---------------------------------------------------------------- per-bond strength
    def set_bond_strength(self, eps0_factor=None, sigma_t_factor=None):
        """Per-bond strength multipliers, in the order of :attr:`bond_pairs` (set after the bonds
        formed, before or between runs).

        eps0_factor : (n_bonds,) factor f on the bond's crack-onset strain: the bond uses f·ε0 and
            f·εf (εf = relDuctility·ε0), so its normal peak stress is f·E·ε0 and its damage
            ω(κ) = 1 − (fε0/κ)·exp(−(κ − fε0)/(fεf)) is the material's law in κ/f; None = all 1.
        sigma_t_factor : (n_bonds,) factor on the cohesion c0 (YADE's sigmaT); None = all 1.

        Factors must be finite and > 0.  Factors of exactly 1 reproduce the plain run bit for bit.
        Non-cohesive contacts always use the material's values.  Returns self.
        """
        nb = self.n_bonds
        new = {}
        for name, val, attr in (("eps0_factor", eps0_factor, "f_eps0"), ("sigma_t_factor", sigma_t_factor, "f_c0")):
            if val is None:
                new[attr] = np.ones(nb)
                continue
            f = np.asarray(val, dtype=np.float64)
            if f.ndim == 0:
                f = np.full(nb, float(f))
            if f.shape != (nb,):
                raise SolverError(f"set_bond_strength: {name} must have shape ({nb},) (one per bond), got {f.shape}")
            bad = ~(np.isfinite(f) & (f > 0))
            if np.any(bad):
                k = int(np.nonzero(bad)[0][0])
                raise SolverError(f"set_bond_strength: {name}[{k}] = {f[k]!r}; factors must be finite and > 0")
            new[attr] = f
        for attr, f in new.items():
            getattr(self.bonds, attr)[:] = f
        self.bonds.use_f = eps0_factor is not None or sigma_t_factor is not None
        return self

    @property
    def bond_strength(self) -> dict:
        """Copies of the per-bond factors: ``eps0_factor``, ``sigma_t_factor`` (n_bonds,)."""
        return dict(eps0_factor=self.bonds.f_eps0.copy(), sigma_t_factor=self.bonds.f_c0.copy())

    def set_bond_damage(self, omega):
        """Pre-damage bonds: set each bond's history κ so that ω(κ) = ``omega`` (n_bonds,) in [0, 1)
        with the bond's own (f·ε0, f·εf); a pre-damaged bond carries (1 − ω)·E in tension (its
        compression is intact, as in CPM) and its remaining strength is the softening branch from
        κ on.  ω = 0 leaves a bond untouched.  Call after :meth:`set_bond_strength`.  Returns self."""
        nb = self.n_bonds
        w = np.asarray(omega, dtype=np.float64)
        if w.ndim == 0:
            w = np.full(nb, float(w))
        if w.shape != (nb,):
            raise SolverError(f"set_bond_damage: omega must have shape ({nb},), got {w.shape}")
        bad = ~(np.isfinite(w) & (w >= 0) & (w < 1))
        if np.any(bad):
            k = int(np.nonzero(bad)[0][0])
            raise SolverError(f"set_bond_damage: omega[{k}] = {w[k]!r}; must be in [0, 1)")
        b = self.bonds
        e0 = self.params.eps0 * b.f_eps0
        ef = self.params.eps_f * b.f_eps0
        sel = w > 0
        # ω(κ) rises monotonically from 0 at κ = ε0 to 1: bisection on log κ
        lo = np.log(e0)
        hi = np.log(e0 * (1.0 + 200.0 * self.params.rel_ductility))
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            k = np.exp(mid)
            om = 1.0 - (e0 / k) * np.exp(-(k - e0) / ef)
            up = om > w
            hi = np.where(up, mid, hi)
            lo = np.where(up, lo, mid)
        kap = np.exp(0.5 * (lo + hi))
        b.kappa[sel] = np.maximum(b.kappa[sel], kap[sel])
        b.omega[sel] = 1.0 - (e0[sel] / b.kappa[sel]) * np.exp(-(b.kappa[sel] - e0[sel]) / ef[sel])
        return self

    # ---------------------------------------------------------------- rigid cylinders
    def _clear_cylinders(self):
        nc = len(_cyl.CYL_COLUMNS)
        self.cyl = np.zeros((0, nc))
        self.cyl_kind = np.zeros(0, dtype=np.int64)
        self.cyl_inertia = np.zeros(0)
        self.cyl_direction = np.zeros((0, 2))
        self._cy_pt = np.zeros(1)
        self._cy_pv = np.zeros(1)
        self._cy_ptr = np.zeros(1, dtype=np.int64)
        self._cy_idx = np.zeros(0, dtype=np.int64)
        self.cyl_shear = np.zeros((0, 3))
        self.cyl_reaction = np.zeros((0, 4))
        self.cyl_travel = np.zeros(0)
        self._cy_force = np.zeros((0, 3))
        self._cy_torque = np.zeros((0, 3))

    def _cyl_args(self):
        return (self.cyl, self.cyl_kind, self.cyl_inertia, self.cyl_direction, self._cy_pt, self._cy_pv,
                self._cy_ptr, self._cy_idx, self.cyl_shear, self.cyl_reaction, self.cyl_travel,
                self._cy_force, self._cy_torque)

    def set_cylinders(self, table, kind, inertia, candidates, times=(0.0,), speeds=(0.0,), direction=None):
        """Rigid cylinders (axes along y) evaluated inside the compiled step loop.

        Each step, before the spheres move, every cylinder's contact forces on its candidate
        spheres are computed with the law of :mod:`dem.cylinder` (from the state at the start
        of the step), added to those spheres' forces, and the cylinders then move by kind.

        Parameters
        ----------
        table : (nc, 9) rows with columns :data:`dem.cylinder.CYL_COLUMNS` (x, z, radius [m],
            vx, vz [m/s], spin [rad/s], kn, kt [N/m² per m of sphere radius], mu); copied into
            :attr:`cyl`, the live state (x, z, vx, vz, spin change as the run goes).
        kind : (nc,) codes :data:`dem.cylinder.CYL_FIXED_FREE` (fixed axis, free spin),
            ``CYL_FIXED_LOCKED`` (fixed axis, no spin), ``CYL_PRESCRIBED`` (axis moves at the
            program speed along ``direction``, free spin), ``CYL_PRESCRIBED_LOCKED``.
        inertia : (nc,) moment of inertia about the axis [kg m²] (> 0 where the spin is free).
        candidates : nc sequences of caller sphere indices that may touch each cylinder during
            the run (only those are tested).
        times, speeds : speed program of the prescribed cylinders, ``np.interp(t, times, speeds)``
            [s], [m/s] (t = step × dt at the start of a step).
        direction : (nc, 2) unit (x, z) direction of the prescribed motion (default (0, -1): down).

        After a run, :attr:`cyl_reaction` (nc, 4) holds the force (Fx, Fz) [N] and torque about
        +y (N m) that the spheres exert on each cylinder in the last step, and its number of
        contacts; :attr:`cyl_travel` (nc,) the distance each prescribed axis has moved [m].
        Calling again replaces the cylinders (springs restart from zero).
        """
        ncol = len(_cyl.CYL_COLUMNS)
        tab = np.array(table, dtype=np.float64, ndmin=2)
        if tab.ndim != 2 or tab.shape[1] != ncol:
            raise SolverError(f"cylinder table: expected shape (nc, {ncol}) with columns {_cyl.CYL_COLUMNS}, "
                              f"got {tab.shape}")
        m = tab.shape[0]
        if not np.all(np.isfinite(tab)):
            raise SolverError("cylinder table: non-finite entry")
        for k, name in ((2, "radius"), (6, "kn")):
            if np.any(tab[:, k] <= 0):
                raise SolverError(f"cylinder {int(np.nonzero(tab[:, k] <= 0)[0][0])}: {name} must be > 0")
        for k, name in ((7, "kt"), (8, "mu")):
            if np.any(tab[:, k] < 0):
                raise SolverError(f"cylinder {int(np.nonzero(tab[:, k] < 0)[0][0])}: {name} must be >= 0")
        kd = np.asarray(kind, dtype=np.int64).reshape(-1)
        if kd.shape != (m,) or np.any((kd < 0) | (kd > 3)):
            raise SolverError(f"cylinder kind: expected {m} codes in 0..3 (dem.cylinder.CYL_*), got {kind!r}")
        inr = np.asarray(inertia, dtype=np.float64).reshape(-1)
        if inr.shape != (m,):
            raise SolverError(f"cylinder inertia: expected shape ({m},), got {inr.shape}")
        free = (kd & _cyl.CYL_LOCKED_BIT) == 0
        if np.any(free & ~(inr > 0)):
            raise SolverError(f"cylinder {int(np.nonzero(free & ~(inr > 0))[0][0])}: free spin needs inertia > 0")
        if len(candidates) != m:
            raise SolverError(f"candidates: expected {m} index lists, got {len(candidates)}")
        idx = [self.internal_index(np.asarray(c, dtype=np.int64).reshape(-1)) for c in candidates]
        ptr = np.zeros(m + 1, dtype=np.int64)
        ptr[1:] = np.cumsum([c.size for c in idx])
        pt = np.asarray(times, dtype=np.float64).reshape(-1)
        pv = np.asarray(speeds, dtype=np.float64).reshape(-1)
        if pt.size < 1 or pt.shape != pv.shape or np.any(np.diff(pt) < 0) or not np.all(np.isfinite(pv)):
            raise SolverError("cylinder speed program: times and speeds must be equal-length finite arrays "
                              "with non-decreasing times")
        dr = np.tile([0.0, -1.0], (m, 1)) if direction is None else np.array(direction, dtype=np.float64, ndmin=2)
        if dr.shape != (m, 2) or not np.allclose(np.hypot(dr[:, 0], dr[:, 1]), 1.0):
            raise SolverError(f"cylinder direction: expected ({m}, 2) unit (x, z) vectors")
        self.cyl = np.ascontiguousarray(tab)
        self.cyl_kind = kd.copy()
        self.cyl_inertia = np.where(free, inr, 1.0)
        self.cyl_direction = np.ascontiguousarray(dr)
        self._cy_pt = pt.copy()
        self._cy_pv = pv.copy()
        self._cy_ptr = ptr
        self._cy_idx = np.ascontiguousarray(np.concatenate(idx) if m else np.zeros(0, np.int64), dtype=np.int64)
        self.cyl_shear = np.zeros((self._cy_idx.size, 3))
        self.cyl_reaction = np.zeros((m, 4))
        self.cyl_travel = np.zeros(m)
        self._cy_force = np.zeros((self.n if m else 0, 3))
        self._cy_torque = np.zeros((self.n if m else 0, 3))

    def internal_index(self, idx) -> np.ndarray:
        """Map caller sphere indices to the solver's internal order."""
        idx = np.asarray(idx, dtype=np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= self.n):
            raise SolverError(f"sphere index out of range 0..{self.n - 1}")
        return self._inv[idx]

    def add_group(self, group) -> int:
        """Register a prescribed-motion group (:class:`dem.boundary.PrescribedGroup`); returns its id."""
        idx = self.internal_index(group.indices)
        if np.any(self.group_of[idx] >= 0):
            raise SolverError("a sphere can belong to one prescribed-motion group only")
        gid = len(self._groups)
        self._groups.append(group)
        self.group_of[idx] = gid
        self.blocked[idx] |= np.int8(group.dof_mask)
        v0 = group.speed_at(0.0)
        for k in range(3):
            if (group.dof_mask >> k) & 1:
                self.vel[idx, k] = v0 * group.direction[k]
        self._pack_groups()
        return gid

    def _pack_groups(self):
        ng = len(self._groups)
        kmax = max([len(g.times) for g in self._groups], default=1)
        self._g_period = np.array([g.update_every for g in self._groups], dtype=np.int64)
        self._g_start = np.array([g.update_every if g.start_step is None else g.start_step
                                  for g in self._groups], dtype=np.int64)
        self._g_t = np.zeros((ng, kmax))
        self._g_v = np.zeros((ng, kmax))
        self._g_nt = np.zeros(ng, dtype=np.int64)
        self._g_dir = np.zeros((ng, 3))
        for k, g in enumerate(self._groups):
            m = len(g.times)
            self._g_t[k, :m] = g.times
            self._g_v[k, :m] = g.speeds
            self._g_nt[k] = m
            self._g_dir[k] = g.direction

    # ---------------------------------------------------------------- stepping
    def run(self, n_steps: int, callback=None, every: int = 0) -> int:
        """Advance ``n_steps`` steps.  ``callback(sim)`` is called every ``every`` steps (and at the
        end); if it returns True the run stops.  Returns the number of steps done."""
        n_steps = int(n_steps)
        if n_steps < 0:
            raise SolverError("n_steps must be >= 0")
        every = int(every) if every else n_steps
        prev_threads = numba.get_num_threads()
        numba.set_num_threads(self.effective_threads())
        try:
            return self._run(n_steps, callback, every)
        finally:
            numba.set_num_threads(prev_threads)

    #: below this many bonds + spheres the kernels run on one thread (thread wake-up costs more
    #: than the work); results are bit-identical for any thread count
    SMALL_PROBLEM = 8000

    def effective_threads(self) -> int:
        """Threads used by :meth:`run`: ``threads`` if given, else 1 for small problems, else all."""
        if self.threads is not None:
            return max(1, min(int(self.threads), numba.config.NUMBA_NUM_THREADS))
        if self.n_bonds + len(self.cands) + self.n < self.SMALL_PROBLEM:
            return 1
        return numba.config.NUMBA_NUM_THREADS

    def _run(self, n_steps, callback, every):
        done = 0
        while done < n_steps:
            chunk = min(every, n_steps - done) if callback is not None else n_steps - done
            k = 0
            while k < chunk:
                k += self._advance(chunk - k)
            done += chunk
            if callback is not None and callback(self):
                break
        return done

    def _advance(self, n: int) -> int:
        p = self.params
        b = self.bonds
        c = self.cands
        k = _run_steps(n, self.step_count, self.dt, self.damping, self.gravity,
                       self.pos, self.vel, self.angvel, self.rad, self.inv_m, self.inv_i, self.mass,
                       self.inertia, self.force, self.torque, self.ext_force, self.ext_torque,
                       self.blocked, self.group_of, self._g_period, self._g_start, self._g_t, self._g_v, self._g_nt,
                       self._g_dir, *b.args(), *c.args(),
                       self.pos_ref, (0.5 * self.skin) ** 2, self.disp2, self.w_damp, self.w_ext,
                       p.young, p.shear_modulus, p.tan_phi, p.sigma_t, p.eps0, p.eps_f, p.eps_soft,
                       p.rel_kn_soft, *self._cyl_args())
        self.step_count += k
        if float(self.disp2.max()) > (0.5 * self.skin) ** 2:
            self._rebuild_verlet()
        return k

    @property
    def time(self) -> float:
        """Simulated time [s] (step_count × dt)."""
        return self.step_count * self.dt

    # ---------------------------------------------------------------- views in caller order
    def _pub(self, a):
        return a[self._inv]

    @property
    def positions(self):
        return self._pub(self.pos)

    @property
    def radii(self):
        return self._pub(self.rad)

    @property
    def velocities(self):
        return self._pub(self.vel)

    @property
    def angular_velocities(self):
        return self._pub(self.angvel)

    @property
    def forces(self):
        """Net force on each sphere in the last step (contacts + external, no gravity) [N]."""
        return self._pub(self.force)

    @property
    def torques(self):
        return self._pub(self.torque)

    def set_velocities(self, v):
        self.vel[:] = np.asarray(v, float)[self._perm]

    def set_angular_velocities(self, w):
        self.angvel[:] = np.asarray(w, float)[self._perm]

    @property
    def n_bonds(self) -> int:
        return len(self.bonds)

    @property
    def bond_pairs(self) -> np.ndarray:
        """(nb, 2) caller sphere indices of each bond."""
        return np.stack([self._perm[self.bonds.i], self._perm[self.bonds.j]], axis=1)

    def bond_state(self) -> dict:
        """Per-bond arrays (copies): omega, kappa, eps_n, sigma_n [Pa], sigma_t (nb,3) [Pa],
        normal (nb,3), contact_point (nb,3) [m], L0 [m], area [m²], kn, ks [N/m],
        residual_strength (YADE relResidualStrength)."""
        b = self.bonds
        return self._contact_state(b)

    def _contact_state(self, b):
        p = self.params
        st = p.shear_modulus * (b.eps_t - b.eps_tpl)  # stress of the last step up to the return
        fs = b.out[:, :3] - (b.sig_n * b.area)[:, None] * b.nrm
        sig_t = np.where(b.area[:, None] > 0, fs / np.where(b.area > 0, b.area, 1.0)[:, None], st)
        cp = self.pos[b.i] + b.out[:, 6:7] * b.nrm if len(b) else np.zeros((0, 3))
        return dict(omega=b.omega.copy(), kappa=b.kappa.copy(), eps_n=b.eps_n.copy(), sigma_n=b.sig_n.copy(),
                    sigma_t=sig_t, normal=b.nrm.copy(), contact_point=cp, L0=b.L0.copy(), area=b.area.copy(),
                    kn=b.area * p.young / b.L0, ks=b.area * p.shear_modulus / b.L0,
                    residual_strength=_cpm.residual_strength(p, b.kappa / b.f_eps0, b.omega, b.cohesive),  # κ/(fε0)
                    active=b.active.astype(bool))

    def energies(self) -> dict:
        """Energy terms [J] at the last force evaluation: kinetic (velocities synchronised to it), elastic (bonds + contacts, YADE's
        formula), damage (normal work minus normal elastic energy of cohesive bonds),
        plastic (shear slip), damping (Cundall), external (work of prescribed motions and
        external forces on blocked DOFs)."""
        # leap-frog velocities live at t - dt/2; synchronise them with the positions of the last
        # force evaluation: v(t) ≈ v(t + dt/2) - dt/2 · F/m on the free DOFs (damping neglected)
        free_t = np.stack([((self.blocked >> k) & 1) == 0 for k in range(3)], axis=1)
        free_r = np.stack([((self.blocked >> (k + 3)) & 1) == 0 for k in range(3)], axis=1)
        v = self.vel - np.where(free_t, 0.5 * self.dt * (self.force * self.inv_m[:, None] + self.gravity), 0.0)
        w = self.angvel - np.where(free_r, 0.5 * self.dt * self.torque * self.inv_i[:, None], 0.0)
        ek = 0.5 * float(np.sum(self.mass * np.einsum("ij,ij->i", v, v))
                         + np.sum(self.inertia * np.einsum("ij,ij->i", w, w)))
        el = 0.0
        eln = 0.0
        wn = 0.0
        wpl = 0.0
        for s in (self.bonds, self.cands):
            if len(s) == 0:
                continue
            act = s.active.astype(bool)
            kn = s.area * self.params.young / s.L0
            ks = s.area * self.params.shear_modulus / s.L0
            fn = s.sig_n * s.area
            fs = s.out[:, :3] - fn[:, None] * s.nrm
            soft = 1.0 - np.where(s.eps_n > 0, s.omega, 0.0)
            en = np.where(act & (soft > 0), 0.5 * fn * fn / (np.where(soft > 0, soft, 1.0) * kn), 0.0)
            es = np.where(act, 0.5 * np.einsum("ij,ij->i", fs, fs) / ks, 0.0)
            el += float(en.sum() + es.sum())
            if s is self.bonds:
                eln += float(en.sum())
                wn += float(s.w_n.sum())
            wpl += float(s.w_pl.sum())
        return dict(kinetic=ek, elastic=el, damage=wn - eln, plastic=wpl,
                    damping=float(self.w_damp.sum()), external=float(self.w_ext.sum()))
