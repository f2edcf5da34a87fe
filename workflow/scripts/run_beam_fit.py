"""Snakemake wrapper: fit the CPM strength parameters on beams (dem.calibration.beam_fit.fit_stage)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.calibration import beam_fit  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
runs = {}
for p in sm.input.runs:
    runs.setdefault(os.path.basename(os.path.dirname(p)), []).append(p)
res = beam_fit.fit_stage(sm.input.calibration, runs, sm.input.experiments, sorted(runs), sm.output.h5)
log.info("beam fit on %s: strength factor %.4f (%s)", sorted(runs), res["factor"], res["per_beam"])
