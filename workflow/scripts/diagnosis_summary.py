"""Snakemake wrapper: the batch table of the diagnosis answers — what ``python -m dem
diagnose-summary results/diagnosis/*.json --csv CSV --md MD`` does (dem.diagnosis.report)."""
import json
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)

from dem.diagnosis.report import write_summary  # noqa: E402

answers = []
for path in sm.input.answers:
    with open(path, encoding="utf-8") as fh:
        answers.append(json.load(fh))
write_summary(answers, sm.output.csv, sm.output.md)
log.info("diagnosis summary: %d records -> %s", len(answers), sm.output.csv)
