"""The HTML report (dem.report.html) built from small real stage files."""
from __future__ import annotations

import base64
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

import stageio
from dem.lab import audit
from dem.geometry import packing
from dem import report
from dem.experiments import flexure
from gradation.stage import run_combined_stage, run_stage as gradation_stage

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
EXPERIMENTS = DATA / "seed" / "flexure_tests.csv"
TINY_FLEX = dict(span_mm=180, support_diameter_mm=20, nose_diameter_mm=20, max_crosshead_mm=0.3)


class _Doc(HTMLParser):
    """Collects tags, attributes and text; fails on nothing (html.parser is lenient), so the
    checks below look at what it collected."""

    def __init__(self):
        super().__init__()
        self.tags, self.attrs, self.text, self.ids = [], [], [], set()
        self.stack = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        d = dict(attrs)
        self.attrs.append((tag, d))
        if "id" in d:
            self.ids.add(d["id"])
        if tag not in ("img", "meta", "br"):
            self.stack.append(tag)

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, f"unbalanced </{tag}> after {self.stack[-3:]}"
        self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)


def _parse(path: Path) -> _Doc:
    d = _Doc()
    d.feed(path.read_text(encoding="utf-8"))
    d.close()
    assert d.stack == [], f"unclosed tags {d.stack}"
    return d


@pytest.fixture(scope="module")
def stages(tmp_path_factory):
    t = tmp_path_factory.mktemp("report_stages")
    g = {}
    for name in ("fine", "coarse"):
        gradation_stage(DATA / "aggregates" / f"{name}.csv", t / f"{name}.h5", t / f"{name}.png")
        g[name] = t / f"{name}.h5"
    run_combined_stage([g["fine"], g["coarse"]], [744, 1707], t / "combined.h5", t / "combined.png")
    box = packing.Box(0.24, 0.06, 0.06)
    packing.run_stage(t / "pack_seed1.h5", box, {"diameter_mm": 10.0}, seed=1, solid_fraction=0.55)
    flexure.run_stage(t / "pack_seed1.h5", t / "beam_seed1.h5", config=TINY_FLEX,
                      load_png=t / "beam_seed1.load.png", crack_png=t / "beam_seed1.cracks.png")
    # the same run filed as a prediction of L2 and a fit of L1 (the file name carries the code)
    for new in ("pred_L2_seed1", "fit_L1_seed1"):
        for suf in (".h5", ".load.png", ".cracks.png"):
            shutil.copy(t / f"beam_seed1{suf}", t / f"{new}{suf}")
    audit.write_audit_stage(DATA / "seed", t / "audit.h5")
    return t


def _calibration_file(path: Path) -> Path:
    from dem.calibration import Targets, write_calibration
    from dem.model.cpm import CpmParams

    tg = Targets()
    ach = dict(E=30.3e9, nu=0.201, fc=25.0e6, ft_split=2.87e6)
    strain = np.linspace(0, 2e-3, 20)
    res = dict(params=CpmParams(), achieved=ach, rel_error={k: ach[k] / getattr(tg, k) - 1 for k in ach},
               converged=True, runs=11, slopes={}, history=[],
               curves=dict(compression=dict(strain=strain, stress=25e6 * np.sin(strain / 2e-3 * 1.5)),
                           split=dict(displacement=strain, load=1e5 * strain / 2e-3)))
    scatter = dict(runs=6, per_seed=[dict(seed=1, **ach), dict(seed=2, E=29.5e9, nu=0.199, fc=24.1e6, ft_split=2.80e6)],
                   macro_cv=dict(E=0.019, nu=0.007, fc=0.026, ft_split=0.017),
                   param_rel_sd=dict(young=0.019, eps0=0.017))
    write_calibration(path, res, tg, scatter, params_meta={"seeds": [1, 2], "mode": "material tests"})
    return path


def _build(t: Path, out: Path, **kw) -> Path:
    args = dict(gradation=[t / "fine.h5", t / "coarse.h5", t / "combined.h5"], packing=[t / "pack_seed1.h5"],
                flexure=[t / "beam_seed1.h5"], audit=t / "audit.h5", experiments_csv=EXPERIMENTS,
                config={"packing": {"seeds": [1], "length_mm": 240}, "flexure": TINY_FLEX})
    args.update(kw)
    return report.build_report(out, **args)


def test_report_sections_figures_and_numbers(stages, tmp_path):
    cal = _calibration_file(tmp_path / "calibration.h5")
    out = _build(stages, tmp_path / "report.html", calibration=[cal],
                 predictions=[stages / "pred_L2_seed1.h5"], fitted=[stages / "fit_L1_seed1.h5"],
                 softened=[stages / "pred_L2_seed1.h5"], figures_dir=tmp_path / "figs")
    doc = _parse(out)
    text = " ".join(doc.text)
    for sec in ("gradation", "packing", "calibration", "flexure", "strength", "audit", "provenance"):
        assert sec in doc.ids, sec
    # every image embedded as a PNG data URI: 3 gradation + 2 per flexure run (4 runs) + calibration
    srcs = [a["src"] for tag, a in doc.attrs if tag == "img"]
    assert len(srcs) == 3 + 2 * 4 + 1
    for s in srcs:
        assert s.startswith("data:image/png;base64,")
        assert base64.b64decode(s.split(",", 1)[1]).startswith(b"\x89PNG")
    assert (tmp_path / "figs" / "calibration_calibration.png").read_bytes().startswith(b"\x89PNG")
    # the gradation table carries the shipped tables' moduli (issue 2: 2.24 and 7.27)
    assert re.search(r"fine\s+fine\s+2\.24\s+9\.5\s+4\.75\s+III", text)
    assert re.search(r"coarse\s+coarse\s+7\.27\s+37\.5\s+37\.5", text)
    # recomputed L2 strength: 14800 N * 450 mm / (100 mm * 105² mm²) = 6.04 MPa (reported 7.12)
    assert re.search(r"L2\s+100 × 105 × 450\s+14\.80\s+7\.12\s+6\.04\s", text)
    # the audit's finding text
    assert "flexural strength L2" in text
    assert "reported 7.12 (+17.9 %)" in text
    # the prediction / fit come from the tiny beam: its R appears labelled in the strength table
    R = flexure.read_result(stages / "pred_L2_seed1.h5")["summary"]["flexural_strength_MPa"]
    assert f"{R:.2f} (n = 1) — WARNING: 1 run(s) NOT of the specimen's dimensions" in text
    assert "DEM PREDICTED" in text and "a fit, not a prediction" in text
    assert "softening calibrated to G_F" in text and "Prediction (softening calibrated to G_F) runs" in text
    err = 100 * (R - 6.0408) / 6.0408
    assert f"{err:+.1f}" in text
    # L2's row: the prediction and the G_F-softened prediction (here the same file), each with R
    # and its error, side by side
    row = text[text.index("L2 100 × 105 × 450"):]
    cell = f"{R:.2f} (n = 1) — WARNING: 1 run(s) NOT of the specimen's dimensions"
    assert row.count(cell, 0, row.index("mean of the beams")) == 2
    assert re.search(re.escape(cell) + r".{0,200}?" + re.escape(f"{err:+.1f}") + r"\s+" + re.escape(cell), row)
    # calibration: runs spent and the micro-parameters
    assert re.search(r"DEM runs spent on the calibration:\s*11\s*; on the seed-scatter \(uncertainty\) runs: 6", text)
    assert "sigma_t" in text and "rel. s.d." in text
    assert re.search(r"ft_split\s*MPa\s*2\.860\s*2\.870\s*0\.35", text)
    # provenance: package version, input hashes of a stage file, the config
    assert stageio.package_version() in text
    assert stageio.file_sha256(stages / "beam_seed1.h5") in text
    h = stageio.stage_attrs(stages / "beam_seed1.h5")["input_hashes"]
    assert next(iter(h.values())) in text
    assert "length_mm: 240" in text


def test_report_is_self_contained(stages, tmp_path):
    out = _build(stages, tmp_path / "r.html")
    raw = out.read_text(encoding="utf-8")
    doc = _parse(out)
    assert "script" not in doc.tags and "link" not in doc.tags and "iframe" not in doc.tags
    for tag, a in doc.attrs:
        for key in ("src", "href", "data", "srcset"):
            if key in a:
                v = a[key]
                assert v.startswith("data:") or v.startswith("#"), (tag, key, v[:60])
    assert "url(" not in raw and "@import" not in raw
    assert "http://" not in raw and "https://" not in raw


def test_report_absent_sections_say_not_run(stages, tmp_path):
    out = report.build_report(tmp_path / "r.html", audit=stages / "audit.h5", experiments_csv=EXPERIMENTS)
    text = " ".join(_parse(out).text)
    assert "not run (no calibration stage file given)" in text
    # no prediction, no G_F-softened prediction and no fit given: the three columns say so for each
    # beam; paper's DEM shown as reported
    assert text.count("not run") >= 1 + 3 * 3
    # L1: recomputed 14660*450/(105*105^2) = 5.699 -> paper's DEM 5.68 is -0.3 % (vs printed 5.70: -0.4 %)
    assert re.search(r"L1\s+105 × 105 × 450\s+14\.66\s+5\.70\s+5\.70\s+not run\s+—\s+not run\s+—\s+"
                     r"not run\s+—\s+5\.68\s+-0\.3\s+-0\.4", text)
    # L2: 6.11 against 6.041 -> +1.1 %, against the printed 7.12 -> -14.2 %
    assert re.search(r"6\.11\s+\+1\.1\s+-14\.2", text)


def test_specimen_matching_by_dimensions():
    sp = [dict(code="L1", width_mm=105, height_mm=105, span_mm=450),
          dict(code="L2", width_mm=100, height_mm=105, span_mm=450)]
    geo = dict(width_m=0.1, depth_m=0.105, span_m=0.45)
    assert report.specimen_for_run("run_seed3.h5", geo, sp) == "L2"
    assert report.specimen_for_run("run_seed3.h5", dict(geo, width_m=0.105), sp) == "L1"
    assert report.specimen_for_run("run_seed3.h5", dict(geo, width_m=0.06), sp) is None
    assert report.specimen_for_run("beam_L1_seed2.h5", geo, sp) == "L1"  # the name wins
    assert report.specimen_for_run("XL12.h5", dict(geo, width_m=0.06), sp) is None


def test_report_figures_lists_pngs_beside_stage_files():
    figs = report.report_figures(gradation=["r/g/fine.h5"], flexure=["r/f/u_seed1.h5"], predictions=["r/p/L1.h5"])
    assert [str(p) for p in figs] == ["r/g/fine.png", "r/f/u_seed1.load.png", "r/f/u_seed1.cracks.png",
                                      "r/p/L1.load.png", "r/p/L1.cracks.png"]


def test_bad_inputs_write_nothing(stages, tmp_path):
    out = tmp_path / "r.html"
    with pytest.raises(report.ReportError, match="nope.h5: report input not found"):
        _build(stages, out, flexure=[tmp_path / "nope.h5"])
    assert not out.exists()
    with pytest.raises(report.ReportError, match="'packing' stage file, expected a 'flexure'"):
        _build(stages, out, flexure=[stages / "pack_seed1.h5"])
    assert not out.exists()
    # an existing report survives a failed rebuild untouched
    out.write_text("old")
    with pytest.raises(report.ReportError):
        _build(stages, out, audit=stages / "beam_seed1.h5")
    assert out.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


_BENCH_HEAD = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def test_report_per_rule_time_table_from_benchmark_files(tmp_path):
    """The timings section sums Snakemake's benchmark files per rule (the folder name) and names the
    longest job (the file's stem); a file that is not a benchmark table is refused by name."""
    b = tmp_path / "benchmarks"
    rows = {("flexure", "uniform_1"): (12.5, 310.2), ("flexure", "graded_1"): (20.25, 402.0),
            ("calibration", "uniform"): (100.0, 512.7)}
    files = []
    for (rule, job), (s, rss) in rows.items():
        f = b / rule / f"{job}.tsv"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(_BENCH_HEAD + f"{s}\t0:00:{int(s):02d}\t{rss}\t1\t1\t1\t0\t0\t50\t{s}\n")
        files.append(f)
    got = report.read_benchmarks(files)
    assert [(g["rule"], g["job"], g["s"]) for g in got] == [(r, j, v[0]) for (r, j), v in rows.items()]
    html = report.build_report(tmp_path / "r.html", experiments_csv=EXPERIMENTS, benchmarks=files).read_text()
    sec = html[html.index('<section id="timings">'):]
    sec = sec[:sec.index("</section>")]
    cells = re.findall(r"<td>([^<]*)</td>", sec)
    assert cells[cells.index("flexure"):cells.index("flexure") + 5] == ["flexure", "2", "32.8", "20.2 (graded_1)", "402"]
    assert cells[cells.index("calibration"):cells.index("calibration") + 5] == ["calibration", "1", "100.0",
                                                                              "100.0 (uniform)", "513"]
    assert "3 jobs, 132.8 s" in sec
    bad = b / "flexure" / "broken.tsv"
    bad.write_text("s\tmax_rss\n")
    with pytest.raises(report.ReportError, match="broken.tsv: not a Snakemake benchmark table"):
        report.build_report(tmp_path / "r2.html", experiments_csv=EXPERIMENTS, benchmarks=[bad])
    assert not (tmp_path / "r2.html").exists()
