"""Snakemake wrapper: flexure of a specimen's beam with the calibrated parameters (a prediction)."""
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
res = flexure.run_stage(sm.input.packing, sm.output.h5, config=cfg, material_h5=sm.input.calibration,
                        load_png=sm.output.load, crack_png=sm.output.cracks)
log.info("prediction %s seed %s: %s", sm.wildcards.code, sm.wildcards.seed, json.dumps(res.summary()))
