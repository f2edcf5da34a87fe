# Four-point (ASTM C78) flexural test of every packed beam, to failure.

FLEX = config.get("flexure", {})
MATERIAL = config.get("material", {})


def flexure_outputs():
    return expand(f"{RESULTS}/flexure/{{model}}_seed{{seed}}.{{ext}}", model=PACK["models"], seed=PACK["seeds"],
                  ext=["h5", "load.png", "cracks.png"])


rule flexure:
    input:
        packing=f"{RESULTS}/packing/{{model}}_seed{{seed}}.h5",
        code=code_inputs("run_flexure.py"),
    output:
        h5=f"{RESULTS}/flexure/{{model}}_seed{{seed}}.h5",
        load=report(f"{RESULTS}/flexure/{{model}}_seed{{seed}}.load.png", caption="../report/flexure_load.rst",
                    category="Flexure"),
        cracks=report(f"{RESULTS}/flexure/{{model}}_seed{{seed}}.cracks.png", caption="../report/flexure_cracks.rst",
                      category="Flexure"),
        vtk=directory(f"{RESULTS}/flexure/{{model}}_seed{{seed}}_vtk"),
    wildcard_constraints:
        model="uniform|graded",
        seed=r"\d+",
    params:
        flexure=FLEX,
        material=MATERIAL,
    threads: threads_of("flexure")
    resources:
        **resources_of("flexure"),
    benchmark:
        benchmark_of("flexure", 'model', 'seed'),
    log:
        f"{RESULTS}/logs/flexure_{{model}}_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_flexure.py"
