"""The YADE-equivalent four-point beam: ``/work/shared/peers/yade/fourpoint_cpm.py`` in our solver.

Same packing, material, boundary condition and measurement as the YADE peer script:

* load zones: the top layer of spheres within ``zone_w/2`` of x = L/2 ± span/6; support zones:
  the bottom layer within ``zone_w/2`` of x = (L ∓ span)/2 (the script's ``layer()``: for the top,
  spheres with z + r > max(z + r) - r; for the bottom, z - r < min(z - r) + r);
* those spheres have the z DOF blocked (YADE ``blockedDOFs = 'z'``), free in x, y and rotation;
  the load spheres move down at v(t) = vel · min(1, t/t_ramp), updated every 10 steps
  (``PyRunner(iterPeriod=10)``), the supports do not move;
* deflection gauge: spheres with |x - L/2| < 2 r0 and z < 1.5 r0 (bottom face at mid-span);
* every 50 steps (``PyRunner(iterPeriod=50)``): load = |Σ Fz| on the load spheres, reaction on the
  support spheres, head displacement and net deflection from the values after the first step;
* stop when head > 0.6 mm, or head > 0.02 mm and head > 1.5 × head at peak and load < 0.3 × peak.

Public API: :func:`read_spheres`, :class:`BeamSetup`, :func:`run_glued_beam`,
:func:`dem.experiments.analysis.prepeak_slope`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, asdict

import numpy as np

from dem.model.boundary import PrescribedGroup, ramp
from dem.experiments.analysis import prepeak_slope
from dem.model.cpm import CpmParams
from dem.model.simulation import Simulation

__all__ = ["read_spheres", "BeamSetup", "run_glued_beam", "BeamInputError"]


class BeamInputError(ValueError):
    """Bad sphere file or beam setup."""


def read_spheres(path):
    """``(positions (n,3), radii (n,))`` [m] of a YADE ``SpherePack.save`` file (:mod:`dem.geometry.yade_io`)."""
    from dem.geometry.yade_io import read_spheres as _read

    ys = _read(path)
    return ys.positions, ys.radii


@dataclass
class BeamSetup:
    """Geometry and loading of the YADE peer script (SI units; defaults = its defaults)."""

    length: float = 0.535
    width: float = 0.105
    depth: float = 0.105
    span: float = 0.450
    radius: float = 0.005       # nominal radius used by the deflection gauge (script's RADIUS)
    vel: float = 0.05           # load-head speed [m/s]
    t_ramp: float = 0.002       # ramp time [s]
    zone_w: float = 0.02        # width of each load/support zone [m]
    damping: float = 0.2
    dt_safety: float = 0.8
    ramp_every: int = 10
    record_every: int = 50
    max_head: float = 0.0006
    max_steps: int = 200000


def _layer(pos, rad, x, top, zone_w):
    """The YADE script's bearing layer; one definition, in :func:`dem.experiments.flexure.glued_layer`."""
    from dem.experiments.flexure import glued_layer

    return glued_layer(pos, rad, x, top, zone_w)


def run_glued_beam(positions, radii, params: CpmParams | None = None, setup: BeamSetup | None = None,
                   threads: int | None = None, progress=None) -> dict:
    """Run the glued-layer four-point test to failure; returns a dict of results.

    positions : (n,3) [m], radii : (n,) [m], in the beam box [0, L]×[0, B]×[0, D].
    Result keys: ``curve`` (dict of arrays time_s, head_m, deflection_m, load_N,
    support_reaction_N), ``peak_load_N``, ``head_at_peak_m``, ``deflection_at_peak_m``,
    ``flexural_strength_MPa`` (P L / (b d²)), ``slope_head_N_per_m``, ``slope_deflection_N_per_m``,
    ``steps``, ``dt``, ``wall_s`` (stepping only), ``setup_s``, ``n_spheres``, ``n_bonds``,
    ``n_load``, ``n_support``, ``bond_steps_per_s``, ``damage`` (bonds with κ > 2 ε0: contact
    point, ω, κ/ε0), ``energies``.
    """
    params = CpmParams() if params is None else params
    st = BeamSetup() if setup is None else setup
    t0 = time.perf_counter()
    pos = np.asarray(positions, float)
    rad = np.asarray(radii, float)
    sim = Simulation(pos, rad, params, damping=st.damping, dt_safety=st.dt_safety, threads=threads)
    L = st.length
    xs = [(L - st.span) / 2, (L + st.span) / 2]
    xl = [L / 2 - st.span / 6, L / 2 + st.span / 6]
    lod = np.concatenate([_layer(pos, rad, x, True, st.zone_w) for x in xl])
    sup = np.concatenate([_layer(pos, rad, x, False, st.zone_w) for x in xs])
    mid = np.nonzero((np.abs(pos[:, 0] - L / 2) < 2 * st.radius) & (pos[:, 2] < 1.5 * st.radius))[0]
    if mid.size == 0:
        raise BeamInputError("no sphere in the mid-span deflection gauge")
    tr, vr = ramp(st.vel, st.t_ramp)
    g_lod = PrescribedGroup(lod, (0.0, 0.0, -1.0), tr, vr, dofs="z", update_every=st.ramp_every, name="load")
    g_sup = PrescribedGroup(sup, (0.0, 0.0, -1.0), [0.0], [0.0], dofs="z", update_every=st.ramp_every,
                            name="support")
    sim.add_group(g_lod)
    sim.add_group(g_sup)
    i_lod = sim.internal_index(lod)
    i_sup = sim.internal_index(sup)
    i_mid = sim.internal_index(mid)
    setup_s = time.perf_counter() - t0

    t1 = time.perf_counter()
    sim.run(1)  # YADE's O.step() with the enlarged interaction radius
    z_mid0 = sim.pos[i_mid, 2].mean()
    z_load0 = sim.pos[i_lod, 2].mean()
    rows = []
    peak = [0.0, 0.0]

    def record(s):
        F = abs(s.force[i_lod, 2].sum())
        R = abs(s.force[i_sup, 2].sum())
        defl = z_mid0 - s.pos[i_mid, 2].mean()
        head = z_load0 - s.pos[i_lod, 2].mean()
        rows.append((s.step_count * s.dt, head, defl, F, R))
        if F > peak[0]:
            peak[0], peak[1] = F, head
        if progress is not None:
            progress(s.step_count, head, F)
        return bool(head > st.max_head or (head > 2e-5 and head > 1.5 * peak[1] and F < 0.3 * peak[0]))

    sim.run(st.max_steps, callback=record, every=st.record_every)
    wall = time.perf_counter() - t1
    a = np.array(rows)
    curve = dict(time_s=a[:, 0], head_m=a[:, 1], deflection_m=a[:, 2], load_N=a[:, 3],
                 support_reaction_N=a[:, 4])
    ip = int(np.argmax(a[:, 3]))
    bs = sim.bond_state()
    dmg = bs["kappa"] > 2 * params.eps0
    steps = sim.step_count
    return dict(
        curve=curve, peak_load_N=float(a[ip, 3]), head_at_peak_m=float(a[ip, 1]),
        deflection_at_peak_m=float(a[ip, 2]),
        flexural_strength_MPa=float(a[ip, 3] * st.span / (st.width * st.depth ** 2) / 1e6),
        slope_head_N_per_m=prepeak_slope(a[:, 1], a[:, 3]),
        slope_deflection_N_per_m=prepeak_slope(a[:, 2], a[:, 3]),
        steps=steps, dt=sim.dt, wall_s=wall, setup_s=setup_s, n_spheres=sim.n, n_bonds=sim.n_bonds,
        n_load=int(lod.size), n_support=int(sup.size), bond_steps_per_s=sim.n_bonds * steps / wall,
        damage=dict(contact_point=bs["contact_point"][dmg], omega=bs["omega"][dmg],
                    kappa_rel=bs["kappa"][dmg] / params.eps0),
        energies=sim.energies(), n_verlet_builds=sim.n_verlet_builds, setup=asdict(st),
        params=params.as_dict(),
    )
