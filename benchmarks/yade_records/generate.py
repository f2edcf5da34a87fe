"""YADE benchmark records for concrete-dem, made by a simulator other than the tool's own.

    python benchmarks/yade_records/generate.py run       # the YADE runs (one at a time, -j1), resumable
    python benchmarks/yade_records/generate.py convert   # YADE output -> record folders + truth files
    python benchmarks/yade_records/generate.py table     # peaks and stiffness against the references

The case list below (packing seeds, effects, their parameters, the dev/heldout split) was fixed
before any case was run or anything was tuned (SPLIT.md).  The heldout batch must never be used
for a decision about the tool.

This file does not import the project's ``dem`` package: the records are independent of the tool.
It needs numpy and PyYAML; the YADE runs need the Debian package ``yade`` (2023.02a).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "out"
RAW = OUT / "raw"  # bulky YADE output (git-ignored)
SCRIPT = HERE / "yade_beam.py"

# ------------------------------------------------------------------------- fixed before any run
#: settings of every YADE run (all classes alike)
YADE_COMMON = {"VEL": "0.1", "RAMP_S": "0.0015", "STOP_FRAC": "0.6", "HEAD_MAX_MM": "0.45",
               "SPHERES_IN_CELL": "1000", "REC_EVERY": "10"}
#: batch -> split.  Batch C is held out: never to be used for a decision.
SPLIT = {"A": "dev", "B": "dev", "C": "heldout"}
#: (batch, case key, effect, YADE environment of the effect, post-processing parameters, packing seed)
CASES = [
    ("A", "ref1", "none", {}, {}, 101),
    ("A", "ref2", "none", {}, {}, 102),
    ("A", "rf", "roller_friction", {"MU": "0.4"}, {}, 103),
    ("A", "flaw", "flaw", {"FLAW_X_MM": "120", "FLAW_DEPTH_MM": "35"}, {}, 104),
    ("A", "sd", "surface_damage", {"SD_THICK_MM": "20", "SD_DAMAGE": "0.5"}, {}, 105),
    ("A", "soft", "softening", {"RELDUCT": "90"}, {}, 106),
    ("A", "scat", "strength_scatter", {"SCATTER_COV": "0.3", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "1107"}, {}, 107),
    ("A", "comp", "compliance", {}, {"extra_compliance_m_per_N": 1.5e-8}, 108),
    ("B", "ref1", "none", {}, {}, 201),
    ("B", "ref2", "none", {}, {}, 202),
    ("B", "rf", "roller_friction", {"MU": "0.25"}, {}, 203),
    ("B", "flaw", "flaw", {"FLAW_X_MM": "-30", "FLAW_DEPTH_MM": "20"}, {}, 204),
    ("B", "sd", "surface_damage", {"SD_THICK_MM": "15", "SD_DAMAGE": "0.6"}, {}, 205),
    ("B", "soft", "softening", {"RELDUCT": "10"}, {}, 206),
    ("B", "scat", "strength_scatter", {"SCATTER_COV": "0.35", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "2107"}, {}, 207),
    ("B", "comp", "compliance", {}, {"extra_compliance_m_per_N": 4e-9}, 208),
    ("C", "ref1", "none", {}, {}, 301),
    ("C", "ref2", "none", {}, {}, 302),
    ("C", "rf", "roller_friction", {"MU": "0.6"}, {}, 303),
    ("C", "flaw", "flaw", {"FLAW_X_MM": "-100", "FLAW_DEPTH_MM": "40"}, {}, 304),
    ("C", "sd", "surface_damage", {"SD_THICK_MM": "25", "SD_DAMAGE": "0.4"}, {}, 305),
    ("C", "soft", "softening", {"RELDUCT": "70"}, {}, 306),
    ("C", "scat", "strength_scatter", {"SCATTER_COV": "0.25", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "3107"}, {}, 307),
    ("C", "comp", "compliance", {}, {"extra_compliance_m_per_N": 1.0e-8}, 308),
]
#: seed of the shuffle that gives the effect records their numbers (beam1..6) within a batch
ID_SHUFFLE_SEED = 20240601
#: seed of every record's measurement-chain draws: NOISE_SEED_BASE + packing seed
NOISE_SEED_BASE = 7_000_000


def yade_env(batch, key, effect, env, seed):
    e = dict(os.environ)
    for k in list(e):
        if k in ("MU", "FLAW_X_MM", "FLAW_DEPTH_MM", "SD_THICK_MM", "SD_DAMAGE", "RELDUCT", "SCATTER_COV",
                 "SCATTER_CORR_MM", "SCATTER_SEED", "GRAVITY", "SETTLE_MS", "SPHERES", "EFFECT", "OUT", "SEED"):
            del e[k]
    e.update(YADE_COMMON)
    e.update(env)
    e["EFFECT"] = "none" if effect == "compliance" else effect  # compliance: a machine property, added later
    e["SEED"] = str(seed)
    e["OUT"] = str(RAW / f"{batch}_{key}")
    e["OMP_NUM_THREADS"] = "1"
    return e


def cmd_run(only=None):
    RAW.mkdir(parents=True, exist_ok=True)
    log = RAW / "runs.jsonl"
    for batch, key, effect, env, post, seed in CASES:
        name = f"{batch}_{key}"
        if only and name not in only:
            continue
        d = RAW / name
        if (d / "summary.json").exists():
            continue
        if d.exists():
            shutil.rmtree(d)
        d.mkdir(parents=True)
        t0, c0 = time.time(), os.times()
        with open(d / "yade.log", "w") as fh:
            rc = subprocess.call(["yade", "-n", "-x", "-j1", str(SCRIPT)], env=yade_env(batch, key, effect, env, seed),
                                 stdout=fh, stderr=subprocess.STDOUT, cwd=d)
        c1 = os.times()
        cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
        rec = {"case": name, "rc": rc, "wall_s": time.time() - t0, "cpu_s": cpu}
        with open(log, "a") as fh:
            fh.write(json.dumps(rec) + "\n")
        print(json.dumps(rec), flush=True)
        if rc != 0 or not (d / "summary.json").exists():
            print(f"YADE failed on {name}: see {d / 'yade.log'}", file=sys.stderr)
            return 1
    return 0


def cmd_convert():
    raise NotImplementedError


def cmd_table():
    raise NotImplementedError


def main(argv):
    if not argv or argv[0] not in ("run", "convert", "table"):
        print(__doc__)
        return 2
    if argv[0] == "run":
        return cmd_run(set(argv[1:]) or None)
    return cmd_convert() if argv[0] == "convert" else cmd_table()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
