"""Audit of the experimental records before they are used: recompute what can be recomputed.

Every check yields :class:`Finding` s that name both sides' numbers (the value *reported* and the
value *recomputed* from the other reported data), their relative difference and a severity:

``error``    the two sides disagree beyond what rounding or normal scatter allows;
``warning``  a plausibility problem (outside typical ranges, or a small disagreement);
``info``     consistent (within rounding), or a derived number worth showing.

Checks: modulus of rupture R = P·L/(b·d²) of every beam (third-point loading, ASTM
C78/C78M, Calculation; computed by :func:`dem.experiments.analysis.flexural_strength`); the reported
averages against the mean of the rows; the paper's "2.13 %" DEM-vs-experiment claim against every
natural reading of the table; the mix's mass sum against the specimens' unit weight and the
stated density; the mix's absolute volume (:func:`dem.model.concrete.absolute_volume`); dimensions
given in different places; the DEM's load capacity against its flexural strengths; the DEM's
particle count against the beam volume; the material data against fib MC2010 relations; the
specimen geometry against ASTM C31/C192 and C78 (:func:`audit_specimen_geometry`: cross-section at
least 3 x the coarse aggregate's nominal maximum size, read from its sieve analysis with
:func:`gradation.analyze`; beam length at least 3 x depth + 50 mm; and, in
:func:`audit_dimensions`, the span 3 x depth within 2 %).

``audit_seed(data_dir)`` runs them all on data/seed (the seed paper's tables as reported).
"""
from __future__ import annotations

import json
import math
import os
import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import pandas as pd

from dem.model import concrete
from dem.experiments.analysis import flexural_strength

__all__ = [
    "AuditInputError",
    "Finding",
    "SEVERITIES",
    "SEED_TEXT",
    "modulus_of_rupture_MPa",
    "audit_flexure_table",
    "audit_difference_claim",
    "audit_dimensions",
    "audit_dem_model",
    "audit_mix",
    "audit_material",
    "audit_specimen_geometry",
    "coarse_nominal_max_size_mm",
    "default_coarse_csv",
    "BEAM_SECTION_PER_NMS",
    "BEAM_LENGTH_OVER_3D_MM",
    "C78_SPAN_PER_DEPTH",
    "C78_SPAN_TOLERANCE",
    "audit_seed",
    "recomputed_flexure_table",
    "write_audit_stage",
    "SEED_FILES",
    "render_findings_markdown",
    "findings_to_json",
]

SEVERITIES = ("error", "warning", "info")

#: Numbers of the seed paper's text that data/seed/flexure_tests.yaml does not carry (used when the
#: yaml's ``reported_elsewhere`` lacks the key).
SEED_TEXT = {
    "beam_section_mm_text": 105.0,  # section 2.1.2: "a width and height of 105 mm, respectively"
}

#: Densest packing of equal spheres (Kepler/Hales): π/√18.
MAX_EQUAL_SPHERE_PACKING = math.pi / math.sqrt(18.0)

# ---------------------------------------------------------------------------------------------
# Specimen-geometry rules.  Status of the check against public copies (project search tool,
# 2026-12): the C78 rule "test span within 2 % of three times its depth as tested" and the
# C31/C192 rules below are from the reviewer's memory of the standards; no public copy of their
# clause text was found, so no clause numbers are given (UNVERIFIED).  Consistent with them, and
# found: FHWA TechBrief FHWA-HRT-17-119 (2017): standard beams 6 x 6 x 21 in. (152 x 152 x
# 533 mm), small beams 4 x 4 x 14 in. (100 x 100 x 355 mm) adopted by ASTM/AASHTO
# (14 in. = 3 x 4 in. + 2 in.); a C78 lab handout (scribd "G4 Flexural Strength of Concrete
# Third-Point Loading"): 152 x 152 mm section, length not less than 508 mm (3 x 152 + 52 mm) for
# a maximum aggregate size up to 50 mm (152 mm >= 3 x 50 mm); a C78 blog summary: "span length
# not less than three times the depth".

#: ASTM C31/C31M, C192/C192M (beams): the smaller cross-sectional dimension at least three times
#: the nominal maximum size of the coarse aggregate.  UNVERIFIED wording (see above).
BEAM_SECTION_PER_NMS = 3.0
#: ASTM C31/C31M, C192/C192M (beams): length at least 50 mm (2 in.) greater than three times the
#: depth as tested.  UNVERIFIED wording (see above).
BEAM_LENGTH_OVER_3D_MM = 50.0
#: ASTM C78/C78M (test specimen): test span within 2 % of three times the depth as tested.
#: UNVERIFIED wording (see above).
C78_SPAN_PER_DEPTH = 3.0
C78_SPAN_TOLERANCE = 0.02

_FLEXURE_REQUIRED = ("code", "height_mm", "width_mm", "span_mm", "load_N", "flexural_strength_MPa")


class AuditInputError(ValueError):
    """An input of the audit is missing or malformed (names file, column or key)."""


@dataclass
class Finding:
    """One checked item: ``reported`` vs ``recomputed`` in ``unit``; rel_diff = reported/recomputed − 1."""

    item: str
    reported: float | str | None
    recomputed: float | str | None
    unit: str
    rel_diff: float | None
    severity: str
    note: str
    source: str

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity must be one of {SEVERITIES}, got {self.severity!r}")

    def to_dict(self) -> dict:
        return asdict(self)


def _f(x) -> float:
    return float(np.asarray(x, dtype=float))


def _compare(item: str, reported: float, recomputed: float, unit: str, source: str, *,
             abs_tol: float = 0.0, rel_tol: float = 0.01, note_ok: str = "", note_bad: str = "",
             warn_factor: float = 3.0) -> Finding:
    """Finding for two numbers: info within max(abs_tol, rel_tol·|recomputed|), warning within
    ``warn_factor`` times that, error beyond."""
    reported, recomputed = _f(reported), _f(recomputed)
    diff = reported - recomputed
    rel = diff / recomputed if recomputed != 0 else math.inf
    tol = max(abs_tol, rel_tol * abs(recomputed))
    if abs(diff) <= tol * (1 + 1e-9):
        sev, note = "info", note_ok or "consistent within rounding"
    elif abs(diff) <= warn_factor * tol:
        sev, note = "warning", note_bad or f"differs by {100 * rel:+.2f} %"
    else:
        sev, note = "error", note_bad or f"differs by {100 * rel:+.2f} %"
    return Finding(item, reported, recomputed, unit, rel, sev, note, source)


def modulus_of_rupture_MPa(load_N: float, span_mm: float, width_mm: float, depth_mm: float) -> float:
    """R = P·L/(b·d²), MPa, of a third-point loaded beam (ASTM C78/C78M, Calculation, eq. 1)."""
    return flexural_strength(load_N, span_mm / 1e3, width_mm / 1e3, depth_mm / 1e3, span_mm / 3e3).strength_Pa / 1e6


def _require_columns(df: pd.DataFrame, cols: Iterable[str], what: str) -> None:
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise AuditInputError(f"{what}: missing column(s) {missing} (have {list(df.columns)})")


def audit_flexure_table(df: pd.DataFrame, reported_averages: Mapping[str, float] | None = None,
                        source: str = "Table 2") -> list[Finding]:
    """Recompute each beam's R from load and dimensions, and the averages from the rows.

    ``df`` columns: code, height_mm (d), width_mm (b), span_mm (L), load_N (peak P),
    flexural_strength_MPa, optional dem_flexural_strength_MPa.  ``reported_averages`` maps a
    strength column to its printed average.  A reported R is consistent when it matches within the
    rounding of its two printed decimals (0.005 MPa) or 1 %.
    """
    _require_columns(df, _FLEXURE_REQUIRED, source)
    out: list[Finding] = []
    recomputed = []
    for _, row in df.iterrows():
        P, L, b, d = _f(row["load_N"]), _f(row["span_mm"]), _f(row["width_mm"]), _f(row["height_mm"])
        R = modulus_of_rupture_MPa(P, L, b, d)
        recomputed.append(R)
        rep = _f(row["flexural_strength_MPa"])
        alt = {
            "b and d swapped": P * L / (d * b * b),
            "centre-point 3PL/(2bd^2)": 1.5 * P * L / (b * d * d),
        }
        alt_txt = "; ".join(f"{k}: {v:.2f}" for k, v in alt.items())
        implied_P = rep * b * d * d / L
        f = _compare(
            f"flexural strength {row['code']}", rep, R, "MPa", f"{source}, row {row['code']}",
            abs_tol=0.005, rel_tol=0.01,
            note_ok=f"R = P*L/(b*d^2) = {P:g}*{L:g}/({b:g}*{d:g}^2) = {R:.3f} MPa, as reported",
            note_bad=(f"R = P*L/(b*d^2) = {P:g}*{L:g}/({b:g}*{d:g}^2) = {R:.3f} MPa, reported {rep:g} "
                      f"({100 * (rep / R - 1):+.1f} %); the reported R needs P = {implied_P:.0f} N; "
                      f"other readings do not reproduce it ({alt_txt} MPa)"),
        )
        out.append(f)
    df_rec = np.asarray(recomputed)
    for col, label in (("flexural_strength_MPa", "experimental"), ("dem_flexural_strength_MPa", "DEM")):
        if col not in df.columns:
            continue
        mean_rows = float(np.mean(df[col].astype(float)))
        if reported_averages and col in reported_averages:
            out.append(_compare(
                f"average {label} flexural strength", reported_averages[col], mean_rows, "MPa",
                f"{source}, row Averages", abs_tol=0.005, rel_tol=0.0,
                note_ok=f"mean of the rows {' , '.join(f'{v:g}' for v in df[col])} = {mean_rows:.3f} MPa",
                note_bad=(f"mean of the rows ({' + '.join(f'{v:g}' for v in df[col])})/{len(df)} = {mean_rows:.3f} MPa, "
                          f"reported {_f(reported_averages[col]):g}"),
            ))
    printed = (reported_averages or {}).get("flexural_strength_MPa")
    mean_rep = _f(printed) if printed is not None else float(np.mean(df["flexural_strength_MPa"].astype(float)))
    what = "printed average" if printed is not None else "mean of the reported strengths"
    out.append(_compare(
        f"average experimental flexural strength: {what} vs recomputed from loads", mean_rep, float(df_rec.mean()),
        "MPa", f"{source}", abs_tol=0.005, rel_tol=0.0,
        note_ok=f"mean of the strengths recomputed from the loads: {df_rec.mean():.3f} MPa",
        note_bad=(f"{what} {mean_rep:.3f} MPa vs mean of the strengths recomputed "
                  f"from the loads {df_rec.mean():.3f} MPa (" + ", ".join(f"{v:.3f}" for v in df_rec) + ")"),
    ))
    return out


def _pct(a: float, b: float, denom: float) -> float:
    return 100.0 * abs(a - b) / denom


def audit_difference_claim(df: pd.DataFrame, claimed_percent: float,
                           reported_averages: Mapping[str, float] | None = None,
                           source: str = "abstract, section 3.2, conclusion") -> list[Finding]:
    """Which reading of the table, if any, gives the claimed DEM-vs-experiment difference?

    Tried: the averages (reported, mean of the rows, recomputed from the loads) and each beam
    (reported and recomputed), each relative to the experimental, the DEM and the mean value, plus
    the mean of the per-beam differences.  A reading matches when it rounds to the claim (±0.005).
    """
    _require_columns(df, _FLEXURE_REQUIRED + ("dem_flexural_strength_MPa",), source)
    exp_rep = df["flexural_strength_MPa"].astype(float).to_numpy()
    dem = df["dem_flexural_strength_MPa"].astype(float).to_numpy()
    exp_rec = np.array([modulus_of_rupture_MPa(_f(r.load_N), _f(r.span_mm), _f(r.width_mm), _f(r.height_mm))
                        for r in df.itertuples()])
    exps = {"experimental mean of rows": exp_rep.mean(), "experimental mean recomputed from loads": exp_rec.mean()}
    dems = {"DEM mean of rows": dem.mean()}
    if reported_averages:
        if "flexural_strength_MPa" in reported_averages:
            exps["experimental reported average"] = _f(reported_averages["flexural_strength_MPa"])
        if "dem_flexural_strength_MPa" in reported_averages:
            dems["DEM reported average"] = _f(reported_averages["dem_flexural_strength_MPa"])
    readings: dict[str, float] = {}
    for (en, e), (dn, d_) in ((x, y) for x in exps.items() for y in dems.items()):
        for den_name, den in (("experimental", e), ("DEM", d_), ("their mean", 0.5 * (e + d_))):
            readings[f"|{en} - {dn}| / {den_name}"] = _pct(e, d_, den)
    for i, code in enumerate(df["code"]):
        for kind, ev in (("reported", exp_rep[i]), ("recomputed", exp_rec[i])):
            for den_name, den in (("experimental", ev), ("DEM", dem[i])):
                readings[f"beam {code}: |{kind} - DEM| / {den_name}"] = _pct(ev, dem[i], den)
    for kind, ev in (("reported", exp_rep), ("recomputed", exp_rec)):
        readings[f"mean over beams of |{kind} - DEM| / {kind}"] = float(np.mean(100 * np.abs(ev - dem) / ev))
    claim = _f(claimed_percent)
    matches = [k for k, v in readings.items() if abs(v - claim) <= 0.005 + 1e-9]
    closest = min(readings, key=lambda k: abs(readings[k] - claim))
    listing = "; ".join(f"{k} = {v:.2f} %" for k, v in readings.items())
    if matches:
        note = f"reproduced by: {', '.join(matches)}. All readings: {listing}"
        sev, rec = "info", readings[matches[0]]
    else:
        note = (f"no reading of the table gives {claim:g} %; closest: {closest} = {readings[closest]:.2f} %. "
                f"All readings: {listing}")
        sev, rec = "error", readings[closest]
    return [Finding(f"DEM vs experiment difference claim ({claim:g} %)", claim, rec, "%",
                    (claim / rec - 1) if rec else None, sev, note, source)]


def audit_dimensions(df: pd.DataFrame, reported_elsewhere: Mapping[str, Any],
                     source: str = "Table 2") -> list[Finding]:
    """Dimensions given in different places: the text's beam length and section, the DEM beam's
    length, against Table 2; the test geometry (span inside the beam, span/depth of ASTM C78)."""
    _require_columns(df, ("code", "height_mm", "width_mm", "span_mm"), source)
    out: list[Finding] = []
    elsewhere = {**SEED_TEXT, **dict(reported_elsewhere)}
    for r in df.itertuples():
        code = r.code
        if "length_mm" in df.columns:
            for key, where in (("beam_length_mm_text", "section 2.1.2 (text)"), ("dem_beam_length_mm", "abstract / section 2.3 (DEM beam)")):
                if key in elsewhere:
                    f = _compare(f"beam length {code}: {where} vs {source}", elsewhere[key], r.length_mm, "mm",
                                 f"{where} vs {source}, row {code}", rel_tol=0.01,
                                 note_bad=f"{where} gives {elsewhere[key]:g} mm, {source} gives {r.length_mm:g} mm for {code}")
                    if key == "dem_beam_length_mm" and f.severity == "error":
                        # a modelling choice rather than a contradiction: the overhang does not enter R
                        f.severity = "warning"
                        f.note += " (the simulated beam is not the tested one; the overhang does not enter R = PL/(bd^2))"
                    out.append(f)
            if r.span_mm >= r.length_mm:
                out.append(Finding(f"span vs length {code}", r.span_mm, r.length_mm, "mm", r.span_mm / r.length_mm - 1,
                                   "error", "the span does not fit in the beam", f"{source}, row {code}"))
        sec = elsewhere.get("beam_section_mm_text")
        if sec is not None:
            for dim, val in (("width", r.width_mm), ("height", r.height_mm)):
                out.append(_compare(f"beam {dim} {code}: text vs {source}", sec, val, "mm",
                                    f"section 2.1.2 vs {source}, row {code}", rel_tol=0.01,
                                    note_bad=f"the text gives a {sec:g} mm {dim}, {source} {val:g} mm for {code}"))
        f = _span_depth_finding(code, float(r.span_mm), float(r.height_mm), source)
        if f is not None:
            out.append(f)
    return out


def _span_depth_finding(code: str, span_mm: float, depth_mm: float, source: str) -> Finding | None:
    """ASTM C78 span rule: span within 2 % of 3 x depth; a Finding (warning) when broken, else None.

    A warning, not an error: R = P*L/(b*d^2) holds for third-point loading at any span, but a
    span other than 3d is not a C78 test and its R is not directly comparable with C78 values."""
    ratio = span_mm / depth_mm
    rel = ratio / C78_SPAN_PER_DEPTH - 1.0
    if abs(rel) <= C78_SPAN_TOLERANCE * (1 + 1e-9):
        return None
    need = C78_SPAN_PER_DEPTH * depth_mm
    return Finding(f"span/depth {code}", ratio, C78_SPAN_PER_DEPTH, "-", rel, "warning",
                   f"span/depth = {span_mm:g}/{depth_mm:g} = {ratio:.2f} ({100 * rel:+.1f} % from 3); ASTM C78 "
                   f"asks a test span within {100 * C78_SPAN_TOLERANCE:g} % of three times the depth, "
                   f"{need:g} +/- {C78_SPAN_TOLERANCE * need:.1f} mm for d = {depth_mm:g} mm (the paper cites "
                   "ASTM D6272, a standard for plastics)",
                   f"{source}, row {code}")


def coarse_nominal_max_size_mm(coarse_csv: str | os.PathLike) -> float:
    """Nominal maximum size (mm) of a coarse aggregate from its sieve table, by
    :func:`gradation.analyze` (its yaml companion, if any, supplies the original mass).

    Raises :class:`AuditInputError` naming the file when it cannot be read or gives no nominal
    maximum size."""
    import gradation

    p = Path(coarse_csv)
    if not p.is_file():
        raise AuditInputError(f"{p}: file not found (coarse-aggregate sieve table for the specimen-size check)")
    try:
        res = gradation.analyze(p)
    except gradation.GradationInputError as e:
        raise AuditInputError(f"{p}: {e}") from e
    if res.nominal_max_size_mm is None:
        raise AuditInputError(f"{p}: the sieve analysis gives no nominal maximum size (the top sieve "
                              f"retains more than 5 %); pass nominal_max_size_mm instead")
    return float(res.nominal_max_size_mm)


def audit_specimen_geometry(df: pd.DataFrame, nominal_max_size_mm: float | None = None, *,
                            coarse_csv: str | os.PathLike | None = None,
                            source: str = "Table 2") -> list[Finding]:
    """The beams against the specimen rules of ASTM C31/C192 (which C78 requires its beams to meet).

    ``df`` columns: code, height_mm (depth as tested), width_mm, optional length_mm.
    ``nominal_max_size_mm``: the coarse aggregate's nominal maximum size (mm); if None it is read
    from ``coarse_csv`` by :func:`coarse_nominal_max_size_mm`; one of the two is required.

    Per beam: the smaller cross-sectional dimension against 3 x NMS (error when smaller: a
    section too small for its aggregate is excluded by C31/C192, and its R is not a standard
    result); the length against 3 x depth + 50 mm (error when shorter).  Each gives an info
    finding when met.  The span rule of C78 (3 x depth within 2 %) is in :func:`audit_dimensions`.
    """
    _require_columns(df, ("code", "height_mm", "width_mm"), source)
    if nominal_max_size_mm is None:
        if coarse_csv is None:
            raise AuditInputError("audit_specimen_geometry: give nominal_max_size_mm or coarse_csv "
                                  "(the coarse aggregate's sieve table)")
        nms = coarse_nominal_max_size_mm(coarse_csv)
        nms_src = f"{Path(coarse_csv).name}, gradation.analyze"
    else:
        try:
            nms = _f(nominal_max_size_mm)
        except (TypeError, ValueError):
            nms = math.nan
        nms_src = "given"
    if not (math.isfinite(nms) and nms > 0):
        raise AuditInputError(f"nominal_max_size_mm must be a positive number of mm, got {nominal_max_size_mm!r}")
    out: list[Finding] = []
    need = BEAM_SECTION_PER_NMS * nms
    for r in df.itertuples():
        b, d = _f(r.width_mm), _f(r.height_mm)
        small = min(b, d)
        ok = small >= need * (1 - 1e-9)
        note = (f"smaller cross-section dimension min({b:g}, {d:g}) = {small:g} mm {'>=' if ok else '<'} "
                f"{BEAM_SECTION_PER_NMS:g} x nominal maximum size {nms:g} mm ({nms_src}) = {need:g} mm "
                f"(ASTM C31/C192 beams, required by C78)")
        if not ok:
            note += (f"; {need - small:g} mm short: a {nms:g} mm aggregate needs a section of at least "
                     f"{need:g} mm (the standard 150 x 150 mm beam)")
        out.append(Finding(f"beam section vs aggregate size {r.code}", small, need, "mm", small / need - 1,
                           "info" if ok else "error", note, f"{source}, row {r.code} + coarse aggregate"))
        if "length_mm" in df.columns:
            L = _f(r.length_mm)
            need_L = 3.0 * d + BEAM_LENGTH_OVER_3D_MM
            okL = L >= need_L * (1 - 1e-9)
            out.append(Finding(
                f"beam length vs depth {r.code}", L, need_L, "mm", L / need_L - 1, "info" if okL else "error",
                f"length {L:g} mm {'>=' if okL else '<'} 3 x depth + {BEAM_LENGTH_OVER_3D_MM:g} mm = "
                f"3 x {d:g} + {BEAM_LENGTH_OVER_3D_MM:g} = {need_L:g} mm (ASTM C31/C192 beams)",
                f"{source}, row {r.code}"))
    return out


def audit_dem_model(df: pd.DataFrame, reported_elsewhere: Mapping[str, Any],
                    source: str = "section 3.3") -> list[Finding]:
    """The DEM's printed load capacity against its printed flexural strengths, and its particle
    count against the beam's volume."""
    out: list[Finding] = []
    el = dict(reported_elsewhere)
    sec = float(el.get("beam_section_mm_text", SEED_TEXT["beam_section_mm_text"]))
    if "dem_load_capacity_N" in el and "dem_flexural_strength_MPa" in df.columns:
        P = float(el["dem_load_capacity_N"])
        L = float(np.mean(df["span_mm"].astype(float)))
        R = modulus_of_rupture_MPa(P, L, sec, sec)
        for r in df.itertuples():
            implied = r.dem_flexural_strength_MPa * sec * sec * sec / L
            out.append(_compare(f"DEM flexural strength {r.code} vs DEM load capacity", r.dem_flexural_strength_MPa, R,
                                "MPa", f"Table 2 row {r.code} vs {source}", abs_tol=0.005, rel_tol=0.01,
                                note_bad=(f"R from the DEM load {P:g} N on {sec:g}x{sec:g} mm, span {L:g} mm: "
                                          f"{P:g}*{L:g}/({sec:g}*{sec:g}^2) = {R:.3f} MPa; Table 2 gives "
                                          f"{r.dem_flexural_strength_MPa:g} MPa, which needs P = {implied:.0f} N")))
    part = el.get("dem_particles")
    length = el.get("dem_beam_length_mm")
    if isinstance(part, str) and length is not None:
        m_d = re.search(r"(\d+(?:\.\d+)?)\s*mm", part)
        m_n = re.search(r"(\d[\d,]*)\s+(?:uniform\s+)?spheres", part)
        if m_d and m_n:
            dia = float(m_d.group(1))
            n = int(m_n.group(1).replace(",", ""))
            v_spheres = n * math.pi * dia**3 / 6.0
            v_beam = sec * sec * float(length)
            phi = v_spheres / v_beam
            n_max = MAX_EQUAL_SPHERE_PACKING * v_beam / (math.pi * dia**3 / 6.0)
            sev = "error" if phi > MAX_EQUAL_SPHERE_PACKING else "info"
            out.append(Finding("DEM particle count vs beam volume", phi, MAX_EQUAL_SPHERE_PACKING, "-",
                               phi / MAX_EQUAL_SPHERE_PACKING - 1, sev,
                               (f"{n} spheres of {dia:g} mm fill {v_spheres / 1e6:.3f} L of a {sec:g}x{sec:g}x{float(length):g} mm "
                                f"beam ({v_beam / 1e6:.3f} L): solid fraction {phi:.3f}, above the densest packing of equal "
                                f"spheres {MAX_EQUAL_SPHERE_PACKING:.4f} (at most {n_max:.0f} spheres; random close packing "
                                f"~0.64 holds {0.64 * v_beam / (math.pi * dia**3 / 6):.0f})") if sev == "error" else
                               f"solid fraction {phi:.3f}", "section 3.1 vs abstract"))
    if str(el.get("dem_model_dimension", "")).upper() == "2D":
        out.append(Finding("DEM model dimension", "2D", "3D", "-", None, "warning",
                           "section 3.3 calls the model 2-dimensional, while sections 2.3/3.1 describe a 105 x 105 x 535 mm "
                           "beam of spheres (3D)", "section 3.3 vs sections 2.3, 3.1"))
    return out


def audit_mix(mix_df: pd.DataFrame, specimens: pd.DataFrame | None = None, *,
              stated_density_kg_m3: float | None = None, air_percent: float = 0.0,
              source: str = "Table 1") -> list[Finding]:
    """The mix: mass sum vs stated density and specimens' unit weight, absolute volume, w/c.

    ``mix_df``: columns material, kg_per_m3, optional specific_gravity and source (a source text
    containing "assumed" marks an assumed specific gravity, which the finding says).
    ``specimens``: columns code, length_mm, width_mm, height_mm, mass_kg (unit weight = m/(L·b·d)).
    """
    _require_columns(mix_df, ("material", "kg_per_m3"), source)
    masses = {str(m): _f(k) for m, k in zip(mix_df["material"], mix_df["kg_per_m3"])}
    mass_sum = sum(masses.values())
    out: list[Finding] = []
    if stated_density_kg_m3 is not None:
        out.append(_compare("mix mass sum vs stated density", mass_sum, stated_density_kg_m3, "kg/m3",
                            f"{source} vs section 3.3", rel_tol=0.02,
                            note_bad=(f"{' + '.join(f'{v:g}' for v in masses.values())} = {mass_sum:g} kg per m3 of concrete, "
                                      f"but the stated density is {_f(stated_density_kg_m3):g} kg/m3")))
    unit_weights = {}
    if specimens is not None:
        _require_columns(specimens, ("code", "length_mm", "width_mm", "height_mm", "mass_kg"), "specimens")
        for r in specimens.itertuples():
            vol = r.length_mm * r.width_mm * r.height_mm * 1e-9
            uw = r.mass_kg / vol
            unit_weights[r.code] = uw
            calc = f"{r.mass_kg:g} kg / ({r.length_mm:g} x {r.width_mm:g} x {r.height_mm:g} mm) = {uw:.0f} kg/m3"
            out.append(_compare(f"mix mass sum vs unit weight of {r.code}", mass_sum, uw, "kg/m3",
                                f"{source} vs Table 2, row {r.code}", rel_tol=0.02,
                                note_bad=f"mix masses sum to {mass_sum:g} kg/m3; specimen {r.code}: {calc}"))
            if stated_density_kg_m3 is not None:
                out.append(_compare(f"unit weight of {r.code} vs stated density", uw, stated_density_kg_m3, "kg/m3",
                                    f"Table 2, row {r.code} vs section 3.3", rel_tol=0.03,
                                    note_ok=calc, note_bad=f"{calc}; stated density {_f(stated_density_kg_m3):g} kg/m3"))
    if "specific_gravity" in mix_df.columns:
        sgs = {str(m): _f(s) for m, s in zip(mix_df["material"], mix_df["specific_gravity"])}
        v = concrete.absolute_volume(masses, sgs, air_percent=air_percent)
        assumed = []
        if "source" in mix_df.columns:
            assumed = [str(m) for m, s in zip(mix_df["material"], mix_df["source"]) if "assum" in str(s).lower()]
        parts = " + ".join(f"{masses[k]:g}/{1000 * sgs[k]:g}" for k in masses)
        note = (f"{parts} + air {air_percent:g} % = {v.total_m3:.4f} m3; at that volume the masses give "
                f"{mass_sum / v.total_m3:.0f} kg/m3")
        if unit_weights:
            note += " (specimens: " + ", ".join(f"{k} {u:.0f}" for k, u in unit_weights.items()) + " kg/m3)"
        if assumed:
            note += f"; specific gravities ASSUMED, not in the source, for: {', '.join(assumed)}"
        out.append(_compare("mix absolute volume", v.total_m3, 1.0, "m3", f"{source} (+ specific gravities)",
                            rel_tol=concrete.VOLUME_TOLERANCE, warn_factor=1.0, note_ok=note, note_bad=note))
    try:
        c = concrete.ingredient_kg_m3(masses, "cement")
        w = concrete.ingredient_kg_m3(masses, "water")
        out.append(Finding("water/cement ratio", None, w / c, "-", None, "info",
                           f"w/c = {w:g}/{c:g} = {w / c:.4f} (by mass; not stated in the source)", source))
    except ValueError:
        pass
    return out


def audit_material(material: Mapping[str, Any], flexural_strengths_MPa: Mapping[str, float] | None = None,
                   depth_mm: float = 105.0, source: str = "section 3.3") -> list[Finding]:
    """The material data against fib MC2010 relations from fc (plausibility, never an error):
    E vs Eci (eq. 5.1-21), ft,split vs fctm (eq. 5.1-3, 5.1-8; 5-95 % band 0.7..1.3 fctm, eq.
    5.1-4/5), flexural strengths (``{code: MPa}``) vs fct,fl (eq. 5.1-6/7) from ft,split."""
    out: list[Finding] = []
    fc = material.get("fc_MPa")
    if fc is None:
        return out
    fc = _f(fc)
    if "E_GPa" in material:
        out.append(_compare("E vs fib MC2010 Eci(fc)", material["E_GPa"], concrete.eci_GPa(fc), "GPa", source,
                            rel_tol=0.10, warn_factor=2.0,
                            note_ok=f"Eci = 21.5*(fc/10)^(1/3) = {concrete.eci_GPa(fc):.2f} GPa (quartzite aggregate)"))
    if "ft_split_MPa" in material:
        fct = concrete.fctm_MPa(fc)
        ts = _f(material["ft_split_MPa"])
        inside = 0.7 * fct <= ts <= 1.3 * fct
        out.append(Finding("splitting strength vs fib MC2010 fctm(fc)", ts, fct, "MPa", ts / fct - 1,
                           "info" if inside else "warning",
                           f"fctm = 0.3*(fc-8)^(2/3) = {fct:.2f} MPa (alpha_sp = 1); 5-95 % band "
                           f"{0.7 * fct:.2f}..{1.3 * fct:.2f} MPa", source))
        fl = concrete.fct_fl_MPa(ts, depth_mm)
        for code, R in (flexural_strengths_MPa or {}).items():
            out.append(_compare(f"flexural strength {code} (recomputed) vs fib MC2010 fct,fl(ft_split)", R, fl, "MPa",
                                f"Table 2 vs {source}", rel_tol=0.15, warn_factor=2.0,
                                note_ok=f"fct,fl = ft,split/alpha_fl(h={depth_mm:g} mm) = {fl:.2f} MPa",
                                note_bad=f"fct,fl = ft,split/alpha_fl(h={depth_mm:g} mm) = {ts:g}/"
                                         f"{concrete.flexural_size_factor(depth_mm):.4f} = {fl:.2f} MPa"))
    for f in out:  # plausibility only
        if f.severity == "error":
            f.severity = "warning"
    return out


def _read_csv(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise AuditInputError(f"{path}: file not found")
    return pd.read_csv(path)


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise AuditInputError(f"{path}: file not found")
    import stageio

    try:
        d = stageio.load_yaml(Path(path)) or {}
    except stageio.YamlError as exc:
        raise AuditInputError(str(exc)) from None
    if not isinstance(d, dict):
        raise AuditInputError(f"{path}: expected a mapping at the top level")
    return d


#: the files :func:`audit_seed` reads from its folder
SEED_FILES = ("flexure_tests.csv", "flexure_tests.yaml", "material.yaml", "mix.csv")


def recomputed_flexure_table(df: pd.DataFrame) -> pd.DataFrame:
    """Copy of a flexure table with ``flexural_strength_recomputed_MPa`` = P·L/(b·d²) from its load
    and dimensions, the value to use: the load and the dimensions are the measurements, the
    printed strength is derived from them."""
    _require_columns(df, _FLEXURE_REQUIRED, "flexure table")
    out = df.copy()
    out["flexural_strength_recomputed_MPa"] = [
        modulus_of_rupture_MPa(_f(r.load_N), _f(r.span_mm), _f(r.width_mm), _f(r.height_mm)) for r in df.itertuples()]
    return out


def default_coarse_csv(data_dir: str | os.PathLike) -> Path:
    """Where :func:`audit_seed` looks for the coarse aggregate's sieve table by default:
    ``<data_dir>/../aggregates/coarse.csv`` (data/aggregates/coarse.csv for data/seed)."""
    return Path(data_dir).parent / "aggregates" / "coarse.csv"


def _specimen_findings(table: pd.DataFrame, data_dir: Path, coarse_csv,
                       nominal_max_size_mm) -> tuple[list[Finding], list[Path]]:
    """Specimen-geometry findings for :func:`audit_seed`, and the files they read."""
    if nominal_max_size_mm is not None:
        return audit_specimen_geometry(table, nominal_max_size_mm), []
    path = Path(coarse_csv) if coarse_csv is not None else default_coarse_csv(data_dir)
    if coarse_csv is None and not path.is_file():
        return [Finding("beam section vs aggregate size", None, None, "mm", None, "warning",
                        f"not checked: no coarse-aggregate sieve table at {path} and no nominal maximum "
                        "size given (audit_seed(..., coarse_csv=... or nominal_max_size_mm=...))",
                        "ASTM C31/C192")], []
    used = [path] + [q for q in (path.with_suffix(".yaml"), path.with_suffix(".yml")) if q.is_file()]
    return audit_specimen_geometry(table, coarse_csv=path), used


def audit_seed(data_dir: str | os.PathLike = "data/seed", *, coarse_csv: str | os.PathLike | None = None,
               nominal_max_size_mm: float | None = None) -> list[Finding]:
    """All checks on a folder laid out like data/seed: flexure_tests.csv + flexure_tests.yaml
    (reported_averages, reported_elsewhere), material.yaml, mix.csv; and the specimen geometry
    (:func:`audit_specimen_geometry`), the coarse aggregate's nominal maximum size taken from
    ``nominal_max_size_mm``, else from the sieve table ``coarse_csv``, else from
    :func:`default_coarse_csv` when that file exists (else a warning finding says it was not checked)."""
    return _audit_seed(data_dir, coarse_csv, nominal_max_size_mm)[0]


def _audit_seed(data_dir, coarse_csv=None, nominal_max_size_mm=None) -> tuple[list[Finding], list[Path]]:
    d = Path(data_dir)
    table = _read_csv(d / "flexure_tests.csv")
    meta = _read_yaml(d / "flexure_tests.yaml")
    material = _read_yaml(d / "material.yaml")
    mix = _read_csv(d / "mix.csv")
    averages = meta.get("reported_averages") or {}
    elsewhere = meta.get("reported_elsewhere") or {}
    findings = audit_flexure_table(table, averages)
    if "dem_vs_experiment_difference_percent" in elsewhere:
        findings += audit_difference_claim(table, elsewhere["dem_vs_experiment_difference_percent"], averages)
    findings += audit_dimensions(table, elsewhere)
    findings += audit_dem_model(table, elsewhere)
    findings += audit_mix(mix, table if "mass_kg" in table.columns else None,
                          stated_density_kg_m3=material.get("density_kg_m3"))
    R = {r.code: modulus_of_rupture_MPa(_f(r.load_N), _f(r.span_mm), _f(r.width_mm), _f(r.height_mm))
         for r in table.itertuples()}
    findings += audit_material(material, R, depth_mm=float(np.mean(table["height_mm"])))
    spec, used = _specimen_findings(table, d, coarse_csv, nominal_max_size_mm)
    findings += spec
    return findings, used


def write_audit_stage(data_dir: str | os.PathLike, target: str | os.PathLike, *,
                      coarse_csv: str | os.PathLike | None = None,
                      nominal_max_size_mm: float | None = None) -> list[Finding]:
    """Stage ``audit``: :func:`audit_seed` on ``data_dir``, stored in the HDF5 stage file ``target``.

    ``coarse_csv`` / ``nominal_max_size_mm`` as in :func:`audit_seed`; the coarse sieve table (and
    its yaml) it reads join the input hashes, the two options the parameters.

    Datasets: ``findings_json`` (text, :func:`findings_to_json`), ``findings_markdown`` (text),
    ``flexure_table_csv`` (text, :func:`recomputed_flexure_table`); attributes ``n_error``,
    ``n_warning``, ``n_info``.  The audit runs before the file is opened, so bad input writes nothing.
    """
    import stageio

    d = Path(data_dir)
    findings, used = _audit_seed(d, coarse_csv, nominal_max_size_mm)
    table = recomputed_flexure_table(pd.read_csv(d / "flexure_tests.csv"))
    params = {"data_dir": str(d), "coarse_csv": "" if coarse_csv is None else str(coarse_csv),
              "nominal_max_size_mm": "" if nominal_max_size_mm is None else float(nominal_max_size_mm)}
    with stageio.write_stage(target, "audit", params=params, inputs=[d / n for n in SEED_FILES] + used) as f:
        f["findings_json"] = findings_to_json(findings)
        f["findings_markdown"] = render_findings_markdown(findings)
        f["flexure_table_csv"] = table.to_csv(index=False)
        for sev in SEVERITIES:
            f.attrs[f"n_{sev}"] = sum(1 for x in findings if x.severity == sev)
    return findings


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (float, np.floating)):
        return f"{v:.4g}" if abs(v) < 1e5 else f"{v:.0f}"
    return str(v)


def render_findings_markdown(findings: Iterable[Finding]) -> str:
    """A Markdown table of the findings, errors first (stable order otherwise)."""
    rank = {s: i for i, s in enumerate(SEVERITIES)}
    rows = sorted(findings, key=lambda f: rank[f.severity])
    lines = ["| severity | item | reported | recomputed | unit | diff % | source | note |",
             "|---|---|---|---|---|---|---|---|"]
    for f in rows:
        rd = "" if f.rel_diff is None or not math.isfinite(f.rel_diff) else f"{100 * f.rel_diff:+.1f}"
        cells = [f.severity, f.item, _fmt(f.reported), _fmt(f.recomputed), f.unit, rd, f.source, f.note]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def findings_to_json(findings: Iterable[Finding], indent: int | None = 2) -> str:
    """JSON text: a list of finding objects (non-finite numbers become null)."""
    def clean(v):
        if isinstance(v, (float, np.floating)):
            return float(v) if math.isfinite(v) else None
        return v
    return json.dumps([{k: clean(v) for k, v in f.to_dict().items()} for f in findings], indent=indent)
