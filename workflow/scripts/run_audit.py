"""Snakemake wrapper: audit the seed's records (science in dem.lab.audit)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

from dem.lab import audit  # noqa: E402
from stageio import atomic_write_bytes  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
findings = audit.write_audit_stage(os.path.dirname(sm.input.tables[0]), sm.output.h5, coarse_csv=sm.input.coarse)
atomic_write_bytes(sm.output.md, audit.render_findings_markdown(findings).encode())
n_err = sum(f.severity == "error" for f in findings)
log.info("audit: %d findings, %d errors", len(findings), n_err)
