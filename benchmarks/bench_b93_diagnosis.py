"""Issue 18's real-record case: the Hoover B93 notched beam (real lab data) diagnosed against a
baseline built from its stated fc and E with fib MC2010's fracture energy, and what the answer
carries over to the D = 215 mm beam of the same batch.

The diagnosis (python -m dem diagnose data/records/hoover_b93, the cohesive-hinge simulator):
the notch is in every baseline, the net deflection is the compared displacement, and the
candidates the test cannot show (machine compliance under closed-loop deflection control, a flaw
or a strength field's weakest link in a notched beam, a rate effect without a stated rate) are not
tried.  Printed: the answer with its posterior, every regime's mismatch before and after, each
candidate's fit, the record's own work of fracture against its stated G_F and MC2010's.

The carry-over: the D = 215 mm beam (data/blind/hoover_b215: specimen, set-up, material; no
curve) simulated with the baseline and, when the answer is an effect, with that effect's fitted
parameters (the specimen's own strength factor is not carried: another specimen); its nominal
strength σN = 1.5·P·S/(b·D²) over B93's, against the test's 0.826 quoted in issue 19 (the
D = 215 mm curves are held out and never read).

Run: python benchmarks/bench_b93_diagnosis.py [--json]
"""
import argparse
import json
import time
from pathlib import Path

from dem.diagnosis import HingeSimulator, diagnose, effects
from dem.diagnosis.core import with_self_weight
from dem.diagnosis.simulator import SimInput
from dem.experiments.analysis import flexural_strength
from dem.lab.records import curve_work_of_fracture_N_per_m, load_record

ROOT = Path(__file__).resolve().parents[1]
#: σN(215)/σN(93) of the test, as quoted in issue 19's anchors (the curves are held out)
TEST_SIZE_RATIO = 0.826

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--json", action="store_true")
a = ap.parse_args()
t0 = time.perf_counter()
b93 = load_record(ROOT / "data/records/hoover_b93")
b215 = load_record(ROOT / "data/blind/hoover_b215", require_curve=False)
sim = HingeSimulator()
d = diagnose(b93, sim)
out = {"effect": d.effect, "reason": d.reason, "posterior": d.posterior, "fit_before": d.fit_before,
       "fit_after": d.fit_after, "regimes_before": d.baseline["regimes"], "regimes_after": d.mismatch_after,
       "baseline": {k: d.baseline[k] for k in ("E_GPa", "ft_MPa", "GF_N_per_m")},
       "candidates": [{k: c[k] for k in ("name", "two_ln_bayes_factor", "posterior", "rmse_N",
                                         "peak_error_percent")} | {"parameters": {k: v["value"] for k, v in
                                                                                   c["parameters"].items()}}
                      for c in d.candidates]}
# the record's own work of fracture over its range (RILEM TC 50-FMC: work / ligament area; no
# self-weight correction: the mean curve starts at zero load with the weight in place)
cv = b93.curve
soft = next((c for c in d.candidates if c["name"] == "softening"), None)
out["fracture_energy_N_per_m"] = {
    "stated": b93.material.GF_N_per_m, "mc2010_baseline": d.baseline["GF_N_per_m"],
    "work_under_the_record_to_its_end": curve_work_of_fracture_N_per_m(b93.specimen, b93.setup, cv),
    "record_end_mm": float(cv.deflection_mm.max()),
    "softening_candidate_fit": None if soft is None else d.baseline["GF_N_per_m"] * soft["parameters"]["GF_factor"]["value"]}


def peak_and_sigma(rec, inp):
    c = sim.simulate(inp)
    sn = flexural_strength(c.peak_load_N, rec.setup.span_mm * 1e-3, rec.specimen.width_mm * 1e-3,
                           rec.specimen.depth_mm * 1e-3, 0.0).strength_Pa / 1e6
    return c.peak_load_N, sn


rows = {}
base93 = with_self_weight(SimInput.from_record(b93), b93)
base215 = with_self_weight(SimInput.from_record(b215), b215)
base215.max_crosshead_m = 0.3e-3
variants = {"baseline": lambda i, rec: i}
if d.effect not in ("none", "unexplained"):
    eff = effects.get(d.effect)
    # the specimen's own strength (ft_factor) is not carried to the other size
    pars = {k: v["value"] for k, v in d.parameters.items() if k != "ft_factor" and not v.get("derived")}
    variants[f"with {d.effect}"] = lambda i, rec: eff.apply(i, pars)
for name, f in variants.items():
    p93, s93 = peak_and_sigma(b93, f(base93, b93))
    p215, s215 = peak_and_sigma(b215, f(base215, b215))
    rows[name] = {"b93_peak_N": p93, "b93_sigmaN_MPa": s93, "b215_peak_N": p215, "b215_sigmaN_MPa": s215,
                  "ratio": s215 / s93, "ratio_error": s215 / s93 - TEST_SIZE_RATIO}
# what-if, not the diagnosis: the record's stated G_F in place of MC2010's
gf = b93.material.GF_N_per_m
p93, s93 = peak_and_sigma(b93, base93.with_material(GF_N_per_m=gf))
p215, s215 = peak_and_sigma(b215, base215.with_material(GF_N_per_m=gf))
rows["stated G_F (what-if)"] = {"b93_peak_N": p93, "b93_sigmaN_MPa": s93, "b215_peak_N": p215,
                                "b215_sigmaN_MPa": s215, "ratio": s215 / s93, "ratio_error": s215 / s93 - TEST_SIZE_RATIO}
out["carry_over"] = rows
out["test_size_ratio"] = TEST_SIZE_RATIO
out["record_peak_N"] = float(cv.load_N.max())
out["wall_s"] = time.perf_counter() - t0
if a.json:
    print(json.dumps(out, indent=1, default=float))
else:
    print(f"B93 diagnosis (hinge, baseline fc {b93.material.fc_MPa} MPa, E {b93.material.E_GPa} GPa, "
          f"G_F {d.baseline['GF_N_per_m']:.1f} N/m MC2010): {d.effect}")
    print(f"  {d.reason}")
    print(f"  posterior: " + ", ".join(f"{k} {v:.3f}" for k, v in d.posterior.items()))
    for r in d.baseline["regimes"]:
        print(f"  {r['regime']:<20} {r.get('value', 0):+9.2f} {r.get('unit', ''):<2} severity {r['severity']:.2f}"
              f"{'  FLAGGED' if r['flagged'] else ''}")
    for c in out["candidates"]:
        print(f"  candidate {c['name']:<16} 2·ln B {c['two_ln_bayes_factor']:+7.1f}  posterior {c['posterior']:.3f}  "
              f"peak {c['peak_error_percent']:+5.1f} %  RMSE {c['rmse_N']:.0f} N  {c['parameters']}")
    g = out["fracture_energy_N_per_m"]
    print(f"  G_F: stated {g['stated']}, MC2010 {g['mc2010_baseline']:.1f}, work under the record to "
          f"{g['record_end_mm']:.3f} mm {g['work_under_the_record_to_its_end']:.1f}, softening candidate "
          f"{g['softening_candidate_fit']:.1f} N/m")
    print(f"carry-over to D = 215 mm (test ratio {TEST_SIZE_RATIO}):")
    for k, r in rows.items():
        print(f"  {k:<22} B93 {r['b93_peak_N']:7.0f} N ({100 * (r['b93_peak_N'] / out['record_peak_N'] - 1):+.1f} %)"
              f"  B215 {r['b215_peak_N']:7.0f} N  sigmaN {r['b93_sigmaN_MPa']:.3f} -> {r['b215_sigmaN_MPa']:.3f} MPa"
              f"  ratio {r['ratio']:.3f} ({r['ratio_error']:+.3f})")
    print(f"wall {out['wall_s']:.1f} s")
