"""Snakemake wrapper: flexural test of one packed beam (science in dem.experiments.flexure.run_stage)."""
import json
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.experiments import flexure  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
cfg = dict(sm.params.flexure)
cfg.setdefault("threads", sm.threads)
res = flexure.run_stage(sm.input.packing, sm.output.h5, material=dict(sm.params.material), config=cfg,
                        load_png=sm.output.load, crack_png=sm.output.cracks, vtk_dir=sm.output.vtk)
log.info("flexure %s seed %s: %s", sm.wildcards.model, sm.wildcards.seed, json.dumps(res.summary()))
