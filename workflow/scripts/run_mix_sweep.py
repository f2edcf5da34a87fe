"""Snakemake wrapper: the mix sweep (dem.mix.whatif.run_sweep_stage): table, CSV, markdown, PNG.

params: mixes (names, in table order), base, seeds, model; inputs follow the results/mix~NAME layout,
and gradings (the graded model's {mix: grading} JSON; empty for the uniform model).
"""
import json
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.mix import whatif  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
res = sm.params.results
gradings = {}
for p in sm.input.get("gradings", []):
    with open(p, encoding="utf-8") as fh:
        gradings = json.load(fh)
entries = [dict(name=m, targets=os.path.join(res, f"mix~{m}", "targets.h5"),
                params=os.path.join(res, f"mix~{m}", "params.h5"),
                beams=[os.path.join(res, f"mix~{m}", f"beam_seed{s}.h5") for s in sm.params.seeds],
                gradation=os.path.join(res, f"mix~{m}", "gradation", "combined.h5"),
                fine=os.path.join(res, f"mix~{m}", "gradation", "fine.h5"),
                coarse=os.path.join(res, f"mix~{m}", "gradation", "coarse.h5"),
                grading=gradings.get(m, ""), model=sm.params.model)
           for m in sm.params.mixes]
rows = whatif.run_sweep_stage(sm.output.h5, entries, sm.params.base, out_csv=sm.output.csv, out_md=sm.output.md,
                              out_png=sm.output.png)
for r in rows:
    log.info("mix %s: w/c %.3f, R %.3f +- %.3f MPa (%d/%d valid)", r["mix"], r["wc"], r["R_mean_MPa"], r["R_sd_MPa"],
             r["n_valid"], r["n"])
