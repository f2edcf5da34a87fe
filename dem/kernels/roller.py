"""Rigid cylinders (rollers and loading noses) touching spheres: one contact law, one place.

A cylinder's axis is parallel to y (across the beam's width); in the x-z plane it is a circle
of radius ``R`` centred at ``(xc, zc)``.  Sphere-cylinder contact:

* overlap δ = R + r − d, d = distance of the sphere centre from the axis in the x-z plane
  (the sphere's y is free: the cylinder is longer than the beam is wide);
* normal n = (x − xc, 0, z − zc)/d, pointing from the cylinder to the sphere;
* normal force Fn = kn·δ (compression only), with kn = kn_per_radius · r so that large and
  small spheres see the same contact pressure scale (like a CPM bond, kN = E·π·r²/L0 ∝ E·r);
* tangential force from an incremental elastic spring kt·Δu_s in the contact plane, capped by
  Coulomb friction μ·Fn (radial return); the spring is kept per (cylinder, sphere) pair and
  rotated into the current contact plane every step;
* the force acts at the contact point c = x_s − (r − δ/2)·n, so the sphere gets a torque
  (c − x_s) × F and the cylinder the reaction −F and the torque about its axis.

The relative velocity at the contact point includes both spins, so a freely rotating roller
(ASTM C78: supports and load-applying blocks "free to rotate") rolls instead of sliding.

Kernels (plain arrays, numba; private to the package): :func:`_cylinder_forces` (one cylinder),
:func:`_step_cylinders` (every cylinder, one step, called from the step loop) and
:func:`_all_cylinders` (the forces alone, a reference for tests).  The table layout is
:data:`CYL_COLUMNS`; :meth:`dem.model.simulation.Simulation.set_cylinders` validates it.
"""
from __future__ import annotations

import numba
import numpy as np

__all__ = ["CYL_COLUMNS", "CYL_FIXED_FREE", "CYL_FIXED_LOCKED", "CYL_PRESCRIBED", "CYL_PRESCRIBED_LOCKED"]


@numba.njit(cache=True)
def _cylinder_forces(pos, vel, angvel, radii, cand, cx, cz, cR, cvx, cvz, cspin, kn, kt, mu, dt,
                     shear, force, torque):
    """Contact forces of one cylinder on its candidate spheres, added into ``force``/``torque``.

    pos, vel, angvel : (N, 3) sphere state; radii : (N,); cand : (M,) int sphere indices;
    shear : (M, 3) tangential spring per candidate (updated in place);
    force, torque : (N, 3) accumulators.  Returns (Fx, Fz, Ty) on the cylinder (reaction) and the
    number of active contacts.
    """
    Fx = 0.0
    Fz = 0.0
    Ty = 0.0
    nact = 0
    for k in range(cand.shape[0]):
        i = cand[k]
        dx = pos[i, 0] - cx
        dz = pos[i, 2] - cz
        d = np.sqrt(dx * dx + dz * dz)
        r = radii[i]
        delta = cR + r - d
        if delta <= 0.0 or d == 0.0:
            shear[k, 0] = 0.0
            shear[k, 1] = 0.0
            shear[k, 2] = 0.0
            continue
        nact += 1
        nx = dx / d
        nz = dz / d
        # contact point, branch vectors from sphere centre and cylinder axis
        arm_s = r - 0.5 * delta
        bsx = -arm_s * nx
        bsz = -arm_s * nz
        arm_c = cR - 0.5 * delta
        bcx = arm_c * nx
        bcz = arm_c * nz
        # velocity of the sphere's material point at c: v + w x b  (b = (bsx, 0, bsz))
        wx = angvel[i, 0]
        wy = angvel[i, 1]
        wz = angvel[i, 2]
        vsx = vel[i, 0] + (wy * bsz - wz * 0.0)
        vsy = vel[i, 1] + (wz * bsx - wx * bsz)
        vsz = vel[i, 2] + (wx * 0.0 - wy * bsx)
        # cylinder's material point at c: v_c + spin e_y x b_c = (spin*bcz, 0, -spin*bcx)
        vcx = cvx + cspin * bcz
        vcz = cvz - cspin * bcx
        rvx = vsx - vcx
        rvy = vsy
        rvz = vsz - vcz
        # rotate the stored spring into the current tangent plane (remove its normal part, keep norm)
        sx = shear[k, 0]
        sy = shear[k, 1]
        sz = shear[k, 2]
        s2 = sx * sx + sy * sy + sz * sz
        sn = sx * nx + sz * nz
        sx -= sn * nx
        sz -= sn * nz
        t2 = sx * sx + sy * sy + sz * sz
        if t2 > 0.0:
            sc = np.sqrt(s2 / t2)
            sx *= sc
            sy *= sc
            sz *= sc
        # tangential relative displacement increment
        vn = rvx * nx + rvz * nz
        ktr = kt * r
        sx += ktr * (rvx - vn * nx) * dt
        sy += ktr * rvy * dt
        sz += ktr * (rvz - vn * nz) * dt
        fn = kn * r * delta
        fs = np.sqrt(sx * sx + sy * sy + sz * sz)
        lim = mu * fn
        if fs > lim:
            if fs > 0.0:
                q = lim / fs
                sx *= q
                sy *= q
                sz *= q
        shear[k, 0] = sx
        shear[k, 1] = sy
        shear[k, 2] = sz
        # force on the sphere: normal push plus friction opposing the slip (spring stores -F_t)
        fx = fn * nx - sx
        fy = -sy
        fz = fn * nz - sz
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += fz
        # torque on the sphere: b x F
        torque[i, 0] -= bsz * fy
        torque[i, 1] += bsz * fx - bsx * fz
        torque[i, 2] += bsx * fy
        Fx -= fx
        Fz -= fz
        # torque on the cylinder about +y from -F at b_c: (b_c x (-F))_y = bcz*(-fx) - bcx*(-fz)
        Ty += -bcz * fx + bcx * fz
    return Fx, Fz, Ty, nact


#: columns of the packed cylinder table used by :func:`_all_cylinders`
CYL_COLUMNS = ("x", "z", "radius", "vx", "vz", "spin", "kn", "kt", "mu")


@numba.njit(cache=True)
def _table_forces(pos, vel, angvel, radii, cand_ptr, cand_idx, cyl, shear, force, torque, dt, out):
    """Every cylinder of the table in order, its contacts on its CSR slice of candidates added
    into ``force``/``torque``; ``out`` (nc, 4) gets (Fx, Fz, Ty, n_contacts) on each cylinder."""
    for c in range(cyl.shape[0]):
        a = cand_ptr[c]
        b = cand_ptr[c + 1]
        fx, fz, ty, n = _cylinder_forces(pos, vel, angvel, radii, cand_idx[a:b], cyl[c, 0], cyl[c, 1], cyl[c, 2],
                                         cyl[c, 3], cyl[c, 4], cyl[c, 5], cyl[c, 6], cyl[c, 7], cyl[c, 8], dt,
                                         shear[a:b], force, torque)
        out[c, 0] = fx
        out[c, 1] = fz
        out[c, 2] = ty
        out[c, 3] = n


@numba.njit(cache=True)
def _all_cylinders(pos, vel, angvel, radii, cand_ptr, cand_idx, cyl, shear, force, torque, dt, out):
    """All cylinders in one call: zero ``force``/``torque`` and add every cylinder's contacts.

    Kept as the reference the compiled in-loop version (:func:`_step_cylinders`) is tested against
    bit for bit (tests/test_cylinder.py); the solver itself uses ``_step_cylinders``.

    cyl : (nc, 9) table with columns :data:`CYL_COLUMNS`; cand_ptr (nc+1,), cand_idx (M,) a CSR of
    candidate spheres; shear (M, 3); out (nc, 4) receives (Fx, Fz, Ty, n_contacts) per cylinder.
    """
    force[:, :] = 0.0
    torque[:, :] = 0.0
    _table_forces(pos, vel, angvel, radii, cand_ptr, cand_idx, cyl, shear, force, torque, dt, out)


#: cylinder kinds for :func:`_step_cylinders` (bit flags): the axis is fixed or moves at a
#: prescribed speed along a direction in the x-z plane; the spin is free (integrated with the
#: cylinder's inertia from the contact torques) or locked at zero
CYL_FIXED_FREE = 0
CYL_FIXED_LOCKED = 1
CYL_PRESCRIBED = 2
CYL_PRESCRIBED_LOCKED = 3
CYL_LOCKED_BIT = 1
CYL_PRESCRIBED_BIT = 2


@numba.njit(cache=True)
def _step_cylinders(pos, vel, angvel, radii, cand_ptr, cand_idx, cyl, kind, inertia, direction,
                    prog_t, prog_v, t, dt, shear, force, torque, out, travel):
    """One time step of every rigid cylinder, called from the solver's step loop before the
    spheres are integrated.

    1. contact forces of all cylinders on their candidate spheres (:func:`_cylinder_forces`,
       cylinders in table order); ``force``/``torque`` (N, 3) are zeroed on the candidate rows
       first and then receive the sums; ``out`` (nc, 4) gets (Fx, Fz, Ty, n_contacts) on each
       cylinder;
    2. spins: locked (``kind & CYL_LOCKED_BIT``) -> 0, else spin += dt·Ty/inertia;
    3. axes: prescribed (``kind & CYL_PRESCRIBED_BIT``) -> speed v = interp(t, prog_t, prog_v),
       (vx, vz) = v·direction, (x, z) += (vx, vz)·dt, travel += v·dt; fixed axes stay.

    cyl : (nc, 9) table with columns :data:`CYL_COLUMNS` (updated in place); kind (nc,) int64;
    inertia (nc,) [kg m²]; direction (nc, 2) unit (x, z); prog_t, prog_v : speed program
    [s], [m/s]; t : time of this step [s]; shear (M, 3) tangential springs of the candidate CSR
    (cand_ptr (nc+1,), cand_idx (M,)); travel (nc,) [m].
    """
    for k in range(cand_idx.shape[0]):
        i = cand_idx[k]
        for q in range(3):
            force[i, q] = 0.0
            torque[i, q] = 0.0
    _table_forces(pos, vel, angvel, radii, cand_ptr, cand_idx, cyl, shear, force, torque, dt, out)
    v = np.interp(t, prog_t, prog_v) if prog_t.shape[0] > 0 else 0.0
    for c in range(cyl.shape[0]):
        if kind[c] & CYL_LOCKED_BIT:
            cyl[c, 5] = 0.0
        else:
            cyl[c, 5] += dt * out[c, 2] / inertia[c]
        if kind[c] & CYL_PRESCRIBED_BIT:
            cyl[c, 3] = v * direction[c, 0]
            cyl[c, 4] = v * direction[c, 1]
            cyl[c, 0] += cyl[c, 3] * dt
            cyl[c, 1] += cyl[c, 4] * dt
            travel[c] += v * dt
