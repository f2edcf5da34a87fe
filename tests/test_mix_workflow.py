"""Mix what-ifs in the workflow (issue 8), driven through Snakemake's Python API (snakemake.api).

One real run of the mix rules on the smoke scenario's tiny beam (its 2 mixes and a coarser sand, 1 packing seed, a
one-seed calibration) with the uniform sphere model, then one mix's water content is changed in its
mix table and a dry run of the same API says which jobs would run: exactly that mix's targets,
parameters and beam, and the sweep; no gradation, no packing, no calibration, nothing of the other
mixes.  The same with the graded packing model (the smoke scenario's): one packing and one
calibration per grading, the what-if grading's calibration transferred (fewer DEM runs), a w/c change
reusing them, a change of one mix's aggregate rerunning that grading's packing and calibration only.
"""
import csv
import io
from pathlib import Path

import pytest
import yaml
from _repo_lock import repo_code_lock

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / ".test" / "config" / "config.yaml"
SWEEP = "results/mixes/sweep.csv"


GRADINGS = "results/mixes/gradings.json"


def _api(workdir: Path, configfile: Path, targets, dryrun: bool) -> list[str]:
    """Run (or dry-run) the workflow for ``targets``; return the output files of the jobs that ran
    (would run), relative to ``workdir``."""
    from snakemake.api import SnakemakeApi
    from snakemake.settings.types import (ConfigSettings, DAGSettings, OutputSettings, Quietness,
                                          ResourceSettings)

    updated: list[str] = []
    with repo_code_lock(), SnakemakeApi(OutputSettings(quiet={Quietness.PROGRESS, Quietness.RULES}, show_failed_logs=True)) as api:
        wf = api.workflow(resource_settings=ResourceSettings(cores=2),
                          config_settings=ConfigSettings(configfiles=[configfile]),
                          snakefile=REPO / "Snakefile", workdir=workdir)
        dag = wf.dag(DAGSettings(targets=frozenset(targets)))
        dag.execute_workflow(executor="dryrun" if dryrun else "local", updated_files=updated)
    return sorted({str(f) for f in updated})


def _set_field(table: Path, mix: str, field: str, value: str) -> None:
    rows = list(csv.DictReader(io.StringIO(table.read_text())))
    assert any(r["name"] == mix for r in rows)
    for r in rows:
        if r["name"] == mix:
            r[field] = value
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    table.write_text(buf.getvalue())


def _set_water(table: Path, mix: str, water: float) -> None:
    _set_field(table, mix, "water_kg_m3", f"{water:g}")


def _run_smoke_mixes(wd: Path, extra_row: str, mixes: dict, calibration: dict | None = None):
    """The smoke scenario's mix table plus ``extra_row``, its config with ``mixes`` (and
    ``calibration``) overridden, run once through the API: returns (workdir, config, table)."""
    table = wd / "mixes.csv"
    table.write_text((REPO / ".test" / "data" / "mixes.csv").read_text().rstrip("\n") + "\n" + extra_row + "\n")
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["mixes"] = {**cfg.get("mixes", {}), "table": str(table), **mixes}
    if calibration:
        cfg["calibration"] = {**cfg.get("calibration", {}), **calibration}
    cfile = wd / "config.yaml"
    cfile.write_text(yaml.safe_dump(cfg))
    ran = _api(wd, cfile, [SWEEP], dryrun=False)
    assert SWEEP in ran
    return wd, cfile, table


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """The smoke scenario's mix rules run once (real DEM beams) with the uniform sphere model, a
    gradation what-if (the coarser sand) added; returns (workdir, config, table)."""
    return _run_smoke_mixes(tmp_path_factory.mktemp("mixwf"),
                            "coarse_sand,396,181,744,1707,data/aggregates/fine_coarse_sand.csv,data/aggregates/coarse.csv,,",
                            {"seeds": [1], "model": "uniform"},
                            {"seeds": [1]})  # no scatter runs: keep it short


@pytest.mark.slow
def test_mix_rules_run_and_the_sweep_follows_the_stress_scaling(warm):
    from dem.mix import whatif

    wd, _, _ = warm
    rows = {r["mix"]: r for r in whatif.read_sweep(wd / "results" / "mixes" / "sweep.h5")["rows"]}
    assert set(rows) == {"base", "wc040", "coarse_sand"}
    for r in rows.values():
        assert r["n_valid"] == r["n"] == 1, r  # every beam broke by a flexural crack
        assert not r["volume_ok"]  # the seed's proportions fill 1.23 m3: flagged, not refused
    # fib MC2010 eq. 5.1-3a by hand: Abrams with B = 7 calibrated on 25.13 MPa at w/c 181/396 gives
    # 28.0817 MPa at w/c 0.40; ft ratio ((28.0817 - 8)/(25.13 - 8))**(2/3) = 1.11180
    assert rows["wc040"]["ft_ratio"] == pytest.approx(1.11180, abs=2e-4)
    # the CPM model's stresses all scale with young*eps0 (rate scaled with the material): the lower
    # w/c beam's strength follows ft,split to within a few per cent (measured: +0.25 %)
    ratio = rows["wc040"]["R_mean_MPa"] / rows["base"]["R_mean_MPa"]
    assert ratio == pytest.approx(1.11180, rel=0.03)
    # the uniform sphere model does not see the sand: same packing, same parameters, same beam
    assert rows["coarse_sand"]["fm_fine"] == pytest.approx(2.92, abs=1e-9)
    assert rows["coarse_sand"]["fm_combined"] > rows["base"]["fm_combined"]
    assert rows["coarse_sand"]["R_mean_MPa"] == rows["base"]["R_mean_MPa"]
    for name in ("sweep.md", "sweep.png"):
        assert (wd / "results" / "mixes" / name).stat().st_size > 500


@pytest.mark.slow
def test_changing_one_mix_wc_reruns_exactly_that_mix(warm):
    wd, cfile, table = warm
    # warm: nothing to do.  (In a checkout that others edit while this runs, a package module's newer
    # mtime makes its stages due too: that set is measured here and taken out below.)
    before = set(_api(wd, cfile, [SWEEP], dryrun=True))
    original = table.read_text()
    try:
        _set_water(table, "wc040", 190.0)  # w/c 0.40 -> 0.42, nothing else
        todo = _api(wd, cfile, [SWEEP], dryrun=True)
    finally:
        table.write_text(original)
    must = ["results/mix~wc040/targets.h5", "results/mix~wc040/params.h5", "results/mix~wc040/beam_seed1.h5",
            "results/mixes/sweep.h5", "results/mixes/sweep.csv", "results/mixes/sweep.png"]
    for f in must:
        assert f in todo, (f, todo)
    new = [f for f in todo if f not in before]
    assert "results/mix~wc040/targets.h5" in new
    for f in new:
        assert f.startswith("results/mix~wc040/") or f.startswith("results/mixes/"), (f, todo)
        assert "/gradation/" not in f and "packing" not in f, (f, todo)
    # the other mixes and the shared stages stay as they are
    assert not [f for f in new if f.startswith(("results/mix~base/", "results/mix~coarse_sand/", "results/beams/",
                                                "results/calibration/", "results/gradation/"))]
    # and with the table back as it was, nothing of the what-if is left to do
    assert set(_api(wd, cfile, [SWEEP], dryrun=True)) <= before


# ------------------------------------------------------------------------------ graded packing model
@pytest.fixture(scope="module")
def warm_graded(tmp_path_factory):
    """The smoke scenario's mixes and a 19 mm coarse aggregate with the smoke scenario's graded
    packing model (spheres from each mix's combined sieve curve above 9.5 mm, x0.6 to suit the 60 mm
    beam), run once: returns (workdir, config, table)."""
    cfg = yaml.safe_load(SMOKE.read_text())
    assert cfg["mixes"]["model"] == "graded" and cfg["mixes"]["scale"] == 0.6
    return _run_smoke_mixes(tmp_path_factory.mktemp("mixwf_graded"),
                            "coarse19,396,181,744,1707,data/aggregates/fine.csv,data/aggregates/coarse_no67.csv,,",
                            {"seeds": [1]})


@pytest.mark.slow
def test_graded_model_a_packing_and_calibration_per_grading(warm_graded):
    from dem import calibration
    from dem.mix import whatif
    from dem.geometry.packing import read_packing

    wd, _, _ = warm_graded
    res = wd / "results"
    rows = {r["mix"]: r for r in whatif.read_sweep(res / "mixes" / "sweep.h5")["rows"]}
    assert {r["grading"] for r in rows.values()} == {"base", "coarse19"}
    assert rows["wc040"]["grading"] == "base"  # a w/c change keeps the base packing
    base_cal = calibration.read_calibration(res / "grading~base" / "calibration.h5")
    c19 = calibration.read_calibration(res / "grading~coarse19" / "calibration.h5")
    assert base_cal["mode"] == "search" and c19["mode"] == "transfer"
    assert c19["runs"] < base_cal["runs"]  # the what-if grading does not pay a full calibration
    for k in ("E", "ft_split"):  # the transfer meets the elastic and tensile targets (smoke tol 5 %)
        assert abs(c19["rel_error"][k]) <= 0.05, (k, c19["rel_error"])
    # the 19 mm aggregate's packing has smaller spheres: top size 25 mm x 0.6 against 37.5 mm x 0.6
    pb = read_packing(res / "grading~base" / "beam_seed1.packing.h5")
    p19 = read_packing(res / "grading~coarse19" / "beam_seed1.packing.h5")
    assert 2 * p19.radii.max() <= 0.6 * 0.025 + 1e-9 < 2 * pb.radii.max() <= 0.6 * 0.0375 + 1e-9
    assert len(p19.radii) > len(pb.radii)
    # and the beams differ (different packings), the base-grading beams follow the stress scaling
    assert rows["coarse19"]["R_mean_MPa"] != rows["base"]["R_mean_MPa"]


@pytest.mark.slow
def test_graded_model_reruns_only_what_a_change_affects(warm_graded):
    wd, cfile, table = warm_graded
    before = set(_api(wd, cfile, [SWEEP], dryrun=True))
    original = table.read_text()

    def changed():
        # the gradings are a checkpoint: what lies below it is known once it has run, so run the
        # stages up to it (cheap: sieve analyses and the grouping), then dry-run the sweep
        ran = _api(wd, cfile, [GRADINGS], dryrun=False)
        return [f for f in ran + _api(wd, cfile, [SWEEP], dryrun=True) if f not in before]

    try:
        _set_water(table, "wc040", 190.0)  # w/c only: the grading's packing and calibration are reused
        wc = changed()
        table.write_text(original)
        _set_field(table, "coarse19", "coarse_kg_m3", "1650")  # the 19 mm grading's proportions
        gr = changed()
    finally:
        table.write_text(original)
    assert "results/mix~wc040/beam_seed1.h5" in wc
    assert not [f for f in wc if "grading~" in f or not f.startswith(("results/mix~wc040/", "results/mixes/"))], wc
    for f in ("results/mix~coarse19/gradation/combined.h5", "results/grading~coarse19/beam_seed1.packing.h5",
              "results/grading~coarse19/calibration.h5", "results/mix~coarse19/beam_seed1.h5"):
        assert f in gr, (f, gr)
    assert not [f for f in gr if f.startswith(("results/grading~base/", "results/mix~base/", "results/mix~wc040/"))], gr


# ---------------------------------------------------------------------------------- cluster profiles
PROFILES = REPO / "workflow" / "profiles"
PLUGINS = {"slurm": ["snakemake_executor_plugin_slurm"],
           "kubernetes": ["snakemake_executor_plugin_kubernetes", "snakemake_storage_plugin_fs"]}


def _value(resource):
    """A rule's resource as a plain value (Snakemake wraps it in a Resource object)."""
    return getattr(resource, "value", resource)


def _rules():
    """The workflow's rules (smoke config), parsed through the API without building a DAG."""
    from snakemake.api import SnakemakeApi
    from snakemake.settings.types import ConfigSettings, OutputSettings, Quietness, ResourceSettings

    out = {}
    import tempfile

    with tempfile.TemporaryDirectory() as wd:
        with SnakemakeApi(OutputSettings(quiet={Quietness.ALL})) as api:
            wf = api.workflow(resource_settings=ResourceSettings(cores=2),
                              config_settings=ConfigSettings(configfiles=[SMOKE]),
                              snakefile=REPO / "Snakefile", workdir=Path(wd))
            for r in wf._workflow.rules:
                files = [str(f) for f in r.input if isinstance(f, str)]
                out[r.name] = dict(dem=any(f.endswith(("dem/model/simulation.py", "dem/geometry/packing.py")) for f in files),
                                   solver=any(f.endswith("dem/model/simulation.py") for f in files),
                                   mem_mb=_value(r.resources.get("mem_mb")), runtime=_value(r.resources.get("runtime")),
                                   cores=_value(r.resources.get("_cores")),
                                   benchmark=str(r.benchmark) if r.benchmark is not None else None)
    return out


@pytest.fixture(scope="module")
def rules():
    return _rules()


RESOURCES = REPO / "workflow" / "resources.yaml"
DEM_RULES = {"flexure", "calibration", "prediction", "fitted_flexure", "mix_beam", "packing", "specimen_packing",
             "grading_packing", "grading_calibration"}


def _resource_problems(rules, table):
    """What is wrong with the rules' declared resources against the one table: every rule (but
    the target 'all') threads >= 1, mem_mb >= 500 and runtime >= 5 minutes, equal to its row of
    ``table``; every rule a benchmark file results/benchmarks/{rule}/...tsv."""
    out = []
    for name, r in sorted(rules.items()):
        if name == "all":
            continue
        row = table.get(name) or {}
        for key, got, least in (("threads", r["cores"], 1), ("mem_mb", r["mem_mb"], 500), ("runtime", r["runtime"], 5)):
            want = row.get(key)
            if not isinstance(want, int) or want < least:
                out.append(f"{name}: {key} not declared in the table (>= {least})")
            elif got != want:
                out.append(f"{name}: {key} {got} != the table's {want}")
        if not (r["benchmark"] or "").startswith(f"results/benchmarks/{name}/"):
            out.append(f"{name}: no benchmark file ({r['benchmark']})")
    out += [f"{n}: the table names no rule" for n in sorted(set(table) - set(rules))]
    return out


def test_every_rule_reads_its_threads_and_resources_from_the_one_table(rules):
    table = yaml.safe_load(RESOURCES.read_text())
    assert DEM_RULES <= {n for n, r in rules.items() if r["dem"]}
    assert _resource_problems(rules, table) == []
    # and the check fails on a DEM rule with no declared memory, or a table that disagrees with a rule
    no_mem = {**table, "flexure": {k: v for k, v in table["flexure"].items() if k != "mem_mb"}}
    assert _resource_problems(rules, no_mem) == ["flexure: mem_mb not declared in the table (>= 500)"]
    t = table["mix_beam"]["threads"]
    other = {**table, "mix_beam": {**table["mix_beam"], "threads": t + 1}}
    assert _resource_problems(rules, other) == [f"mix_beam: threads {t} != the table's {t + 1}"]
    no_bench = {**rules, "flexure": {**rules["flexure"], "benchmark": None}}
    assert _resource_problems(no_bench, table) == ["flexure: no benchmark file (None)"]


def test_only_light_stages_run_on_the_submitting_host():
    """``local: true`` rows (Snakemake localrules under a cluster executor): table and report stages,
    never a DEM solve, a packing, the diagnosis or a prediction."""
    table = yaml.safe_load(RESOURCES.read_text())
    local = {n for n, row in table.items() if row.get("local")}
    assert {"gradation", "gradation_combined", "audit", "mix_gradings", "report", "diagnosis_summary"} <= local
    assert not local & (DEM_RULES | {"diagnosis", "predict", "beam_fit"})
    assert all(table[n]["threads"] == 1 for n in local)


@pytest.mark.parametrize("profile", ["slurm", "kubernetes"])
def test_profiles_do_not_declare_resources_again(profile):
    cfg = yaml.safe_load((PROFILES / profile / "config.yaml").read_text())
    assert cfg["executor"] == profile
    assert not {"set-threads", "set-resources", "default-resources"} & set(cfg), sorted(cfg)


def test_mix_beam_rule_declares_its_resources(rules):
    r = rules["mix_beam"]
    assert r["solver"] and r["cores"] == 1 and r["mem_mb"] == 2000  # one thread a solve (workflow/resources.yaml)


def test_slurm_profile_is_valid_snakemake_options(tmp_path):
    """The profile's options (all Snakemake core options) are accepted, with the executor replaced
    by the dry-run one, so that no plugin is needed."""
    import shutil
    import subprocess
    import sys

    exe = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    proc = subprocess.run(exe.split() + ["-s", str(REPO / "Snakefile"), "-d", str(tmp_path), "--configfile", str(SMOKE),
                                         "--profile", str(PROFILES / "slurm"), "--executor", "dryrun", "-n"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "mix_beam" in proc.stdout and "calibration" in proc.stdout


@pytest.mark.parametrize("profile", ["slurm", "kubernetes"])
def test_profile_dry_run_with_its_executor(profile, tmp_path):
    import importlib.util
    import shutil
    import subprocess
    import sys

    missing = [m for m in PLUGINS[profile] if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed (pip install {' '.join(m.replace('_', '-') for m in missing)})")
    exe = f"{sys.executable} -m snakemake"  # this interpreter's, with its plugins
    extra = []
    if profile == "kubernetes":
        # pods share no file system: every input is read from the default storage.  The profile's
        # S3 needs a bucket and credentials; here the same storage layer with the fs provider, the
        # inputs (the tree's data, code and the smoke scenario) put where it looks for them
        store = tmp_path / "store"
        for sub in ("data", ".test", "dem", "gradation", "stageio", "workflow"):
            shutil.copytree(REPO / sub, store / str(REPO).lstrip("/") / sub,
                            ignore=shutil.ignore_patterns("__pycache__", "results", ".snakemake"))
        extra = ["--default-storage-provider", "fs", "--default-storage-prefix", str(store)]
    proc = subprocess.run(exe.split() + ["-s", str(REPO / "Snakefile"), "-d", str(tmp_path), "--configfile", str(SMOKE),
                                         "--profile", str(PROFILES / profile), "-n", *extra],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "mix_beam" in proc.stdout


# ---------------------------------------------------------------------------------- the report
@pytest.mark.slow
def test_report_embeds_the_mix_sweep(warm, tmp_path):
    from dem import report

    wd, _, _ = warm
    out = report.build_report(tmp_path / "r.html", mix_sweep=wd / "results" / "mixes" / "sweep.h5",
                              experiments_csv=REPO / "data" / "seed" / "flexure_tests.csv")
    html = out.read_text()
    sec = html[html.index('<section id="mixes">'):]
    sec = sec[:sec.index("</section>")]
    assert "data:image/png;base64," in sec and "wc040" in sec and "coarse_sand" in sec and "(flagged)" in sec


def test_report_without_mixes_says_so(tmp_path):
    from dem import report

    html = report.build_report(tmp_path / "r.html", experiments_csv=REPO / "data" / "seed" / "flexure_tests.csv").read_text()
    assert "No mix what-ifs in this run" in html
    with pytest.raises(report.ReportError, match="not found"):
        report.build_report(tmp_path / "r2.html", mix_sweep=tmp_path / "nope.h5")
    assert not (tmp_path / "r2.html").exists()


def test_bad_mix_table_stops_the_workflow_naming_file_line_column(tmp_path):
    import shutil
    import subprocess
    import sys

    table = tmp_path / "mixes.csv"
    table.write_text((REPO / ".test" / "data" / "mixes.csv").read_text().replace("452.5", "4525"))
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["mixes"] = {**cfg.get("mixes", {}), "table": str(table)}
    cfile = tmp_path / "config.yaml"
    cfile.write_text(yaml.safe_dump(cfg))
    exe = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    proc = subprocess.run(exe.split() + ["-s", str(REPO / "Snakefile"), "-d", str(tmp_path), "--configfile", str(cfile),
                                         "--cores", "1"], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert f"{table}: line 3 (mix 'wc040'): column 'cement_kg_m3': 4525 outside" in out
    assert not (tmp_path / "results").exists()
