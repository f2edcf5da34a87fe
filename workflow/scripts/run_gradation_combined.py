"""Snakemake wrapper: combined gradation of the mix (science in gradation.run_combined_stage)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

import gradation  # noqa: E402

log = _log.setup(snakemake)  # noqa: F821
res = gradation.run_combined_stage(list(snakemake.input.h5), list(snakemake.params.masses_kg_m3),  # noqa: F821
                                   snakemake.output.h5, plot_png=snakemake.output.png)  # noqa: F821
log.info("combined: FM %s", res.fineness_modulus)
