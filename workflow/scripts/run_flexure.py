"""Snakemake wrapper: the flexural test of one packed beam (science in dem.experiments.flexure.run_stage),
for every rule that runs one: ``flexure`` (CPM parameters from the config, ``params.material``), and
``prediction``, ``fitted_flexure``, ``mix_beam`` (parameters from a calibration or mix stage file,
``input.material``)."""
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
material_h5 = sm.input.get("material")
res = flexure.run_stage(sm.input.packing, sm.output.h5, config=cfg, material_h5=material_h5,
                        material=None if material_h5 else dict(sm.params.material),
                        load_png=sm.output.load, crack_png=sm.output.cracks, vtk_dir=sm.output.get("vtk"))
log.info("%s %s: %s", sm.rule, ", ".join(f"{k} {v}" for k, v in sm.wildcards.items()), json.dumps(res.summary()))
