"""``diagnose()``: baseline → locate → explain → answer."""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from scipy.optimize import minimize

from dem.lab.records import Record, RecordError, load_record

from . import effects
from .fit import (DEFAULT_DISCREPANCY, TWO_LN_B_MIN, CandidateFit, Discrepancy, Evaluator, MeanDiscrepancy, decide,
                  discrepancy_from_references, refit, runner_up, score_all)
from .locate import FLAG, TAU_STIFFNESS, Allowance, align, compare, locate
from .simulator import SimInput, Simulator, material_from_record, measure

__all__ = ["Diagnosis", "diagnose", "calibrate_references", "Calibration", "baseline_input"]

FIT_KEYS = ("rmse_N", "peak_error_percent", "stiffness_error_percent", "net_stiffness_error_percent",
            "crack_position_error_mm")


@dataclass
class Calibration:
    """Baseline parameters calibrated on companion specimens taken as normal."""

    ft_Pa: float
    GF_N_per_m: float
    compliance_m_per_N: float
    n_references: int
    simulator_calls: int
    references: list[str]
    per_reference_compliance: list[float] = field(default_factory=list)
    rmse_N: list[float] = field(default_factory=list)
    allowance: Allowance = field(default_factory=Allowance)
    #: flexural-to-stated modulus ratio measured on the references' net deflection (1: not measured)
    E_factor: float = 1.0
    #: the likelihood's model discrepancy learned from the references (fit.discrepancy_from_references)
    discrepancy_sd_rel: tuple = DEFAULT_DISCREPANCY.sd_rel
    discrepancy_rho: tuple = DEFAULT_DISCREPANCY.rho
    discrepancy_source: str = DEFAULT_DISCREPANCY.source
    #: the references' stated loading rates, mm/s (shared conditions: in the calibration)
    rates_mm_per_s: list[float] = field(default_factory=list)
    #: the discrepancy's shared part, the references' mean residual (fit.MeanDiscrepancy.to_dict)
    discrepancy_mean: dict | None = None

    @property
    def discrepancy(self) -> Discrepancy:
        return Discrepancy(tuple(self.discrepancy_sd_rel), tuple(self.discrepancy_rho), self.discrepancy_source,
                           MeanDiscrepancy.from_dict(self.discrepancy_mean))

    def to_dict(self) -> dict:
        return {"ft_MPa": self.ft_Pa / 1e6, "GF_N_per_m": self.GF_N_per_m,
                "compliance_mm_per_kN": self.compliance_m_per_N * 1e6, "n_references": self.n_references,
                "simulator_calls": self.simulator_calls, "references": self.references,
                "per_reference_compliance_mm_per_kN": [c * 1e6 for c in self.per_reference_compliance],
                "rmse_N": self.rmse_N, "model_error_allowance": self.allowance.to_dict(),
                "E_factor": self.E_factor, "discrepancy": self.discrepancy.to_dict(),
                "rates_mm_per_s": self.rates_mm_per_s}


_CAL_CACHE: dict = {}
#: stage name of the persisted reference calibration (:func:`calibrate_references`, ``cache_dir``)
CAL_STAGE = "reference_calibration"
#: what a persisted calibration holds, in its key: a file written by code that stored less is
#: not reused (2: with the discrepancy's mean residual)
CAL_FORMAT = "reference-calibration-2"


def _digest_value(h, v) -> None:
    if isinstance(v, np.ndarray):
        h.update(str(v.dtype).encode() + str(v.shape).encode())
        h.update(np.ascontiguousarray(v).tobytes())
    elif dataclasses.is_dataclass(v) and not isinstance(v, type):
        for f in dataclasses.fields(v):
            h.update(f.name.encode())
            _digest_value(h, getattr(v, f.name))
    elif isinstance(v, dict):
        for k in sorted(v, key=str):
            h.update(str(k).encode())
            _digest_value(h, v[k])
    elif isinstance(v, (list, tuple)):
        h.update(b"[%d" % len(v))
        for x in v:
            _digest_value(h, x)
    else:
        h.update(repr(v).encode())


def record_digest(rec: Record) -> str:
    """SHA-256 of a record's content (specimen, setup, material, every curve and crack column,
    extra fields), not of its path, file times or warnings: two copies of one record have the
    same digest, and any changed value changes it."""
    h = hashlib.sha256()
    for f in dataclasses.fields(rec):
        if f.name in ("path", "warnings", "notes"):
            continue
        h.update(f.name.encode())
        _digest_value(h, getattr(rec, f.name))
    return h.hexdigest()


def simulator_identity(simulator) -> dict:
    """What a reference calibration depends on besides the records: the simulator's name and
    settings (the DEM's sphere radius, crosshead, stiffness correction and the SHA-256 of its
    calibration file's parameters)."""
    ident = {"name": getattr(simulator, "name", type(simulator).__name__)}
    for k in ("radius_mm", "crosshead", "stiffness_correction", "max_steps", "flexure"):
        if hasattr(simulator, k):
            ident[k] = getattr(simulator, k)
    cal = getattr(simulator, "cal", None)
    if isinstance(cal, dict) and "params" in cal:
        ident["cpm_params"] = hashlib.sha256(repr(cal["params"]).encode()).hexdigest()
    return ident


def calibration_key(refs: Sequence[Record], simulator, budget: int) -> str:
    """Content key of a reference calibration: SHA-256 over the references' digests
    (:func:`record_digest`, in order), :func:`simulator_identity` and the budget."""
    h = hashlib.sha256()
    h.update(CAL_FORMAT.encode())
    for r in refs:
        h.update(record_digest(r).encode())
    h.update(json.dumps(simulator_identity(simulator), sort_keys=True, default=str).encode())
    h.update(str(int(budget)).encode())
    return h.hexdigest()


def _write_calibration(path: Path, key: str, cal: "Calibration") -> None:
    import stageio

    d = dataclasses.asdict(cal)
    with stageio.write_stage(path, CAL_STAGE, params={"key": key}) as f:
        f.attrs["calibration"] = json.dumps(_clean(d))


def _read_calibration(path: Path, key: str) -> "Calibration | None":
    import stageio

    try:
        with stageio.read_stage(path, CAL_STAGE) as f:
            if json.loads(f.attrs["params"]).get("key") != key:
                return None
            d = json.loads(f.attrs["calibration"])
    except (OSError, KeyError, ValueError, stageio.StageFileError):
        return None
    d["allowance"] = Allowance(**d["allowance"])
    return Calibration(**d)


#: log-standard deviation of the prior on GF around fib MC2010 eq. 5.1-9
GF_PRIOR_LOG_SD = 0.3


def _fit_compliance(al, cur) -> float:
    """A reference's crosshead compliance beyond the model's (:func:`effects.compliance.crosshead_compliance_lsq`),
    at least 0."""
    from .effects.compliance import crosshead_compliance_lsq

    C = crosshead_compliance_lsq(al, cur)
    return float(max(C, 0.0)) if C is not None else 0.0


#: bounds of the flexural-to-stated modulus ratio taken from references (outside them the stated
#: E or the deflection channel is wrong, not the model: the ratio is then not used)
E_FACTOR_BOUNDS = (0.6, 1.6)


def _E_factor(refs, als, inps, simulator) -> tuple[float, int]:
    """The ratio of the references' flexural modulus to their stated E: each reference's
    net-deflection (yoke) slope of the straight part over the baseline's (both compliance-free;
    the elastic slope, bending and shear, is proportional to E), two fixed-point steps, geometric
    mean.  The stated E is a cylinder's (ASTM C469) or another simulator's macroscopic one; the
    beam's own initial slope differs from it by a systematic factor that the companions measure
    (a model error left in the stiffness allowance otherwise: 20 % on DEM-made records).  1.0
    when a reference has no deflection channel, when the ratio is outside E_FACTOR_BOUNDS, or
    when |ln ratio| is within twice the standard error of n specimens' mean modulus,
    2·TAU_STIFFNESS/√n (specimen scatter, not a systematic difference).
    Returns (factor, simulator calls)."""
    if not refs or any(al.deflection_m is None for al in als):
        return 1.0, 0
    f, calls = 1.0, 0
    for _ in range(2):
        logs = []
        for al, inp in zip(als, inps):
            raw = simulator.simulate(inp.with_material(E_Pa=inp.material["E_Pa"] * f))
            calls += 1
            e = compare(al, measure(raw, inp.rate_m_per_s, 0.0, control=inp.control)).metrics.get(
                "net_stiffness_error_percent")
            if e is None or not math.isfinite(e) or e <= -100.0:
                return 1.0, calls
            logs.append(math.log(f / (1.0 + e / 100.0)))
        f = math.exp(float(np.mean(logs)))
    if not (E_FACTOR_BOUNDS[0] <= f <= E_FACTOR_BOUNDS[1]):
        return 1.0, calls
    # a ratio within twice the standard error of a mean of n specimens' moduli (TAU_STIFFNESS
    # each) is specimen scatter, not a systematic difference: not applied (it would only move
    # the baseline by noise)
    if abs(math.log(f)) <= 2.0 * TAU_STIFFNESS / math.sqrt(len(refs)):
        return 1.0, calls
    return float(f), calls


def calibrate_references(refs: Sequence[Record], simulator: Simulator, budget: int = 60,
                         cache_dir=None) -> Calibration:
    """Fit the baseline's free material parameters (ft, GF of the surrogate; whatever the
    simulator's ``material`` keys are otherwise) and the lab's normal compliance on companion
    specimens taken as normal: minimise Σ n_eff,i·ln(RSS_i/n_i) + (ln(GF/GF_MC2010)/0.3)² over ft
    and GF (log-scaled, Nelder–Mead, ``budget`` calls); the prior on GF (MC2010 eq. 5.1-9, about
    30 % scatter) keeps GF where the curves do not inform it (a brittle drop after the peak leaves
    ft and GF traded against each other through the size effect).  The compliance of each
    reference by the linear least squares of compliance.quick_fit at every step; the normal
    compliance = their mean.  The likelihood's discrepancy comes from the calibrated references'
    residuals: its mean (their mean residual, taken off every record's) and its sd about it
    (:func:`dem.diagnosis.fit.discrepancy_from_references`).  Before that, when every reference
    has a net-deflection channel, the stated E is scaled by the references' flexural-to-stated modulus ratio (:func:`_E_factor`),
    and the baseline of a record uses the record's stated E times that ratio.

    Cached by content (:func:`calibration_key`: the references' values, the simulator's settings,
    the budget) in this process and, with ``cache_dir``, in a ``reference_calibration`` stage file
    ``cache_dir/refcal_<key>.h5`` that every later diagnosis against the same references reuses
    (a changed value in a reference changes the key; a renamed or touched file does not)."""
    key = calibration_key(refs, simulator, budget)
    if key in _CAL_CACHE:
        return _CAL_CACHE[key]
    cache_file = Path(cache_dir) / f"refcal_{key[:32]}.h5" if cache_dir is not None else None
    if cache_file is not None and cache_file.is_file():
        cal = _read_calibration(cache_file, key)
        if cal is not None:
            _CAL_CACHE[key] = cal
            return cal
    als = [align(r) for r in refs]
    inps = [with_self_weight(SimInput.from_record(r, strength_required=False), r) for r in refs]
    Ef, fcalls = _E_factor(refs, als, inps, simulator)
    if Ef != 1.0:
        inps = [i.with_material(E_Pa=i.material["E_Pa"] * Ef) for i in inps]
    ft0 = float(np.mean([i.material["ft_Pa"] for i in inps]))
    GF0 = float(np.mean([i.material["GF_N_per_m"] for i in inps]))
    calls = [fcalls]
    state = {}
    from .fit import noise_n_eff
    n_effs = [noise_n_eff(al, len(al.grid_m)) for al in als]

    def run(theta):
        ft, GF = ft0 * math.exp(theta[0]), GF0 * math.exp(theta[1])
        tot, Cs, rms, cmps = 0.0, [], [], []
        for r, al, inp in zip(refs, als, inps):
            i2 = inp.with_material(ft_Pa=ft, GF_N_per_m=GF)
            raw = simulator.simulate(i2)
            calls[0] += 1
            cur = measure(raw, i2.rate_m_per_s, 0.0, control=i2.control)
            # a deflection-controlled record sees no machine compliance
            C = _fit_compliance(al, cur) if i2.control == "crosshead" else 0.0
            cur = measure(raw, i2.rate_m_per_s, C, control=i2.control)
            c = compare(al, cur)
            tot += n_effs[len(Cs)] * math.log(float(np.dot(c.residual, c.residual)) / len(c.residual))
            Cs.append(C)
            rms.append(c.metrics["rmse_N"])
            cmps.append(c)
        state[tuple(np.round(theta, 10))] = (Cs, rms, cmps)
        return tot + (theta[1] / GF_PRIOR_LOG_SD) ** 2

    res = minimize(run, np.zeros(2), method="Nelder-Mead",
                   bounds=[(math.log(0.3), math.log(3.0)), (math.log(0.2), math.log(5.0))],
                   options={"maxfev": max(8, budget), "xatol": 2e-3, "fatol": 1e-5,
                            "initial_simplex": np.array([[0, 0], [0.15, 0], [0, 0.4]])})
    run(res.x)
    Cs, rms, cmps = state[tuple(np.round(res.x, 10))]
    cal = Calibration(ft0 * math.exp(res.x[0]), GF0 * math.exp(res.x[1]), float(np.mean(Cs)), len(refs), calls[0],
                      [str(r.path) for r in refs], Cs, rms, Allowance.from_references(cmps, als), Ef)
    disc = discrepancy_from_references(cmps, [al.peak_N for al in als], als)
    cal.discrepancy_sd_rel, cal.discrepancy_rho, cal.discrepancy_source = disc.sd_rel, disc.rho, disc.source
    cal.discrepancy_mean = disc.mean.to_dict() if disc.mean is not None else None
    cal.rates_mm_per_s = [float(r.setup.rate_mm_per_s) for r in refs]
    _CAL_CACHE[key] = cal
    if cache_file is not None:
        _write_calibration(cache_file, key, cal)
    return cal


#: density of the self weight when the record states none: normal-weight plain concrete,
#: 24 kN/m³ (EN 1991-1-1:2002, Table A.1) / g
DEFAULT_DENSITY_KG_M3 = 24e3 / 9.80665
#: the record's stated loading rate and its references' count as one condition when within this
#: factor of each other: the rate effect is then in the calibration, not a candidate
RATE_SHARED_FACTOR = 3.0


def with_self_weight(inp: SimInput, rec: Record) -> SimInput:
    """``inp`` with the beam's own weight on: the record's density (stated, or its mass over its
    volume), else DEFAULT_DENSITY_KG_M3.  Self weight is always in the baseline: it is there on
    every beam, references included."""
    from .effects.self_weight import _record_density

    rho = _record_density(rec)
    return inp.with_effect("self_weight", {"density_kg_m3": float(rho if rho is not None else DEFAULT_DENSITY_KG_M3)})


def shared_with_references(rec: Record, cal: "Calibration | None") -> list[str]:
    """Candidate effects the record shares with its references, hence already in the calibrated
    baseline: ``self_weight`` always (it is in every baseline), ``rate_effect`` when every
    reference's stated rate is within RATE_SHARED_FACTOR of the record's."""
    out = ["self_weight"]
    if cal is not None and cal.rates_mm_per_s:
        r = float(rec.setup.rate_mm_per_s)
        if r > 0 and all(q > 0 and max(r / q, q / r) <= RATE_SHARED_FACTOR for q in cal.rates_mm_per_s):
            out.append("rate_effect")
    return out


def _same_geometry(rec: Record, refs: Sequence[Record], rel: float = 0.10) -> bool:
    """True when some reference has the record's depth and span within ``rel``."""
    d, L = rec.specimen.depth_mm, rec.setup.span_mm
    return any(abs(r.specimen.depth_mm / d - 1.0) <= rel and abs(r.setup.span_mm / L - 1.0) <= rel for r in refs)


def baseline_input(rec: Record, cal: Calibration | None, compliance_m_per_N: float | None = None) -> tuple[SimInput, float, list[str]]:
    """The baseline simulation input and normal compliance for ``rec``; notes say where each came from."""
    mat = material_from_record(rec, strength_required=cal is None)
    notes = [f"E = {mat['E_Pa'] / 1e9:g} GPa from the record", f"ft from {mat['ft_source']}"]
    C0 = 0.0
    if cal is not None:
        mat["ft_Pa"], mat["GF_N_per_m"] = cal.ft_Pa, cal.GF_N_per_m
        if cal.E_factor != 1.0:
            mat["E_Pa"] = mat["E_Pa"] * cal.E_factor
            notes[0] += (f" × {cal.E_factor:.3f} (the references' flexural-to-stated modulus ratio, net "
                         f"deflection) = {mat['E_Pa'] / 1e9:.3g} GPa")
        C0 = cal.compliance_m_per_N
        notes = [notes[0], f"ft = {cal.ft_Pa / 1e6:.3f} MPa, GF = {cal.GF_N_per_m:.1f} N/m, normal compliance "
                           f"{C0 * 1e6:.4g} mm/kN calibrated on {cal.n_references} reference record(s)"]
    else:
        notes.append("no references: GF from fib MC2010 eq. 5.1-9; machine taken as rigid (any compliance "
                     "of the record's crosshead counts as the compliance effect)")
    if compliance_m_per_N is not None:
        C0 = float(compliance_m_per_N)
        notes.append(f"normal compliance {C0 * 1e6:.4g} mm/kN given by the user")
    from .simulator import record_control

    if record_control(rec) == "deflection":
        if C0:
            notes.append(f"normal compliance {C0 * 1e6:.4g} mm/kN not used: the record is load against net "
                         f"deflection, which no machine compliance enters")
        C0 = 0.0
    mat["machine_compliance_m_per_N"] = C0
    inp = with_self_weight(SimInput.from_record(rec, material=mat), rec)
    if inp.notch_depth_m > 0:
        notes.append(f"notch {inp.notch_depth_m * 1e3:g} mm deep at mid-span in the baseline (the specimen's)")
    notes.append(f"self weight in the baseline: density {inp.effects['self_weight']['density_kg_m3']:.0f} kg/m³")
    return inp, C0, notes


@dataclass
class Diagnosis:
    record: str
    effect: str
    parameters: dict[str, dict[str, float]]
    mismatch: list[dict]
    fit_before: dict[str, Any]
    fit_after: dict[str, Any]
    candidates: list[dict]
    reason: str
    baseline: dict[str, Any]
    simulator: str
    simulator_calls: int
    n_eff: float
    mismatch_after: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    runner_up: dict | None = None
    ambiguous: bool = False
    #: posterior probability of each answer (``none`` and every candidate tried)
    posterior: dict = field(default_factory=dict)
    # for the figure (not serialised)
    _aligned: Any = field(default=None, repr=False)
    _base_curve: Any = field(default=None, repr=False)
    _best_curve: Any = field(default=None, repr=False)
    _before: Any = field(default=None, repr=False)

    def to_dict(self) -> dict:
        keys = ("record", "effect", "parameters", "mismatch", "fit_before", "fit_after", "candidates", "reason",
                "baseline", "simulator", "simulator_calls", "n_eff", "mismatch_after", "notes", "runner_up",
                "ambiguous", "posterior")
        return _clean({k: getattr(self, k) for k in keys})

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)


def _clean(o):
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def _mismatch_out(before, chosen: CandidateFit | None) -> list[dict]:
    """The located mismatch: the flagged regimes; when none is flagged and the answer is an
    effect the record predicts, the regimes it moved by at least one tolerance (not flagged)."""
    out = [m.to_dict() for m in before if m.flagged]
    if not out and chosen is not None and chosen.predicted:
        after = {m.regime: m.severity for m in chosen.mismatch_after}
        out = [m.to_dict() for m in before if m.regime in after and m.severity - after[m.regime] >= 1.0]
    return out


def _fit_summary(c: CandidateFit) -> dict:
    m = c.comparison.metrics
    return {k: m.get(k) for k in FIT_KEYS}


def _params_out(c: CandidateFit | None, inp: SimInput | None = None) -> dict:
    """The chosen fit's parameters {name: {value, uncertainty, at_bound}}, with what the effect
    adds to report (:meth:`Effect.report`: a derived quantity, an uncertainty the data make
    larger than the fit's curvature)."""
    if c is None:
        return {}
    out = {k: {"value": v, "uncertainty": c.uncertainty.get(k, 0.0 if k not in c.uncertainty else None),
               "at_bound": k in c.at_bound}
           for k, v in c.params.items()}
    if inp is not None and c.name in effects.REGISTRY:
        for k, extra in effects.get(c.name).report(c.params, c.uncertainty, inp).items():
            out.setdefault(k, {"at_bound": False}).update(extra)
    return out


def diagnose(record_dir, simulator: Simulator, references: Sequence = (), budget: int = 40,
             candidates: Sequence[str] | None = None, compliance_m_per_N: float | None = None,
             cache_dir=None) -> Diagnosis:
    """Diagnose one record (see :func:`_diagnose_once` for the arguments).

    Without references and without a stated machine compliance the baseline's machine is rigid,
    so a lab's ordinary machine and seating compliance is itself a mismatch, and its huge gain
    in the crosshead would hide any other effect.  When compliance is the answer but leaves
    regimes flagged — a clear flag (≥ FLAG + 1) or one other than a marginal peak — (or the
    answer is ``unexplained`` and compliance gains decisively), the
    compliance fitted on this record is taken as the lab's and the record is diagnosed again on
    top of it: an effect found then is the answer (the compliance is reported in the notes);
    else the first answer stands."""
    d1 = _diagnose_once(record_dir, simulator, references, budget, candidates, compliance_m_per_N, cache_dir)
    if references or compliance_m_per_N is not None:
        return d1
    comp = next((c for c in d1.candidates if c["name"] == "compliance"), None)
    if comp is None or comp["delta_bic"] is None or comp["delta_bic"] < TWO_LN_B_MIN:
        return d1
    if d1.effect == "compliance":
        # what compliance leaves: a marginal peak flag alone is no reason to look further — with
        # no companions ft is the record's splitting strength through MC2010, uncertain by more
        # than that, and one marginal flag is expected on a third of normal specimens
        left = [m for m in d1.mismatch_after if m.get("flagged")]
        if not any(m["severity"] >= FLAG + 1.0 or m["regime"] != "peak" for m in left):
            return d1
    elif d1.effect != "unexplained":
        return d1
    C = float(comp["parameters"]["compliance_m_per_N"]["value"] or 0.0)
    if C <= 0.0:
        return d1
    d2 = _diagnose_once(d1._aligned.rec if d1._aligned is not None else record_dir, simulator, references, budget,
                        candidates, C)
    if d2.effect in ("none", "unexplained", "compliance"):
        d1.notes.append(f"with the fitted crosshead compliance {C * 1e6:.4g} mm/kN taken as the lab's, the rest "
                        f"was diagnosed again: {d2.effect} ({d2.reason[:160]}); the first answer stands")
        return d1
    # its compliance was not the user's, and its machine is not rigid
    d2.notes = [n for n in d2.notes if "given by the user" not in n and "machine taken as rigid" not in n]
    d2.notes.append(f"no references: the crosshead compliance {C * 1e6:.4g} mm/kN fitted on this record (ΔBIC "
                    f"{comp['delta_bic']:.1f} against a rigid machine) is taken as the lab's machine and seating "
                    f"compliance, and the mismatch it leaves diagnosed on top of it")
    d2.simulator_calls += d1.simulator_calls
    return d2


def check_diagnosable(rec: Record) -> None:
    """Refuse, by file and field, a record the diagnosis cannot compare: it needs a curve of load
    against the crosshead in time (``time_s``, ``crosshead_mm``) or, for a closed-loop test, against
    the net mid-span deflection (``deflection_mm``; its notch, if any, is part of every baseline)."""
    where = rec.path if rec.path is not None else Path("record")
    c = rec.curve
    if c is None:
        raise RecordError(where / "curve.csv", "the diagnosis needs a curve (curve.csv)")
    if c.deflection_mm is None:
        missing = [k for k in ("time_s", "crosshead_mm") if getattr(c, k) is None]
        if missing:
            raise RecordError(where / "curve.csv", f"the diagnosis needs the column(s) {', '.join(missing)} (load "
                              "against crosshead in time), or deflection_mm (load against net deflection)",
                              field=missing[0])


def _diagnose_once(record_dir, simulator: Simulator, references: Sequence = (), budget: int = 40,
                   candidates: Sequence[str] | None = None, compliance_m_per_N: float | None = None,
                   cache_dir=None) -> Diagnosis:
    """Diagnose one record.

    record_dir : a record folder (or a loaded :class:`Record`).
    simulator : a :class:`~dem.diagnosis.simulator.Simulator` (e.g. HingeSimulator()).
    references : companion records (folders or Records) taken as normal: calibrate ft, GF and the
        lab's normal compliance on them.
    budget : simulator calls per candidate refit (the Laplace step adds 2k²+1).
    candidates : effect names to try (default: all the simulator supports).
    compliance_m_per_N : the lab's normal compliance when known (overrides the references').
    cache_dir : folder of the references' calibration stage files (:func:`calibrate_references`).
    Raises dem.lab.records.RecordError for a malformed record.
    """
    rec = record_dir if isinstance(record_dir, Record) else load_record(record_dir)
    refs = [r if isinstance(r, Record) else load_record(r) for r in references]
    for r in [rec] + refs:
        check_diagnosable(r)
    cal = calibrate_references(refs, simulator, cache_dir=cache_dir) if refs else None
    inp, C0, notes = baseline_input(rec, cal, compliance_m_per_N)
    al = align(rec)
    al.allowance = cal.allowance if cal is not None else Allowance()
    if cal is not None and not _same_geometry(rec, refs):
        # a model error measured on one geometry does not carry over to another (the size effect
        # and the softening branch depend on depth and span): the stated defaults are the floor
        al.allowance = al.allowance.at_least(Allowance(), "the record's depth/span differ from the references' "
                                                          "by > 10 %: the defaults are the floor")
    al.normal_compliance_m_per_N = C0
    al.discrepancy = cal.discrepancy if cal is not None else DEFAULT_DISCREPANCY
    if cal is not None and not _same_geometry(rec, refs):
        # the references' shared error belongs to their geometry: not carried to another one
        al.discrepancy = al.discrepancy.at_least(DEFAULT_DISCREPANCY, "the record's geometry differs: at least the "
                                                                      "default").without_mean("no mean residual")
    if cal is not None and len(cal.per_reference_compliance) > 1 and cal.compliance_m_per_N > 0:
        al.compliance_rel_sd = float(np.std(cal.per_reference_compliance, ddof=1) / cal.compliance_m_per_N)
    notes += al.notes
    notes += [f"record warning: {w}" for r in [rec, *refs] for w in r.warnings]
    if rec.curve.cmod_mm is not None:
        notes.append("cmod_mm is read but not compared (the baseline's crack opening is not calibrated)")
    notes.append(f"model-error allowance ({al.allowance.source}): " + ", ".join(
        f"{k} {100 * getattr(al.allowance, k):.1f} %" for k in Allowance.KEYS))
    notes.append(f"seating toe {al.toe_m * 1e3:.4f} mm removed; load noise {al.noise_N:.1f} N")
    ev = Evaluator(rec, al, simulator, inp, C0)
    base_cmp = compare(al, ev.baseline_curve)
    before = locate(al, base_cmp)
    baseline = CandidateFit("baseline", "-", {}, {}, 0, ev.calls, float(np.dot(base_cmp.residual, base_cmp.residual)),
                            len(base_cmp.residual), base_cmp.crack_chi2, base_cmp, ev.baseline_curve)
    shared = shared_with_references(rec, cal)
    names = list(candidates) if candidates is not None else [n for n in effects.names() if n not in shared]
    if candidates is None:
        notes.append("in the baseline, not diagnosed (shared with the references or always present): "
                     + ", ".join(shared))
    notes.append(f"model discrepancy of the likelihood: {al.discrepancy.source}")
    fits: list[CandidateFit] = []
    skipped = []
    from .effects.specimen import SpecimenVariation, WithSpecimen

    not_applicable = []
    for name in names:
        eff = effects.get(name)
        if not simulator.supports(name):
            skipped.append(name)
            continue
        ok, why = eff.applies(inp, rec)
        if not ok:
            not_applicable.append(f"{name} ({why})")
            continue
        f = refit(WithSpecimen(eff), ev, budget=budget + 3 ** (len(eff.params(inp, rec)) + 1))
        f.predicted = bool(eff.predicted(inp, rec))
        fits.append(f)
    # the null's search gets what a candidate of as many parameters gets (its 3ᵏ grid on top of
    # the budget): an under-optimised null would hand its shortfall to every candidate as evidence
    nullv = SpecimenVariation()
    null = refit(nullv, ev, budget=budget + 3 ** len(nullv.params(inp, rec)))
    n_eff = score_all(baseline, fits, al, null=null)
    effect, chosen, reason = decide(before, baseline, fits, al)
    posterior = {"none": baseline.posterior, **{c.name: c.posterior for c in fits}}
    if chosen is not None and chosen.at_bound:
        reason += (f"; {', '.join(chosen.at_bound)} of {chosen.name} at the bound of its range: the record asks for "
                   f"more than this effect can be within its bounds")
    ru = runner_up(chosen, fits)
    if ru is not None and ru["ambiguous"]:
        reason += (f"; NOT told apart from {', '.join(ru['not_told_apart'])} on these data (runner-up "
                   f"{ru['name']}: 2·ln B = {ru['bic_gap']:.1f}, Bayes factor {ru['evidence_ratio']:.1f})")
    if effect == "unexplained":
        chosen = None  # the best partial candidate is named in the reason, not the answer
    if skipped:
        notes.append(f"not supported by simulator {simulator.name}: {', '.join(skipped)}")
    if not_applicable:
        notes.append("not tried, the record's test cannot show them: " + "; ".join(not_applicable))
    nflag = sum(m.flagged for m in before)
    if not refs and nflag >= 3:
        notes.append(f"no references and {nflag} regimes flagged: the baseline's material is the record's stated "
                     f"values through fib MC2010 (ft from the splitting or compressive strength, GF from fc); a "
                     f"mismatch in this many regimes may be that material, not a missing effect (another "
                     f"simulator's stated values relate to its beams differently) — give companion records with "
                     f"--reference to calibrate it (--reference auto takes the sibling folders named as controls, "
                     f"ref/control/…, with the same material)")
    best = chosen if chosen is not None else baseline
    cal_d = cal.to_dict() if cal else None
    d = Diagnosis(
        record=str(rec.path), effect=effect, parameters=_params_out(chosen, inp),
        mismatch=_mismatch_out(before, chosen),
        fit_before=_fit_summary(baseline), fit_after=_fit_summary(best),
        candidates=[c.summary() for c in fits], reason=reason,
        baseline={"E_GPa": inp.material["E_Pa"] / 1e9, "ft_MPa": inp.material["ft_Pa"] / 1e6,
                  "GF_N_per_m": inp.material["GF_N_per_m"], "compliance_mm_per_kN": C0 * 1e6,
                  "calibration": cal_d, "regimes": [m.to_dict() for m in before],
                  "model_error_allowance": al.allowance.to_dict(), "discrepancy": al.discrepancy.to_dict(),
                  "effects": dict(inp.effects)},
        simulator=getattr(simulator, "name", type(simulator).__name__), simulator_calls=ev.calls,
        n_eff=n_eff, mismatch_after=[m.to_dict() for m in (chosen.mismatch_after if chosen else before)],
        notes=notes, runner_up=ru, ambiguous=bool(ru is not None and ru["ambiguous"]), posterior=posterior,
    )
    d._aligned, d._base_curve, d._best_curve, d._before = al, ev.baseline_curve, (chosen.curve if chosen else None), before
    return d
