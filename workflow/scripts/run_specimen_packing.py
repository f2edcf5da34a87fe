"""Snakemake wrapper: packing of an experimental specimen's own beam (dem.geometry.packing.run_stage)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.geometry import packing  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
d = sm.params.dims
shape = {"length_mm": d["length_mm"], "width_mm": d["width_mm"], "depth_mm": d["height_mm"]}
res = packing.run_stage(sm.output.h5, shape, {"radius_mm": sm.params.radius_mm}, seed=int(sm.wildcards.seed))
log.info("specimen %s seed %s: %d spheres, solid fraction %.3f", sm.wildcards.code, sm.wildcards.seed,
         res.metrics["n_spheres"], res.metrics["solid_fraction"])
