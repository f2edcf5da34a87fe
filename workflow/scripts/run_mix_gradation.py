"""Snakemake wrapper: the sieve analyses and the combined gradation of one mix (gradation package).

Outputs fine, coarse, combined (stage files) and combined_png; params: fine_kg_m3, coarse_kg_m3.
"""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

import gradation  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
fine = gradation.run_stage(sm.input.fine, sm.output.fine)
coarse = gradation.run_stage(sm.input.coarse, sm.output.coarse)
comb = gradation.run_combined_stage([sm.output.fine, sm.output.coarse],
                                    [float(sm.params.fine_kg_m3), float(sm.params.coarse_kg_m3)],
                                    sm.output.combined, plot_png=sm.output.combined_png)
log.info("mix %s: FM fine %s, coarse %s, combined %s", sm.wildcards.mix, fine.fineness_modulus,
         coarse.fineness_modulus, comb.fineness_modulus)
