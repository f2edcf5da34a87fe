"""Snakemake wrapper: leave-one-out table (dem.calibration.beam_fit.leave_one_out_markdown)."""
import os
import re
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.calibration import beam_fit  # noqa: E402
from stageio import atomic_write_bytes  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
loo = {}
for p in sm.input.runs:
    code = os.path.basename(os.path.dirname(p))
    other = re.search(r"_fit_on-(.+)_seed\d+\.h5$", p).group(1)
    loo.setdefault(code, {}).setdefault(f"beam {other}", []).append(p)
md = beam_fit.leave_one_out_markdown(sm.input.experiments, loo)
atomic_write_bytes(sm.output.md, md.encode())
log.info("leave-one-out:\n%s", md)
