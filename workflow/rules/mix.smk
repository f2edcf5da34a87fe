# Mix-design what-ifs (issue 8): one result folder per mix, results/mix~NAME/:
#   gradation/{fine,coarse,combined}.h5  <- the mix's sieve tables and aggregate proportions only
#   targets.h5                           <- the mix's (and the base mix's) proportions, the base material
#   params.h5                            <- targets + the packing model's calibration (scaled, no DEM run)
#   beam_seed{S}.h5 (+ .load/.cracks.png) <- params + the base specimen's packing of seed S
# and results/mixes/sweep.{h5,csv,md,png} over all mixes.
#
# The mix table is read here, when the workflow is parsed, and each row reaches its jobs through
# `params:` (it is deliberately no input file): editing one row reruns exactly that mix's targets ->
# params -> beams and the sweep (Snakemake's params trigger), its gradation only when its sieve
# tables or aggregate contents change, and nothing of the other mixes.  Editing the base row reruns
# every mix's targets (they are anchored on it).
#
# Packing model: `uniform` (the seed's 10 mm spheres).  Its packing does not depend on the mix, so the
# beams reuse the base specimen's packings (rule specimen_packing, shared with the prediction) and one
# calibration (results/calibration/uniform.h5) serves every mix.  A graded model would need a packing
# and a calibration per distinct gradation; it is not offered here (see dem/whatif.py).

from dem import whatif as _whatif

MIXCFG = config.get("mixes", {})
MIX_TABLE = repo_path(MIXCFG["table"]) if MIXCFG.get("table") else None
MIXES = _whatif.read_mixes(MIX_TABLE, root=BASE) if MIX_TABLE else {}
MIX_BASE = MIXCFG.get("base", "base")
if MIXES and MIX_BASE not in MIXES:
    raise ValueError(f"{MIX_TABLE}: config mixes.base = {MIX_BASE!r} is not a mix of the table ({', '.join(MIXES)})")
MIX_SEEDS = MIXCFG.get("seeds", [1, 2])
MIX_MODEL = MIXCFG.get("model", "uniform")
MIX_SPECIMEN = MIXCFG.get("specimen") or (next(iter(SPECIMENS)) if SPECIMENS else None)
if MIXES and MIX_SPECIMEN not in SPECIMENS:
    raise ValueError(f"config mixes.specimen = {MIX_SPECIMEN!r} is not a specimen of {SPECIMENS_CSV} ({', '.join(SPECIMENS)})")
MIX_RES = f"{RESULTS}/mix~{{mix}}"
DEM_CODE = package_code("dem", ["flexure.py", "flexure_analysis.py", "cylinder.py", "solver.py", "cpm.py",
                                "boundary.py", "plots.py"]) + package_code("stageio")


def mix_outputs():
    if not MIXES:
        return []
    return [f"{RESULTS}/mixes/sweep.{ext}" for ext in ("h5", "csv", "md", "png")]


def mix_beam_outputs():
    return [f"{RESULTS}/mix~{m}/beam_seed{s}.h5" for m in MIXES for s in MIX_SEEDS]


wildcard_constraints:
    mix="|".join(MIXES) if MIXES else "(?!)",


rule mix_gradation:
    input:
        fine=lambda w: MIXES[w.mix].fine_sieve,
        coarse=lambda w: MIXES[w.mix].coarse_sieve,
        meta=lambda w: companion(MIXES[w.mix].fine_sieve) + companion(MIXES[w.mix].coarse_sieve),
        code=package_code("gradation") + package_code("stageio"),
    output:
        fine=f"{MIX_RES}/gradation/fine.h5",
        coarse=f"{MIX_RES}/gradation/coarse.h5",
        combined=f"{MIX_RES}/gradation/combined.h5",
        combined_png=f"{MIX_RES}/gradation/combined.png",
    params:
        fine_kg_m3=lambda w: MIXES[w.mix].fine_kg_m3,
        coarse_kg_m3=lambda w: MIXES[w.mix].coarse_kg_m3,
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    log:
        f"{RESULTS}/logs/mix~{{mix}}/gradation.log",
    script:
        "../scripts/run_mix_gradation.py"


rule mix_targets:
    input:
        material=repo_path(CAL["targets"]),
        code=package_code("dem", ["whatif.py", "mixdesign.py", "calibration.py"]) + package_code("stageio"),
    output:
        h5=f"{MIX_RES}/targets.h5",
    params:
        mix=lambda w: MIXES[w.mix].proportions(),
        base=lambda w: MIXES[MIX_BASE].proportions(),
        depth_mm=lambda w: float(SPECIMENS[MIX_SPECIMEN]["height_mm"]),
        anchor=MIXCFG.get("anchor", "base"),
        abrams_B=MIXCFG.get("abrams_B", 7.0),
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    log:
        f"{RESULTS}/logs/mix~{{mix}}/targets.log",
    script:
        "../scripts/run_mix_targets.py"


rule mix_params:
    input:
        targets=f"{MIX_RES}/targets.h5",
        calibration=f"{RESULTS}/calibration/{MIX_MODEL}.h5",
        code=package_code("dem", ["whatif.py", "calibration.py", "cpm.py"]) + package_code("stageio"),
    output:
        h5=f"{MIX_RES}/params.h5",
    params:
        fc_ratio=MIXCFG.get("fc_ratio", "keep"),
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    log:
        f"{RESULTS}/logs/mix~{{mix}}/params.log",
    script:
        "../scripts/run_mix_params.py"


rule mix_beam:
    input:
        packing=lambda w: f"{RESULTS}/beams/{MIX_SPECIMEN}/{MIX_MODEL}_seed{w.seed}.packing.h5",
        params=f"{MIX_RES}/params.h5",
        code=DEM_CODE,
    output:
        h5=f"{MIX_RES}/beam_seed{{seed}}.h5",
        load=f"{MIX_RES}/beam_seed{{seed}}.load.png",
        cracks=f"{MIX_RES}/beam_seed{{seed}}.cracks.png",
    wildcard_constraints:
        seed=r"\d+",
    params:
        flexure=lambda w: {**FLEX, "span_mm": float(SPECIMENS[MIX_SPECIMEN]["span_mm"])},
    threads: 2
    resources:
        mem_mb=2000,
        runtime=30,
    log:
        f"{RESULTS}/logs/mix~{{mix}}/beam_seed{{seed}}.log",
    script:
        "../scripts/run_mix_beam.py"


rule mix_sweep:
    input:
        targets=expand(f"{RESULTS}/mix~{{mix}}/targets.h5", mix=list(MIXES)),
        params=expand(f"{RESULTS}/mix~{{mix}}/params.h5", mix=list(MIXES)),
        gradation=expand(f"{RESULTS}/mix~{{mix}}/gradation/{{g}}.h5", mix=list(MIXES), g=["fine", "coarse", "combined"]),
        beams=mix_beam_outputs(),
        code=package_code("dem", ["whatif.py", "flexure.py"]) + package_code("stageio"),
    output:
        h5=f"{RESULTS}/mixes/sweep.h5",
        csv=f"{RESULTS}/mixes/sweep.csv",
        md=f"{RESULTS}/mixes/sweep.md",
        png=report(f"{RESULTS}/mixes/sweep.png", caption="../report/mix_sweep.rst", category="Mix what-ifs"),
    params:
        mixes=list(MIXES),
        base=MIX_BASE,
        seeds=MIX_SEEDS,
        results=RESULTS,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    log:
        f"{RESULTS}/logs/mix_sweep.log",
    script:
        "../scripts/run_mix_sweep.py"
