"""Concealed-effect benchmark of the diagnosis on records made by the DEM (issue 7).

Records: a small four-point beam (default 200 x 50 x 50 mm, span 150, load span 50, 10 mm
spheres) simulated with :class:`dem.diagnosis.dem_simulator.DemSimulator` with one effect switched
on in the DEM (a flaw, a strength field, a pre-damaged tension face, restrained rollers, an extra
compliance in the measurement) or none; each record from its own packing seed (the diagnosis
baseline packs seed 0, so a packing's normal scatter is part of what it must not mistake for an
effect), the specimen's E and ft off the reported values by a few %, and measured like a lab: the
lab's machine compliance (known to the diagnosis, as ``--machine-compliance-mm-per-kN``), a seating
toe and a pre-contact gap, white + AR(1) load noise, displacement noise, uneven sampling,
cracks.csv from the DEM crack map.  The label is hidden (random record ids in a temp folder).
Two companion normal records of the same batch (other packing seeds) are the references of every
diagnosis (ft and the model-error allowance calibrated on them, as ``--reference``).

Each record is diagnosed twice: with the hinge surrogate (:class:`HingeSimulator`) and with the
DEM simulator (a bounded budget of re-simulations per candidate).  Printed: one line per record,
the confusion table of each simulator (rows: concealed effect, columns: named), the parameter
recovered where named right, and the time per record.

    python benchmarks/bench_diagnosis_dem.py [--effects compliance,flaw,...,none] [--budget-dem 10]
        [--radius-mm 5] [--seed 7] [--keep DIR] [--no-hinge] [--threads N]
"""
from __future__ import annotations

import pathlib as _pathlib
import sys as _sys

_sys.path.insert(0, str(_pathlib.Path(__file__).resolve().parents[1]))  # the repository root: benchmarks.synth

import argparse
import json
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from dem.diagnosis.core import diagnose
from dem.diagnosis.dem_simulator import DemSimulator
from dem.diagnosis.hinge import HingeSimulator, elastic_compliance
from dem.diagnosis.simulator import SimInput, measure

from benchmarks.synth import LabChain, lab_measurement
from benchmarks.synth import effect_size
from dem.lab.records import write_record

DEFAULT_EFFECTS = "compliance,flaw,strength_scatter,surface_damage,roller_friction,softening,none"
#: concealed effect parameters (drawn uniformly); lengths as fractions of the beam's depth / half span
RANGES = {
    "compliance": {"factor": (0.8, 1.5)},  # extra compliance / the beam's own load-point compliance
    "flaw": {"depth_rel": (0.3, 0.45), "x_rel": (0.15, 0.45)},  # x: fraction of the half span, random side
    "strength_scatter": {"cov": (0.25, 0.35)},
    "surface_damage": {"thickness_rel": (0.2, 0.3), "damage": (0.6, 0.8)},
    "roller_friction": {"mu": (0.4, 0.6)},
    "softening": {"GF_factor": (2.5, 3.5)},
}
SCATTER_CORR_M = 0.01
#: this benchmark's lab (benchmarks.synth.lab_measurement): it stops at 10 % of the peak or twice
#: the peak's crosshead; a smaller toe and gap and less noise than the synthetic records' lab
LAB_DEM = LabChain(stop_load=0.1, stop_disp=2.0, toe_mm=(0.002, 0.006), gap_mm=(0.001, 0.003), samples=(400, 700),
                   switch_at=(0.3, 0.7), switch_factor=(0.5, 2.0), white=(0.003, 0.008), ar1=(0.003, 0.008),
                   offset=0.0, crosshead_noise_m=0.05e-6, deflection_noise_m=0.1e-6)


def lab_record(folder, raw, inp: SimInput, C_lab: float, rng, rid: str, reported: dict):
    """Measure a DEM curve like a lab and write the record (see the module docstring)."""
    cur = measure(raw, inp.rate_m_per_s, C_lab)
    t, load, xc_meas, defl, x_end = lab_measurement(cur.crosshead_m, cur.load_N, cur.deflection_m,
                                                    inp.rate_m_per_s, rng, LAB_DEM)
    hcr = float(np.interp(x_end, cur.crosshead_m, cur.crack_height_m))
    cracks = {"x_mm": [float(np.clip(1e3 * raw.crack_x_m + rng.normal(0.0, 2.0), -0.5e3 * inp.length_m,
                                     0.5e3 * inp.length_m))],
              "height_mm": [float(np.clip(1e3 * hcr + rng.normal(0.0, 2.0), 0.0, 1e3 * inp.depth_m))]}
    write_record(folder, id=rid,
                 specimen={"length_mm": 1e3 * inp.length_m, "width_mm": 1e3 * inp.width_m, "depth_mm": 1e3 * inp.depth_m},
                 setup={"span_mm": 1e3 * inp.span_m, "load_span_mm": 1e3 * inp.load_span_m,
                        "rate_mm_per_s": 1e3 * inp.rate_m_per_s, "nose_diameter_mm": 1e3 * inp.nose_diameter_m},
                 material=reported,
                 curve={"time_s": t, "load_N": load, "crosshead_mm": 1e3 * xc_meas, "deflection_mm": 1e3 * defl},
                 cracks=cracks, notes="synthetic DEM benchmark record (benchmarks/bench_diagnosis_dem.py)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--effects", default=DEFAULT_EFFECTS, help="concealed effects, one record each ('none': null)")
    ap.add_argument("--nulls", type=int, default=1, help="extra null records beyond those in --effects")
    ap.add_argument("--references", type=int, default=2,
                    help="companion normal records of the batch (ft and the model-error allowance are calibrated on "
                         "them; the first diagnosis per simulator pays for it)")
    ap.add_argument("--budget-dem", type=int, default=10, help="DEM re-simulations per candidate refit")
    ap.add_argument("--budget-hinge", type=int, default=40)
    ap.add_argument("--radius-mm", type=float, default=5.0)
    ap.add_argument("--dims", default="200,50,50,150,50", help="length,width,depth,span,load span (mm)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--no-hinge", action="store_true", help="diagnose with the DEM simulator only")
    ap.add_argument("--keep", metavar="DIR", help="write the records and truth.json here")
    a = ap.parse_args(argv)
    effects = [e.strip() for e in a.effects.split(",") if e.strip()] + ["none"] * a.nulls
    for e in effects:
        if e != "none" and e not in RANGES:
            print(f"error: --effects: {e!r} not in the benchmark ({', '.join(RANGES)}, none)", file=sys.stderr)
            return 2
    Lt, b, d, L, Ls = (float(v) * 1e-3 for v in a.dims.split(","))
    rng = np.random.default_rng(a.seed)
    reported = {"E_GPa": 30.0, "poisson": 0.2, "density_kg_m3": 2400.0, "fc_MPa": 30.0, "ft_split_MPa": 2.9}
    gen = DemSimulator(radius_mm=a.radius_mm, threads=a.threads)
    dem = DemSimulator(radius_mm=a.radius_mm, threads=a.threads)
    hinge = HingeSimulator()
    sims = [("dem", dem, a.budget_dem)] + ([] if a.no_hinge else [("hinge", hinge, a.budget_hinge)])
    conf = {n: defaultdict(int) for n, _, _ in sims}
    times = {n: [] for n, _, _ in sims}
    recov = defaultdict(list)
    truths = {}
    small = []
    t_all = time.perf_counter()
    def specimen(pseed):
        mat = {"E_Pa": reported["E_GPa"] * 1e9 * rng.normal(1.0, 0.03), "nu": 0.2,
               "ft_Pa": reported["ft_split_MPa"] * 1e6 * rng.normal(1.0, 0.03), "density_kg_m3": 2400.0}
        return SimInput(Lt, b, d, L, Ls, rng.uniform(0.0005, 0.002) * 1e-3, material=mat, seed=pseed,
                        nose_diameter_m=0.02)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(a.keep) if a.keep else Path(tmp)
        C_lab = 0.3 * elastic_compliance(specimen(0))[0]  # the lab's machine, known to the diagnosis
        refs = []
        for k in range(a.references):  # companion specimens of the batch, taken as normal
            pseed = int(rng.integers(100, 10**5))
            inp = specimen(pseed)
            folder = root / f"ref_{pseed:05d}"
            lab_record(folder, gen.simulate(inp), inp, C_lab, rng, folder.name, reported)
            refs.append(folder)
        order = rng.permutation(len(effects))
        for j in order:
            eff = effects[j]
            pseed = int(rng.integers(100, 10**5))
            inp = specimen(pseed)
            lp, _ = elastic_compliance(inp)
            R = RANGES.get(eff, {})
            u = {k: float(rng.uniform(*v)) for k, v in R.items()}
            params: dict = {}
            if eff == "flaw":
                params = {"depth_m": u["depth_rel"] * d, "x_m": float(rng.choice([-1, 1])) * u["x_rel"] * 0.5 * L}
            elif eff == "strength_scatter":
                params = {"cov": u["cov"], "corr_length_m": SCATTER_CORR_M}
            elif eff == "surface_damage":
                params = {"thickness_m": u["thickness_rel"] * d, "damage": u["damage"]}
            elif eff == "roller_friction":
                params = {"mu": u["mu"]}
            elif eff == "softening":
                params = {"GF_factor": u["GF_factor"]}
            t0 = time.perf_counter()
            ginp = inp.with_effect(eff, params) if eff not in ("none", "compliance") else inp
            raw = gen.simulate(ginp)
            C = C_lab + (u["factor"] * lp if eff == "compliance" else 0.0)
            if eff == "compliance":
                params = {"compliance_m_per_N": u["factor"] * lp}
            rid = f"rec_{pseed:05d}"
            folder = root / rid
            lab_record(folder, raw, inp, C, rng, rid, reported)
            t_gen = time.perf_counter() - t0
            size = None
            if eff not in ("none", "compliance"):
                # the same specimen without the effect: is the effect larger than a specimen's scatter?
                raw0 = gen.simulate(inp)
                size = effect_size(measure(raw0, inp.rate_m_per_s, C_lab), measure(raw, inp.rate_m_per_s, C_lab),
                                   raw0.crack_x_m, raw.crack_x_m, inp)
            truths[rid] = {"effect": eff, "params": params, "packing_seed": pseed, "crack_x_mm": 1e3 * raw.crack_x_m,
                           "peak_N": raw.peak_load_N, "lab_compliance_m_per_N": C_lab, "effect_size": size}
            det = size is None or size["detectable"]
            if not det:
                small.append(rid)
            line = [f"{eff:17s}{'' if det else '(small)'} seed {pseed:5d} peak {raw.peak_load_N:6.0f} N gen {t_gen:5.1f} s"]
            for name, sim, budget in sims:
                t1 = time.perf_counter()
                dg = diagnose(folder, sim, references=refs, budget=budget, compliance_m_per_N=C_lab)
                times[name].append(time.perf_counter() - t1)
                conf[name][(eff, dg.effect)] += 1
                line.append(f"{name}: {dg.effect:17s} rmse {dg.fit_before['rmse_N']:5.0f}->{dg.fit_after['rmse_N']:5.0f} N "
                            f"({times[name][-1]:5.0f} s, {dg.simulator_calls} calls)")
                if dg.effect == eff and eff != "none":
                    got = {k: v["value"] for k, v in dg.parameters.items()}
                    recov[(name, eff)].append((params, got))
                truths[rid][f"named_{name}"] = dg.effect
            print("  " + " | ".join(line), flush=True)
        if a.keep:
            (root / "truth.json").write_text(json.dumps(truths, indent=1, default=float))
    labels = list(RANGES) + ["none"]
    used = [l for l in labels if any(e == l for e in effects)]
    cols = used + sorted({c for n in conf for (_, c) in conf[n]} - set(used))
    for name, sim, budget in sims:
        cf = conf[name]
        print(f"\nConfusion table, simulator {name} (budget {budget} calls per candidate); rows: concealed, columns: named")
        print(f"{'':17s}" + "".join(f"{c[:8]:>9s}" for c in cols) + "   correct")
        ok = n = 0
        for r in used:
            nr = sum(cf[(r, c)] for c in cols)
            ok += cf[(r, r)]
            n += nr
            print(f"{r:17s}" + "".join(f"{cf[(r, c)]:9d}" for c in cols) + f"   {cf[(r, r)]}/{nr}")
        nn = sum(cf[("none", c)] for c in cols)
        print(f"named right: {ok}/{n};  false alarms on null records: {nn - cf[('none', 'none')]}/{nn};  "
              f"time per record: median {np.median(times[name]):.1f} s, max {np.max(times[name]):.1f} s")
    print(f"records whose effect is below three normal tolerances (benchmarks.synth.effect_size): "
          f"{len(small)} {small}")
    if recov:
        print("\nParameters where named right: concealed vs recovered")
        for (name, eff), v in sorted(recov.items()):
            for tp, got in v:
                print(f"  {name:5s} {eff:17s} true " + ", ".join(f"{k} {x:.4g}" for k, x in tp.items())
                      + "  recovered " + ", ".join(f"{k} {x:.4g}" for k, x in got.items()))
    print(f"\ntotal wall {time.perf_counter() - t_all:.0f} s; DEM simulator: {dem.calls} runs, "
          f"{dem.cost:.2f} s per run (mean); record generator {gen.calls} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
