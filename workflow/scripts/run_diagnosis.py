"""Snakemake wrapper: diagnose one flexure record — what ``python -m dem diagnose RECORD
--simulator S --plot PNG --out JSON`` does (science in dem.diagnosis.core.diagnose)."""
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
# this tree's packages (the code the rule declares as inputs), before any installed copy
sys.path.insert(1, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
import _log  # noqa: E402

sm = snakemake  # noqa: F821
log = _log.setup(sm)
p = sm.params


try:
    from dem.diagnosis.core import diagnose
    from dem.diagnosis.registry import make_simulator
    from dem.diagnosis.report import plot_diagnosis, write_h5, write_json

    sim = make_simulator(p.simulator, radius_mm=p.radius_mm, cache_dir=p.cache_dir, threads=sm.threads,
                         calibration_h5=p.get("calibration_h5"))
    d = diagnose(p.record_dir, sim, references=list(p.references), budget=int(p.budget),
                 candidates=list(p.effects) if p.effects else None)
except ValueError as exc:  # RecordError and bad settings: one line, nothing written
    log.error("diagnosis of %s failed: %s", p.record_dir, exc)
    sys.exit(2)
plot_diagnosis(d, sm.output.png)
write_h5(d, sm.output.h5, params={"simulator": p.simulator, "budget": int(p.budget),
                                  "effects": list(p.effects) if p.effects else None})
write_json(d, sm.output.json)  # last: the JSON's presence means the stage is complete
log.info("diagnosis %s (%s): effect %s, rmse %.0f N -> %.0f N, %d simulator calls", sm.wildcards.record,
         p.simulator, d.effect, d.fit_before["rmse_N"], d.fit_after["rmse_N"], d.simulator_calls)
