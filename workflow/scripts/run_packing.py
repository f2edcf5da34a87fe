"""Snakemake wrapper: a dense sphere packing of one beam (science in dem.geometry.packing.run_stage),
for every rule that packs one: ``packing`` (the config's beam), ``specimen_packing`` (an
experimental specimen's own beam), ``grading_packing`` (the mixes' beam for one grading).
params: ``shape`` (length_mm, width_mm, depth_mm), ``sizes`` (a size spec, dem.geometry.packing.size_spec),
``solid_fraction`` (None: the packing's default); input ``gradation``: the combined sieve curve of
a graded size spec."""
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
grad = sm.input.get("gradation") or None
if grad is not None and not isinstance(grad, str):  # a list-valued input: [] or [combined.h5]
    grad = grad[0] if len(grad) else None
kw = {} if p.solid_fraction is None else {"solid_fraction": float(p.solid_fraction)}
res = packing.run_stage(sm.output.h5, dict(p.shape), dict(p.sizes), seed=int(sm.wildcards.seed), gradation_h5=grad, **kw)
log.info("%s %s: %s", sm.rule, ", ".join(f"{k} {v}" for k, v in sm.wildcards.items()),
         {k: res.metrics[k] for k in ("n_spheres", "solid_fraction", "max_overlap_rel", "seconds") if k in res.metrics})
