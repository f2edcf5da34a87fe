"""data/calibration_default.json (the DEM simulator's calibration when none is given) is kept in
step with the code: its parameters, re-measured on the specimens it names, reach what it says they
reach (the elastic figures to 1e-5, the strengths within the calibration's tolerance: see
below).  When this fails, the solver, the packing or the virtual tests changed: regenerate it
with ``python data/make_calibration_default.py``."""
import json
from pathlib import Path

import pytest

from dem.calibration.material import Calibrator
from dem.diagnosis.dem_simulator import CALIBRATION_JSON, load_calibration
from dem.experiments import material_tests
from dem.geometry.sizes import UniformSizes

REGEN = "python data/make_calibration_default.py"


@pytest.mark.slow
def test_shipped_calibration_reaches_what_it_states_with_todays_code():
    d = json.loads(Path(CALIBRATION_JSON).read_text())
    sp = d["specimens"]
    size = UniformSizes(sp["diameter_mm"] * 1e-3)
    prism = material_tests.specimen("compression", size, sp["seed"], tuple(sp["prism_m"]), relax=sp["relax"])
    disc = material_tests.specimen("split", size, sp["seed"], tuple(sp["disc_m"]), relax=sp["relax"])
    cal = Calibrator((prism.positions, prism.radii), (disc.positions, disc.radii), platens=sp["platens"])
    p = load_calibration()["params"]
    got = dict(E=cal.elastic(p).E, nu=cal.history[-1]["nu"], ft_split=cal.split(p).ft_split,
               fc=cal.compression(p).peak_stress)
    want = {k: d["achieved"][k] for k in got}
    # The same code reproduces these to the last bit on one machine, not across machines: on
    # 2026-12-21 (AMD Zen 4 with AVX-512, numpy 2.4.6) the same code gave E +2.4e-7, nu -1.0e-7,
    # ft,split +0.10 % and fc +0.84 % against the values written on another machine (numpy's
    # SIMD sums differ by CPU; the packing and then the chaotic post-peak follow).  So the
    # elastic figures are held to 1e-5 (40 times that machine-to-machine difference) and the
    # strengths to the calibration's own tolerance (settings.tol): a change of the code that
    # moves them further makes the file stale.
    tol = {"E": 1e-5, "nu": 1e-5, "ft_split": d["settings"]["tol"], "fc": d["settings"]["tol"]}
    off = {k: got[k] / want[k] - 1.0 for k in got if abs(got[k] / want[k] - 1.0) > tol[k]}
    assert not off, f"{CALIBRATION_JSON}: stale (relative change {off}); regenerate it: {REGEN}"
