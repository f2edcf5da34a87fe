# Mix-design what-ifs (issue 8): one result folder per mix, results/mix~NAME/:
#   gradation/{fine,coarse,combined}.h5  <- the mix's sieve tables and aggregate proportions only
#   targets.h5                           <- the mix's (and the base mix's) proportions, the base material
#   params.h5                            <- targets + the packing model's calibration (scaled, no DEM run)
#   beam_seed{S}.h5 (+ .load/.cracks.png) <- params + the packing of seed S
# and results/mixes/sweep.{h5,csv,md,png} over all mixes.
#
# The mix table is read here, when the workflow is parsed, and each row reaches its jobs through
# `params:` (it is deliberately no input file): editing one row reruns exactly that mix's targets ->
# params -> beams and the sweep (Snakemake's params trigger), its gradation only when its sieve
# tables or aggregate contents change, and nothing of the other mixes.  Editing the base row reruns
# every mix's targets (they are anchored on it).
#
# Packing models (config mixes.model):
# * uniform: the seed's 10 mm spheres.  The packing does not depend on the mix: the beams reuse the
#   base specimen's packings (rule specimen_packing, shared with the prediction) and one calibration
#   (results/calibration/uniform.h5) serves every mix; a gradation change cannot change the beam.
# * graded: spheres from each mix's combined sieve curve above mixes.dmin_mm.  Mixes whose resolved
#   size distributions agree within dem.mix.whatif.GRADING_TOL_PP share a "grading" (results/grading~REP/,
#   REP the first such mix, the base mix first): its beam packings (per seed) and its calibration on
#   material specimens 3 x the top sphere size (ASTM C31/C192).  The base grading is calibrated by
#   the full search; every other grading by dem.calibration.transfer from the base grading's
#   parameters (3 DEM runs per correction), so a gradation what-if does not pay a full calibration.
#   A w/c change keeps the grading (the ACI 211.1 way moves a little sand only: < 0.1 point),
#   a new coarse aggregate gets its own.

from dem.mix import whatif as _whatif

MIXCFG = config.get("mixes", {})
MIX_TABLE = repo_path(MIXCFG["table"]) if MIXCFG.get("table") else None
MIXES = _whatif.read_mixes(MIX_TABLE, root=BASE) if MIX_TABLE else {}
MIX_BASE = MIXCFG.get("base", "base")
if MIXES and MIX_BASE not in MIXES:
    raise ValueError(f"{MIX_TABLE}: config mixes.base = {MIX_BASE!r} is not a mix of the table ({', '.join(MIXES)})")
MIX_SEEDS = MIXCFG.get("seeds", [1, 2])
MIX_MODEL = MIXCFG.get("model", "uniform")
MIX_DMIN = float(MIXCFG.get("dmin_mm", 4.75))
MIX_SCALE = float(MIXCFG.get("scale", 1.0))
# graded: which mixes share a grading is science (their sieve analyses and size distributions), so
# it is a stage, not computed while the DAG is built: checkpoint mix_gradings writes
# results/mixes/gradings.json ({mix: grading}) from the mixes' combined gradations, and the rules
# that need a mix's grading read it through the checkpoint (mix_grading()).
GRADINGS_JSON = f"{RESULTS}/mixes/gradings.json"
GRADE_RES = f"{RESULTS}/grading~{{grading}}"
MIX_SPECIMEN = MIXCFG.get("specimen") or (next(iter(SPECIMENS)) if SPECIMENS else None)
if MIXES and MIX_SPECIMEN not in SPECIMENS:
    raise ValueError(f"config mixes.specimen = {MIX_SPECIMEN!r} is not a specimen of {SPECIMENS_CSV} ({', '.join(SPECIMENS)})")
MIX_RES = f"{RESULTS}/mix~{{mix}}"


def mix_outputs():
    if not MIXES:
        return []
    return [f"{RESULTS}/mixes/sweep.{ext}" for ext in ("h5", "csv", "md", "png")]


def mix_beam_outputs():
    return [f"{RESULTS}/mix~{m}/beam_seed{s}.h5" for m in MIXES for s in MIX_SEEDS]


wildcard_constraints:
    mix="|".join(MIXES) if MIXES else "(?!)",
    grading="|".join(MIXES) if MIXES and MIX_MODEL == "graded" else "(?!)",  # a grading is named by a mix


def mix_grading(name):
    """The grading of mix ``name`` (graded model), from checkpoint mix_gradings' output."""
    import json

    with open(checkpoints.mix_gradings.get().output.json, encoding="utf-8") as fh:
        return json.load(fh)[name]


def mix_calibration(w):
    """The calibration a mix's parameters are scaled from."""
    if MIX_MODEL == "graded":
        return f"{RESULTS}/grading~{mix_grading(w.mix)}/calibration.h5"
    return f"{RESULTS}/calibration/{MIX_MODEL}.h5"


def mix_packing(w):
    """The packing of a mix's beam of seed ``w.seed``."""
    if MIX_MODEL == "graded":
        return f"{RESULTS}/grading~{mix_grading(w.mix)}/beam_seed{w.seed}.packing.h5"
    return f"{RESULTS}/beams/{MIX_SPECIMEN}/{MIX_MODEL}_seed{w.seed}.packing.h5"


rule mix_gradation:
    input:
        fine=lambda w: MIXES[w.mix].fine_sieve,
        coarse=lambda w: MIXES[w.mix].coarse_sieve,
        meta=lambda w: companion(MIXES[w.mix].fine_sieve) + companion(MIXES[w.mix].coarse_sieve),
        code=code_inputs("run_mix_gradation.py"),
    output:
        fine=f"{MIX_RES}/gradation/fine.h5",
        coarse=f"{MIX_RES}/gradation/coarse.h5",
        combined=f"{MIX_RES}/gradation/combined.h5",
        combined_png=f"{MIX_RES}/gradation/combined.png",
    params:
        fine_kg_m3=lambda w: MIXES[w.mix].fine_kg_m3,
        coarse_kg_m3=lambda w: MIXES[w.mix].coarse_kg_m3,
    threads: threads_of("mix_gradation")
    resources:
        **resources_of("mix_gradation"),
    benchmark:
        benchmark_of('mix_gradation', 'mix'),
    log:
        f"{RESULTS}/logs/mix~{{mix}}/gradation.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_mix_gradation.py"


checkpoint mix_gradings:
    """{mix: grading} of the graded model: mixes whose resolved size distributions agree within
    dem.mix.whatif.GRADING_TOL_PP share a grading (the base mix first)."""
    input:
        combined=expand(f"{RESULTS}/mix~{{mix}}/gradation/combined.h5", mix=list(MIXES)),
        code=code_inputs("run_mix_gradings.py"),
    output:
        json=GRADINGS_JSON,
    params:
        mixes=list(MIXES),
        base=MIX_BASE,
        dmin_mm=MIX_DMIN,
        scale=MIX_SCALE,
    threads: threads_of("mix_gradings")
    resources:
        **resources_of("mix_gradings"),
    benchmark:
        benchmark_of('mix_gradings'),
    log:
        f"{RESULTS}/logs/mix_gradings.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_mix_gradings.py"


rule mix_targets:
    input:
        material=repo_path(CAL["targets"]),
        code=code_inputs("run_mix_targets.py"),
    output:
        h5=f"{MIX_RES}/targets.h5",
    params:
        mix=lambda w: MIXES[w.mix].proportions(),
        base=lambda w: MIXES[MIX_BASE].proportions(),
        depth_mm=lambda w: float(SPECIMENS[MIX_SPECIMEN]["height_mm"]),
        anchor=MIXCFG.get("anchor", "base"),
        abrams_B=MIXCFG.get("abrams_B", 7.0),
    threads: threads_of("mix_targets")
    resources:
        **resources_of("mix_targets"),
    benchmark:
        benchmark_of('mix_targets', 'mix'),
    log:
        f"{RESULTS}/logs/mix~{{mix}}/targets.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_mix_targets.py"


rule mix_params:
    input:
        targets=f"{MIX_RES}/targets.h5",
        calibration=mix_calibration,
        code=code_inputs("run_mix_params.py"),
    output:
        h5=f"{MIX_RES}/params.h5",
    params:
        fc_ratio=MIXCFG.get("fc_ratio", "keep"),
    threads: threads_of("mix_params")
    resources:
        **resources_of("mix_params"),
    benchmark:
        benchmark_of('mix_params', 'mix'),
    log:
        f"{RESULTS}/logs/mix~{{mix}}/params.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_mix_params.py"


rule mix_beam:
    input:
        packing=mix_packing,
        material=f"{MIX_RES}/params.h5",
        code=code_inputs("run_flexure.py"),
    output:
        h5=f"{MIX_RES}/beam_seed{{seed}}.h5",
        load=f"{MIX_RES}/beam_seed{{seed}}.load.png",
        cracks=f"{MIX_RES}/beam_seed{{seed}}.cracks.png",
    wildcard_constraints:
        seed=r"\d+",
    params:
        flexure=lambda w: {**FLEX, "span_mm": float(SPECIMENS[MIX_SPECIMEN]["span_mm"])},
    threads: threads_of("mix_beam")
    resources:
        **resources_of("mix_beam"),
    benchmark:
        benchmark_of("mix_beam", 'mix', 'seed'),
    log:
        f"{RESULTS}/logs/mix~{{mix}}/beam_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_flexure.py"


rule grading_packing:
    input:
        gradation=f"{RESULTS}/mix~{{grading}}/gradation/combined.h5",
        code=code_inputs("run_packing.py"),
    output:
        h5=f"{GRADE_RES}/beam_seed{{seed}}.packing.h5",
    wildcard_constraints:
        seed=r"\d+",
    params:
        shape=specimen_shape(SPECIMENS[MIX_SPECIMEN]),
        sizes={"dmin_mm": MIX_DMIN, "scale": MIX_SCALE},
        solid_fraction=MIXCFG.get("solid_fraction"),
    threads: threads_of("grading_packing")
    resources:
        **resources_of("grading_packing"),
    benchmark:
        benchmark_of("grading_packing", 'grading', 'seed'),
    log:
        f"{RESULTS}/logs/grading~{{grading}}/packing_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_packing.py"


def _grading_source(w):
    """The base grading's calibration, which every other grading's is transferred from."""
    return [] if w.grading == MIX_BASE else [f"{RESULTS}/grading~{MIX_BASE}/calibration.h5"]


rule grading_calibration:
    input:
        targets=repo_path(CAL["targets"]),
        gradation=f"{RESULTS}/mix~{{grading}}/gradation/combined.h5",
        source=_grading_source,
        code=code_inputs("run_grading_calibration.py"),
    output:
        h5=f"{GRADE_RES}/calibration.h5",
    params:
        seeds=MIXCFG.get("calibration_seeds", [1]),
        sizes={"dmin_mm": MIX_DMIN, "scale": MIX_SCALE},
        tol=CAL["tol"],
        platens=CAL.get("platens", "fixed"),
        prism_mm=MIXCFG.get("prism_mm"),
        solid_fraction=MIXCFG.get("solid_fraction"),
        disc_mm=MIXCFG.get("disc_mm"),
    threads: threads_of("grading_calibration")
    # the mix beams of its grading wait for it
    priority: 20
    resources:
        **resources_of("grading_calibration"),
    benchmark:
        benchmark_of("grading_calibration", 'grading'),
    log:
        f"{RESULTS}/logs/grading~{{grading}}/calibration.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_grading_calibration.py"


rule mix_sweep:
    input:
        targets=expand(f"{RESULTS}/mix~{{mix}}/targets.h5", mix=list(MIXES)),
        params=expand(f"{RESULTS}/mix~{{mix}}/params.h5", mix=list(MIXES)),
        gradation=expand(f"{RESULTS}/mix~{{mix}}/gradation/{{g}}.h5", mix=list(MIXES), g=["fine", "coarse", "combined"]),
        beams=mix_beam_outputs(),
        gradings=[GRADINGS_JSON] if MIX_MODEL == "graded" else [],
        code=code_inputs("run_mix_sweep.py"),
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
        model=MIX_MODEL,
    threads: threads_of("mix_sweep")
    resources:
        **resources_of("mix_sweep"),
    benchmark:
        benchmark_of('mix_sweep'),
    log:
        f"{RESULTS}/logs/mix_sweep.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_mix_sweep.py"
