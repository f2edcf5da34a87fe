# Calibration of the CPM micro-parameters on virtual material tests (E, nu, fc, ft,split), and the
# honest prediction: beams of the experimental specimens' own dimensions, several packing seeds,
# simulated with the calibrated parameters (nothing here is fitted on the beams).

import csv as _csv

CAL = config["calibration"]
PRED = config["prediction"]
SPECIMENS_CSV = repo_path(PRED["specimens"])


def _specimens():
    with open(SPECIMENS_CSV) as fh:
        return {r["code"]: r for r in _csv.DictReader(fh)}


SPECIMENS = _specimens()


def specimen_shape(row):
    """A specimen table row's beam as a packing shape (mm): its length, width and height (the depth)."""
    return {"length_mm": float(row["length_mm"]), "width_mm": float(row["width_mm"]),
            "depth_mm": float(row["height_mm"])}


def calibration_outputs():
    return expand(f"{RESULTS}/calibration/{{model}}.h5", model=PRED["models"])


def prediction_outputs():
    return expand(f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.h5", code=list(SPECIMENS),
                  model=PRED["models"], seed=PRED["seeds"])


rule calibration:
    input:
        targets=repo_path(CAL["targets"]),
        code=code_inputs("run_calibration.py"),
    output:
        h5=f"{RESULTS}/calibration/{{model}}.h5",
    wildcard_constraints:
        model="uniform",
    params:
        seeds=CAL["seeds"],
        radius_mm=PACK["radius_mm"],
        prism_mm=CAL.get("prism_mm"),
        disc_mm=CAL.get("disc_mm"),
        tol=CAL["tol"],
        platens=CAL.get("platens", "fixed"),
    threads: threads_of("calibration")
    # every prediction, fitted beam and the Hoover prediction wait for it: first on the critical path
    priority: 30
    resources:
        **resources_of("calibration"),
    benchmark:
        benchmark_of("calibration", 'model'),
    log:
        f"{RESULTS}/logs/calibration_{{model}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_calibration.py"


rule specimen_packing:
    input:
        specimens=SPECIMENS_CSV,
        code=code_inputs("run_packing.py"),
    output:
        h5=f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.packing.h5",
    wildcard_constraints:
        model="uniform",
        seed=r"\d+",
    params:
        shape=lambda w: specimen_shape(SPECIMENS[w.code]),
        sizes={"radius_mm": PACK["radius_mm"]},
        solid_fraction=None,
    threads: threads_of("specimen_packing")
    resources:
        **resources_of("specimen_packing"),
    benchmark:
        benchmark_of("specimen_packing", 'code', 'model', 'seed'),
    log:
        f"{RESULTS}/logs/specimen_packing_{{code}}_{{model}}_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_packing.py"


rule prediction:
    input:
        packing=f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.packing.h5",
        material=f"{RESULTS}/calibration/{{model}}.h5",
        code=code_inputs("run_flexure.py"),
    output:
        h5=f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.h5",
        load=f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.load.png",
        cracks=f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.cracks.png",
    wildcard_constraints:
        model="uniform",
        seed=r"\d+",
    params:
        flexure=lambda w: {**FLEX, "span_mm": float(SPECIMENS[w.code]["span_mm"])},
    threads: threads_of("prediction")
    resources:
        **resources_of("prediction"),
    benchmark:
        benchmark_of("prediction", 'code', 'model', 'seed'),
    log:
        f"{RESULTS}/logs/prediction_{{code}}_{{model}}_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_flexure.py"


# ---- the honest prediction with the softening calibrated to G_F (fib MC2010's 73 fcm^0.18 of the
# calibration's fc, or prediction.GF_N_per_m): the calibration's rel_ductility replaced by the one
# that makes the virtual work-of-fracture test dissipate that G_F at the packing's sphere size,
# then the same specimen beams (nothing of the beams is used: still a prediction)

def softened_outputs():
    if not PRED.get("softening_calibrated", True):
        return []
    return expand(f"{RESULTS}/beams/{{code}}/{{model}}_gf_seed{{seed}}.h5", code=list(SPECIMENS),
                  model=PRED["models"], seed=PRED["seeds"])


rule softening_calibration:
    input:
        calibration=f"{RESULTS}/calibration/{{model}}.h5",
        code=code_inputs("run_softening.py"),
    output:
        h5=f"{RESULTS}/calibration/{{model}}_gf.h5",
    wildcard_constraints:
        model="uniform",
    params:
        d_mm=2.0 * PACK["radius_mm"],
        GF_N_per_m=PRED.get("GF_N_per_m"),
    threads: threads_of("softening_calibration")
    priority: 25
    resources:
        **resources_of("softening_calibration"),
    benchmark:
        benchmark_of("softening_calibration", 'model'),
    log:
        f"{RESULTS}/logs/softening_calibration_{{model}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_softening.py"


rule softened_prediction:
    input:
        packing=f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.packing.h5",
        material=f"{RESULTS}/calibration/{{model}}_gf.h5",
        code=code_inputs("run_flexure.py"),
    output:
        h5=f"{RESULTS}/beams/{{code}}/{{model}}_gf_seed{{seed}}.h5",
        load=f"{RESULTS}/beams/{{code}}/{{model}}_gf_seed{{seed}}.load.png",
        cracks=f"{RESULTS}/beams/{{code}}/{{model}}_gf_seed{{seed}}.cracks.png",
    wildcard_constraints:
        model="uniform",
        seed=r"\d+",
    params:
        flexure=lambda w: {**FLEX, "span_mm": float(SPECIMENS[w.code]["span_mm"])},
    threads: threads_of("softened_prediction")
    resources:
        **resources_of("softened_prediction"),
    benchmark:
        benchmark_of("softened_prediction", 'code', 'model', 'seed'),
    log:
        f"{RESULTS}/logs/softened_prediction_{{code}}_{{model}}_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_flexure.py"


# ---- the beam-fitted modes: "fit_all" is fitted on every beam and run on them (a fit, as the paper
# did); "fit_on-X" is fitted on beam X only and run on the others (leave-one-out)

def _fit_on(fitset):
    return list(SPECIMENS) if fitset == "all" else [fitset[len("on-"):]]


def fitted_outputs():
    return expand(f"{RESULTS}/beams/{{code}}/{{model}}_fit_all_seed{{seed}}.h5", code=list(SPECIMENS),
                  model=PRED["models"], seed=PRED["seeds"])


def loo_outputs():
    if len(SPECIMENS) < 2:
        return []
    return [f"{RESULTS}/beams/{c}/{m}_fit_on-{o}_seed{s}.h5" for c in SPECIMENS for o in SPECIMENS if o != c
            for m in PRED["models"] for s in PRED["seeds"]]


rule beam_fit:
    input:
        calibration=f"{RESULTS}/calibration/{{model}}.h5",
        runs=lambda w: expand(f"{RESULTS}/beams/{{code}}/{w.model}_seed{{seed}}.h5", code=_fit_on(w.fitset),
                              seed=PRED["seeds"]),
        experiments=SPECIMENS_CSV,
        code=code_inputs("run_beam_fit.py"),
    output:
        h5=f"{RESULTS}/calibration/{{model}}_fit_{{fitset}}.h5",
    wildcard_constraints:
        model="uniform",
        fitset=r"all|on-[^_/]+",
    threads: threads_of("beam_fit")
    resources:
        **resources_of("beam_fit"),
    benchmark:
        benchmark_of('beam_fit', 'model', 'fitset'),
    log:
        f"{RESULTS}/logs/beam_fit_{{model}}_{{fitset}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_beam_fit.py"


rule fitted_flexure:
    input:
        packing=f"{RESULTS}/beams/{{code}}/{{model}}_seed{{seed}}.packing.h5",
        material=f"{RESULTS}/calibration/{{model}}_fit_{{fitset}}.h5",
        code=code_inputs("run_flexure.py"),
    output:
        h5=f"{RESULTS}/beams/{{code}}/{{model}}_fit_{{fitset}}_seed{{seed}}.h5",
        load=f"{RESULTS}/beams/{{code}}/{{model}}_fit_{{fitset}}_seed{{seed}}.load.png",
        cracks=f"{RESULTS}/beams/{{code}}/{{model}}_fit_{{fitset}}_seed{{seed}}.cracks.png",
    wildcard_constraints:
        model="uniform",
        fitset=r"all|on-[^_/]+",
        seed=r"\d+",
    params:
        flexure=lambda w: {**FLEX, "span_mm": float(SPECIMENS[w.code]["span_mm"])},
    threads: threads_of("fitted_flexure")
    resources:
        **resources_of("fitted_flexure"),
    benchmark:
        benchmark_of("fitted_flexure", 'code', 'model', 'fitset', 'seed'),
    log:
        f"{RESULTS}/logs/fitted_{{code}}_{{model}}_{{fitset}}_seed{{seed}}.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_flexure.py"


rule leave_one_out:
    input:
        runs=loo_outputs(),
        experiments=SPECIMENS_CSV,
        code=code_inputs("run_leave_one_out.py"),
    output:
        md=f"{RESULTS}/beams/leave_one_out.md",
    threads: threads_of("leave_one_out")
    resources:
        **resources_of("leave_one_out"),
    benchmark:
        benchmark_of('leave_one_out'),
    log:
        f"{RESULTS}/logs/leave_one_out.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_leave_one_out.py"
