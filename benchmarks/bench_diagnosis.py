"""Concealed-effect benchmark of the diagnosis (issue 7).

For each batch (random concrete) two companion reference beams (100x100x400, span 300) are made
normal; then for each effect of the library, records with that effect switched on in a RICHER
model than the diagnosis baseline (benchmarks.synth: Hordijk softening with random constants
vs the baseline's bilinear MC2010, random hinge width, every specimen's own random strength field
— its packing seed — distributed pre-peak microcracking, specimen scatter of E/ft/GF and of the
lab compliance, seating toe, pre-contact gap, white + AR(1) load noise, a load-cell offset,
uneven sampling with a rate switch), plus null records with no effect.  Machine compliance is in
every record (the lab's normal one, calibrated on the references); the concealed "compliance"
effect is an EXTRA 1-3x of it (a soft seating pad).  Every record has its own packing seed.
Geometries: the seed's 105 mm beam and ASTM C78's 150 mm one for the effects; self weight on
long beams only, half "slender" (span 1.8 m, depth 80 mm: the weight takes 13-15 % off the
peak, at the edge of detection) and half "long" (span 2.4 m: 23-28 %); null records on all four.
The label is hidden (records written with records.write_record, ids random); diagnose() runs on
each; printed: the confusion table (true x named) on all records and on the records whose effect
is larger than three normal tolerances (benchmarks.synth.effect_size: the same specimen
simulated without the effect), answers declared ambiguous, parameter recovery (true vs
recovered, within a stated tolerance), fit improvement (RMSE and peak error before -> after),
false alarms on nulls, time per record.

    python benchmarks/bench_diagnosis.py [--batches 3] [--per-effect 2] [--nulls 3] [--simulator hinge]
                                         [--keep DIR]

The --simulator switch takes 'hinge' now; 'dem' when the lead wires the DEM flexure simulator
(dem.diagnosis.registry.SIMULATORS).  The records are always generated with the surrogate.
"""
from __future__ import annotations

import pathlib as _pathlib
import sys as _sys

_sys.path.insert(0, str(_pathlib.Path(__file__).resolve().parents[1]))  # the repository root: benchmarks.synth

import argparse
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from dem.diagnosis import diagnose
from dem.diagnosis.effects import names
from benchmarks.synth import generate, make_batch

#: parameter recovery: (name printed, truth(truth, diagnosis) -> value, recovered(diagnosis) -> value,
#: tolerance, "rel" | "abs").  Tolerances are stated, not fitted to the results: what a lab engineer
#: would accept for the quantity (a friction coefficient to ±0.1, a density to 10 %, ...); a
#: parameter the data barely constrain gets a loose one and says so in its name.
def _p(d, k):
    v = d.parameters.get(k, {}).get("value")
    return None if v is None else float(v)


def _dif(rate):
    from dem.diagnosis.hinge import rate_factors
    return rate_factors(rate)[0]


RECOVER = {
    "compliance": ("extra compliance (m/N)", lambda t, d: t["params"]["compliance_m_per_N"],
                   lambda d: _p(d, "compliance_m_per_N"), 0.15, "rel"),
    "roller_friction": ("mu", lambda t, d: t["params"]["mu"], lambda d: _p(d, "mu"), 0.10, "abs"),
    # one specimen shows its weakest section, not the field's cov (reported, loosely: ±σ_n/|z_n|):
    # the strength of the section that cracked is what it can be checked on
    "strength_scatter": ("cracked-section ft / ft", lambda t, d: t["crack_ft_Pa"] / t["ft_true_Pa"],
                         lambda d: None if _p(d, "weakest_section_ft_Pa") is None
                         else _p(d, "weakest_section_ft_Pa") / (1e6 * d.baseline["ft_MPa"]), 0.10, "rel"),
    "flaw": ("flaw depth (m)", lambda t, d: t["params"]["depth_m"], lambda d: _p(d, "depth_m"), 0.30, "rel"),
    "surface_damage": ("damage x thickness (m)", lambda t, d: t["params"]["damage"] * t["params"]["thickness_m"],
                       lambda d: None if _p(d, "damage") is None else _p(d, "damage") * _p(d, "thickness_m"),
                       0.40, "rel"),
    "rate_effect": ("DIF on ft (MC2010)", lambda t, d: _dif(t["params"]["strain_rate_per_s"]),
                    lambda d: None if _p(d, "strain_rate_per_s") is None else _dif(_p(d, "strain_rate_per_s")),
                    0.03, "rel"),
    "self_weight": ("density (kg/m3)", lambda t, d: t["params"]["density_kg_m3"], lambda d: _p(d, "density_kg_m3"),
                    0.10, "rel"),
    "softening": ("GF / baseline GF", lambda t, d: t["GF_true"] * t["params"]["GF_factor"] / d.baseline["GF_N_per_m"],
                  lambda d: _p(d, "GF_factor"), 0.30, "rel"),
}
#: flaw position: the answer's x against the flaw's true x
FLAW_X_TOL_M = 0.015


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batches", type=int, default=3)
    ap.add_argument("--per-effect", type=int, default=1, help="records per effect per batch")
    ap.add_argument("--nulls", type=int, default=2, help="null records per batch")
    ap.add_argument("--budget", type=int, default=40)
    ap.add_argument("--simulator", default="hinge")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--keep", metavar="DIR", help="write the records (and truth.json) here instead of a temp dir")
    a = ap.parse_args(argv)
    from dem.diagnosis.registry import make_simulator
    try:
        sim = make_simulator(a.simulator)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    effects = names()
    labels = effects + ["none"]
    rng = np.random.default_rng(a.seed)
    conf = defaultdict(int)
    conf_det = defaultdict(int)
    ambiguous_hit = defaultdict(int)
    rec_rows = defaultdict(list)
    improve = defaultdict(list)
    times = []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(a.keep) if a.keep else Path(tmp)
        truths = {}
        for bi in range(a.batches):
            bseed = int(rng.integers(1, 10**6))
            batch = make_batch(bseed)
            refs = []
            for i in range(2):
                p = tmp / f"b{bi}_ref{i}"
                generate(p, batch, None, "reference", seed=int(rng.integers(1, 10**6)))
                refs.append(p)
            jobs = [(e, k) for e in effects for k in range(a.per_effect)] + [(None, k) for k in range(a.nulls)]
            order = rng.permutation(len(jobs))
            for j in order:
                eff, k = jobs[j]
                # self weight only matters on long beams: half "slender" (13-15 % of the peak, at the
                # edge of detection), half "long" (23-28 %); null records on every geometry
                geo = str(rng.choice(["slender", "long"] if eff == "self_weight" else
                                     ["seed", "astm150", "slender", "long"] if eff is None else ["seed", "astm150"]))
                rseed = int(rng.integers(1, 10**6))
                folder = tmp / f"rec_{rseed:06d}"
                truth = generate(folder, batch, eff, geo, seed=rseed, rid=f"rec_{rseed:06d}")
                truths[folder.name] = dict(truth, refs=[str(r) for r in refs])
                t0 = time.perf_counter()
                d = diagnose(folder, sim, references=refs, budget=a.budget)
                times.append(time.perf_counter() - t0)
                true = truth["effect"]
                det = bool(truth.get("effect_size", {}).get("detectable", True)) if true != "none" else True
                conf[(true, d.effect)] += 1
                if det:
                    conf_det[(true, d.effect)] += 1
                ru = d.runner_up
                if d.effect != true and ru is not None and ru["ambiguous"] and ru["name"] == true:
                    ambiguous_hit[true] += 1
                line = {"true": true, "named": d.effect, "geometry": geo, "detectable": det,
                        "rmse_before": d.fit_before["rmse_N"], "rmse_after": d.fit_after["rmse_N"],
                        "peak_before": d.fit_before["peak_error_percent"], "peak_after": d.fit_after["peak_error_percent"],
                        "runner_up": None if ru is None else (ru["name"], ru["evidence_ratio"], ru["ambiguous"])}
                if true in RECOVER and d.effect == true:
                    label, ft_, fd_, tol, kind = RECOVER[true]
                    tv, dv = ft_(truth, d), fd_(d)
                    if tv is not None and dv is not None:
                        err = (dv - tv) / tv if kind == "rel" else dv - tv
                        ok = abs(err) <= tol
                        if true == "flaw" and "x_m" in d.parameters:
                            ok = ok and abs(d.parameters["x_m"]["value"] - truth["params"]["x_m"]) <= FLAW_X_TOL_M
                        rec_rows[true].append((tv, dv, err, ok))
                if d.effect == true and true != "none":
                    improve[true].append((d.fit_before["rmse_N"], d.fit_after["rmse_N"],
                                          d.fit_before["peak_error_percent"], d.fit_after["peak_error_percent"]))
                rows.append(line)
                rus = "" if ru is None else f"  runner-up {ru['name']} x{ru['evidence_ratio']:.3g}" + (" AMBIGUOUS" if ru["ambiguous"] else "")
                print(f"  batch {bi} {geo:8s} true {true:17s}{'' if det else '(small)'} named {d.effect:17s} rmse "
                      f"{line['rmse_before']:7.0f} -> {line['rmse_after']:7.0f} N  ({times[-1]:.1f} s){rus}", flush=True)
        if a.keep:
            import json
            (tmp / "truth.json").write_text(json.dumps(truths, indent=1, default=float))
    cols = labels + ["unexplained"]
    short = {l: l[:8] for l in cols}

    def table(cf, title):
        print()
        print(title)
        print(f"{'':17s}" + "".join(f"{short[c]:>9s}" for c in cols) + "   correct")
        ok_all = n_all = 0
        for r in labels:
            n = sum(cf[(r, c)] for c in cols)
            ok = cf[(r, r)]
            ok_all += ok
            n_all += n
            print(f"{r:17s}" + "".join(f"{cf[(r, c)]:9d}" for c in cols) + f"   {ok}/{n}")
        nn = sum(cf[("none", c)] for c in cols)
        print(f"named right: {ok_all}/{n_all};  false alarms on null records: {nn - cf[('none', 'none')]}/{nn}")

    table(conf, "Confusion table, all records (rows: concealed effect, columns: named effect)")
    table(conf_det, "Confusion table, records whose effect is larger than three normal tolerances "
                    "(benchmarks.synth.effect_size)")
    n_small = sum(1 for r in rows if not r["detectable"])
    print(f"records with an effect below three tolerances (left out of the second table): {n_small}")
    if ambiguous_hit:
        print("answers declared ambiguous with the true effect as the runner-up: "
              + ", ".join(f"{k} {v}" for k, v in ambiguous_hit.items()))
    print("\nParameter recovery (records named right): true vs recovered, tolerance stated in the benchmark")
    for e in effects:
        v = rec_rows.get(e, [])
        if not v:
            continue
        label, _, _, tol, kind = RECOVER[e]
        nok = sum(1 for r in v if r[3])
        errs = np.abs([r[2] for r in v])
        unit = "%" if kind == "rel" else ""
        sc = 100.0 if kind == "rel" else 1.0
        print(f"  {e:17s} {label:24s} within {tol * sc:g}{unit}{' (+ x within 15 mm)' if e == 'flaw' else ''}: "
              f"{nok}/{len(v)};  median |err| {sc * np.median(errs):.3g}{unit}, max {sc * np.max(errs):.3g}{unit}")
        for tv, dv, err, ok in v:
            print(f"      true {tv:10.4g}  recovered {dv:10.4g}  {'ok' if ok else 'OUT'}")
    print("\nFit improvement (records named right): RMSE of the load curve and peak-load error, before -> after")
    for e in effects:
        v = improve.get(e, [])
        if v:
            a_ = np.array(v)
            print(f"  {e:17s} RMSE median {np.median(a_[:, 0]):7.0f} -> {np.median(a_[:, 1]):6.0f} N "
                  f"(-{100 * np.median(1 - a_[:, 1] / a_[:, 0]):.0f} %);  |peak error| median "
                  f"{np.median(np.abs(a_[:, 2])):5.1f} -> {np.median(np.abs(a_[:, 3])):4.1f} %  (n={len(v)})")
    print(f"\ntime per record: median {np.median(times):.1f} s, max {np.max(times):.1f} s "
          f"(simulator {sim.name}, budget {a.budget} calls per candidate)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
