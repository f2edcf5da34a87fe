# ASTM C136 sieve analysis of each aggregate, and the combined gradation of the mix.

AGGREGATES = list(config["aggregates"])


def gradation_outputs():
    out = expand(f"{RESULTS}/gradation/{{agg}}.{{ext}}", agg=AGGREGATES, ext=["h5", "png"])
    return out + [f"{RESULTS}/gradation/combined.h5", f"{RESULTS}/gradation/combined.png"]


rule gradation:
    input:
        csv=lambda w: repo_path(config["aggregates"][w.agg]),
        meta=lambda w: companion(config["aggregates"][w.agg]),
        code=code_inputs("run_gradation.py"),
    output:
        h5=f"{RESULTS}/gradation/{{agg}}.h5",
        png=report(f"{RESULTS}/gradation/{{agg}}.png", caption="../report/gradation.rst", category="Gradation"),
    wildcard_constraints:
        agg="|".join(AGGREGATES),
    threads: threads_of("gradation")
    resources:
        **resources_of("gradation"),
    benchmark:
        benchmark_of('gradation', 'agg'),
    log:
        f"{RESULTS}/logs/gradation_{{agg}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_gradation.py"


rule gradation_combined:
    input:
        h5=expand(f"{RESULTS}/gradation/{{agg}}.h5", agg=AGGREGATES),
        code=code_inputs("run_gradation_combined.py"),
    output:
        h5=f"{RESULTS}/gradation/combined.h5",
        png=report(f"{RESULTS}/gradation/combined.png", caption="../report/gradation.rst", category="Gradation"),
    params:
        masses_kg_m3=[config["mix"][f"{a}_kg_m3"] for a in AGGREGATES],
    threads: threads_of("gradation_combined")
    resources:
        **resources_of("gradation_combined"),
    benchmark:
        benchmark_of('gradation_combined'),
    log:
        f"{RESULTS}/logs/gradation_combined.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_gradation_combined.py"
