"""Snakemake wrapper: ASTM C136 analysis of one aggregate (science in gradation.run_stage)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

import gradation  # noqa: E402

log = _log.setup(snakemake)  # noqa: F821
res = gradation.run_stage(snakemake.input.csv, snakemake.output.h5, plot_png=snakemake.output.png)  # noqa: F821
log.info("%s: FM %s, max %s mm, nominal max %s mm", snakemake.wildcards.agg,  # noqa: F821
         res.fineness_modulus, res.max_size_mm, res.nominal_max_size_mm)
