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
#: batch -> split.  Batch J is held out: never to be used for a decision.  Batches D-I were held
#: out until their one scoring (D-G 2026-12-21, H and I 2026-12-22) and are dev data now.  Batch C was the
#: held-out batch until its one scoring (2026-12-17); having been looked at, it is dev data now
#: (SPLIT.md).  Its folder stays under out/heldout/C so that earlier figures can be re-run.
SPLIT = {"A": "dev", "B": "dev", "C": "dev", "D": "dev", "E": "dev", "F": "dev", "G": "dev", "H": "dev",
         "I": "dev", "J": "heldout"}
#: where a batch's records live (out/<folder>/<batch>/): the split they were made for
FOLDER = {"A": "dev", "B": "dev", "C": "heldout", "D": "heldout2", "E": "heldout3", "F": "heldout4",
          "G": "heldout5", "H": "heldout6", "I": "heldout7", "J": "heldout8"}
def draw_batch(seed: int) -> dict:
    """The effect parameters of a batch by batch E's rule (SPLIT.md): each drawn once from
    numpy default_rng(seed), in this order, uniform over batches A-C's range: mu 0.25-0.6; the flaw
    side -1 or +1, |x| 30-120 mm, depth 20-40 mm; the damaged layer 15-25 mm x 0.4-0.6; the
    softening direction -1 or +1 and factor 2-3 (relDuctility 30 x or / it); cov 0.25-0.35;
    compliance 4e-9-1.5e-8 m/N; rounded as the batches print them.  draw_batch(20261221) and
    draw_batch(20261224) give batches E's and H's values."""
    import numpy as np

    r = np.random.default_rng(seed)
    mu = r.uniform(0.25, 0.6)
    side = int(r.choice([-1, 1]))
    x, depth = r.uniform(30, 120), r.uniform(20, 40)
    thick, dmg = r.uniform(15, 25), r.uniform(0.4, 0.6)
    sdir = int(r.choice([-1, 1]))
    f = r.uniform(2, 3)
    cov, comp = r.uniform(0.25, 0.35), r.uniform(4e-9, 1.5e-8)
    return {"mu": round(mu, 2), "flaw_x_mm": round(side * x), "flaw_depth_mm": round(depth),
            "sd_thick_mm": round(thick), "sd_damage": round(dmg, 2),
            "rel_ductility": round(30 * f if sdir > 0 else 30 / f, 1), "cov": round(cov, 2),
            "compliance_m_per_N": float(f"{comp:.3g}")}


def _drawn_cases(batch: str, p: dict, seed0: int, field_seed: str) -> list:
    """The ten cases of a batch drawn by E's rule (:func:`draw_batch` values ``p``): two
    references, the six effects, two normal beams, packing seeds seed0 + 1 ... seed0 + 10."""
    return [
        (batch, "ref1", "none", {}, {}, seed0 + 1),
        (batch, "ref2", "none", {}, {}, seed0 + 2),
        (batch, "rf", "roller_friction", {"MU": f"{p['mu']:g}"}, {}, seed0 + 3),
        (batch, "flaw", "flaw", {"FLAW_X_MM": f"{p['flaw_x_mm']:g}", "FLAW_DEPTH_MM": f"{p['flaw_depth_mm']:g}"}, {},
         seed0 + 4),
        (batch, "sd", "surface_damage", {"SD_THICK_MM": f"{p['sd_thick_mm']:g}", "SD_DAMAGE": f"{p['sd_damage']:g}"},
         {}, seed0 + 5),
        (batch, "soft", "softening", {"RELDUCT": f"{p['rel_ductility']:g}"}, {}, seed0 + 6),
        (batch, "scat", "strength_scatter", {"SCATTER_COV": f"{p['cov']:g}", "SCATTER_CORR_MM": "50",
                                             "SCATTER_SEED": field_seed}, {}, seed0 + 7),
        (batch, "comp", "compliance", {}, {"extra_compliance_m_per_N": p["compliance_m_per_N"]}, seed0 + 8),
        (batch, "null1", "none", {}, {}, seed0 + 9),
        (batch, "null2", "none", {}, {}, seed0 + 10),
    ]


#: batch I's parameters (E's rule, drawn before any I run)
_I = draw_batch(20261225)
#: batch J's parameters (E's rule, drawn before any J run and before I's one scoring)
_J = draw_batch(20261226)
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
    # batch D (2026-12-21, held out): every effect parameter the mean of batches A-C's, rounded
    # (a rule fixed before any D run; the flaw on the + side at the mean |x|), new seeds 401-408
    ("D", "ref1", "none", {}, {}, 401),
    ("D", "ref2", "none", {}, {}, 402),
    ("D", "rf", "roller_friction", {"MU": "0.42"}, {}, 403),
    ("D", "flaw", "flaw", {"FLAW_X_MM": "83", "FLAW_DEPTH_MM": "32"}, {}, 404),
    ("D", "sd", "surface_damage", {"SD_THICK_MM": "20", "SD_DAMAGE": "0.5"}, {}, 405),
    ("D", "soft", "softening", {"RELDUCT": "57"}, {}, 406),
    ("D", "scat", "strength_scatter", {"SCATTER_COV": "0.3", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "4107"}, {}, 407),
    ("D", "comp", "compliance", {}, {"extra_compliance_m_per_N": 9.7e-9}, 408),
    # two normal beams among the effect records (added before any D record was converted or
    # diagnosed): null cases diagnosed against the two references, as a user's normal beam would be
    ("D", "null1", "none", {}, {}, 409),
    ("D", "null2", "none", {}, {}, 410),
    # batch E (2026-12-21, held out; D was scored once and is dev data now).  Rule fixed before any
    # E run: each parameter drawn once from numpy default_rng(20261221), in this order, uniform
    # over batches A-C's range (mu 0.25-0.6; flaw side +-1, |x| 30-120 mm, depth 20-40 mm; surface
    # damage 15-25 mm x 0.4-0.6; softening: relDuctility 30 x or / a factor 2-3, direction +-1;
    # cov 0.25-0.35; compliance 4e-9-1.5e-8 m/N), rounded; new seeds 501-510, two normal beams
    ("E", "ref1", "none", {}, {}, 501),
    ("E", "ref2", "none", {}, {}, 502),
    ("E", "rf", "roller_friction", {"MU": "0.54"}, {}, 503),
    ("E", "flaw", "flaw", {"FLAW_X_MM": "-100", "FLAW_DEPTH_MM": "24"}, {}, 504),
    ("E", "sd", "surface_damage", {"SD_THICK_MM": "16", "SD_DAMAGE": "0.55"}, {}, 505),
    ("E", "soft", "softening", {"RELDUCT": "10.7"}, {}, 506),
    ("E", "scat", "strength_scatter", {"SCATTER_COV": "0.28", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "5107"}, {}, 507),
    ("E", "comp", "compliance", {}, {"extra_compliance_m_per_N": 1.39e-8}, 508),
    ("E", "null1", "none", {}, {}, 509),
    ("E", "null2", "none", {}, {}, 510),
    # batch F (2026-12-21, held out; E was scored once and is dev data now): E's rule with
    # numpy default_rng(20261222), drawn before any F run; new seeds 601-610, two normal beams
    ("F", "ref1", "none", {}, {}, 601),
    ("F", "ref2", "none", {}, {}, 602),
    ("F", "rf", "roller_friction", {"MU": "0.42"}, {}, 603),
    ("F", "flaw", "flaw", {"FLAW_X_MM": "34", "FLAW_DEPTH_MM": "37"}, {}, 604),
    ("F", "sd", "surface_damage", {"SD_THICK_MM": "20", "SD_DAMAGE": "0.44"}, {}, 605),
    ("F", "soft", "softening", {"RELDUCT": "71"}, {}, 606),
    ("F", "scat", "strength_scatter", {"SCATTER_COV": "0.34", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "6107"}, {}, 607),
    ("F", "comp", "compliance", {}, {"extra_compliance_m_per_N": 1.07e-8}, 608),
    ("F", "null1", "none", {}, {}, 609),
    ("F", "null2", "none", {}, {}, 610),
    # batch G (2026-12-21, held out for the next change of the procedure; F was scored once and
    # is dev data now): E's rule with numpy default_rng(20261223), drawn before any G run; new
    # seeds 701-710, two normal beams
    ("G", "ref1", "none", {}, {}, 701),
    ("G", "ref2", "none", {}, {}, 702),
    ("G", "rf", "roller_friction", {"MU": "0.44"}, {}, 703),
    ("G", "flaw", "flaw", {"FLAW_X_MM": "117", "FLAW_DEPTH_MM": "33"}, {}, 704),
    ("G", "sd", "surface_damage", {"SD_THICK_MM": "23", "SD_DAMAGE": "0.55"}, {}, 705),
    ("G", "soft", "softening", {"RELDUCT": "62.2"}, {}, 706),
    ("G", "scat", "strength_scatter", {"SCATTER_COV": "0.3", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "7107"}, {}, 707),
    ("G", "comp", "compliance", {}, {"extra_compliance_m_per_N": 1.2e-8}, 708),
    ("G", "null1", "none", {}, {}, 709),
    ("G", "null2", "none", {}, {}, 710),
    # batch H (2026-12-21, held out for the next change; G was scored once and is dev data now):
    # E's rule with numpy default_rng(20261224), drawn before any H run; seeds 801-810
    ("H", "ref1", "none", {}, {}, 801),
    ("H", "ref2", "none", {}, {}, 802),
    ("H", "rf", "roller_friction", {"MU": "0.5"}, {}, 803),
    ("H", "flaw", "flaw", {"FLAW_X_MM": "-79", "FLAW_DEPTH_MM": "21"}, {}, 804),
    ("H", "sd", "surface_damage", {"SD_THICK_MM": "18", "SD_DAMAGE": "0.54"}, {}, 805),
    ("H", "soft", "softening", {"RELDUCT": "69.1"}, {}, 806),
    ("H", "scat", "strength_scatter", {"SCATTER_COV": "0.25", "SCATTER_CORR_MM": "50", "SCATTER_SEED": "8107"}, {}, 807),
    ("H", "comp", "compliance", {}, {"extra_compliance_m_per_N": 1.4e-8}, 808),
    ("H", "null1", "none", {}, {}, 809),
    ("H", "null2", "none", {}, {}, 810),
    # batch I (2026-12-22, made before H's one scoring, held out for the change after it): E's
    # rule, draw_batch(20261225) (which gives E's and H's values back from their seeds), drawn
    # before any I run; seeds 901-910
    *_drawn_cases("I", _I, 900, "9107"),
    # batch J (2026-12-22, written before I's one scoring, held out for the change after it): E's
    # rule, draw_batch(20261226); seeds 1001-1010
    *_drawn_cases("J", _J, 1000, "10107"),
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


# ------------------------------------------------------------------- statements of every record
#: the specimen and setup of the YADE beam (yade_beam.py), mm
SPECIMEN = {"length_mm": 535.0, "width_mm": 105.0, "depth_mm": 105.0}
SPAN_MM, LOAD_SPAN_MM = 450.0, 150.0
#: the material statement of every record of every batch (one YADE material): the peer's prism
#: runs of the same CPM parameters (shared/peers/yade/README.md): E 27.98 / 27.76 GPa (tension /
#: compression), fc 27.0 MPa, direct tension 3.24 and 3.66 MPa on two packings (mean 3.45 MPa),
#: stated as a splitting strength 3.45 / 0.9 = 3.8 MPa (CEB-FIP MC90: fct = 0.9 fct,sp); poisson
#: 0.2 is the CPM kT/kN ratio, not a measured macroscopic value; density 2500 kg/m3 is the
#: spheres' material density (the runs have no gravity).
MATERIAL = {"E_GPa": 27.9, "poisson": 0.2, "density_kg_m3": 2500.0, "fc_MPa": 27.0, "ft_split_MPa": 3.8}
NOTES = ("Synthetic benchmark record, not a measurement: simulated with YADE 2023.02a (CPM law) by "
         "benchmarks/yade_records (generate.py); measurement noise added")
#: measurement chain, drawn per record from the same distributions for every class
CHAIN = {
    "rate_mm_per_s": (0.0008, 0.0016),     # stated crosshead rate, uniform
    "rate_actual_factor": (0.98, 1.02),    # the machine's actual rate / stated, uniform
    "logger_hz": (2.0, 4.0),               # sampling frequency, uniform (thinned to <= 2000 rows)
    "t_start_s": (0.5, 3.0),               # logger time of the first sample, uniform
    "load_noise_N": (8.0, 25.0),           # white noise sd on the load, uniform
    "load_offset_sd_N": 5.0,               # zero offset of the load cell, normal
    "crosshead_noise_mm": (0.3e-3, 1.0e-3),  # white noise sd on the crosshead, uniform
    "deflection_noise_mm": (0.2e-3, 0.6e-3),  # white noise sd on the net deflection (yoke LVDT), uniform
    "normal_compliance_m_per_N": 3e-9,     # the lab's machine + seating compliance ...
    "normal_compliance_log_sd": 0.08,      # ... re-seating scatter from test to test, log-normal
}
MAX_ROWS = 2000


def _ids():
    """case name -> record id; effect records numbered beam1..6 in a seeded shuffled order."""
    rng = np.random.default_rng(ID_SHUFFLE_SEED)
    out = {}
    for batch in SPLIT:
        eff = [k for b, k, *_ in CASES if b == batch and not k.startswith("ref")]
        for n, j in enumerate(rng.permutation(len(eff)), 1):
            out[f"{batch}_{eff[j]}"] = f"y{batch}_beam{n}"
        for b, k, *_ in CASES:
            if b == batch and k.startswith("ref"):
                out[f"{batch}_{k}"] = f"y{batch}_{k}"
    return out


def find_cracks(dmg, depth=0.105, xc=0.2675, kappa_min=10.0, link=0.012, min_height=0.2):
    """Cracks from the damage field: bonds with kappa > kappa_min eps0, single-linkage clusters
    (contact points closer than ``link``); a cluster is a crack when it starts at the bottom face
    (lowest point < 0.15 depth) and rises at least ``min_height`` of the depth.  x: mean x of the
    cluster's points in the bottom 0.3 depth (where a crack is seen on the tension face), mm from
    mid-span; height: its highest point, mm above the bottom face.  Sorted by height, highest first."""
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree
    pts = dmg[dmg[:, 4] > kappa_min, :3]
    if len(pts) == 0:
        return []
    pairs = cKDTree(pts).query_pairs(link, output_type="ndarray")
    from scipy.sparse import coo_matrix
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(pts), len(pts))) if len(pairs) else \
        coo_matrix((len(pts), len(pts)))
    n, lab = connected_components(g, directed=False)
    out = []
    for c in range(n):
        p = pts[lab == c]
        if p[:, 2].min() > 0.15 * depth or np.ptp(p[:, 2]) < min_height * depth:
            continue
        low = p[p[:, 2] < 0.3 * depth]
        out.append({"x_mm": float((low[:, 0].mean() - xc) * 1e3), "height_mm": float(min(p[:, 2].max(), depth) * 1e3),
                    "n_bonds": int(len(p))})
    return sorted(out, key=lambda c: -c["height_mm"])


def _stiffness(x, P, lo=0.1, hi=0.4):
    """slope (N/mm) of load on displacement over lo..hi of the peak on the rising branch"""
    i = int(np.argmax(P))
    sel = np.zeros(len(P), bool)
    sel[: i + 1] = True
    sel &= (P >= lo * P[i]) & (P <= hi * P[i])
    return float(np.polyfit(x[sel], P[sel], 1)[0])


def convert_one(batch, key, effect, env, post, seed, rid):
    import yaml
    raw = RAW / f"{batch}_{key}"
    summ = json.loads((raw / "summary.json").read_text())
    c = np.loadtxt(raw / "curve.csv", delimiter=",", skiprows=1)
    t_y, head, defl, F, R = c.T
    rng = np.random.default_rng(NOISE_SEED_BASE + seed)
    U = lambda k: float(rng.uniform(*CHAIN[k]))
    rate = U("rate_mm_per_s")
    rate_act = rate * U("rate_actual_factor")
    fs = U("logger_hz")
    t_start = U("t_start_s")
    sP, sx, sd = U("load_noise_N"), U("crosshead_noise_mm"), U("deflection_noise_mm")
    P_off = float(rng.normal(0.0, CHAIN["load_offset_sd_N"]))
    C0 = CHAIN["normal_compliance_m_per_N"] * math.exp(float(rng.normal(0.0, CHAIN["normal_compliance_log_sd"])))
    C = C0 + float(post.get("extra_compliance_m_per_N", 0.0))
    # springs in series: the crosshead = the beam's load-zone displacement + C x load
    xh = (head + C * F) * 1e3  # mm
    # crosshead control, quasi-static (CPM is rate independent): the machine advances the crosshead
    # at a constant rate; where the YADE curve's crosshead would go back (a snap-back through the
    # machine spring) the real test jumps at constant crosshead: those rows are dropped
    keep = np.ones(len(xh), bool)
    run = -np.inf
    for i, v in enumerate(xh):
        if v > run:
            run = v
        else:
            keep[i] = False
    xh_k, F_k, d_k = xh[keep], F[keep], defl[keep] * 1e3
    xh_k = xh_k - xh_k[0]
    t_lab = t_start + xh_k / rate_act
    dur = t_lab[-1] - t_lab[0]
    fs = min(fs, (MAX_ROWS - 1) / dur)
    ts = t_lab[0] + np.arange(0.0, dur, 1.0 / fs)
    n = len(ts)
    P_s = np.interp(ts, t_lab, F_k) + P_off + rng.normal(0.0, sP, n)
    x_s = np.interp(ts, t_lab, xh_k) + rng.normal(0.0, sx, n)
    d_s = np.interp(ts, t_lab, d_k) + rng.normal(0.0, sd, n)
    dmg = np.loadtxt(raw / "damage.csv", delimiter=",", skiprows=1, ndmin=2)
    cracks = find_cracks(dmg)
    folder = OUT / FOLDER[batch] / batch / rid
    folder.mkdir(parents=True, exist_ok=True)
    doc = {"id": rid, "specimen": dict(SPECIMEN),
           "setup": {"span_mm": SPAN_MM, "load_span_mm": LOAD_SPAN_MM, "rate_mm_per_s": round(rate, 6),
                     "loading": "crosshead"},
           "material": dict(MATERIAL), "notes": NOTES}
    (folder / "record.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    with open(folder / "curve.csv", "w") as fh:
        fh.write("time_s,load_N,crosshead_mm,deflection_mm\n")
        for r in zip(ts, P_s, x_s, d_s):
            fh.write("%.3f,%.2f,%.6f,%.6f\n" % r)
    with open(folder / "cracks.csv", "w") as fh:
        fh.write("x_mm,height_mm\n")
        for k in cracks:
            fh.write("%.1f,%.1f\n" % (k["x_mm"], k["height_mm"]))
    # failure mode: a flexural crack through most of the depth, inside the span
    main = cracks[0] if cracks else None
    top = dmg[(dmg[:, 4] > 10.0) & (dmg[:, 2] > 0.105 - 0.02)]
    flexural = bool(main and main["height_mm"] >= 0.5 * SPECIMEN["depth_mm"] and abs(main["x_mm"]) < SPAN_MM / 2 - 30)
    truth = {"id": rid, "split": SPLIT[batch], "batch": batch, "case": key, "effect": effect,
             "effect_parameters": {**{k: float(v) for k, v in env.items()}, **post},
             "reference": key.startswith("ref"), "packing_seed": seed,
             "measurement_chain": {"rate_mm_per_s_stated": rate, "rate_mm_per_s_actual": rate_act, "logger_hz": fs,
                                   "t_start_s": t_start, "load_noise_N": sP, "load_offset_N": P_off,
                                   "crosshead_noise_mm": sx, "deflection_noise_mm": sd,
                                   "normal_compliance_m_per_N": C0, "total_compliance_m_per_N": C,
                                   "rows": n, "yade_rows_dropped_snapback": int((~keep).sum())},
             "noise_free": {"peak_load_N": float(F.max()), "head_at_peak_mm": float(head[np.argmax(F)] * 1e3),
                            "stiffness_head_N_per_mm": _stiffness(head * 1e3, F),
                            "stiffness_crosshead_N_per_mm": _stiffness(xh, F),
                            "stiffness_deflection_N_per_mm": _stiffness(defl * 1e3, F),
                            "final_load_fraction": float(F[-1] / F.max())},
             "cracks": cracks, "failure": {"flexural": flexural,
                                           "bonds_kappa_gt_10_within_20mm_of_top": int(len(top)),
                                           "bonds_kappa_gt_10": int((dmg[:, 4] > 10).sum())},
             "yade": {k: summ[k] for k in ("n_spheres", "n_bonds", "steps", "dt", "pack_s", "run_s", "cpu_s",
                                           "solid_fraction", "effect_info", "friction_max_total_N", "vel_m_per_s")}}
    tdir = OUT / FOLDER[batch] / batch / "truth"
    tdir.mkdir(parents=True, exist_ok=True)
    (tdir / f"{rid}.json").write_text(json.dumps(truth, indent=1))
    return truth


def cmd_convert():
    import yaml
    ids = _ids()
    done = []
    for batch, key, effect, env, post, seed in CASES:
        if not (RAW / f"{batch}_{key}" / "summary.json").exists():
            print(f"skip {batch}_{key}: no YADE output yet")
            continue
        done.append(convert_one(batch, key, effect, env, post, seed, ids[f"{batch}_{key}"]))
    for batch in SPLIT:
        recs = [t for t in done if t["batch"] == batch]
        if not recs:
            continue
        refs = [t["id"] for t in recs if t["reference"]]
        comp = {t["id"]: ([r for r in refs if r != t["id"]] if t["reference"] else list(refs)) for t in
                sorted(recs, key=lambda t: t["id"])}
        (OUT / FOLDER[batch] / batch / "companions.yaml").write_text(
            "# companion (reference) records of each record, folders relative to this folder\n"
            + yaml.safe_dump(comp, sort_keys=False))
    return cmd_table()


def cmd_table():
    """The truth table (out/table.md) of the dev batches.  A held-out batch is not tabulated: its
    truths stay in its truth files until its one scoring (an earlier version printed and committed
    every batch's rows, held-out ones included)."""
    rows = []
    held = []
    for batch in SPLIT:
        tdir = OUT / FOLDER[batch] / batch / "truth"
        if not tdir.exists():
            continue
        if SPLIT[batch] == "heldout":
            held.append(batch)
            continue
        ts = [json.loads(p.read_text()) for p in sorted(tdir.glob("*.json"))]
        refs = [t for t in ts if t["reference"]]
        if not refs:
            continue
        pk0 = np.mean([t["noise_free"]["peak_load_N"] for t in refs])
        kx0 = np.mean([t["noise_free"]["stiffness_crosshead_N_per_mm"] for t in refs])
        kd0 = np.mean([t["noise_free"]["stiffness_deflection_N_per_mm"] for t in refs])
        for t in sorted(ts, key=lambda t: (not t["reference"], t["id"])):
            nf = t["noise_free"]
            par = ", ".join(f"{k} {v:g}" for k, v in t["effect_parameters"].items() if k != "SCATTER_SEED")
            cr = "; ".join(f"{c['x_mm']:+.0f}/{c['height_mm']:.0f}" for c in t["cracks"][:3])
            rows.append(f"| {t['id']} | {t['split']} | {t['effect']}{' (ref)' if t['reference'] else ''} | {par} | "
                        f"{nf['peak_load_N'] / 1e3:.2f} | {nf['peak_load_N'] / pk0 - 1:+.1%} | "
                        f"{nf['stiffness_crosshead_N_per_mm'] / kx0 - 1:+.1%} | {nf['stiffness_deflection_N_per_mm'] / kd0 - 1:+.1%} | "
                        f"{nf['final_load_fraction']:.2f} | {cr} | {'yes' if t['failure']['flexural'] else 'NO'} | "
                        f"{t['yade']['cpu_s']:.0f} |")
    head = ("| id | split | true effect | parameters | peak kN | peak vs refs | k crosshead vs refs | "
            "k deflection vs refs | end load / peak | cracks x/height mm | flexural | YADE CPU s |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|")
    text = head + "\n" + "\n".join(rows)
    if held:
        text += f"\n\nHeld out, not tabulated: batch(es) {', '.join(held)}."
    (OUT / "table.md").write_text(text + "\n")
    print(text)
    return 0


def main(argv):
    if not argv or argv[0] not in ("run", "convert", "table"):
        print(__doc__)
        return 2
    if argv[0] == "run":
        return cmd_run(set(argv[1:]) or None)
    return cmd_convert() if argv[0] == "convert" else cmd_table()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
