"""Snakemake wrapper: calibration of the graded model on one grading's material specimens
(dem.calibration.run_stage; transferred from the base grading's calibration when one is given)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem import calibration  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
p = sm.params
src = list(sm.input.source)
mm = lambda v: None if v is None else tuple(float(x) * 1e-3 for x in v)  # noqa: E731
res = calibration.run_stage(sm.output.h5, sm.input.targets, seeds=list(p.seeds), sizes=dict(p.sizes),
                            gradation_h5=sm.input.gradation, tol=p.tol, log=log.info, platens=p.platens,
                            prism_dims=mm(p.prism_mm), disc_dims=mm(p.disc_mm), solid_fraction=p.solid_fraction,
                            transfer_from=src[0] if src else None)
log.info("grading %s: %s, %d runs, achieved %s", sm.wildcards.grading, res.get("mode", "search"), res["runs"],
         res.get("achieved"))
