"""The .vtu writer: parse the XML back and decode each binary array (VTK XML binary layout)."""
import base64
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from dem.io.vtk import write_pvd, write_vtu


def _decode(el):
    raw = base64.b64decode(el.text)
    nbytes = np.frombuffer(raw[:4], np.uint32)[0]
    dt = {"Float64": np.float64, "Int64": np.int64, "UInt8": np.uint8, "Float32": np.float32}[el.get("type")]
    assert nbytes == len(raw) - 4
    a = np.frombuffer(raw[4:], dt)
    k = int(el.get("NumberOfComponents"))
    return a.reshape(-1, k) if k > 1 else a


def test_vtu_roundtrip(tmp_path):
    rng = np.random.default_rng(1)
    pos = rng.random((7, 3))
    dmg = rng.random(7)
    disp = rng.random((7, 3))
    p = write_vtu(tmp_path / "f.vtu", pos, {"radius": np.full(7, 0.005), "damage": dmg, "displacement": disp})
    root = ET.parse(p).getroot()
    piece = root.find(".//Piece")
    assert piece.get("NumberOfPoints") == "7"
    arrays = {e.get("Name"): _decode(e) for e in root.iter("DataArray")}
    np.testing.assert_array_equal(arrays["Points"], pos)
    np.testing.assert_array_equal(arrays["damage"], dmg)
    np.testing.assert_array_equal(arrays["displacement"], disp)
    np.testing.assert_array_equal(arrays["types"], np.ones(7))
    np.testing.assert_array_equal(arrays["offsets"], np.arange(1, 8))
    pvd = write_pvd(tmp_path / "s.pvd", [(0.0, "f.vtu"), (1e-3, "f.vtu")])
    sets = ET.parse(pvd).getroot().findall(".//DataSet")
    assert [s.get("file") for s in sets] == ["f.vtu", "f.vtu"]


def test_vtu_refuses_mismatched_arrays(tmp_path):
    with pytest.raises(ValueError, match="damage"):
        write_vtu(tmp_path / "f.vtu", np.zeros((3, 3)), {"damage": np.zeros(4)})
    assert not (tmp_path / "f.vtu").exists()
