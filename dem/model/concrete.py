"""From a concrete mix to material targets, by named and cited relations.

Units are in the names: kg/m³ of concrete for mix contents, MPa for strengths, GPa for moduli,
N/m for fracture energy, mm for the beam depth of the size effect.  Pure Python/numpy.

Relations used (each one function, one place):

* **Abrams' law** (D. A. Abrams, *Design of Concrete Mixtures*, Bulletin 1, Structural Materials
  Research Laboratory, Lewis Institute, Chicago 1918): ``fc = A / B**(w/c)``.  The textbook
  28-day constants are A ≈ 96 MPa (14 000 psi) and B ≈ 7 (see Neville, *Properties of Concrete*,
  "Abrams' water/cement ratio rule"; Abrams' own w/c was by volume, the modern quotation uses the
  mass ratio).  Here B keeps its typical value 7 and A is *calibrated on the base mix* (the seed's
  25.13 MPa at w/c = 181/396), so the base mix is reproduced exactly and only the slope
  ``d ln fc / d(w/c) = −ln B`` is borrowed from the literature.  B is a parameter: where a second
  mix of the same materials has a measured strength, :meth:`AbramsLaw.fit_two_points` gives both.
* **fib Model Code 2010** (fib Bulletins 65/66, 2012; published 2013), §5.1:

  - eq. 5.1-1   fck = fcm − Δf, Δf = 8 MPa;
  - eq. 5.1-3a  fctm = 0.3·fck^(2/3)               (≤ C50/60);
    eq. 5.1-3b  fctm = 2.12·ln(1 + 0.1·(fck + Δf))   (> C50/60);
  - eq. 5.1-6/7 fctm = αfl·fctm,fl, αfl = 0.06·hb^0.7 / (1 + 0.06·hb^0.7), hb beam depth in mm;
  - eq. 5.1-8   fctm = αsp·fct,sp, αsp = 1.0 (§5.1.5.1);
  - eq. 5.1-9   GF = 73·fcm^0.18 (N/m, fcm in MPa);
  - eq. 5.1-21  Eci = Ec0·αE·(fcm/10)^(1/3), Ec0 = 21.5 GPa, αE from Table 5.1-6
    (basalt 1.2, quartzite 1.0, limestone 0.9, sandstone 0.7);
  - eq. 5.1-23  Ec = αi·Eci, αi = 0.8 + 0.2·fcm/88 ≤ 1.0 (reduced modulus, no initial plasticity);
  - §5.1.7.3    ν ≈ 0.2 (0.14 … 0.26).
* **Absolute volume** of a mix (the absolute-volume method of ACI 211.1): the volumes
  mass/(SG·ρw) of the ingredients plus the air content must fill 1 m³.
"""
from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field
from typing import Mapping

import pandas as pd

__all__ = [
    "ABRAMS_B_TYPICAL",
    "MC2010_DELTA_F_MPA",
    "MC2010_EC0_GPA",
    "MC2010_ALPHA_E",
    "WATER_DENSITY_KG_M3",
    "VOLUME_TOLERANCE",
    "water_cement_ratio",
    "AbramsLaw",
    "fck_from_fcm_MPa",
    "fctm_MPa",
    "flexural_size_factor",
    "fct_fl_MPa",
    "fct_from_splitting_MPa",
    "splitting_from_fct_MPa",
    "eci_GPa",
    "ec_GPa",
    "fracture_energy_N_per_m",
    "MixVolume",
    "absolute_volume",
    "MixTargets",
    "mix_targets",
    "seed_abrams_law",
    "read_mix_csv",
    "ingredient_kg_m3",
]

#: Abrams' B for 28-day strength (typical textbook value, see module docstring).
ABRAMS_B_TYPICAL = 7.0
#: fib MC2010 eq. 5.1-1: margin between mean and characteristic compressive strength, MPa.
MC2010_DELTA_F_MPA = 8.0
#: fib MC2010 eq. 5.1-21: Ec0, GPa.
MC2010_EC0_GPA = 21.5
#: fib MC2010 Table 5.1-6: αE by aggregate type.
MC2010_ALPHA_E = {"basalt": 1.2, "dense_limestone": 1.2, "quartzite": 1.0, "limestone": 0.9, "sandstone": 0.7}
#: Density of water used with specific gravities, kg/m³.
WATER_DENSITY_KG_M3 = 1000.0
#: Accepted relative deviation of a mix's absolute volume from 1 m³ (±2 %).
VOLUME_TOLERANCE = 0.02


def _positive(name: str, v: float) -> float:
    v = float(v)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    return v


def water_cement_ratio(water_kg_m3: float, cement_kg_m3: float) -> float:
    """w/c by mass (dimensionless) from the water and cement contents, kg/m³."""
    return _positive("water_kg_m3", water_kg_m3) / _positive("cement_kg_m3", cement_kg_m3)


@dataclass(frozen=True)
class AbramsLaw:
    """Abrams' law ``fc_MPa = A_MPa / B**wc`` (w/c by mass, 28-day mean strength fcm)."""

    A_MPa: float
    B: float = ABRAMS_B_TYPICAL
    source: str = ""

    def __post_init__(self):
        _positive("A_MPa", self.A_MPa)
        if not (math.isfinite(self.B) and self.B > 1.0):
            raise ValueError(f"Abrams' B must be > 1 (strength falls with w/c), got {self.B!r}")

    @classmethod
    def calibrate(cls, fc_MPa: float, wc: float, B: float = ABRAMS_B_TYPICAL, source: str = "") -> "AbramsLaw":
        """A from one mix of known strength: A = fc·B^(w/c); B kept at its given value."""
        fc, wc = _positive("fc_MPa", fc_MPa), _positive("wc", wc)
        return cls(A_MPa=fc * B**wc, B=B, source=source or f"A calibrated on fc={fc:g} MPa at w/c={wc:.4f}, B={B:g}")

    @classmethod
    def fit_two_points(cls, fc1_MPa: float, wc1: float, fc2_MPa: float, wc2: float) -> "AbramsLaw":
        """A and B from two mixes of the same materials: ln fc = ln A − (w/c)·ln B."""
        fc1, fc2 = _positive("fc1_MPa", fc1_MPa), _positive("fc2_MPa", fc2_MPa)
        wc1, wc2 = _positive("wc1", wc1), _positive("wc2", wc2)
        if wc1 == wc2:
            raise ValueError("fit_two_points needs two different w/c ratios")
        lnB = (math.log(fc1) - math.log(fc2)) / (wc2 - wc1)
        return cls(A_MPa=fc1 * math.exp(lnB * wc1), B=math.exp(lnB), source="A, B fitted on two mixes")

    def fc_MPa(self, wc: float) -> float:
        """Mean 28-day compressive strength, MPa, at w/c ``wc`` (by mass)."""
        return self.A_MPa / self.B ** _positive("wc", wc)

    def wc_for_fc(self, fc_MPa: float) -> float:
        """Inverse: the w/c that gives ``fc_MPa``."""
        return math.log(self.A_MPa / _positive("fc_MPa", fc_MPa)) / math.log(self.B)


def fck_from_fcm_MPa(fcm_MPa: float, delta_f_MPa: float = MC2010_DELTA_F_MPA) -> float:
    """fib MC2010 eq. 5.1-1: fck = fcm − Δf (MPa)."""
    fck = _positive("fcm_MPa", fcm_MPa) - delta_f_MPa
    if fck <= 0:
        raise ValueError(f"fcm_MPa={fcm_MPa!r} gives fck <= 0 (fck = fcm - {delta_f_MPa} MPa)")
    return fck


def fctm_MPa(fcm_MPa: float) -> float:
    """Mean axial tensile strength, MPa, from the mean compressive strength (fib MC2010 eq. 5.1-3a/b).

    fck = fcm − 8 MPa; fctm = 0.3·fck^(2/3) for fck ≤ 50 MPa, else 2.12·ln(1 + 0.1·fcm).
    """
    fck = fck_from_fcm_MPa(fcm_MPa)
    if fck <= 50.0:
        return 0.3 * fck ** (2.0 / 3.0)
    return 2.12 * math.log(1.0 + 0.1 * float(fcm_MPa))


def flexural_size_factor(depth_mm: float) -> float:
    """fib MC2010 eq. 5.1-7: αfl = 0.06·hb^0.7 / (1 + 0.06·hb^0.7), hb the beam depth in mm."""
    h = _positive("depth_mm", depth_mm) ** 0.7
    return 0.06 * h / (1.0 + 0.06 * h)


def fct_fl_MPa(fct_MPa: float, depth_mm: float) -> float:
    """Mean flexural tensile strength, MPa, of a beam of depth ``depth_mm`` (fib MC2010 eq. 5.1-6).

    fct = αfl·fct,fl  ⇒  fct,fl = fct/αfl = fct·(1 + 0.06·hb^0.7)/(0.06·hb^0.7).
    """
    return _positive("fct_MPa", fct_MPa) / flexural_size_factor(depth_mm)


def fct_from_splitting_MPa(ft_split_MPa: float, alpha_sp: float = 1.0) -> float:
    """Axial tensile strength from the splitting strength, fib MC2010 eq. 5.1-8 (αsp = 1.0, §5.1.5.1)."""
    return _positive("alpha_sp", alpha_sp) * _positive("ft_split_MPa", ft_split_MPa)


def splitting_from_fct_MPa(fct_MPa: float, alpha_sp: float = 1.0) -> float:
    """Inverse of :func:`fct_from_splitting_MPa`: fct,sp = fct/αsp (MPa)."""
    return _positive("fct_MPa", fct_MPa) / _positive("alpha_sp", alpha_sp)


def eci_GPa(fcm_MPa: float, alpha_E: float | str = 1.0) -> float:
    """Tangent modulus at 28 days, GPa: Eci = 21.5 GPa·αE·(fcm/10)^(1/3) (fib MC2010 eq. 5.1-21).

    ``alpha_E`` is a number or an aggregate name of Table 5.1-6 (quartzite = 1.0 by default).
    """
    if isinstance(alpha_E, str):
        try:
            alpha_E = MC2010_ALPHA_E[alpha_E.lower()]
        except KeyError:
            raise ValueError(f"unknown aggregate {alpha_E!r} for alpha_E; known: {sorted(MC2010_ALPHA_E)}") from None
    return MC2010_EC0_GPA * _positive("alpha_E", alpha_E) * (_positive("fcm_MPa", fcm_MPa) / 10.0) ** (1.0 / 3.0)


def ec_GPa(fcm_MPa: float, alpha_E: float | str = 1.0) -> float:
    """Reduced (secant-like) modulus, GPa: Ec = αi·Eci, αi = 0.8 + 0.2·fcm/88 ≤ 1 (fib MC2010 eq. 5.1-23)."""
    alpha_i = min(1.0, 0.8 + 0.2 * float(fcm_MPa) / 88.0)
    return alpha_i * eci_GPa(fcm_MPa, alpha_E)


def fracture_energy_N_per_m(fcm_MPa: float) -> float:
    """Mode-I fracture energy, N/m: GF = 73·fcm^0.18 (fcm in MPa; fib MC2010 eq. 5.1-9)."""
    return 73.0 * _positive("fcm_MPa", fcm_MPa) ** 0.18


@dataclass
class MixVolume:
    """Absolute volume of 1 m³ of a mix by its stated masses.

    ``components_m3`` maps each ingredient to mass/(SG·1000 kg/m³); ``air_m3`` is the air content;
    ``total_m3`` their sum; ``ok`` is |total − 1| ≤ ``tolerance``; ``mass_sum_kg_m3`` the sum of
    the masses (the fresh density the mix implies if it did fill 1 m³).
    """

    components_m3: dict[str, float]
    air_m3: float
    total_m3: float
    mass_sum_kg_m3: float
    tolerance: float
    ok: bool
    note: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


def absolute_volume(
    masses_kg_m3: Mapping[str, float],
    specific_gravities: Mapping[str, float],
    air_percent: float = 0.0,
    tolerance: float = VOLUME_TOLERANCE,
) -> MixVolume:
    """Absolute volume, m³, of the masses (kg per nominal m³ of concrete) with their specific gravities.

    Every ingredient of ``masses_kg_m3`` needs a specific gravity (water: 1.0).  ``air_percent`` is
    the air content in % of the concrete volume.  A proportioned mix fills 1 m³ within
    ``tolerance`` (default ±2 %); ``ok`` is False and ``note`` says by how much otherwise.
    """
    if not masses_kg_m3:
        raise ValueError("absolute_volume: no ingredients given")
    if not (0.0 <= float(air_percent) < 100.0):
        raise ValueError(f"air_percent must be in [0, 100), got {air_percent!r}")
    comps: dict[str, float] = {}
    for name, m in masses_kg_m3.items():
        if name not in specific_gravities:
            raise ValueError(f"absolute_volume: no specific gravity for ingredient {name!r}")
        m = float(m)
        if not math.isfinite(m) or m < 0:
            raise ValueError(f"absolute_volume: mass of {name!r} must be >= 0 kg/m3, got {m!r}")
        comps[name] = m / (_positive(f"specific gravity of {name!r}", specific_gravities[name]) * WATER_DENSITY_KG_M3)
    air = float(air_percent) / 100.0
    total = sum(comps.values()) + air
    ok = abs(total - 1.0) <= tolerance
    mass_sum = float(sum(float(m) for m in masses_kg_m3.values()))
    note = "" if ok else (
        f"absolute volume {total:.4f} m3 is {100 * (total - 1):+.1f} % off 1 m3 (tolerance ±{100 * tolerance:g} %): "
        f"the masses ({mass_sum:.0f} kg) do not describe 1 m3 of concrete"
    )
    return MixVolume(comps, air, total, mass_sum, float(tolerance), ok, note)


@dataclass
class MixTargets:
    """Material targets of a mix (inputs of the calibration) and how they were obtained.

    Strengths in MPa, moduli in GPa, fracture energy in N/m, density in kg/m³.
    """

    wc: float
    fc_MPa: float            # mean compressive strength fcm (Abrams)
    fck_MPa: float           # MC2010 eq. 5.1-1
    fctm_MPa: float          # axial tensile strength, MC2010 eq. 5.1-3
    ft_split_MPa: float      # splitting strength, MC2010 eq. 5.1-8 (αsp = 1)
    fct_fl_MPa: float        # flexural tensile strength of a beam of depth_mm, MC2010 eq. 5.1-6/7
    depth_mm: float
    Eci_GPa: float           # initial tangent modulus, MC2010 eq. 5.1-21
    Ec_GPa: float            # reduced modulus, MC2010 eq. 5.1-23
    E_GPa: float             # the DEM's elastic target: Eci (the CPM law is linear before damage)
    GF_N_per_m: float        # MC2010 eq. 5.1-9
    poisson: float
    abrams_A_MPa: float
    abrams_B: float
    volume: MixVolume | None = None
    relations: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def seed_abrams_law(B: float = ABRAMS_B_TYPICAL) -> AbramsLaw:
    """Abrams' law calibrated on the seed's base mix: fcm = 25.13 MPa at w/c = 181/396 (Table 1, §3.3)."""
    return AbramsLaw.calibrate(25.13, water_cement_ratio(181.0, 396.0), B=B,
                               source="Ma'arif et al. 2023: 25.13 MPa (section 3.3) at w/c = 181/396 (Table 1)")


def mix_targets(
    cement_kg_m3: float,
    water_kg_m3: float,
    abrams: AbramsLaw,
    *,
    depth_mm: float = 105.0,
    alpha_E: float | str = 1.0,
    poisson: float = 0.2,
    masses_kg_m3: Mapping[str, float] | None = None,
    specific_gravities: Mapping[str, float] | None = None,
    air_percent: float = 0.0,
) -> MixTargets:
    """Material targets of a mix from its cement and water contents (kg/m³).

    fcm from Abrams' law (``abrams``, e.g. :func:`seed_abrams_law`), everything else from fcm by
    fib MC2010 (see the module docstring).  When ``masses_kg_m3`` and ``specific_gravities`` are
    given, the mix's absolute volume is checked too (``targets.volume``; it does not stop the
    computation, the caller decides what a failed check means).
    """
    if not (0.0 <= poisson < 0.5):
        raise ValueError(f"poisson must be in [0, 0.5), got {poisson!r}")
    wc = water_cement_ratio(water_kg_m3, cement_kg_m3)
    fcm = abrams.fc_MPa(wc)
    fct = fctm_MPa(fcm)
    vol = None
    if masses_kg_m3 is not None:
        if specific_gravities is None:
            raise ValueError("mix_targets: masses_kg_m3 given without specific_gravities")
        vol = absolute_volume(masses_kg_m3, specific_gravities, air_percent)
    return MixTargets(
        wc=wc, fc_MPa=fcm, fck_MPa=fck_from_fcm_MPa(fcm), fctm_MPa=fct,
        ft_split_MPa=splitting_from_fct_MPa(fct), fct_fl_MPa=fct_fl_MPa(fct, depth_mm), depth_mm=float(depth_mm),
        Eci_GPa=eci_GPa(fcm, alpha_E), Ec_GPa=ec_GPa(fcm, alpha_E), E_GPa=eci_GPa(fcm, alpha_E), GF_N_per_m=fracture_energy_N_per_m(fcm),
        poisson=float(poisson), abrams_A_MPa=abrams.A_MPa, abrams_B=abrams.B, volume=vol,
        relations={
            "fc_MPa": f"Abrams 1918: fc = A/B^(w/c), {abrams.source}",
            "fck_MPa": "fib MC2010 eq. 5.1-1 (fck = fcm - 8 MPa)",
            "fctm_MPa": "fib MC2010 eq. 5.1-3a/b",
            "ft_split_MPa": "fib MC2010 eq. 5.1-8, alpha_sp = 1.0",
            "fct_fl_MPa": "fib MC2010 eq. 5.1-6/5.1-7 (size factor alpha_fl)",
            "Eci_GPa": "fib MC2010 eq. 5.1-21 (Ec0 = 21.5 GPa)",
            "Ec_GPa": "fib MC2010 eq. 5.1-23 (alpha_i)",
            "E_GPa": "= Eci_GPa: the DEM's contact law is linear before damage, so its initial modulus is the target",
            "GF_N_per_m": "fib MC2010 eq. 5.1-9",
            "poisson": "fib MC2010 section 5.1.7.3 (0.2)",
        },
    )


def read_mix_csv(path: str | os.PathLike) -> pd.DataFrame:
    """Read a mix table (columns ``material, kg_per_m3`` and optional ``specific_gravity, source``).

    One row per ingredient, contents in kg per m³ of concrete (data/seed/mix.csv is the seed's
    Table 1).  Raises ValueError naming the file, line and column of a missing column, a missing
    or non-numeric value, a negative content or a specific gravity outside 0.5..6.
    """
    path = os.fspath(path)
    try:
        df = pd.read_csv(path, dtype={"material": str}, keep_default_na=False, na_values=[""])
    except FileNotFoundError:
        raise ValueError(f"{path}: mix table not found") from None
    for col in ("material", "kg_per_m3"):
        if col not in df.columns:
            raise ValueError(f"{path}: missing column {col!r} (have {list(df.columns)})")
    for i, row in df.iterrows():
        line = int(i) + 2  # 1-based, after the header line
        if not isinstance(row["material"], str) or not row["material"].strip():
            raise ValueError(f"{path}: line {line}: column 'material' is empty")
        for col, lo, hi in (("kg_per_m3", 0.0, 5000.0), ("specific_gravity", 0.5, 6.0)):
            if col not in df.columns:
                continue
            try:
                v = float(row[col])
            except (TypeError, ValueError):
                raise ValueError(f"{path}: line {line}: column {col!r}: not a number: {row[col]!r}") from None
            if not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"{path}: line {line}: column {col!r}: {v!r} outside {lo:g}..{hi:g}")
    if df["material"].duplicated().any():
        dup = df["material"][df["material"].duplicated()].iloc[0]
        raise ValueError(f"{path}: material {dup!r} listed twice")
    return df


def ingredient_kg_m3(masses_kg_m3: Mapping[str, float], role: str) -> float:
    """Total content (kg/m³) of the ingredients whose name contains ``role`` (e.g. "cement", "water")."""
    hits = [float(m) for name, m in masses_kg_m3.items() if role.lower() in name.lower()]
    if not hits:
        raise ValueError(f"no ingredient named like {role!r} in {sorted(masses_kg_m3)}")
    return sum(hits)
