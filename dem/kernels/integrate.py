"""The time-step kernels of the bonded-sphere solver (numba; private to the package).

One step in YADE's engine order is described in :mod:`dem.model.simulation`, which owns the
state, builds the records of :mod:`dem.kernels.state` and calls :func:`_run_steps`.  Plain
arrays in (grouped in named tuples); no validation, no I/O.

* :func:`_contact_pass` — the geometry and force of every contact in a range (bonds or Verlet
  candidates), each writing its own row;
* :func:`_bond_pass` — the same for cohesive bonds, ``_BOND_WAYS`` interleaved per iteration, generated
  from :func:`_contact_pass`'s source at import (:func:`_interleaved_source`,
  :func:`_load_bond_pass`), so the law has one source;
* :func:`_run_steps` — the step loop: rollers (:mod:`dem.kernels.roller`), contacts, the
  per-sphere sums in a fixed CSR order (bit-identical for any thread count), Newton/Cundall
  integration, the speed programs of prescribed groups and the Verlet-list rebuild test.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numba
import numpy as np
from numba import prange

from dem.kernels.bond import _cpm_law
from dem.kernels.roller import _step_cylinders

#: bonds per iteration of :func:`_bond_pass` (statements interleaved; benchmarks/bench_bond_pass.py)
_BOND_WAYS = 2

# ----------------------------------------------------------------------------------------------
# kernels
# ----------------------------------------------------------------------------------------------
@numba.njit(cache=True, parallel=True, error_model="numpy")
def _contact_pass(C, lo, hi, P, dt, M):
    """Geometry + CPM law + force row of contacts ``lo <= c < hi`` of ``C``
    (:class:`~dem.kernels.state.Contacts`; spheres C.i[c], C.j[c] of ``P``,
    :class:`~dem.kernels.state.Particles`; material ``M``, :class:`~dem.kernels.state.Material`);
    each iteration writes only its own rows, so the pass is race-free.  ``C.f_eps0[c]``
    multiplies the contact's ε0 and εf, ``C.f_c0[c]`` its cohesion c0 (per-bond strength), read
    only when ``C.use_f`` (without factors the law gets the material's scalars; factors of
    exactly 1 give the same bits either way, x·1.0 = x in IEEE arithmetic)."""
    ci = C.i
    cj = C.j
    L0 = C.L0
    refpd = C.refpd
    area = C.area
    nrm = C.nrm
    eps_t = C.eps_t
    eps_tpl = C.eps_tpl
    eps_npl = C.eps_npl
    eps_n = C.eps_n
    sig_n = C.sig_n
    kappa = C.kappa
    omega = C.omega
    w_n = C.w_n
    w_pl = C.w_pl
    out = C.out
    cohesive = C.cohesive
    active = C.active
    use_f = C.use_f
    f_eps0 = C.f_eps0
    f_c0 = C.f_c0
    pos = P.pos
    vel = P.vel
    angvel = P.angvel
    rad = P.rad
    E = M.E
    G = M.G
    tan_phi = M.tan_phi
    c0 = M.c0
    eps0 = M.eps0
    epsf = M.epsf
    eps_soft = M.eps_soft
    rel_kn_soft = M.rel_kn_soft
    for c in prange(lo, hi):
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



@numba.njit(cache=True, error_model="numpy")
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0



@numba.njit(cache=True, parallel=True, error_model="numpy")
def _run_steps(n_steps, step0, ctl, P, B, C, M, L, Y):
    """Run up to ``n_steps`` steps from step number ``step0``; returns the number done (stops
    after a step that needs a Verlet rebuild).

    ``ctl``: :class:`~dem.kernels.state.Controls`; ``P``: the spheres
    (:class:`~dem.kernels.state.Particles`); ``B``: the bonds, all cohesive, and ``C``: the
    Verlet candidate contacts (:class:`~dem.kernels.state.Contacts`); ``M``: the material
    (:class:`~dem.kernels.state.Material`); ``L``: the prescribed groups
    (:class:`~dem.kernels.state.Loading`); ``Y``: the rigid cylinders
    (:class:`~dem.kernels.state.Cylinders`)."""
    dt = ctl.dt
    damping = ctl.damping
    gravity = ctl.gravity
    skin_half2 = ctl.skin_half2
    pos = P.pos
    vel = P.vel
    angvel = P.angvel
    rad = P.rad
    inv_m = P.inv_m
    inv_i = P.inv_i
    mass = P.mass
    force = P.force
    torque = P.torque
    ext_force = P.ext_force
    ext_torque = P.ext_torque
    blocked = P.blocked
    group_of = P.group_of
    pos_ref = P.pos_ref
    disp2 = P.disp2
    w_damp = P.w_damp
    w_ext = P.w_ext
    bi = B.i
    b_out = B.out
    b_ptr = B.ptr
    b_idx = B.idx
    ci = C.i
    c_out = C.out
    c_ptr = C.ptr
    c_idx = C.idx
    g_period = L.period
    g_start = L.start
    g_t = L.t
    g_v = L.v
    g_nt = L.nt
    g_dir = L.dir
    cy_tab = Y.tab
    cy_force = Y.force
    cy_torque = Y.torque
    nb = bi.shape[0]
    nb_tail = _BOND_WAYS * (nb // _BOND_WAYS)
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
            _step_cylinders(pos, vel, angvel, rad, Y.ptr, Y.idx, cy_tab, Y.kind, Y.inertia, Y.dir,
                            Y.pt, Y.pv, step * dt, dt, Y.shear, cy_force, cy_torque, Y.out, Y.travel)
        # ---- contacts
        # bonds are all cohesive: _BOND_WAYS at a time, the remainder one by one after them
        if nb >= _BOND_WAYS:
            _bond_pass(B, P, dt, M)
        if nb_tail < nb:
            _contact_pass(B, nb_tail, nb, P, dt, M)
        if nc > 0:
            _contact_pass(C, 0, nc, P, dt, M)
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
# _bond_pass: generated from _contact_pass at import
# ----------------------------------------------------------------------------------------------
_BOND_PASS2_HEAD = '''"""Generated by dem.kernels.integrate._interleaved_source from _contact_pass; do not edit."""
import math

import numba
from numba import prange

from dem.kernels.bond import _cpm_law


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _bond_pass{w}(C, P, dt, M):
    """_contact_pass for cohesive bonds only (always active), {w} bonds per iteration with their
    statements interleaved; handles bonds 0 .. {w}*(n//{w})-1 of C."""
'''


def _interleaved_source(module_source: str, ways: int = 2) -> str:
    """Source of a module defining ``_bond_pass{ways}``, made from :func:`_contact_pass` in
    ``module_source``: the same unpacking of the records, then the loop body without the
    branches of non-cohesive contacts, each statement written for bond ``c_a = ways·q``, then
    for ``c_b = ways·q + 1``, … (local names suffixed ``_a``, ``_b``, …).  The operations of each bond
    are those of :func:`_contact_pass`, so the results are bit-identical; the two independent
    dependency chains side by side keep a latency-bound core busy."""
    import ast

    fn = next(n for n in ast.parse(module_source).body
              if isinstance(n, ast.FunctionDef) and n.name == "_contact_pass")
    head = [st for st in fn.body if isinstance(st, ast.Assign)]
    loop = next(st for st in fn.body if isinstance(st, ast.For))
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

    lines = ["    " + ast.unparse(st) for st in head]
    suffixes = ["_" + chr(ord("a") + k) for k in range(ways)]
    lines += [f"    for q in prange(ci.shape[0] // {ways}):"]
    lines += [f"        c{x} = {ways} * q" + (f" + {k}" if k else "") for k, x in enumerate(suffixes)]
    for st in body:
        for suffix in suffixes:
            t = _Rename(suffix).visit(ast.parse(ast.unparse(st)).body[0])
            lines.extend("        " + ln for ln in ast.unparse(t).split("\n"))
    return _BOND_PASS2_HEAD.replace("{w}", str(ways)) + "\n".join(lines) + "\n"


def _generated_dir() -> Path:
    """Folder of generated kernel modules: ``$DEM_GENERATED_DIR``, else this package's
    ``__pycache__/generated`` when writable, else ``~/.cache/concrete-dem/generated``."""
    env = os.environ.get("DEM_GENERATED_DIR")
    candidates = [Path(env)] if env else []
    candidates += [Path(__file__).resolve().parent / "__pycache__" / "generated",
                   Path.home() / ".cache" / "concrete-dem" / "generated"]
    for d in candidates:
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(d, os.W_OK):
            return d
    raise OSError(f"no writable folder for generated kernels among {[str(d) for d in candidates]}")


def _load_bond_pass(ways: int = 2):
    """Generate the ``ways``-bond pass (``_bond_pass{ways}``) from this module's source and import it from a file named by
    the hash of its source (written once, by temp file + rename, so concurrent imports and
    other source trees never see a partial or foreign file; numba's ``cache=True`` needs the
    function to live in a file whose content and stamp stay put)."""
    import hashlib
    import importlib.util
    import sys
    import tempfile

    src = _interleaved_source(Path(__file__).read_text(), ways)
    tag = hashlib.sha256(src.encode()).hexdigest()[:20]
    name = f"_bond_pass{ways}_{tag}"
    path = _generated_dir() / f"{name}.py"
    if not (path.is_file() and path.read_text() == src):
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=name, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(src)
        os.replace(tmp, path)
    modname = f"dem.kernels._generated.{name}"
    mod = sys.modules.get(modname)
    if mod is None:
        spec = importlib.util.spec_from_file_location(modname, path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[modname] = mod
        spec.loader.exec_module(mod)
    return getattr(mod, f"_bond_pass{ways}")


_bond_pass = _load_bond_pass(_BOND_WAYS)
