"""Snakemake wrapper: the calibration's softening calibrated to a fracture energy by the virtual
work-of-fracture test (science in dem.calibration.fracture.softening_stage)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.calibration import fracture  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
p = sm.params
soft = fracture.softening_stage(sm.input.calibration, sm.output.h5, d_mm=float(p.d_mm), GF_N_per_m=p.GF_N_per_m,
                                threads=sm.threads, log=log.info)
log.info("softening: rel_ductility %.4g for G_F %.4g N/m (%s), %d runs", soft["rel_ductility"],
         soft["GF_target_N_per_m"], soft["GF_source"], soft["runs"])
