# concrete-dem pipeline: sieve tables -> gradation -> packing -> (flexure, calibration, report ...)
# Run:  snakemake --cores 2            (default config: config/config.yaml)
#       snakemake --cores 2 --configfile .test/config/config.yaml -d /tmp/smoke   (CI smoke scenario)
import os
from snakemake.utils import validate, min_version

min_version("9.0")

report: "workflow/report/workflow.rst"


configfile: os.path.join(workflow.basedir, "config", "config.yaml")
validate(config, os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml"))

include: "workflow/rules/common.smk"
include: "workflow/rules/gradation.smk"
include: "workflow/rules/packing.smk"
include: "workflow/rules/audit.smk"
include: "workflow/rules/flexure.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/mix.smk"
include: "workflow/rules/diagnosis.smk"
include: "workflow/rules/predict.smk"
include: "workflow/rules/report.smk"


rule all:
    input:
        gradation_outputs(),
        packing_outputs(),
        audit_outputs(),
        flexure_outputs(),
        calibration_outputs(),
        prediction_outputs(),
        fitted_outputs(),
        [f"{RESULTS}/beams/leave_one_out.md"] if loo_outputs() else [],
        mix_outputs(),
        diagnosis_outputs(),
        predict_outputs(),
        f"{RESULTS}/report/report.html",
