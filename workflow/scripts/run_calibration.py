"""Snakemake wrapper: calibrate the CPM micro-parameters (science in dem.calibration.run_stage)."""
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
mm = lambda v: None if v is None else tuple(float(x) * 1e-3 for x in v)  # noqa: E731
res = calibration.run_stage(sm.output.h5, sm.input.targets, seeds=list(p.seeds),
                            sizes={"diameter_mm": 2.0 * p.radius_mm}, tol=p.tol,
                            prism_dims=mm(p.prism_mm), disc_dims=mm(p.disc_mm), log=log.info,
                            platens=p.platens)  # threads: the solver picks 1 for these small specimens
log.info("calibration: achieved %s with %s runs", res.get("achieved"), res.get("runs"))
