"""The diagnosis's stored outputs: the 'diagnosis' HDF5 stage file (answer, curves, candidates,
input hashes), the batch summary (CSV/Markdown) and `python -m dem diagnose-summary`."""
import csv
import json

import h5py
import numpy as np
import pytest

import stageio
from dem.diagnosis.core import diagnose
from dem.diagnosis.hinge import HingeSimulator
from dem.diagnosis.report import display_param, read_h5, summary_rows, write_h5, write_summary
from benchmarks.synth import generate, make_batch


@pytest.fixture(scope="module")
def answered(tmp_path_factory):
    """A compliance record of a synthetic batch with two references, diagnosed once."""
    d = tmp_path_factory.mktemp("diag_out")
    b = make_batch(3)
    for i in range(2):
        generate(d / f"ref{i}", b, None, "reference", seed=200 + i)
    refs = [d / "ref0", d / "ref1"]
    generate(d / "rec", b, "compliance", "seed", seed=9, params={"factor": 2.0})
    dg = diagnose(d / "rec", HingeSimulator(), references=refs, budget=10)
    return d, refs, dg


def test_h5_stage_file_holds_the_answer_curves_and_input_hashes(answered, tmp_path):
    d, refs, dg = answered
    out = tmp_path / "rec.h5"
    write_h5(dg, out, params={"simulator": "hinge", "budget": 10})
    attrs = stageio.stage_attrs(out, "diagnosis")
    # provenance: every file of the record and of each reference, hashed
    hashes = attrs["input_hashes"]
    for folder in [d / "rec", *refs]:
        for name in ("record.yaml", "curve.csv"):
            assert hashes[str(folder / name)] == stageio.file_sha256(folder / name)
    assert attrs["params"]["budget"] == 10 and attrs["params"]["references"] == [str(r) for r in refs]
    assert attrs["effect"] == dg.effect == "compliance"
    assert read_h5(out) == json.loads(json.dumps(dg.to_dict()))
    with h5py.File(out, "r") as f:
        # the aligned record and both model curves, SI
        assert f["record/load_N"].shape == f["record/crosshead_m"].shape
        assert np.max(f["record/load_N"][...]) == pytest.approx(dg._aligned.peak_N, rel=0.05)
        assert f["baseline/load_N"].shape == f["baseline/crosshead_m"].shape
        assert np.max(f["improved/load_N"][...]) > 0
        names = [n.decode() if isinstance(n, bytes) else n for n in f["candidates"]["name"]]
        assert names == [c["name"] for c in dg.candidates]
        i = names.index("compliance")
        assert f["candidates"]["delta_bic"][i] == pytest.approx(dg.candidates[i]["delta_bic"])
        reg = [r.decode() if isinstance(r, bytes) else r for r in f["mismatch_before"]["regime"]]
        assert "initial_stiffness" in reg
        assert bool(f["mismatch_before"]["flagged"][reg.index("initial_stiffness")])


def test_h5_write_that_fails_keeps_the_previous_file(answered, tmp_path, monkeypatch):
    _, _, dg = answered
    out = tmp_path / "rec.h5"
    write_h5(dg, out)
    before = out.read_bytes()
    import dem.diagnosis.report as rp

    monkeypatch.setattr(rp, "_mismatch_table", lambda rows: (_ for _ in ()).throw(RuntimeError("disk full")))
    with pytest.raises(RuntimeError):
        write_h5(dg, out)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["rec.h5"]  # no temp file left


def test_h5_takes_a_candidate_that_could_not_be_scored(answered, tmp_path):
    import copy

    _, _, dg = answered
    dg2 = copy.copy(dg)
    dg2.candidates = [dict(c) for c in dg.candidates]
    dg2.candidates[0].update(delta_bic=None, rmse_N=None, peak_error_percent=None)
    write_h5(dg2, tmp_path / "x.h5")
    with h5py.File(tmp_path / "x.h5", "r") as f:
        assert np.isnan(f["candidates"]["delta_bic"][0]) and np.isfinite(f["candidates"]["delta_bic"][1])


def test_summary_rows_lab_units_and_ambiguity():
    base = {"record": "/x/b1", "effect": "flaw", "reason": "r", "ambiguous": True,
            "runner_up": {"name": "strength_scatter", "not_told_apart": ["strength_scatter"]},
            "parameters": {"depth_m": {"value": 0.02, "uncertainty": 0.001, "at_bound": False},
                           "x_m": {"value": -0.05, "uncertainty": 0.0, "at_bound": True}},
            "fit_before": {"rmse_N": 900.0, "peak_error_percent": 20.0},
            "fit_after": {"rmse_N": 300.0, "peak_error_percent": -1.0},
            "baseline": {"regimes": [{"regime": "peak", "severity": 3.2, "flagged": True},
                                     {"regime": "pre_peak", "severity": 0.4, "flagged": False}],
                         "calibration": {"references": ["/x/r1", "/x/r2"]}},
            "mismatch_after": [{"regime": "peak", "severity": 0.1, "flagged": False}]}
    (r,) = summary_rows([base])
    assert r["record"] == "b1" and r["not_told_apart_from"] == "strength_scatter"
    assert r["parameters"] == "depth_mm=20±1; x_mm=-50 (at bound)"
    assert r["references"] == "r1, r2" and r["flagged_before"] == "peak 3.2" and r["flagged_after"] == ""
    assert display_param("compliance_m_per_N", 2e-8, 1e-9) == ("compliance_mm_per_kN", pytest.approx(0.02),
                                                               pytest.approx(0.001))
    assert display_param("weakest_section_ft_Pa", 2.5e6)[:2] == ("weakest_section_ft_MPa", pytest.approx(2.5))
    assert display_param("GF_factor", 0.5) == ("GF_factor", 0.5, None)


def test_cli_summary_writes_csv_and_md_and_names_a_bad_file(answered, tmp_path, capsys):
    from dem.cli.diagnose import main as diag_main
    from dem.__main__ import main

    d, refs, dg = answered
    js, h5 = tmp_path / "a.json", tmp_path / "a.h5"
    rc = diag_main([str(d / "rec"), "--reference", *map(str, refs), "--budget", "10", "--out", str(js),
                    "--h5", str(h5)])
    assert rc == 0 and "compliance_mm_per_kN" in capsys.readouterr().out  # human output in lab units
    csv_p, md_p = tmp_path / "s.csv", tmp_path / "s.md"
    assert main(["diagnose-summary", str(js), str(h5), "--csv", str(csv_p), "--md", str(md_p)]) == 0
    rows = list(csv.DictReader(csv_p.open()))
    assert [r["effect"] for r in rows] == ["compliance", "compliance"] and rows[0]["reason"]
    assert md_p.read_text().count("\n") == 4  # header, rule, two rows
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    bad.write_text('{"effect": "none"}')
    assert main(["diagnose-summary", str(js), str(bad), "--csv", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err
    assert "bad.json" in err and "record" in err
    assert not (tmp_path / "t.csv").exists()  # nothing written
