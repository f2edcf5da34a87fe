"""Snakemake wrapper: dense sphere packing of the beam (science in dem.geometry.packing.run_stage)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.geometry import packing  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
p = sm.params
shape = {"length_mm": p.length_mm, "width_mm": p.width_mm, "depth_mm": p.depth_mm}
if sm.wildcards.model == "uniform":
    sizes, grad = {"radius_mm": p.radius_mm}, None
else:
    sizes, grad = {"dmin_mm": p.dmin_mm}, sm.input.gradation[0]
kw = {} if p.solid_fraction is None else {"solid_fraction": p.solid_fraction}
res = packing.run_stage(sm.output.h5, shape, sizes, seed=int(sm.wildcards.seed), gradation_h5=grad, **kw)
log.info("packing %s seed %s: %s", sm.wildcards.model, sm.wildcards.seed,
         {k: res.metrics[k] for k in ("n_spheres", "solid_fraction", "max_overlap_rel", "seconds") if k in res.metrics})
