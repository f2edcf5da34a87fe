"""Snakemake wrapper: which mixes share a grading (dem.mix.whatif.grading_groups_of_curves) from
their combined gradation stage files; writes {mix: grading} as JSON.

Inputs: combined (one stage file per mix, in the order of params.mixes); output: json;
params: mixes, base, dmin_mm, scale.
"""
import json
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

import stageio  # noqa: E402
from gradation.stage import read_stage  # noqa: E402
from dem.mix import whatif  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
curves = {}
for name, path in zip(sm.params.mixes, sm.input.combined):
    g = read_stage(path)
    curves[name] = (g.sieve_mm, g.percent_passing)
groups = whatif.grading_groups_of_curves(curves, sm.params.base, dmin_mm=float(sm.params.dmin_mm),
                                         scale=float(sm.params.scale))
stageio.atomic_write_bytes(sm.output.json, (json.dumps(groups, indent=2, sort_keys=True) + "\n").encode())
log.info("gradings: %s", groups)
