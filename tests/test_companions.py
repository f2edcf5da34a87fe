"""Companions found by name (dem.diagnosis.companions, `--reference auto`, the workflow default)."""
from pathlib import Path

import pytest
import yaml

from dem.diagnosis.companions import find_companions, is_reference_name

ROOT = Path(__file__).resolve().parents[1]
MAT = {"E_GPa": 33.5, "poisson": 0.2, "fc_MPa": 30.8, "ft_split_MPa": 3.02}


def _rec(root: Path, name: str, rid: str | None = None, material=None) -> Path:
    d = root / name
    d.mkdir(parents=True)
    (d / "record.yaml").write_text(yaml.safe_dump({
        "id": rid or name, "specimen": {"length_mm": 400, "width_mm": 100, "depth_mm": 100},
        "setup": {"span_mm": 300, "load_span_mm": 100, "loading": "crosshead", "rate_mm_per_s": 0.001},
        "material": dict(MAT if material is None else material)}))
    return d


@pytest.mark.parametrize("name,ok", [("batch_A_ref1", True), ("ctrl-2", True), ("Reference 3", True),
                                     ("REF01", True), ("B2-control", True), ("beam_normal", True),
                                     ("preform", False), ("abnormal_1", False), ("refit", False),
                                     ("beam3", False)])
def test_reference_token_is_a_word_of_the_name(name, ok):
    assert is_reference_name(name) is ok


def test_find_companions_by_name_and_same_material(tmp_path):
    beam = _rec(tmp_path, "B_beam1")
    r1 = _rec(tmp_path, "B_ref1")
    _rec(tmp_path, "B_ref2")
    _rec(tmp_path, "X", rid="control_7")                      # named so by its id
    _rec(tmp_path, "C_ref1", material=dict(MAT, fc_MPa=40.0))  # another batch's concrete
    _rec(tmp_path, "D_ref1", material={k: v for k, v in MAT.items() if k != "poisson"})  # states less
    _rec(tmp_path, "B_beam2")                                  # same batch, not a control
    (tmp_path / "notes_ref").mkdir()                           # no record.yaml
    bad = tmp_path / "bad_ref"
    bad.mkdir()
    (bad / "record.yaml").write_text("material: [unclosed\n")  # unreadable: skipped here
    assert [p.name for p in find_companions(beam)] == ["B_ref1", "B_ref2", "X"]
    assert [p.name for p in find_companions(r1)] == ["B_ref2", "X"]  # never itself
    assert find_companions(tmp_path / "missing") == []


def test_find_companions_reproduces_the_shipped_companions_yaml():
    recs = ROOT / "data" / "records"
    want = yaml.safe_load((recs / "companions.yaml").read_text())
    for d in sorted(p.parent for p in recs.glob("*/record.yaml")):
        assert [p.name for p in find_companions(d)] == want.get(d.name, []), d.name


def test_cli_reference_auto(tmp_path, capsys):
    from dem.cli.diagnose import build_parser

    p = build_parser()
    beam = _rec(tmp_path, "B_beam1")
    args = p.parse_args([str(beam), "--reference", "auto", str(tmp_path / "B_ref1")])
    assert args.func(args) == 2 and "give it alone" in capsys.readouterr().err
    args = p.parse_args([str(tmp_path / "nope"), "--reference", "auto"])
    assert args.func(args) == 2 and "no such record folder" in capsys.readouterr().err


def test_cli_reference_auto_uses_the_named_controls(tmp_path, capsys):
    """The shipped batch copied elsewhere: `--reference auto` finds its two controls and the
    baseline is calibrated on them."""
    import json
    import shutil

    from dem.cli.diagnose import build_parser

    for n in ("batch_A_beam3", "batch_A_ref1", "batch_A_ref2"):
        shutil.copytree(ROOT / "data" / "records" / n, tmp_path / n)
    p = build_parser()
    args = p.parse_args([str(tmp_path / "batch_A_beam3"), "--reference", "auto", "--json"])
    assert args.func(args) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert "companions found by name" in cap.err and "batch_A_ref2" in cap.err
    assert any("calibrated on 2 reference record(s)" in n for n in d["notes"])
