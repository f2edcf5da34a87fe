"""Small cross-check against YADE 2023.02a on the same spheres (skipped where ``yade`` is absent).

A 7 × 3 × 3 jittered block of CPM spheres: one end layer held (all translations blocked), the
other pulled along the block and sideways (tension + shear, so the bond law, the shear
rotation and the torques are all exercised) until bonds crack.  YADE runs the same engines as
``fourpoint_cpm.py`` (``InsertionSortCollider``, ``Ig2_Sphere_Sphere_ScGeom``,
``Ip2_CpmMat_CpmMat_CpmPhys``, ``Law2_ScGeom_CpmPhys_Cpm``, ``NewtonIntegrator(damping=0.2)``,
first step with interaction radius 1.5), writes the force on the pulled layer every 25 steps and
the final bond damage; our solver must give the same curve (1e-6 of the peak before the peak,
1 % after it, where round-off differences grow) and the same sorted damage values (mean
difference 1e-3, max 5e-2).
The full-beam comparison is in ``benchmarks/bench_solver.py``.
"""
import json
import os
import shutil
import subprocess

import numpy as np
import pytest

from dem.model.boundary import PrescribedGroup
from dem.model.cpm import CpmParams
from dem.model.simulation import Simulation

pytestmark = pytest.mark.yade

YADE = shutil.which("yade")

YADE_SCRIPT = r"""
import json, os
cfg = json.load(open(os.environ['CFG']))
mat = O.materials.append(CpmMat(young=30e9, poisson=0.2, frictionAngle=atan(0.8), sigmaT=3.5e6,
    epsCrackOnset=1e-4, relDuctility=30.0, density=2500.0))
sp = SpherePack(); sp.load(cfg['spheres']); sp.toSimulation(material=mat)
for i in cfg['fixed']:
    O.bodies[i].state.blockedDOFs = 'xyz'; O.bodies[i].state.vel = Vector3(0, 0, 0)
v = Vector3(*cfg['vel'])
for i in cfg['moved']:
    O.bodies[i].state.blockedDOFs = 'xyz'; O.bodies[i].state.vel = v
rows = []
def rec():
    f = sum((O.forces.f(i) for i in cfg['moved']), Vector3(0, 0, 0))
    rows.append([O.iter, f[0], f[1], f[2]])
O.engines = [ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=1.5, label='bo1s')]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=1.5, label='ig2ss')],
        [Ip2_CpmMat_CpmMat_CpmPhys()], [Law2_ScGeom_CpmPhys_Cpm()]),
    NewtonIntegrator(damping=0.2),
    PyRunner(iterPeriod=25, command='rec()')]
O.dt = 0.8 * PWaveTimeStep()
O.step(); bo1s.aabbEnlargeFactor = 1.0; ig2ss.interactionDetectionFactor = 1.0
O.run(cfg['steps'] - 1, True)
om = sorted(i.phys.omega for i in O.interactions if isinstance(i.phys, CpmPhys))
json.dump(dict(rows=rows, omega=om, n_bonds=len(om), dt=O.dt,
               pos=[list(b.state.pos) for b in O.bodies]), open(cfg['out'], 'w'))
"""


def _block():
    r = 0.005
    rng = np.random.default_rng(11)
    g = np.stack(np.meshgrid(np.arange(7), np.arange(3), np.arange(3), indexing="ij"), -1).reshape(-1, 3)
    pos = g * 2.05 * r + rng.uniform(-0.1 * r, 0.1 * r, g.shape) + 0.02
    return pos, np.full(len(pos), r)


@pytest.mark.skipif(YADE is None, reason="yade is not on PATH")
def test_small_block_matches_yade(tmp_path):
    pos, rad = _block()
    x = pos[:, 0]
    fixed = np.nonzero(x < x.min() + 0.004)[0]
    moved = np.nonzero(x > x.max() - 0.004)[0]
    vel = (0.05, 0.02, 0.0)
    steps = 3000
    sph = tmp_path / "block.spheres"
    np.savetxt(sph, np.column_stack([pos, rad, -np.ones(len(rad))]), fmt="%.17g")
    cfg = dict(spheres=str(sph), fixed=fixed.tolist(), moved=moved.tolist(), vel=vel, steps=steps,
               out=str(tmp_path / "yade.json"))
    (tmp_path / "cfg.json").write_text(json.dumps(cfg))
    (tmp_path / "run.py").write_text(YADE_SCRIPT)
    env = dict(os.environ, CFG=str(tmp_path / "cfg.json"), OMP_NUM_THREADS="1")
    proc = subprocess.run([YADE, "-n", "-x", "-j1", str(tmp_path / "run.py")], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    y = json.loads((tmp_path / "yade.json").read_text())

    sim = Simulation(pos, rad, CpmParams())
    assert sim.n_bonds == y["n_bonds"]
    assert sim.dt == pytest.approx(y["dt"], rel=1e-15)
    speed = float(np.linalg.norm(vel))
    sim.add_group(PrescribedGroup(fixed, (1, 0, 0), [0.0], [0.0], dofs="xyz"))
    sim.add_group(PrescribedGroup(moved, np.array(vel) / speed, [0.0], [speed], dofs="xyz"))
    idx = sim.internal_index(moved)
    ours = []

    def cb(s):
        if s.step_count % 25 == 1 and s.step_count > 1:  # YADE records at iter 25, 50, ... (0-based)
            ours.append([s.step_count - 1, *s.force[idx].sum(axis=0)])
    sim.run(steps, callback=cb, every=1)
    yr = np.array(y["rows"])
    orr = np.array(ours)
    n = min(len(yr), len(orr))
    assert n > 100
    assert np.array_equal(yr[:n, 0], orr[:n, 0])
    fy = np.linalg.norm(yr[:n, 1:], axis=1)
    fo = np.linalg.norm(orr[:n, 1:], axis=1)
    ip = int(np.argmax(fy))
    peak = fy[ip]
    assert np.max(np.abs(orr[: ip + 1, 1:] - yr[: ip + 1, 1:])) < 1e-6 * peak
    assert np.max(np.abs(fo - fy)) < 1e-2 * peak
    assert fy[-1] < 0.8 * peak  # the block has cracked past its peak
    om_y = np.array(y["omega"])
    om_o = np.sort(sim.bond_state()["omega"])
    assert np.mean(np.abs(om_o - om_y)) < 1e-3
    assert np.max(np.abs(om_o - om_y)) < 5e-2
    print(f"pre-peak max |dF| / peak = {np.max(np.abs(orr[: ip + 1, 1:] - yr[: ip + 1, 1:])) / peak:.2e}, "
          f"whole curve {np.max(np.abs(fo - fy)) / peak:.2e}, peak {peak:.1f} N vs {fo.max():.1f} N, "
          f"omega mean |d| {np.mean(np.abs(om_o - om_y)):.2e}")
