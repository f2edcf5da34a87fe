"""Snakemake wrapper: material targets of one mix (science in dem.mix.whatif.run_targets_stage).

params: mix, base (Mix field dicts), depth_mm, anchor, abrams_B.  The mix table itself is no input:
its rows arrive as params, so changing one row reruns that mix only.
"""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.mix import whatif  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
p = sm.params
res = whatif.run_targets_stage(sm.output.h5, dict(p.mix), dict(p.base), sm.input.material, depth_mm=p.depth_mm,
                               anchor=p.anchor, abrams_B=p.abrams_B, log=log.warning)
log.info("mix %s: w/c %.4f -> targets %s", sm.wildcards.mix, res["wc"], res["targets"])
