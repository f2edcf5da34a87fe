# Dense sphere packing of the beam, one per particle model and packing seed.

PACK = config["packing"]


def packing_outputs():
    return expand(f"{RESULTS}/packing/{{model}}_seed{{seed}}.h5", model=PACK["models"], seed=PACK["seeds"])


rule packing:
    input:
        gradation=lambda w: [f"{RESULTS}/gradation/combined.h5"] if w.model == "graded" else [],
        code=code_inputs("run_packing.py"),
    output:
        h5=f"{RESULTS}/packing/{{model}}_seed{{seed}}.h5",
    wildcard_constraints:
        model="uniform|graded",
        seed=r"\d+",
    params:
        shape={k: PACK[k] for k in ("length_mm", "width_mm", "depth_mm")},
        sizes=lambda w: {"radius_mm": PACK["radius_mm"]} if w.model == "uniform" else {"dmin_mm": PACK["dmin_mm"]},
        solid_fraction=PACK["solid_fraction"],
    threads: threads_of("packing")
    resources:
        **resources_of("packing"),
    benchmark:
        benchmark_of("packing", 'model', 'seed'),
    log:
        f"{RESULTS}/logs/packing_{{model}}_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_packing.py"
