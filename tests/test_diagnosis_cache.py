"""The references' calibration is cached by content (the records' values and the simulator's
settings), in memory and in a stage file; never by a file's path or time."""
import os
import shutil
from pathlib import Path

import pytest

from dem.diagnosis import HingeSimulator
from dem.diagnosis import core
from dem.diagnosis.core import calibrate_references, calibration_key, record_digest
from dem.lab.records import load_record

DATA = Path(__file__).resolve().parents[1] / "data" / "records"


def test_record_digest_is_content_not_path_or_time(tmp_path):
    a = tmp_path / "a"
    shutil.copytree(DATA / "batch_A_ref1", a)
    d0 = record_digest(load_record(DATA / "batch_A_ref1"))
    os.utime(a / "curve.csv", (1, 1))  # an old mtime: the same content
    assert record_digest(load_record(a)) == d0
    lines = (a / "curve.csv").read_text().splitlines()
    i = len(lines) // 2
    cells = lines[i].split(",")
    j = next(k for k, c in enumerate(cells) if c.strip() and k > 0)
    cells[j] = repr(float(cells[j]) + 1.0)
    lines[i] = ",".join(cells)
    (a / "curve.csv").write_text("\n".join(lines) + "\n")
    os.utime(a / "curve.csv", (1, 1))
    assert record_digest(load_record(a)) != d0


def test_calibration_stage_file_is_reused_by_key(tmp_path, monkeypatch):
    refs = [load_record(DATA / "batch_A_ref1"), load_record(DATA / "batch_A_ref2")]
    sim = HingeSimulator()
    monkeypatch.setattr(core, "_CAL_CACHE", {})
    cal = calibrate_references(refs, sim, budget=12, cache_dir=tmp_path)
    key = calibration_key(refs, sim, 12)
    files = list(tmp_path.glob("refcal_*.h5"))
    assert [f.name for f in files] == [f"refcal_{key[:32]}.h5"]
    # a fresh process (empty memory cache) reads the stage file and runs no simulation
    monkeypatch.setattr(core, "_CAL_CACHE", {})

    class Counting(HingeSimulator):
        calls = 0

        def simulate(self, inp):
            Counting.calls += 1
            return super().simulate(inp)

    csim = Counting()
    assert calibration_key(refs, csim, 12) == key  # same name and settings: same key
    again = calibrate_references(refs, csim, budget=12, cache_dir=tmp_path)
    assert Counting.calls == 0
    assert again.ft_Pa == cal.ft_Pa and again.allowance == cal.allowance and again.E_factor == cal.E_factor
    # another budget is another calibration
    assert calibration_key(refs, sim, 13) != key
