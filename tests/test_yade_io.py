"""dem.geometry.yade_io: YADE's SpherePack.save text format."""
import json
import os
import shutil
import subprocess

import numpy as np
import pytest

from pathlib import Path

from dem.geometry import packing
from dem.geometry import yade_io as yio
from dem.geometry.sizes import UniformSizes

# the peer folder lies beside the checkout (../shared), in CI as here
PEER = str(Path(__file__).resolve().parents[2] / "shared" / "peers" / "yade" / "results" / "beam_r5mm_packing.spheres")

# the first lines of the peer file, as YADE 2023.02 wrote them (5 columns, clumpId -1)
HEAD = """0.0594991 0.00856444 0.0266507 0.005 -1
0.0662554 0.0415511 0.0397398 0.005 -1
0.0061101 0.0381587 0.0110975 0.005 -1
0.0158406 0.0389241 0.0132282 0.005 -1
0.0633114 0.0337321 0.00593002 0.005 -1
0.203617 0.0435722 0.0171372 0.005 -1
"""


def test_read_yade_lines(tmp_path):
    f = tmp_path / "head.spheres"
    f.write_text(HEAD)
    s = yio.read_spheres(f)
    assert s.positions.shape == (6, 3)
    assert s.positions[4, 2] == 0.00593002
    assert np.all(s.radii == 0.005)
    assert s.clump_ids.tolist() == [-1] * 6
    assert s.cell_size is None


@pytest.mark.parametrize("clumps,cell,user", [(False, None, ""), (True, (0.1, 0.2, 0.3), "made by test")])
def test_round_trip_full_precision(tmp_path, clumps, cell, user):
    rng = np.random.default_rng(0)
    pos = rng.random((500, 3)) * 0.5 - 0.1
    r = rng.uniform(1e-3, 1e-2, 500)
    cid = rng.integers(-1, 5, 500) if clumps else None
    f = tmp_path / "rt.spheres"
    yio.write_spheres(f, pos, r, clump_ids=cid, cell_size=cell, user_data=user)
    s = yio.read_spheres(f)
    np.testing.assert_array_equal(s.positions, pos)  # bit-exact
    np.testing.assert_array_equal(s.radii, r)
    if clumps:
        np.testing.assert_array_equal(s.clump_ids, cid)
        np.testing.assert_array_equal(s.cell_size, cell)
        assert s.user_data == user
    else:
        assert s.clump_ids is None and s.cell_size is None
        assert len(f.read_text().splitlines()[0].split()) == 4


def test_packing_round_trip(tmp_path):
    p = packing.pack(packing.Box(0.06, 0.05, 0.05), UniformSizes(0.01), seed=1, solid_fraction=0.45)
    f = tmp_path / "p.spheres"
    yio.export_yade(f, p)
    q = yio.packing_from_yade(f, shape=p.shape)
    np.testing.assert_array_equal(q.positions, p.positions)
    np.testing.assert_array_equal(q.radii, p.radii)
    assert q.metrics["n_bonds"] == p.metrics["n_bonds"]
    # inferred box: the tight bounding box of the spheres
    qi = yio.packing_from_yade(f)
    lo, hi = qi.shape.bounds()
    np.testing.assert_allclose(lo, (p.positions - p.radii[:, None]).min(0))
    np.testing.assert_allclose(hi, (p.positions + p.radii[:, None]).max(0))
    assert qi.params["shape_inferred"]


@pytest.mark.parametrize("text,match", [
    ("0 0 0 1\n0 0 0 1 -1\n", ":2: all line"),
    ("0 0 0\n", ":1: line has 3 columns"),
    ("##PERIODIC:: 1 2\n0 0 0 1\n", ":1: malformed ##PERIODIC"),
    ("0 0 x 1\n", ":1: not numbers"),
    ("0 0 0 -1\n", "radius"),
    ("\n\n", "no spheres"),
])
def test_malformed(tmp_path, text, match):
    f = tmp_path / "bad.spheres"
    f.write_text(text)
    with pytest.raises(yio.YadeFormatError, match=match):
        yio.read_spheres(f)


def test_outside_given_box_and_clumps(tmp_path):
    f = tmp_path / "o.spheres"
    f.write_text("0.01 0.01 0.01 0.005\n0.2 0.01 0.01 0.005\n")
    with pytest.raises(yio.YadeFormatError, match="sphere 1"):
        yio.packing_from_yade(f, shape=packing.Box(0.1, 0.1, 0.1))
    f.write_text("0.01 0.01 0.01 0.005 0\n0.03 0.01 0.01 0.005 0\n")
    with pytest.raises(yio.YadeFormatError, match="clump"):
        yio.packing_from_yade(f)


@pytest.mark.skipif(not os.path.exists(PEER), reason="YADE peer results not present")
def test_peer_packing_import():
    p = yio.packing_from_yade(PEER, shape=packing.Box(0.535, 0.105, 0.105))
    assert p.n == 5100
    assert p.metrics["solid_fraction"] == pytest.approx(0.453, abs=5e-4)  # YADE README: 0.453
    # YADE's own run on this packing formed 30,358 cohesive bonds at interaction radius 1.5
    assert p.metrics["n_bonds"] == 30358
    q = yio.packing_from_yade(PEER)
    assert q.shape.length == pytest.approx(0.535, abs=1e-3)


YADE_CHECK = r'''
import json, os
from yade import pack, utils
sp = pack.SpherePack(); sp.load(os.environ["SPHERES"])
O.materials.append(FrictMat(young=1e9, poisson=0.2, density=2500))
for c, r in sp:
    O.bodies.append(utils.sphere(c, r))
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=1.5)]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=1.5)],
                             [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack(neverErase=True)]),
             NewtonIntegrator(damping=0.0)]
O.dt = 1e-12
O.step()
real = [i for i in O.interactions if i.isReal]
ov = max(i.geom.penetrationDepth / min(O.bodies[i.id1].shape.radius, O.bodies[i.id2].shape.radius) for i in real)
with open(os.environ["RESULT"], "w") as f:
    json.dump({"n": len(sp), "bonds": len(real), "max_overlap_rel": ov}, f)
'''


@pytest.mark.yade
@pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")
def test_yade_reads_our_packing(tmp_path):
    """YADE itself loads the exported file: same sphere count, same bonds at interaction
    radius 1.5 (its collider + Ig2 detection factor), same largest overlap."""
    from dem.geometry.sizes import graded_from_curve

    g = graded_from_curve([20.0, 10.0, 5.0], [100.0, 50.0, 0.0], dmin_mm=5.0)
    p = packing.pack(packing.Box(0.12, 0.06, 0.06), g, seed=3, solid_fraction=0.55)
    f = tmp_path / "p.spheres"
    yio.export_yade(f, p)
    script = tmp_path / "check.py"
    script.write_text(YADE_CHECK)
    res = tmp_path / "res.json"
    env = dict(os.environ, SPHERES=str(f), RESULT=str(res))
    subprocess.run(["yade", "-n", "-x", "-j1", str(script)], cwd=tmp_path, env=env, check=True,
                   capture_output=True, timeout=300)
    got = json.loads(res.read_text())
    assert got["n"] == p.n
    assert got["bonds"] == p.metrics["n_bonds"]
    assert got["max_overlap_rel"] == pytest.approx(p.metrics["max_overlap_rel"], rel=1e-6, abs=1e-12)
