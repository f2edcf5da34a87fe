"""The comparer of .ci/slurm-smoke (.ci/compare_outputs.py): what it ignores, and that it ignores
nothing else — a run's time stamps and wall times pass, any other difference is reported."""
import importlib.util
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("compare_outputs", REPO / ".ci" / "compare_outputs.py")
cmp = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cmp)

HTML = ("<p>Report written {t} (UTC).</p><table><thead><tr><th>steps</th><th>wall [s]</th></tr></thead>"
        "<tbody><tr><td>3825</td><td>{w}</td></tr></tbody></table><p>DEM runs: 7; wall time {w} s</p>"
        "<table><thead><tr><th>file</th><th>created (UTC)</th><th>sha256 of the file</th></tr></thead><tbody>"
        "<tr><td>results/a.h5</td><td>{t}</td><td>{h}</td></tr>"
        "<tr><td>results/predict/b.json</td><td>—</td><td>{h}</td></tr>"
        "<tr><td>data/seed/mix.csv</td><td>{t}</td><td>{c}</td></tr></tbody></table>"
        "<table><thead><tr><th>rule</th><th>jobs</th><th>wall time s (sum)</th><th>longest job, wall time s</th>"
        "<th>peak RSS MB</th></tr></thead><tbody><tr><td>flexure</td><td>2</td><td>{w}</td><td>{w} (uniform_1)</td>"
        "<td>{rss}</td></tr></tbody></table><p>2 jobs, {w} s of wall time in all</p>")
BENCH = "s\th:m:s\tmax_rss\tcpu_time\n{w}\t0:00:01\t{rss}\t{w}\n"


def _run(root: Path, *, t="2026-01-01T00:00:00+00:00", wall=1.5, peak=4631.1, code_hash="c" * 64,
         png=b"\x89PNG-1", html_hash="a" * 64, csv_hash="b" * 64, rss=312.5, bench_cols="s") -> Path:
    res = root / "results"
    (res / "logs").mkdir(parents=True)
    (res / "logs" / "x.log").write_text(f"{t} wall {wall}\n")  # logs: never compared
    with h5py.File(res / "beam.h5", "w") as f:
        f.attrs["stage"] = "flexure"
        f.attrs["created_utc"] = t
        f.attrs["wall_s"] = wall
        f.attrs["summary"] = json.dumps({"peak_load_N": peak, "wall_s": wall, "runs": [{"seconds": wall, "n": 3}]})
        f.attrs["input_hashes"] = json.dumps({"results/packing.h5": str(wall), "dem/solver.py": code_hash})
        f["curve/load_N"] = np.array([0.0, peak, np.nan])
        f["names"] = np.array([b"a", b"b"])
    (res / "beam.png").write_bytes(png)
    (res / "sweep.csv").write_text("mix,R\nbase,3.86\n")
    (res / "report.html").write_text(HTML.format(t=t, w=wall, h=html_hash, c=csv_hash, rss=rss))
    (res / "benchmarks" / "flexure").mkdir(parents=True)  # Snakemake benchmark: files, measurements
    (res / "benchmarks" / "flexure" / "uniform_1.tsv").write_text(BENCH.replace("s\t", bench_cols + "\t", 1)
                                                                  .format(w=wall, rss=rss))
    (res / "predict.json").write_text(json.dumps({"peak_load_N": peak, "run_wall_s": [wall, 2 * wall],
                                                  "wall_s": wall, "curve": [[0.0, 0.0], [0.1, peak]]}))
    return root


def _diff(tmp_path, **b):
    a = _run(tmp_path / "a")
    bb = _run(tmp_path / "b", **b)
    return cmp.main(["x", str(a), str(bb)])


def test_time_stamps_and_wall_times_are_not_differences(tmp_path, capsys):
    assert _diff(tmp_path, t="2027-06-30T12:34:56+00:00", wall=99.25, html_hash="d" * 64, rss=1024.0) == 0
    assert "outputs identical: 6 files compared (1 HDF5), 1 log files not compared" in capsys.readouterr().out


@pytest.mark.parametrize("change, where", [
    (dict(peak=4631.2), "results/beam.h5"),            # a dataset and a JSON attribute's value
    (dict(code_hash="e" * 64), "'input_hashes'"),       # an input's hash that is not a stage file's
    (dict(png=b"\x89PNG-2"), "results/beam.png"),       # a figure, byte for byte
    (dict(csv_hash="f" * 64), "results/report.html"),   # a hash in the report beside a non-.h5 file
    (dict(peak=4631.2), "results/predict.json"),        # a JSON value that is not a timing
    (dict(bench_cols="seconds"), "benchmark columns differ"),  # a benchmark table's header
])
def test_any_other_difference_is_reported(tmp_path, capsys, change, where):
    assert _diff(tmp_path, **change) == 1
    out = capsys.readouterr().out
    assert where in out and "outputs differ" in out


def test_a_missing_file_and_nan_bytes(tmp_path, capsys):
    a, b = _run(tmp_path / "a"), _run(tmp_path / "b")
    (b / "results" / "sweep.csv").unlink()
    assert cmp.main(["x", str(a), str(b)]) == 1
    assert "results/sweep.csv: only in A" in capsys.readouterr().out
    (a / "results" / "sweep.csv").unlink()
    assert cmp.main(["x", str(a), str(b)]) == 0  # NaN == NaN in the curve: bytes compared, not values
