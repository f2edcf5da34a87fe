"""Diagnosis benchmark on records made by another simulator: YADE 2023.02a four-point CPM beams
with the effects built into YADE (benchmarks/yade_records/, its SPLIT.md fixes the dev/heldout
split before any run).  Not circular: neither the records nor the references come from a
simulator the diagnosis uses, and each record is diagnosed against its batch's two references
(companions.yaml) exactly as ``python -m dem diagnose REC --reference R1 R2`` does.

The truth files (``truth/<id>.json``, outside the record folders) are read only after every
record of a split has been diagnosed, to score.  The heldout split is scored and printed first;
``--split dev`` scores only the dev split (the one used while developing).  Splits
(:data:`SPLIT_FOLDERS`): dev = batches A–I (C–I were held out until their one scoring, on
2026-12-17, 2026-12-21 and 2026-12-22), heldout = batch J (2026-12-22, not yet scored).  On dev, every reference is also diagnosed against
each other batch's two references (the cross-batch nulls).

    python benchmarks/bench_diagnosis_yade.py [--split heldout|dev|all] [--simulator hinge|dem]
        [--budget N] [--batches A,B] [--no-cross] [--also-without yJ_beam8] [--json OUT]

Printed: one line per record (split, batch, id, named effect, its posterior probability, the true
effect once scored), then per split the number named right, the false alarms among the nulls
(the references, each diagnosed against the other) and the confusion table (rows: true effect,
columns: named).
"""
from __future__ import annotations

import pathlib as _pathlib
import sys as _sys

_sys.path.insert(0, str(_pathlib.Path(__file__).resolve().parents[1]))

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path

import yaml

from dem.diagnosis.core import diagnose
from dem.diagnosis.registry import make_simulator

ROOT = Path(__file__).resolve().parent / "yade_records" / "out"


#: the batch folders of each split (yade_records/SPLIT.md): batches C–I were held out until their
#: one scoring (C on 2026-12-17, D–G on 2026-12-21, H and I on 2026-12-22) and are dev data since;
#: batch J (written 2026-12-22, before I's scoring, not yet scored) is held out
SPLIT_FOLDERS = {"dev": ["dev/A", "dev/B", "heldout/C", "heldout2/D", "heldout3/E", "heldout4/F", "heldout5/G",
                         "heldout6/H", "heldout7/I"],
                 "heldout": ["heldout8/J"]}


def batches(split: str, only=None) -> list[Path]:
    return [ROOT / f for f in SPLIT_FOLDERS[split] if (ROOT / f / "companions.yaml").is_file()
            and (not only or Path(f).name in only)]


def _refs(b: Path) -> list[str]:
    return sorted(r for r in yaml.safe_load((b / "companions.yaml").read_text()) if "_ref" in r)


def run_split(split: str, simulator, budget: int, cache_dir, only=None, cross: bool = True) -> list[dict]:
    """Diagnose every record of ``split`` (no truth read here).  Then, where the split has two or
    more batches, the cross-batch nulls: each batch's references diagnosed against every other
    batch's two (every batch is the same YADE model on other packings, so a reference of one is a
    normal beam for another) — a null diagnosed against two references, as a user's normal beam
    would be (within a batch a reference has only the other one)."""
    rows = []
    bs = batches(split, only)
    jobs = []
    for b in bs:
        comp = yaml.safe_load((b / "companions.yaml").read_text())
        jobs += [(b, rid, b.name, [b / r for r in comp[rid]]) for rid in sorted(comp)]
    for b in bs if cross else []:
        for nb in bs:
            if nb is not b:
                jobs += [(b, rid, f"{b.name}/{nb.name}", [nb / r for r in _refs(nb)]) for rid in _refs(b)]
    for b, rid, label, refs in jobs:
        t0 = time.perf_counter()
        d = diagnose(b / rid, simulator, references=refs, budget=budget, cache_dir=cache_dir)
        rows.append({"split": split, "batch": label, "folder": str(b), "id": rid, "named": d.effect,
                     "posterior": d.posterior.get(d.effect) if getattr(d, "posterior", None) else None,
                     "runner_up": (d.runner_up or {}).get("name"), "reason": d.reason,
                     "seconds": time.perf_counter() - t0})
        print(f"{split:8s} {label} {rid:10s} named {d.effect:17s} "
              f"p={rows[-1]['posterior'] if rows[-1]['posterior'] is not None else float('nan'):.3f}  "
              f"({rows[-1]['seconds']:.1f} s)", flush=True)
    return rows


#: "three normal tolerances" of the issue's goal, on the noise-free figures of the truth file
#: against the mean of the batch's two references: the peak by 3 × the ASTM C78 single-operator
#: CoV (locate.TAU_PEAK), either stiffness (crosshead, net deflection) by 3 × locate.TAU_STIFFNESS,
#: or a crack outside the middle third (|x| > load span / 2) by more than 3 × the crack-position
#: tolerance 0.1·depth (locate.CRACK_SIGMA_REL), at least simulator.OUTSIDE_CRACK_MIN_HEIGHT of
#: the depth high (the crack the diagnosis itself takes as an ASTM C78 finding)
THREE_TOL = 3.0


def exceeds_three_tolerances(t: dict, refs: list[dict], half_mm: float, depth_mm: float) -> tuple[bool, str]:
    """Whether a record's effect exceeds three normal tolerances in some regime (THREE_TOL), and
    in which; read from the truth files only (after every diagnosis).  half_mm, depth_mm: the
    record's load span / 2 and depth."""
    from dem.diagnosis.locate import CRACK_SIGMA_REL, TAU_PEAK, TAU_STIFFNESS
    from dem.diagnosis.simulator import OUTSIDE_CRACK_MIN_HEIGHT

    nf = t["noise_free"]
    why = []
    for key, tol, name in (("peak_load_N", TAU_PEAK, "peak"), ("stiffness_crosshead_N_per_mm", TAU_STIFFNESS,
                                                                 "crosshead stiffness"),
                           ("stiffness_deflection_N_per_mm", TAU_STIFFNESS, "net stiffness")):
        ref = sum(r["noise_free"][key] for r in refs) / len(refs)
        d = nf[key] / ref - 1.0
        if abs(d) > THREE_TOL * tol:
            why.append(f"{name} {100 * d:+.1f} %")
    half, depth = half_mm, depth_mm
    for c in t.get("cracks", []):
        if abs(c["x_mm"]) - half > THREE_TOL * CRACK_SIGMA_REL * depth and c["height_mm"] >= OUTSIDE_CRACK_MIN_HEIGHT * depth:
            why.append(f"crack at {c['x_mm']:+.0f} mm")
    return bool(why), ", ".join(why)


def score(rows: list[dict]) -> dict:
    """Read the truth of each diagnosed record and count: right, false alarms, confusion; and the
    same for the effect records whose effect exceeds three normal tolerances
    (:func:`exceeds_three_tolerances`), the population of the issue's goal."""
    truths = {}
    for r in rows:
        t = json.loads((Path(r["folder"]) / "truth" / f"{r['id']}.json").read_text())
        truths[(r["folder"], r["id"])] = t
        r["truth"] = t["effect"]
    batch_refs: dict[str, list[dict]] = {}  # folder -> its two references' truths
    for r in rows:
        if r["truth"] == "none":
            r["exceeds_3_tol"], r["exceeds_why"] = False, ""
            continue
        if r["folder"] not in batch_refs:
            ts = [json.loads(p.read_text()) for p in sorted((Path(r["folder"]) / "truth").glob("*.json"))]
            batch_refs[r["folder"]] = [t for t in ts if t["reference"]]
        refs = batch_refs[r["folder"]]
        ry = yaml.safe_load((Path(r["folder"]) / r["id"] / "record.yaml").read_text())
        r["exceeds_3_tol"], r["exceeds_why"] = exceeds_three_tolerances(
            truths[(r["folder"], r["id"])], refs, 0.5 * float(ry["setup"]["load_span_mm"]),
            float(ry["specimen"]["depth_mm"]))
    conf = defaultdict(lambda: defaultdict(int))
    for r in rows:
        conf[r["truth"]][r["named"]] += 1
    nulls = [r for r in rows if r["truth"] == "none"]
    eff = [r for r in rows if r["truth"] != "none"]
    big = [r for r in eff if r["exceeds_3_tol"]]
    return {"right": sum(r["named"] == r["truth"] for r in eff), "effects": len(eff),
            "right_3tol": sum(r["named"] == r["truth"] for r in big), "effects_3tol": len(big),
            "false_alarms": sum(r["named"] != "none" for r in nulls), "nulls": len(nulls),
            "confusion": {k: dict(v) for k, v in conf.items()}}


def table(conf: dict) -> str:
    cols = sorted({c for v in conf.values() for c in v} | set(conf), key=lambda c: (c == "none", c == "unexplained", c))
    rows_ = sorted(conf, key=lambda c: (c == "none", c))
    w = 17
    out = [" " * w + "".join(c[:10].rjust(11) for c in cols) + "    correct"]
    for r in rows_:
        n = sum(conf[r].values())
        out.append(r[:w].ljust(w) + "".join(str(conf[r].get(c, 0)).rjust(11) for c in cols)
                   + f"    {conf[r].get(r, 0)}/{n}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--split", default="all", choices=["all", "heldout", "dev"])
    ap.add_argument("--simulator", default="hinge", choices=["hinge", "dem"])
    ap.add_argument("--budget", type=int, default=40)
    ap.add_argument("--cache-dir", default=None, help="reference-calibration stage files (reused)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--batches", default=None, help="only these batches of the split, comma-separated (e.g. A,D)")
    ap.add_argument("--no-cross", action="store_true", help="leave out the cross-batch nulls")
    ap.add_argument("--also-without", default=None,
                    help="record ids whose truth was seen before the score (SPLIT.md): the split is scored "
                         "again without them (e.g. yJ_beam8)")
    a = ap.parse_args(argv)
    only = set(a.batches.split(",")) if a.batches else None
    sim = make_simulator(a.simulator)
    splits = ["heldout", "dev"] if a.split == "all" else [a.split]
    results = {}
    for s in splits:
        if not batches(s, only):
            print(f"{s}: no records under {', '.join(str(ROOT / f) for f in SPLIT_FOLDERS[s])}")
            continue
        rows = run_split(s, sim, a.budget, a.cache_dir, only, not a.no_cross)
        results[s] = {"rows": rows, **score(rows)}
    for s in splits:
        if s not in results:
            continue
        r = results[s]
        for x in r["rows"]:
            print(f"{s:8s} {x['batch']} {x['id']:10s} true {x['truth']:17s} named {x['named']}")
        for x in r["rows"]:
            if x["truth"] != "none" and not x["exceeds_3_tol"]:
                print(f"{s:8s} {x['batch']} {x['id']:10s} within three normal tolerances ({x['truth']})")
        print(f"\n{s} ({a.simulator}): {r['right']}/{r['effects']} effects named right, "
              f"{r['false_alarms']}/{r['nulls']} false alarms; of the effects exceeding three normal "
              f"tolerances (the goal's population): {r['right_3tol']}/{r['effects_3tol']}")
        print(table(r["confusion"]) + "\n")
        if a.also_without:
            seen = set(a.also_without.split(","))
            r2 = score([x for x in r["rows"] if x["id"] not in seen])
            r["without_seen"] = {k: v for k, v in r2.items() if k != "confusion"}
            print(f"{s} ({a.simulator}) without {', '.join(sorted(seen))}: {r2['right']}/{r2['effects']} effects, "
                  f"{r2['right_3tol']}/{r2['effects_3tol']} of the goal's population, "
                  f"{r2['false_alarms']}/{r2['nulls']} false alarms\n")
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
