"""Snakemake wrapper: the calibrated CPM parameters scaled to one mix's targets (dem.mix.whatif)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.mix import whatif  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
res = whatif.run_params_stage(sm.output.h5, sm.input.targets, sm.input.calibration, fc_ratio=sm.params.fc_ratio)
log.info("mix %s: young %.4g Pa, eps0 %.4g, sigma_t %.4g Pa; model fc %.2f MPa (target %.2f)", sm.wildcards.mix,
         res["params"].young, res["params"].eps0, res["params"].sigma_t, res["fc_model_MPa"], res["fc_target_MPa"])
