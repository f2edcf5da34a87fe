"""Regenerate the SYNTHETIC example records under data/records/ (none is a measurement).

    python data/records/make_synthetic.py

1. batch_A_*: one concrete batch made by the diagnosis benchmark's generator
   (benchmarks.synth: a richer model than the diagnosis baseline, lab-like noise, seating toe,
   uneven sampling; each specimen its own "packing seed" of strength heterogeneity): two
   companion beams taken as normal (batch_A_ref1, batch_A_ref2, 100x100x400 mm, span 300 mm)
   and four test beams (batch_A_beam1..4) in which a concealed effect may be switched on.  Which
   one is written ONLY in ANSWERS.md.  companions.yaml says which records are the companions of
   which (the diagnosis's --reference; each reference is checked against the other one).
2. synthetic_L1, a different generator (below): an analytic crosshead-controlled third-point test of the seed's beam L1 (504 x 105 x 105 mm,
span 450 mm): net mid-span deflection of an elastic beam, Euler-Bernoulli bending plus Timoshenko
shear, delta = P*(23 L^3/(1296 E I) + L/(6 kappa G A)); plus machine compliance 1e-5 mm/N and a
seating toe s0*(1 - exp(-P/Ps)) in the crosshead; mild pre-peak nonlinearity above 80 % of the
peak; peak = 14660 N (L1's reported load); brittle drop after the peak.  Uneven sampling about
5 Hz; Gaussian noise on load (15 N), crosshead (0.5 um) and deflection (0.3 um).  Fixed seed.
"""

import pathlib as _pathlib
import sys as _sys

_sys.path.insert(0, str(_pathlib.Path(__file__).resolve().parents[2]))  # the repository root: benchmarks.synth
from pathlib import Path

import numpy as np

from dem.lab.records import write_record

E, NU, L, B, D, LENGTH = 30e3, 0.2, 450.0, 105.0, 105.0, 504.0  # MPa, -, mm
PMAX, RATE, K_MACHINE, S0, PS = 14660.0, 0.0015, 1.0e5, 0.03, 500.0  # N, mm/s, N/mm, mm, N


def deflection_mm(P):
    I, A, G = B * D**3 / 12, B * D, E / (2 * (1 + NU))
    lin = P * (23 * L**3 / (1296 * E * I) + L / (6 * (5 / 6) * G * A))
    u = np.clip((P / PMAX - 0.8) / 0.2, 0, None)
    return lin * (1 + 0.08 * u**2)  # pre-peak microcracking: secant softens by 8 % at the peak


def crosshead_mm(P):
    return deflection_mm(P) + P / K_MACHINE + S0 * (1 - np.exp(-P / PS))


HERE = Path(__file__).parent
#: the concealed cases: folder -> (effect or None, geometry, seed, fixed effect parameters)
BATCH_A = {
    "batch_A_beam1": ("flaw", "seed", 4101, {"depth_rel": 0.3, "x_rel": 0.55}),
    "batch_A_beam2": ("compliance", "astm150", 4102, {"factor": 2.0}),
    "batch_A_beam3": (None, "seed", 4103, None),
    "batch_A_beam4": ("softening", "seed", 4104, {"GF_factor": 0.4}),
}
BATCH_A_SEED = 2031


def make_batch_a(root=HERE):
    """Write the batch_A records and companions.yaml; returns {folder: hidden truth}."""
    import yaml

    from benchmarks.synth import generate, make_batch
    from stageio import atomic_write_bytes

    batch = make_batch(BATCH_A_SEED)
    truths = {}
    refs = ["batch_A_ref1", "batch_A_ref2"]
    for i, name in enumerate(refs):
        truths[name] = generate(root / name, batch, None, "reference", seed=4001 + i, rid=name)
    for name, (eff, geo, seed, params) in BATCH_A.items():
        truths[name] = generate(root / name, batch, eff, geo, seed=seed, rid=name, params=params)
    comp = {name: list(refs) for name in BATCH_A}
    comp["batch_A_ref1"] = ["batch_A_ref2"]
    comp["batch_A_ref2"] = ["batch_A_ref1"]
    text = ("# companion (reference) records of each record, folders relative to data/records/:\n"
            "# python -m dem diagnose data/records/R --reference data/records/C ... for each C of R\n"
            + yaml.safe_dump(comp, sort_keys=True))
    atomic_write_bytes(root / "companions.yaml", text.encode())
    return truths


def main(out=HERE / "synthetic_L1", seed=7):
    rng = np.random.default_rng(seed)
    Pg = np.linspace(0, PMAX, 20001)
    x_peak = crosshead_mm(PMAX)
    t = np.cumsum(rng.uniform(0.1, 0.3, int((x_peak / RATE + 3.0) / 0.2) + 10))
    t = t[t <= x_peak / RATE + 3.0]
    x = RATE * t
    P = np.where(x <= x_peak, np.interp(x, crosshead_mm(Pg), Pg), PMAX * np.exp(-(x - x_peak) / 0.002))
    # after the fracture the yoke reads the broken halves' rigid rotation: keep the last elastic value
    defl = np.where(x <= x_peak, deflection_mm(np.minimum(P, PMAX)), deflection_mm(PMAX) + (x - x_peak))
    curve = {
        "time_s": t,
        "load_N": P + rng.normal(0, 15.0, t.size),
        "crosshead_mm": x + rng.normal(0, 5e-4, t.size),
        "deflection_mm": defl + rng.normal(0, 3e-4, t.size),
    }
    write_record(
        out, id="synthetic_L1",
        specimen={"length_mm": LENGTH, "width_mm": B, "depth_mm": D, "mass_kg": 12.9},
        setup={"span_mm": L, "load_span_mm": L / 3, "loading": "crosshead", "rate_mm_per_s": RATE},
        material={"E_GPa": 30.0, "poisson": NU, "density_kg_m3": 2500.0, "fc_MPa": 25.13, "ft_split_MPa": 2.86},
        curve=curve, cracks={"x_mm": [18.0], "height_mm": [95.0]},
        notes=("SYNTHETIC record, not a measurement: generated by data/records/make_synthetic.py (elastic beam "
               "E = 30 GPa with shear, machine compliance 1e-5 mm/N, seating toe 0.03 mm, peak 14660 N = seed "
               "L1's reported load, brittle drop; seed 7). Dimensions, mass and material as reported for the "
               "seed's beam L1 (data/seed)."),
    )
    return out


def write_answers(truths, root=HERE):
    """ANSWERS.md: the hidden truth of every generated record (the records do not carry it)."""
    from stageio import atomic_write_bytes

    lines = ["# Answers to the shipped example records (do not read before diagnosing)", "",
             "Written by data/records/make_synthetic.py together with the records.  The records themselves do",
             "not carry the effect; `python -m dem diagnose data/records/R --reference ...` (companions in",
             "companions.yaml) should name it.", "",
             "| record | concealed effect | true parameters | generator (richer model than the baseline) |",
             "|---|---|---|---|",
             "| synthetic_L1 | compliance: machine compliance 1e-5 mm/N in the crosshead and no companions to "
             "calibrate it, so against a rigid-machine baseline it is the missing effect (the peak is set to L1's "
             "reported 14660 N, not by a model) | compliance_m_per_N = 1e-08 | make_synthetic.main (analytic elastic "
             "beam, 8 % pre-peak softening of the secant, brittle drop) |"]
    for k, t in truths.items():
        ps = ", ".join(f"{a} = {v:.4g}" for a, v in t["params"].items() if isinstance(v, (int, float)))
        u = t["richer"]
        gen = (f"packing seed {t['packing_seed']}, Hordijk c1 = {u['hordijk_c1']:.2f}, c2 = {u['hordijk_c2']:.2f}, "
               f"hinge width {u['hinge_width_rel']:.2f} d, own strength cov {u['normal_cov']:.3f}, pre-peak "
               f"microcracking {u['prepeak_beta']:.3f}; true crack at {t['crack_x_mm']:+.1f} mm")
        lines.append(f"| {k} | {t['effect']} | {ps or '-'} | {gen} |")
    atomic_write_bytes(root / "ANSWERS.md", ("\n".join(lines) + "\n").encode())


if __name__ == "__main__":
    print(main())
    truths = make_batch_a()
    write_answers(truths)
    for k in truths:
        print(HERE / k)
    print(HERE / "companions.yaml")
    print(HERE / "ANSWERS.md")
