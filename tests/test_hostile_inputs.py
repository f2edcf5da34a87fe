"""Hostile and broken inputs at every edge of the command lines and the workflow: each gets one line
naming the file (or option) the user gave and the rule broken, exit status 2, nothing written and
nothing lost.  Each case is a finding of a hostile-input sweep (alias bombs, an --out equal to an
input, 1e308, NaN, wrong types, directories and symlink loops in place of files, huge fields,
implausible packings, outputs that cannot be written)."""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

import stageio

REPO = Path(__file__).resolve().parents[1]
FINE = REPO / "data" / "aggregates" / "fine.csv"
RECORD = REPO / "data" / "records" / "batch_A_beam3"
SMOKE = REPO / ".test" / "config" / "config.yaml"

#: an alias-expansion ("billion laughs") document: 9^6 strings from seven lines
BOMB_ANCHORS = "\n".join([
    'l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]',
    *[f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 9) + "]" for k in range(1, 6)],
]) + "\n"


def _one_line_error(capsys_or_text, rc, *needles):
    err = capsys_or_text if isinstance(capsys_or_text, str) else capsys_or_text.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert str(n) in lines[0], (n, lines[0])
    return lines[0]


def _no_temps(folder: Path):
    left = [p.name for p in folder.rglob(".*") if ".tmp" in p.name]
    assert not left, left


def _gradation(*argv):
    from gradation.__main__ import main

    return main([str(a) for a in argv])


def _dem(*argv):
    from dem.__main__ import main

    return main([str(a) for a in argv])


@pytest.fixture
def sieve(tmp_path):
    """A copy of the shipped fine sieve table and its YAML."""
    shutil.copy(FINE, tmp_path / "fine.csv")
    shutil.copy(FINE.with_suffix(".yaml"), tmp_path / "fine.yaml")
    return tmp_path / "fine.csv"


@pytest.fixture
def grad_h5(sieve, capsys):
    out = sieve.with_name("fine.h5")
    assert _gradation("analyze", sieve, "--out", out) == 0
    capsys.readouterr()
    return out


# ------------------------------------------------------------------------------ YAML alias bombs
def test_alias_bomb_as_the_name_of_a_sieve_table(sieve, capsys):
    meta = sieve.with_suffix(".yaml")
    meta.write_text(BOMB_ANCHORS + "name: [*l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5]\n")
    out = sieve.with_name("out.h5")
    rc = _gradation("analyze", sieve, "--out", out)
    _one_line_error(capsys, rc, meta, "aliases")
    assert not out.exists()
    _no_temps(sieve.parent)


def test_alias_bomb_as_the_id_of_a_record(tmp_path, capsys):
    rec = tmp_path / "rec"
    shutil.copytree(RECORD, rec)
    text = (rec / "record.yaml").read_text()
    (rec / "record.yaml").write_text(BOMB_ANCHORS + "\n".join(
        ("id: [*l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5]" if ln.startswith("id:") else ln)
        for ln in text.splitlines()) + "\n")
    rc = _dem("diagnose", rec, "--out", tmp_path / "a.json")
    _one_line_error(capsys, rc, rec / "record.yaml", "aliases")
    assert not (tmp_path / "a.json").exists()


def test_alias_bomb_in_a_flexure_config(tmp_path, packing_h5, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(BOMB_ANCHORS + "flexure:\n  span_mm: [*l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5]\n")
    rc = _dem("flexure", "--packing", packing_h5, "--config", cfg, "--out", tmp_path / "f.h5")
    _one_line_error(capsys, rc, cfg, "aliases")
    assert not (tmp_path / "f.h5").exists()


def test_the_yaml_loader_refuses_duplicate_keys_and_keeps_small_aliases():
    with pytest.raises(stageio.YamlError, match=r"x.yaml: line 2: key 'a' given twice"):
        stageio.load_yaml("a: 1\na: 2\n", where="x.yaml")
    assert stageio.load_yaml("a: &v 1\nb: *v\n", where="x.yaml") == {"a": 1, "b": 1}
    with pytest.raises(stageio.YamlError, match="larger than"):
        stageio.load_yaml("a: " + "x" * 100 + "\n", where="x.yaml", max_bytes=50)


# ------------------------------------------------------------------------------ --out onto an input
def test_gradation_out_equal_to_its_input_is_refused_and_the_input_kept(sieve, capsys):
    before = sieve.read_bytes()
    rc = _gradation("analyze", sieve, "--out", sieve)
    _one_line_error(capsys, rc, f"--out {sieve}", "refusing to overwrite an input")
    assert sieve.read_bytes() == before


def test_flexure_out_equal_to_its_packing_is_refused_and_the_packing_kept(packing_h5, capsys):
    before = packing_h5.read_bytes()
    rc = _dem("flexure", "--packing", packing_h5, "--out", packing_h5)
    _one_line_error(capsys, rc, f"--out {packing_h5}", "refusing to overwrite an input")
    assert packing_h5.read_bytes() == before


# ------------------------------------------------------------------------------ overflow, NaN, types
def test_sieve_masses_of_1e308_are_refused(tmp_path, capsys):
    csv = tmp_path / "big.csv"
    csv.write_text("sieve_mm,retained_g\n4.75,1e308\n2.36,1e308\npan,1\n")
    out = tmp_path / "big.h5"
    rc = _gradation("analyze", csv, "--out", out)
    _one_line_error(capsys, rc, csv, "line 2", "retained_g", "not a plausible mass")
    assert not out.exists()


def test_combine_masses_of_1e308_are_refused(grad_h5, capsys):
    out = grad_h5.with_name("c.h5")
    rc = _gradation("combine", grad_h5, grad_h5, "--mass-kg-m3", "1e308", "1e308", "--out", out)
    _one_line_error(capsys, rc, "1e+308 kg/m³ is not plausible")
    assert not out.exists()


def _edit_h5(path, fn):
    with h5py.File(path, "r+") as f:
        fn(f)


def _nan_passing(f):
    a = f["percent_passing"][...]
    a[1] = np.nan
    f["percent_passing"][...] = a


def _text_passing(f):
    del f["percent_passing"]
    f["percent_passing"] = np.array([b"a", b"b"])


@pytest.mark.parametrize("edit, needle", [
    (lambda f: f.attrs.__setitem__("format_version", 1.9), "'format_version' must be an integer"),
    (lambda f: f.attrs.__setitem__("format_version", True), "'format_version' must be an integer"),
    (_nan_passing, "NaN"),
    (_text_passing, "wrongly typed"),
    (lambda f: f.attrs.__setitem__("summary", "{not json"), "wrongly typed"),
], ids=["format_1.9", "format_True", "nan", "strings", "bad_json"])
def test_combine_on_a_wrong_stage_file_gives_one_line(grad_h5, capsys, edit, needle):
    _edit_h5(grad_h5, edit)
    out = grad_h5.with_name("c.h5")
    rc = _gradation("combine", grad_h5, "--mass-kg-m3", "700", "--out", out)
    _one_line_error(capsys, rc, grad_h5, needle)
    assert not out.exists()


def test_combine_on_a_corrupted_file_gives_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + os.urandom(200))
    rc = _gradation("combine", bad, "--mass-kg-m3", "700")
    _one_line_error(capsys, rc, bad, "not a readable HDF5 file")


# ------------------------------------------------------------------------------ odd files in a record
def _record_copy(tmp_path):
    rec = tmp_path / "rec"
    shutil.copytree(RECORD, rec)
    return rec


def _dir(p):
    p.unlink()
    p.mkdir()


def _loop(p):
    p.unlink()
    os.symlink(p.name, p)


def _huge_field(p):
    p.write_text(p.read_text().splitlines()[0] + "\n" + "1" * 2_000_000 + ",3\n")


@pytest.mark.parametrize("name", ["record.yaml", "curve.csv", "cracks.csv"])
@pytest.mark.parametrize("how, needle", [(_dir, "is a directory"), (_loop, "a symlink loop"),
                                         (_huge_field, None)], ids=["directory", "symlink_loop", "2MB_field"])
def test_record_files_that_are_folders_loops_or_huge(tmp_path, capsys, name, how, needle):
    rec = _record_copy(tmp_path)
    how(rec / name)
    out = tmp_path / "a.json"
    rc = _dem("diagnose", rec, "--out", out)
    line = _one_line_error(capsys, rc, rec / name)
    if needle:
        assert needle in line and "not found" not in line
    assert not out.exists()


def test_duplicate_key_in_record_yaml(tmp_path, capsys):
    rec = _record_copy(tmp_path)
    y = rec / "record.yaml"
    y.write_text(y.read_text() + "id: another\n")
    rc = _dem("diagnose", rec)
    _one_line_error(capsys, rc, y, "given twice")


# ------------------------------------------------------------------------------ packings
@pytest.fixture(scope="module")
def packing_file(tmp_path_factory):
    from dem.geometry import packing
    from dem.geometry.sizes import UniformSizes

    p = packing.pack(packing.Box(0.06, 0.05, 0.05), UniformSizes(0.01), seed=1, solid_fraction=0.45)
    out = tmp_path_factory.mktemp("pk") / "P.h5"
    packing.write_packing(out, p)
    return out, p


@pytest.fixture
def packing_h5(packing_file, tmp_path):
    dst = tmp_path / "P.h5"
    shutil.copy(packing_file[0], dst)
    return dst


def _yade_file(path, pos, r):
    from dem.geometry import yade_io

    yade_io.write_spheres(path, pos, r)


@pytest.mark.parametrize("change, needle", [
    (lambda pos, r: pos.__setitem__(1, pos[0]), "two spheres in one place"),
    (lambda pos, r: pos.__setitem__(2, pos[2] + np.array([5.0, 0, 0])), "not part of the packed specimen"),
], ids=["coincident", "5m_away"])
def test_implausible_yade_packings_are_refused(tmp_path, packing_file, capsys, change, needle):
    p = packing_file[1]
    pos, r = p.positions.copy(), p.radii.copy()
    change(pos, r)
    f = tmp_path / "s.txt"
    _yade_file(f, pos, r)
    out = tmp_path / "P.h5"
    rc = _dem("pack", "--from-yade", f, "--out", out)
    _one_line_error(capsys, rc, f, needle)
    assert not out.exists()


def test_a_tiny_radius_is_blamed_on_radius_mm(tmp_path, capsys):
    rc = _dem("pack", "--radius-mm", "0.001", "--out", tmp_path / "P.h5")
    line = _one_line_error(capsys, rc, "--radius-mm")
    assert "--dmin-mm" not in line


def test_flexure_material_of_the_wrong_stage_kind(tmp_path, packing_h5, capsys):
    rc = _dem("flexure", "--packing", packing_h5, "--material", packing_h5, "--out", tmp_path / "f.h5")
    _one_line_error(capsys, rc, packing_h5, "is a 'packing' stage file without CPM parameters")
    assert not (tmp_path / "f.h5").exists()


@pytest.mark.parametrize("value", [".nan", ".inf"])
def test_flexure_config_nan_and_inf(tmp_path, packing_h5, capsys, value):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"flexure:\n  span_mm: {value}\n")
    rc = _dem("flexure", "--packing", packing_h5, "--config", cfg, "--out", tmp_path / "f.h5")
    _one_line_error(capsys, rc, cfg, "span_mm", "not a finite number")


# ------------------------------------------------------------------------------ outputs
def test_gradation_out_under_a_plain_file_is_refused_before_the_work(sieve, capsys):
    plain = sieve.with_name("plain")
    plain.write_text("x")
    rc = _gradation("analyze", sieve, "--out", plain / "x.h5")
    _one_line_error(capsys, rc, f"--out {plain / 'x.h5'}", "is not a folder")


def test_a_failing_plot_leaves_no_stage_file(sieve, capsys):
    bad = sieve.with_name("BAD")
    bad.write_text("a plain file")
    out = sieve.with_name("po.h5")
    rc = _gradation("analyze", sieve, "--out", out, "--plot", bad / "x.png")
    _one_line_error(capsys, rc, f"--plot {bad / 'x.png'}")
    assert not out.exists()


def test_flexure_vtk_into_a_plain_file_leaves_no_stage_file(tmp_path, packing_h5, capsys):
    bad = tmp_path / "BAD"
    bad.write_text("a plain file")
    rc = _dem("flexure", "--packing", packing_h5, "--out", tmp_path / "f.h5", "--vtk", bad)
    _one_line_error(capsys, rc, f"--vtk {bad}", "is a file, not a folder")
    assert not (tmp_path / "f.h5").exists()


def test_outputs_together_write_all_or_none(tmp_path):
    a, b = tmp_path / "a.bin", tmp_path / "new" / "b.bin"
    a.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with stageio.outputs_together():
            stageio.atomic_write_bytes(a, b"new")
            stageio.atomic_write_bytes(b, b"new")
            raise RuntimeError("a later output failed")
    assert a.read_bytes() == b"old" and not b.exists() and not b.parent.exists()
    _no_temps(tmp_path)
    with stageio.outputs_together():
        stageio.atomic_write_bytes(a, b"new")
        stageio.atomic_write_bytes(b, b"new")
        assert a.read_bytes() == b"old"  # renamed at the end of the block
    assert a.read_bytes() == b.read_bytes() == b"new"


def test_a_write_error_names_the_target_not_the_temporary_file(tmp_path):
    target = tmp_path / "t.h5"
    with pytest.raises(OSError) as ei:
        with stageio.atomic_path(target) as tmp:
            raise OSError(28, f"No space left writing {tmp}")
    assert str(target) in str(ei.value) and ".tmp" not in str(ei.value)


def test_stale_temporary_files_of_a_killed_write_are_removed_on_the_next_write(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()  # a process id that is gone
    host = "".join(c if c.isalnum() or c in "-_" else "-" for c in socket.gethostname())
    stale = tmp_path / f".x.h5.{host}.{proc.pid}.abc123.h5.tmp"
    live = tmp_path / f".x.h5.{host}.{os.getppid()}.def456.h5.tmp"  # a running writer's
    stale.write_bytes(b"half")
    live.write_bytes(b"half")
    stageio.atomic_write_bytes(tmp_path / "x.h5", b"data")
    assert not stale.exists() and live.exists()


# ------------------------------------------------------------------------------ tables
def test_a_non_utf8_sieve_table_names_the_file(tmp_path, capsys):
    csv = tmp_path / "t.csv"
    csv.write_bytes(b"sieve_mm,retained_g\n4.75,1\xff\npan,1\n")
    rc = _gradation("analyze", csv)
    _one_line_error(capsys, rc, csv, "line 2", "not a UTF-8 text")


def test_a_non_utf8_mix_table_names_the_file(tmp_path):
    from dem.mix import whatif

    t = tmp_path / "mixes.csv"
    t.write_bytes((REPO / ".test" / "data" / "mixes.csv").read_bytes().replace(b"smoke", b"sm\xf6ke"))
    with pytest.raises(whatif.MixTableError, match=rf"{t}: line 2: not a UTF-8 text"):
        whatif.read_mixes(t, root=REPO)


# ------------------------------------------------------------------------------ the workflow's config
def _snakemake_config(tmp_path, extra: str):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(SMOKE.read_text() + extra)
    exe = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    proc = subprocess.run(exe.split() + ["-s", str(REPO / "Snakefile"), "-d", str(tmp_path), "--configfile", str(cfg),
                                         "-n", "--cores", "1"], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300)
    assert proc.returncode != 0
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if "Error validating config" in ln]
    assert len(lines) == 1, proc.stdout + proc.stderr
    assert not (tmp_path / "results").exists()
    return lines[0], proc.stdout + proc.stderr


@pytest.mark.parametrize("extra, needles", [
    (BOMB_ANCHORS.replace("l", "x") + "unknown: [*x5, *x5, *x5, *x5, *x5, *x5, *x5, *x5, *x5]\n", ["c.yaml", "aliases"]),
    ("colour: red\n", ["'colour' was unexpected"]),
], ids=["alias_bomb_unknown_key", "unknown_key"])
def test_snakemake_config_problems_in_one_short_message(tmp_path, extra, needles):
    line, out = _snakemake_config(tmp_path, extra)
    for n in needles:
        assert n in line, line
    assert len(out.splitlines()) < 30, out


@pytest.mark.parametrize("value", [".nan", ".inf"])
def test_snakemake_config_nan_and_inf_are_refused(tmp_path, value):
    cfg = yaml.safe_load(SMOKE.read_text())
    text = yaml.safe_dump(cfg).replace("radius_mm: 5.0", f"radius_mm: {value}")
    assert value in text
    d = tmp_path / "d"
    d.mkdir()
    (d / "c.yaml").write_text(text)
    exe = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    proc = subprocess.run(exe.split() + ["-s", str(REPO / "Snakefile"), "-d", str(d), "--configfile", str(d / "c.yaml"),
                                         "-n", "--cores", "1"], capture_output=True, text=True, cwd=d, timeout=300)
    assert proc.returncode != 0
    assert "Error validating config: packing.radius_mm:" in proc.stdout + proc.stderr
    assert "not a finite number" in proc.stdout + proc.stderr
