"""Concealed-effect records for the benchmark and the tests: a RICHER model than the diagnosis
baseline (Hordijk's exponential softening with random constants c1, c2 instead of MC2010's
bilinear, a random hinge width 0.35–0.65·d instead of 0.5·d, every specimen's own random field of
tensile strength — its "packing seed" — so the crack wanders in the middle third, distributed
pre-peak microcracking the baseline does not have, specimen-to-specimen scatter of E, ft, GF and
of the lab's compliance, a tensile strength off the MC2010 splitting relation by a few %),
measured like a lab: machine compliance in every record, a seating toe and a pre-contact gap, correlated plus
white load noise, displacement noise, uneven sampling, cracks.csv from the model's crack.
Records are written with :func:`dem.lab.records.write_record`; the effect is not in them."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dem.model.concrete import fracture_energy_N_per_m
from dem.lab.records import write_record

from dem.diagnosis.hinge import HingeSimulator, elastic_compliance, nominal_strain_rate
from dem.diagnosis.simulator import SimInput, measure

__all__ = ["Batch", "make_batch", "generate", "effect_size", "EFFECT_RANGES", "GEOMETRIES", "RICHER"]

#: nominal lab compliance, m/N (1e-5 mm/N, as data/records/make_synthetic.py)
LAB_COMPLIANCE = 1e-8

#: geometry (mm): length, width, depth, span, load span
GEOMETRIES = {
    "seed": (504.0, 105.0, 105.0, 450.0, 150.0),
    "astm150": (600.0, 150.0, 150.0, 450.0, 150.0),
    "reference": (400.0, 100.0, 100.0, 300.0, 100.0),
    "slender": (1900.0, 100.0, 80.0, 1800.0, 600.0),
    # a long strip (span/depth 30): its own weight takes 23-28 % off the test load's peak, where on
    # "slender" (span/depth 22.5) it takes 13-15 %, below three tolerances of ASTM C78's precision
    "long": (2500.0, 100.0, 80.0, 2400.0, 800.0),
}

#: benchmark ranges of the concealed effects' parameters (inside the physical bounds of
#: dem.diagnosis.effects, restricted to where the effect is larger than a batch's normal scatter)
EFFECT_RANGES: dict[str, dict[str, tuple[float, float]]] = {
    "compliance": {"factor": (1.0, 3.0)},  # extra compliance / normal lab compliance
    "roller_friction": {"mu": (0.3, 0.6)},
    "strength_scatter": {"cov": (0.15, 0.3)},
    "flaw": {"depth_rel": (0.15, 0.35), "x_rel": (-0.8, 0.8)},  # x as a fraction of the half span
    "surface_damage": {"thickness_rel": (0.12, 0.25), "damage": (0.6, 0.9)},
    "rate_effect": {"rate_mm_per_s": (10.0, 60.0)},
    "self_weight": {"density_kg_m3": (2300.0, 2500.0)},
    "softening": {"GF_factor": (0.3, 0.5)},
}


@dataclass
class Batch:
    """One concrete batch: the material as the lab reports it and as it really is."""

    E_GPa: float
    fc_MPa: float
    ft_split_MPa: float
    ft_true_MPa: float
    GF_true: float
    density: float
    rng: np.random.Generator = field(repr=False)


@dataclass(frozen=True)
class LabChain:
    """How a benchmark's lab measures a mechanical curve (:func:`lab_measurement`): where it stops
    (load below ``stop_load`` x peak, or crosshead beyond ``stop_disp`` x the peak's), its seating
    toe and pre-contact gap [m], samples, a logger-rate switch, white and AR(1) load noise and a
    load offset (fractions of the peak), crosshead and deflection noise [m]."""

    stop_load: float
    stop_disp: float
    toe_mm: tuple
    gap_mm: tuple
    samples: tuple
    switch_at: tuple
    switch_factor: tuple
    white: tuple
    ar1: tuple
    offset: float
    crosshead_noise_m: float
    deflection_noise_m: float


#: the lab of the synthetic (hinge-made) records
LAB_SYNTH = LabChain(stop_load=0.05, stop_disp=1.6, toe_mm=(0.01, 0.04), gap_mm=(0.003, 0.01),
                     samples=(400, 900), switch_at=(0.2, 0.8), switch_factor=(0.4, 2.5), white=(0.003, 0.01),
                     ar1=(0.003, 0.01), offset=0.002, crosshead_noise_m=0.2e-6, deflection_noise_m=0.5e-6)
#: AR(1) coefficient of the correlated load noise
AR1_RHO = 0.9


def lab_measurement(x, P, defl_m, rate_m_per_s: float, rng, lab: LabChain):
    """Measure a mechanical curve (crosshead ``x`` [m], load ``P`` [N], deflection [m]) like a lab:
    it stops after the peak where ``lab`` says, the crosshead runs at ``rate_m_per_s`` through a
    pre-contact gap and a seating toe toe·(1 − exp(−P/(0.05·peak))), the logger samples unevenly
    (exponential intervals whose mean switches once), and load, crosshead and deflection get their
    noise.  Returns (time [s], load [N], crosshead [m], deflection [m], the crosshead where it stopped)."""
    pk = float(P.max())
    ipk = int(np.argmax(P))
    post = np.nonzero((P[ipk:] < lab.stop_load * pk) | (x[ipk:] > lab.stop_disp * x[ipk]))[0]
    end = ipk + (int(post[0]) if post.size else len(P) - 1 - ipk)
    x_end = x[end]
    toe = rng.uniform(*lab.toe_mm) * 1e-3
    gap = rng.uniform(*lab.gap_mm) * 1e-3
    T = (x_end + toe + gap) / rate_m_per_s
    n = int(rng.integers(*lab.samples))
    dt = rng.exponential(1.0, n) * np.where(np.arange(n) < int(rng.uniform(*lab.switch_at) * n), 1.0,
                                            rng.uniform(*lab.switch_factor))
    t = np.cumsum(dt)
    t = t / t[-1] * T
    xc = t * rate_m_per_s  # crosshead, monotone
    # crosshead = gap + x_mech(P) + toe·(1 − exp(−P/Ps)): invert on the model curve
    Ps = 0.05 * pk
    xm_seat = np.maximum.accumulate(x + toe * (1.0 - np.exp(-P / Ps)) + gap)
    xx = np.concatenate([[0.0], xm_seat])
    load = np.interp(xc, xx, np.concatenate([[0.0], P]))
    defl = np.interp(xc, xx, np.concatenate([[0.0], defl_m]))
    sw, sc = rng.uniform(*lab.white) * pk, rng.uniform(*lab.ar1) * pk
    ar = np.zeros(n)
    e = rng.standard_normal(n)
    for i in range(1, n):
        ar[i] = AR1_RHO * ar[i - 1] + math.sqrt(1 - AR1_RHO * AR1_RHO) * e[i]
    load = load + sw * rng.standard_normal(n) + sc * ar + rng.uniform(-lab.offset, lab.offset) * pk
    xc_meas = xc + rng.normal(0.0, lab.crosshead_noise_m, n)
    defl = defl + rng.normal(0.0, lab.deflection_noise_m, n)
    return t, load, xc_meas, defl, x_end


def make_batch(seed: int) -> Batch:
    rng = np.random.default_rng(seed)
    fc = rng.uniform(25.0, 40.0)
    fts = rng.uniform(2.6, 3.4)
    return Batch(E_GPa=rng.uniform(27.0, 34.0), fc_MPa=fc, ft_split_MPa=fts,
                 ft_true_MPa=fts * rng.uniform(0.93, 1.07), GF_true=fracture_energy_N_per_m(fc) * rng.uniform(0.8, 1.25),
                 density=rng.uniform(2300.0, 2450.0), rng=rng)


def effect_size(c0, c1, x0_m: float, x1_m: float, inp: SimInput) -> dict[str, Any]:
    """How much an effect changes a specimen's measured (noise-free) curve: peak change,
    initial-stiffness change (20–45 % of the peak), rms load change on the crosshead range up to
    1.6 x the peak displacement (of the peak), crack shift beyond the middle third (mm); and
    ``detectable``: at least one of them beyond three normal tolerances of the diagnosis (peak
    3 x 5.7 % = ASTM C78's single-operator CoV, stiffness 3 x 5 %, rising-branch curve 15 % of the
    peak, a crack moved 0.3·depth out of the middle third): an effect flagged at two tolerances
    is then seen with about 84 % probability against a specimen's normal scatter; one below two
    tolerances is, by design, one a diagnosis cannot tell from a normal specimen."""
    def slope(c):
        P, x = c.load_N, c.crosshead_m
        j = int(np.argmax(P))
        sel = np.zeros(len(P), bool)
        sel[: j + 1] = True
        sel &= (P >= 0.2 * P[j]) & (P <= 0.45 * P[j])
        return float(np.polyfit(x[sel], P[sel], 1)[0]) if sel.sum() >= 3 else float("nan")
    p0, p1 = float(c0.load_N.max()), float(c1.load_N.max())
    j0 = int(np.argmax(c0.load_N))
    xp = float(c0.crosshead_m[j0])
    xg = np.linspace(0.0, xp, 200)
    P0 = np.interp(xg, c0.crosshead_m, np.maximum.accumulate(c0.load_N))
    P1 = np.interp(xg, c1.crosshead_m, np.maximum.accumulate(c1.load_N))

    def post_work(c):
        j = int(np.argmax(c.load_N))
        xq = np.linspace(float(c.crosshead_m[j]), 1.6 * xp, 200)
        return float(np.trapezoid(np.interp(xq, c.crosshead_m, c.load_N), xq))
    half = 0.5 * inp.load_span_m
    out_mm = 1e3 * max(0.0, abs(x1_m) - max(half, abs(x0_m)))
    d = {"peak_change_percent": 100.0 * (p1 / p0 - 1.0),
         "stiffness_change_percent": 100.0 * (slope(c1) / slope(c0) - 1.0),
         "curve_change_rms_percent": 100.0 * float(np.sqrt(np.mean((P1 - P0) ** 2))) / p0,
         "post_peak_work_change_percent": 100.0 * (post_work(c1) / max(post_work(c0), 1e-30) - 1.0),
         "crack_moved_out_mm": out_mm}
    d["detectable"] = bool(abs(d["peak_change_percent"]) >= 17.1 or abs(d["stiffness_change_percent"]) >= 15.0
                           or d["curve_change_rms_percent"] >= 15.0 or out_mm >= 300.0 * inp.depth_m)
    return d


#: the generator's own "richer model" ranges (the diagnosis baseline knows none of them)
RICHER = {
    "hordijk_c1": (2.5, 3.5), "hordijk_c2": (6.0, 8.0),  # Hordijk (1991): 3, 6.93
    "hinge_width_rel": (0.35, 0.65),  # Olesen: 0.5
    "normal_cov": (0.03, 0.06),  # every specimen's own strength heterogeneity ("packing seed")
    "normal_corr_length_m": (0.03, 0.08),
    "prepeak_beta": (0.0, 0.05),  # distributed pre-peak microcracking: extra displacement at the peak
}


def generate(folder, batch: Batch, effect: str | None, geometry: str = "seed", seed: int = 0,
             rid: str | None = None, params: dict | None = None, packing_seed: int | None = None) -> dict[str, Any]:
    """Write one record; returns the hidden truth {effect, params, ...}.

    The specimen is made by a RICHER model than the diagnosis baseline (see :data:`RICHER`):
    Hordijk softening with random constants, a random hinge width, a random field of tensile
    strength in every specimen (its "packing seed": ``packing_seed``, default ``seed``; cov 3–6 %,
    the crack lands at the weakest section of the constant-moment zone), distributed pre-peak
    microcracking (extra displacement growing as (P/Pmax)^4, up to 5 % of the elastic one at the
    peak), specimen scatter of E, ft, GF and of the lab compliance; measured with a seating toe, a
    pre-contact gap, white + AR(1) load noise, a load-cell zero offset, displacement noise,
    uneven sampling with a change of sampling rate, cracks.csv from the model's crack."""
    rng = np.random.default_rng(seed)
    Lt, b, d, L, Ls = GEOMETRIES[geometry]
    rate_mm_s = rng.uniform(0.001, 0.003)
    E = batch.E_GPa * 1e9 * rng.normal(1.0, 0.03)
    ft = batch.ft_true_MPa * 1e6 * rng.normal(1.0, 0.03)
    GF = batch.GF_true * rng.normal(1.0, 0.05)
    C = LAB_COMPLIANCE * rng.uniform(0.9, 1.1)
    u = {k: float(rng.uniform(*v)) for k, v in RICHER.items()}
    sim = HingeSimulator(softening="hordijk", hinge_width_rel=u["hinge_width_rel"], n_layers=60, n_steps=220,
                         hordijk_c=(u["hordijk_c1"], u["hordijk_c2"]))
    mat = {"E_Pa": E, "nu": 0.2, "ft_Pa": ft, "GF_N_per_m": GF, "density_kg_m3": batch.density,
           "softening": "hordijk"}
    truth: dict[str, Any] = {"effect": effect or "none", "params": {}}
    effects: dict[str, dict] = {
        "strength_scatter": {"cov": u["normal_cov"], "corr_length_m": u["normal_corr_length_m"], "mode": "random"}}
    R = EFFECT_RANGES.get(effect or "", {})
    p = dict(params or {})

    def draw(k):
        return p[k] if k in p else float(rng.uniform(*R[k]))
    if effect == "compliance":
        f = draw("factor")
        truth["params"] = {"compliance_m_per_N": f * LAB_COMPLIANCE}
    elif effect == "roller_friction":
        effects["roller_friction"] = {"mu": draw("mu")}
    elif effect == "strength_scatter":
        effects["strength_scatter"] = {"cov": draw("cov"), "corr_length_m": u["normal_corr_length_m"],
                                       "mode": "random"}
    elif effect == "flaw":
        effects["flaw"] = {"depth_m": draw("depth_rel") * d * 1e-3, "x_m": draw("x_rel") * 0.5 * L * 1e-3}
    elif effect == "surface_damage":
        effects["surface_damage"] = {"thickness_m": draw("thickness_rel") * d * 1e-3, "damage": draw("damage")}
    elif effect == "rate_effect":
        rate_mm_s = draw("rate_mm_per_s")
        effects["rate_effect"] = {"strain_rate_per_s": None}
    elif effect == "self_weight":
        effects["self_weight"] = {"density_kg_m3": draw("density_kg_m3")}
        mat["density_kg_m3"] = effects["self_weight"]["density_kg_m3"]
    elif effect == "softening":
        effects["softening"] = {"GF_factor": draw("GF_factor")}
    elif effect is not None:
        raise ValueError(f"unknown effect {effect!r}")
    inp = SimInput(Lt * 1e-3, b * 1e-3, d * 1e-3, L * 1e-3, Ls * 1e-3, rate_mm_s * 1e-3, material=mat,
                   effects=effects, seed=int(seed if packing_seed is None else packing_seed))
    if effect == "rate_effect":
        truth["params"] = {"strain_rate_per_s": nominal_strain_rate(inp)}
    elif effect not in (None, "compliance"):
        truth["params"] = {k: v for k, v in effects[effect].items() if isinstance(v, (int, float))}
    raw = sim.simulate(inp)
    # the tensile strength of the section that cracked (the specimen's own field, its scatter or a
    # flaw's section): what one specimen's strength_scatter can be checked against
    truth["crack_ft_Pa"] = float(ft * raw.info.get("crack_ft_factor", 1.0))
    Ctot = C + truth["params"].get("compliance_m_per_N", 0.0) if effect == "compliance" else C
    cur = measure(raw, inp.rate_m_per_s, Ctot)
    if effect is not None:
        # the same specimen without the effect (same packing seed, rate, lab): how large is it?
        inp0 = inp.copy()
        if effect == "strength_scatter":
            inp0.effects["strength_scatter"] = {"cov": u["normal_cov"], "corr_length_m": u["normal_corr_length_m"],
                                                "mode": "random"}
        elif effect != "compliance":
            inp0.effects.pop(effect, None)
        raw0 = raw if effect == "compliance" else sim.simulate(inp0)
        truth["effect_size"] = effect_size(measure(raw0, inp.rate_m_per_s, C), cur, raw0.crack_x_m, raw.crack_x_m,
                                           inp)
    # ---- distributed pre-peak microcracking (not in the baseline): extra specimen displacement
    lp, mid = elastic_compliance(inp.with_material(E_Pa=E))
    P = cur.load_N
    pk = float(P.max())
    Prun = np.maximum.accumulate(np.maximum(P, 0.0))
    grow = u["prepeak_beta"] * pk * (Prun / pk) ** 4
    x = cur.crosshead_m + grow * lp
    defl_m = cur.deflection_m + grow * mid
    # ---- the lab's measurement: seating toe, gap, noise, uneven sampling, stop after the peak
    t, load, xc_meas, defl, x_end = lab_measurement(x, P, defl_m, inp.rate_m_per_s, rng, LAB_SYNTH)
    hcr = float(np.interp(x_end, cur.crosshead_m, cur.crack_height_m))
    cracks = {"x_mm": [1e3 * raw.crack_x_m + rng.normal(0.0, 3.0)],
              "height_mm": [float(np.clip(1e3 * hcr + rng.normal(0, 3.0), 0.0, d))]}
    cracks["x_mm"][0] = float(np.clip(cracks["x_mm"][0], -0.5 * Lt, 0.5 * Lt))
    rid = rid or f"concealed_{seed}"
    write_record(folder, id=rid,
                 specimen={"length_mm": Lt, "width_mm": b, "depth_mm": d,
                           "mass_kg": batch.density * Lt * b * d * 1e-9},
                 setup={"span_mm": L, "load_span_mm": Ls, "rate_mm_per_s": rate_mm_s},
                 material={"E_GPa": round(batch.E_GPa, 2), "poisson": 0.2, "density_kg_m3": round(batch.density, 0),
                           "fc_MPa": round(batch.fc_MPa, 2), "ft_split_MPa": round(batch.ft_split_MPa, 3)},
                 curve={"time_s": t, "load_N": load, "crosshead_mm": 1e3 * xc_meas, "deflection_mm": 1e3 * defl},
                 cracks=cracks, notes="SYNTHETIC record, not a measurement: made by benchmarks.synth")
    truth.update({"geometry": geometry, "seed": seed, "packing_seed": inp.seed, "crack_x_mm": 1e3 * raw.crack_x_m,
                  "peak_N": pk, "GF_true": GF, "ft_true_Pa": ft, "richer": u})
    return truth
