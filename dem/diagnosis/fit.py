"""Refit each candidate effect and choose between them.

Score: BIC on an effective sample size,
    BIC = (n_eff/n)·RSS/σ² + k·ln(n_eff) + χ²_crack,   σ² = noise² + (model error · peak)²,
RSS over the residual vector of :func:`locate.compare` (load vs crosshead on the grid, plus load
vs net deflection on the rising branch when both have it), n its length; σ the record's noise
and the baseline's model error on the load curve (:func:`curve_sigma`: at least
CURVE_MODEL_ERROR = 3 % of the peak, more when the references show more) — the baseline is not
the simulator that made the record, so fits that differ by less than its model error tie and the
parameter penalty decides; n_eff the smaller AR(1) effective sample size
(:func:`dem.lab.records.effective_sample_size`) of the record's noise on the grid and of the best
fit's residuals (a smooth model error is not n independent samples); k the fitted parameters
plus those taken from the observation; χ²_crack = (crack-position distance / (0.1·depth))²;
plus the effect's prior penalty −2·ln p(θ)/p(mode) where physics gives a prior
(:meth:`Effect.prior_penalty`, e.g. strength_scatter's cov).

Decision (see :func:`decide`): when the baseline is within tolerance in every regime, only an
effect the record itself predicts (:meth:`Effect.predicted`: the self weight of a stated density,
the rate effect of a stated loading rate, each beyond the normal variation) is tried, and named
when it improves the BIC by more than DELTA_BIC_MIN, moves a regime one tolerance towards the
record and flags none (:func:`_predicted_when_unflagged`); else ``none``.  Otherwise the best-scoring candidate that improves the BIC by more than DELTA_BIC_MIN = 10
("very strong" evidence on Kass & Raftery's 1995 scale, JASA 90:773) and explains the located
mismatch (every clearly flagged regime, severity >= FLAG + 1, falls below max(FLAG, half of what
it was, at most EXPLAINED_MAX = 4); marginal ones do not get worse; at least one flagged regime falls below FLAG — a
candidate that leaves every flag where it was explains nothing; no other regime becomes flagged
beyond FLAG + 1); among the accepted ones one that flags no regime the baseline had within tolerance is
preferred, and among those one that explains every flagged regime, marginal ones too
(:func:`_cleanest`: the located regimes before the BIC's gains elsewhere on the curve); then a candidate with no free parameter (k = 0: self_weight
with the record's density) within AMBIGUOUS_BIC_GAP of the best is preferred (a prediction that
could have failed and did not).  A KNOWN load (KNOWN_LOADS: self_weight with the record's
density) is corrected for first: when it leaves every regime within tolerance and moves each
flagged regime by at least KNOWN_LOAD_MOVE = 0.5 tolerance it is the answer, whatever a fitted
rival gains beyond that (model error); when no candidate removes every flag, it is the answer if
what it leaves flagged the best partly explaining rival leaves too (:func:`_known_load_instead`).
Likewise an explaining effect the record predicts (``predicted``: a stated loading rate beyond
the quasi-static range, a stated density on a long beam) is preferred to a fitted rival that
explains too: the record says it is there.
A candidate counts only when its fitted size is beyond the normal variation
of a specimen (it changes the model by at least MIN_OWN_CHANGE = 1 tolerance in some regime,
:func:`own_change`; and :meth:`Effect.significant`: GF off by more than twice its 30 % scatter, a rate
strength gain above twice ASTM C78's 5.7 %, an extra compliance above twice the test-to-test
scatter of the normal one); when an effect within the normal variation reproduces the flagged
mismatch at least as well as any significant one, the answer is ``none`` (the baseline's own
parameters moved within their normal uncertainty fit: a false alarm is worse than a miss).
When no candidate explains, the best significant one that removes PARTLY_EXPLAINED = 80 % of the
mismatch beyond one tolerance is named (a partial explanation, what it leaves said); failing
that, with a clearly flagged regime, one that removes HALF_EXPLAINED = 50 % and beats every other
significant candidate by more than AMBIGUOUS_BIC_GAP (:func:`_dominant_partial`).
``unexplained`` when none is accepted.  The runner-up (:func:`runner_up`) is reported with the evidence
ratio exp(ΔBIC/2); below a BIC gap of AMBIGUOUS_BIC_GAP = 6 the answer says the data do not tell
the two apart.

Refit: quick_fit where the effect has one, then a bounded search in the unit cube of the
parameters with at most ``budget`` simulator calls (1 parameter: scipy's bounded Brent,
``minimize_scalar``; 2: a 3×3 grid then bounded Nelder–Mead).  Uncertainty: Laplace — the
finite-difference Hessian H of −2·ln L ≈ n_eff·ln(RSS) at the optimum, cov = 2·H⁻¹.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from dem.lab.records import effective_sample_size

from . import effects
from .effects.base import CRACK_IN_FIT
from .locate import FLAG, Aligned, Comparison, Mismatch, compare, locate
from .simulator import SimCurve, SimInput, Simulator, measure

__all__ = ["Evaluator", "CandidateFit", "refit", "score_all", "decide", "runner_up", "DELTA_BIC_MIN",
           "AMBIGUOUS_BIC_GAP"]

DELTA_BIC_MIN = 10.0
#: a known load must move each flagged regime it explains by at least this many tolerances
KNOWN_LOAD_MOVE = 0.5
#: a predicted effect tested with nothing flagged may push a regime up to this many tolerances
WORSE_FLOOR = 1.5
#: a clearly flagged regime is explained when brought below max(FLAG, min(half, EXPLAINED_MAX))
EXPLAINED_MAX = 4.0
#: a fitted effect that changes the model by less than this many tolerances in every regime
#: (:func:`own_change`) is within a normal specimen's variation: not an explanation
MIN_OWN_CHANGE = 1.0
#: effects that are known loads when their parameters are the record's own observations (k = 0):
#: the baseline is corrected for them before any fitted effect is tried (see :func:`decide`)
KNOWN_LOADS = ("self_weight",)
#: BIC gap below which the best and the runner-up are reported as not told apart by the data:
#: 6 = the lower end of "strong" evidence on Kass & Raftery's scale (evidence ratio e^3 ≈ 20)
AMBIGUOUS_BIC_GAP = 6.0


class BudgetExceeded(Exception):
    pass


class Evaluator:
    """Runs (simulator → measurement chain → comparison) with a cache and a call counter."""

    def __init__(self, record, aligned: Aligned, simulator: Simulator, base_input: SimInput,
                 compliance_m_per_N: float = 0.0):
        self.record, self.aligned, self.simulator = record, aligned, simulator
        self.base_input = base_input
        self.C0 = float(compliance_m_per_N)
        self.calls = 0
        self._cache: dict = {}
        self._raw_base: SimCurve | None = None
        self.baseline_curve = self.measured(None, {})

    def measured(self, effect: effects.Effect | None, params: dict[str, Any]) -> SimCurve:
        key = (None if effect is None else effect.name, tuple(sorted((k, round(float(v), 12) if isinstance(v, (int, float)) else v) for k, v in params.items())))
        if key in self._cache:
            return self._cache[key]
        C = self.C0
        if effect is None or effect.enters == "measurement":
            if self._raw_base is None:
                self._raw_base = self.simulator.simulate(self.base_input)
                self.calls += 1
            raw = self._raw_base
            if effect is not None:
                C += float(params.get("compliance_m_per_N", 0.0))
        else:
            raw = self.simulator.simulate(effect.apply(self.base_input, params))
            self.calls += 1
        cur = measure(raw, self.base_input.rate_m_per_s, C)
        cur.info.update(raw.info)
        self._cache[key] = cur
        return cur

    def comparison(self, effect, params) -> Comparison:
        return compare(self.aligned, self.measured(effect, params))


@dataclass
class CandidateFit:
    name: str
    enters: str
    params: dict[str, float]
    uncertainty: dict[str, float]
    k: int
    calls: int
    rss: float
    n: int
    crack_chi2: float
    comparison: Comparison = field(repr=False)
    curve: SimCurve = field(repr=False)
    bic: float = float("nan")
    delta_bic: float = float("nan")
    mismatch_after: list[Mismatch] = field(default_factory=list)
    explains: bool = False
    note: str = ""
    prior_chi2: float = 0.0
    #: the record itself fixes the effect's size (Effect.predicted): tested even with no flag
    predicted: bool = False
    #: the candidate's own change from the baseline per regime, in the regime's tolerances
    #: (:func:`own_change`)
    change: dict = field(default_factory=dict)
    #: fitted parameters that ended on their physical bounds
    at_bound: list = field(default_factory=list)

    def summary(self) -> dict:
        return {"name": self.name, "enters": self.enters,
                "parameters": {k: {"value": v, "uncertainty": self.uncertainty.get(k), "at_bound": k in self.at_bound}
                               for k, v in self.params.items()},
                "k": self.k, "simulator_calls": self.calls, "rss_N2": self.rss, "bic": self.bic,
                "delta_bic": self.delta_bic, "explains_mismatch": self.explains,
                "rmse_N": self.comparison.metrics["rmse_N"],
                "peak_error_percent": self.comparison.metrics["peak_error_percent"],
                "severity_after": {m.regime: m.severity for m in self.mismatch_after},
                "change_in_tolerances": self.change, "predicted": self.predicted, "prior_penalty": self.prior_chi2,
                "note": self.note}


def _rss(c: Comparison) -> float:
    return float(np.dot(c.residual, c.residual))


def refit(effect: effects.Effect, ev: Evaluator, budget: int = 40, n_eff_guess: float = 30.0) -> CandidateFit:
    """Fit ``effect``'s parameters within their bounds with at most ``budget`` simulator calls."""
    rec, inp = ev.record, ev.base_input
    plist = effect.params(inp, rec)
    fixed = effect.fixed(inp, rec)
    calls0 = ev.calls
    note = ""

    def full(theta_u):
        p = dict(fixed)
        for par, u in zip(plist, theta_u):
            p[par.name] = par.from_unit(u)
        return p

    def raw(theta_u):
        # the fit minimises the score's own criterion (BIC ≈ n_eff·ln RSS + χ²_crack, divided by
        # n_eff): the crack position is evidence too — a flaw that the load curve alone would
        # make shallow enough to leave the crack at mid-span contradicts the record's crack
        c = ev.comparison(effect, full(theta_u))
        chi = c.crack_chi2 / n_eff_guess if CRACK_IN_FIT else 0.0
        return math.log(max(_rss(c), 1e-300)) + chi

    def obj(theta_u):
        if ev.calls - calls0 >= budget:
            raise BudgetExceeded
        return raw(theta_u)

    best_u = np.array([par.to_unit(par.default) for par in plist])
    qf = effect.quick_fit(ev)
    if qf is not None:
        best_u = np.array([par.to_unit(qf.get(par.name, par.default)) for par in plist])
        note = "quick_fit"
    # the starting point is always evaluated (a quick fit may have spent the budget already)
    best = [raw(best_u if plist else []), best_u.copy()]

    def tracked(u):
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        v = obj(u)
        if v < best[0]:
            best[0], best[1] = v, u.copy()
        return v

    analytic = effect.enters == "measurement" and qf is not None
    try:
        if analytic:
            pass  # linear in the parameter: the quick fit is the least-squares optimum
        elif len(plist) == 1:
            minimize_scalar(lambda u: tracked([u]), bounds=(0.0, 1.0), method="bounded",
                            options={"maxiter": max(3, budget - 6), "xatol": 2e-3})
            note = (note + "+" if note else "") + "bounded Brent"
        elif len(plist) >= 2:
            grid = [0.15, 0.5, 0.85]
            for g in np.array(np.meshgrid(*[grid] * len(plist))).reshape(len(plist), -1).T:
                tracked(g)
            minimize(tracked, best[1], method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(plist),
                     options={"maxfev": max(4, budget - 3 ** len(plist) - 2 * len(plist) ** 2 - 2),
                              "xatol": 2e-3, "fatol": 1e-4, "initial_simplex": _simplex(best[1])})
            note = (note + "+" if note else "") + "3^k grid + Nelder-Mead"
    except BudgetExceeded:
        note += " (budget reached)"
    u = best[1]
    params = full(u)
    cmp = ev.comparison(effect, params)
    unc = _laplace(effect, plist, u, ev, full, n_eff_guess, calls0, budget + 2 * len(plist) ** 2 + 2)
    k = len(plist) + effect.n_observed_params(inp, rec)
    # a fitted parameter on its physical bound (within 1 % of the range): the fit wanted more
    # than the effect can physically be — the effect is at most part of the answer
    at_bound = [par.name for par, uu in zip(plist, u) if uu <= 0.01 or uu >= 0.99]
    if at_bound:
        note = (note + "; " if note else "") + "on its bound: " + ", ".join(at_bound)
    return CandidateFit(effect.name, effect.enters, {kk: float(v) for kk, v in params.items()}, unc, k,
                        ev.calls - calls0, _rss(cmp), len(cmp.residual), cmp.crack_chi2, cmp,
                        ev.measured(effect, params), note=note, prior_chi2=float(effect.prior_penalty(params)),
                        at_bound=at_bound)


def _simplex(u0):
    k = len(u0)
    S = [np.array(u0, float)]
    for i in range(k):
        e = np.array(u0, float)
        e[i] = e[i] + 0.2 if e[i] < 0.8 else e[i] - 0.2
        S.append(e)
    return np.array(S)


def _laplace(effect, plist, u, ev, full, n_eff, calls0, hard_budget):
    """σ of each parameter from the finite-difference Hessian of n_eff·ln RSS in u (cov = 2·H⁻¹)."""
    k = len(plist)
    if k == 0:
        return {}
    h = 0.02

    def f(uu):
        uu = np.clip(uu, 0.0, 1.0)
        return n_eff * math.log(max(_rss(ev.comparison(effect, full(uu))), 1e-300))

    try:
        f0 = f(u)
        H = np.zeros((k, k))
        us = []
        for i in range(k):
            e = np.zeros(k)
            e[i] = h
            up, um = np.clip(u + e, 0, 1), np.clip(u - e, 0, 1)
            hp, hm = up[i] - u[i], u[i] - um[i]
            fp, fm = f(up), f(um)
            if hp > 0 and hm > 0:
                H[i, i] = 2 * (fp * hm + fm * hp - f0 * (hp + hm)) / (hp * hm * (hp + hm))
            us.append((hp, hm))
        for i in range(k):
            for j in range(i + 1, k):
                e = np.zeros(k)
                e[i] = e[j] = h
                ei = np.zeros(k); ei[i] = h
                ej = np.zeros(k); ej[j] = h
                fij = f(np.clip(u + e, 0, 1))
                H[i, j] = H[j, i] = (fij - f(np.clip(u + ei, 0, 1)) - f(np.clip(u + ej, 0, 1)) + f0) / (h * h)
        cov = 2.0 * np.linalg.inv(H)
        sd = np.sqrt(np.clip(np.diag(cov), 0, None))
        if not np.all(np.isfinite(sd)) or np.any(np.diag(cov) <= 0):
            raise np.linalg.LinAlgError
    except (np.linalg.LinAlgError, ValueError):
        return {p.name: float("nan") for p in plist}
    return {p.name: float(abs(p.d_du(ui)) * s) for p, ui, s in zip(plist, u, sd)}


def noise_n_eff(aligned: Aligned, n: int) -> float:
    """Effective sample size of the record's own noise on the comparison grid: the lag-1
    autocorrelation of the record minus its Savitzky–Golay smoothing (window 15, cubic), applied
    to the n residuals (AR(1): n·(1 − ρ)/(1 + ρ), :func:`dem.lab.records.effective_sample_size`)."""
    from scipy.signal import savgol_filter

    g = aligned.grid_load_N
    if len(g) < 20:
        return float(n)
    r = g - savgol_filter(g, 15, 3)
    ne = effective_sample_size(r)
    return float(max(1.0, min(n, n * ne / len(r))))


#: model-error scale of the load curve in the score, of the peak load: the default pre-peak
#: allowance (locate.Allowance) — references of one geometry cannot show the model error of
#: another, so the score never takes less
CURVE_MODEL_ERROR = 0.03


def curve_sigma(aligned: Aligned) -> float:
    """σ of one residual element, N: the record's noise and the baseline's model error on the load
    curve (max(CURVE_MODEL_ERROR, the measured pre-peak allowance) × peak) in quadrature.  A misfit
    smaller than the model error is not evidence for an effect."""
    a = max(CURVE_MODEL_ERROR, aligned.allowance.pre_peak)
    return float(math.hypot(aligned.noise_N, a * aligned.peak_N))


#: whether the post-peak samples are weighed by the post-peak model error (else the pre-peak one).
#: Off: on the records of the benchmark's default seed and --seed 7 (benchmarks/bench_diagnosis.py
#: --keep, re-diagnosed) it named fewer effects right (47/57 and 42/57 against 49/57 and 45/57 with
#: it off, measured before COV_MAX and CRACK_IN_FIT) — the softening branch then weighs too little
#: to tell softening from strength_scatter on brittle beams
SEGMENT_SIGMA = False


def residual_sigma(cmp: Comparison, aligned: Aligned) -> np.ndarray:
    """σ of each element of ``cmp.residual``, N: :func:`curve_sigma` everywhere except on the
    post-peak samples, whose model error is the post-peak allowance (max(CURVE_MODEL_ERROR,
    allowance.post_peak) × peak, with the noise in quadrature).  The softening branch is where a
    baseline that is not the record's simulator differs most even on a normal specimen (the
    softening shape, the hinge width, a snap-back: the references measure it as its own
    allowance); weighing it like the rising branch lets a fitted effect win the score by fitting
    that model error."""
    s = np.full(len(cmp.residual), curve_sigma(aligned))
    npost = len(cmp.post_residual)
    if SEGMENT_SIGMA and npost:
        a = max(CURVE_MODEL_ERROR, aligned.allowance.post_peak)
        s[cmp.n_crosshead: cmp.n_crosshead + npost] = math.hypot(aligned.noise_N, a * aligned.peak_N)
    return s


def weighted_rss(cmp: Comparison, aligned: Aligned) -> float:
    """Σ (r_i/σ_i)² over the comparison's residual, σ_i of :func:`residual_sigma`."""
    return float(np.sum((cmp.residual / residual_sigma(cmp, aligned)) ** 2))


def score_all(baseline: CandidateFit, cands: list[CandidateFit], aligned: Aligned | None = None) -> float:
    """Fill bic/delta_bic of the baseline and the candidates; returns the n_eff used.

    With ``aligned``: BIC = (n_eff/n)·RSS/σ² + k·ln(n_eff) + χ²_crack, σ = :func:`curve_sigma`
    (Gaussian residuals of known variance = noise + model error, n_eff the smaller of the AR(1)
    effective sample sizes of the record's noise and of the best fit's residuals): fits that differ by less than the model error tie, and the
    parameter penalty then prefers the simpler effect.  Without: the profile-likelihood form
    n_eff·ln(RSS/n) with n_eff of the best model's residuals."""
    allf = [baseline] + cands
    if aligned is not None:
        # the record's noise, or the best fit's residuals when they are more correlated (a
        # model error the best candidate leaves is smooth: it is not n independent samples)
        best = min(allf, key=lambda c: c.rss)
        n_eff = min(noise_n_eff(aligned, baseline.n), effective_sample_size(best.comparison.residual))
        for c in allf:
            c.bic = float(n_eff / c.n * weighted_rss(c.comparison, aligned) + c.k * math.log(max(n_eff, 1.0))
                          + c.crack_chi2 + c.prior_chi2)
    else:
        best = min(allf, key=lambda c: c.rss)
        n_eff = effective_sample_size(best.comparison.residual)
        for c in allf:
            c.bic = float(n_eff * math.log(max(c.rss, 1e-300) / c.n) + c.k * math.log(max(n_eff, 1.0)) + c.crack_chi2
                          + c.prior_chi2)
    for c in allf:
        c.delta_bic = float(baseline.bic - c.bic)
    return float(n_eff)


def own_change(before: list[Mismatch], after: list[Mismatch], c: CandidateFit, baseline: CandidateFit,
               aligned: Aligned) -> dict:
    """How much a candidate changes the model itself, per regime, in that regime's tolerance
    (the tolerance of :func:`dem.diagnosis.locate.locate`, value/severity): |signed error after −
    before| / tolerance for the stiffness, peak and peak-displacement regimes; for the curve
    regimes the rms of the change of the residual (= the model's own change) over the tolerance.
    A fitted effect that changes no regime by MIN_OWN_CHANGE tolerance is one a normal
    specimen's variation already covers (:func:`decide`)."""
    out = {}
    b = {m.regime: m for m in before}
    for m in after:
        m0 = b.get(m.regime)
        if m0 is None:
            continue
        if m0.value is None or m.value is None:
            continue
        tol = abs(m0.value) / m0.severity if m0.severity > 1e-12 else (abs(m.value) / m.severity if m.severity > 1e-12 else 0.0)
        if tol <= 0.0:
            continue
        if m.regime in ("pre_peak", "post_peak"):
            if not (hasattr(baseline.comparison, "residual") and hasattr(c.comparison, "residual")):
                continue
            if m.regime == "pre_peak":
                msk = aligned.masks["pre_peak"]
                r0 = baseline.comparison.residual[: baseline.comparison.n_crosshead][msk]
                r1 = c.comparison.residual[: c.comparison.n_crosshead][msk]
            else:
                r0, r1 = baseline.comparison.post_residual, c.comparison.post_residual
            if len(r0) != len(r1) or len(r0) == 0:
                continue
            out[m.regime] = float(np.sqrt(np.mean((r1 - r0) ** 2))) / tol
        elif m.regime in ("initial_stiffness", "initial_stiffness_net", "peak", "peak_displacement"):
            out[m.regime] = abs(m.value - m0.value) / tol
    return out


def decide(before: list[Mismatch], baseline: CandidateFit, cands: list[CandidateFit], aligned: Aligned) -> tuple[str, CandidateFit | None, str]:
    """The decision rule of the module docstring.  Returns (effect name, chosen fit, reason)."""
    flagged = [m for m in before if m.flagged]
    for c in cands:
        c.mismatch_after = locate(aligned, c.comparison)
        c.change = own_change(before, c.mismatch_after, c, baseline, aligned)
        after = {m.regime: m.severity for m in c.mismatch_after}
        if flagged:
            # a clearly flagged regime (>= FLAG + 1) must be brought below max(FLAG, half of it),
            # and below EXPLAINED_MAX whatever it was (halving a regime 14 tolerances off leaves
            # it 7 off: not explained); a marginal one (FLAG..FLAG+1) only must not get worse (by
            # more than 0.5)
            fixed_all = all(after.get(m.regime, 0.0) <= max(FLAG, min(0.5 * m.severity, EXPLAINED_MAX))
                            if m.severity >= FLAG + 1.0
                            else after.get(m.regime, 0.0) <= m.severity + 0.5 for m in flagged)
            # and it must resolve at least one of them (below FLAG): leaving every marginal flag
            # where it was explains nothing
            fixed_all = fixed_all and any(after.get(m.regime, 0.0) < FLAG for m in flagged)
            new_flags = [m for m in c.mismatch_after if m.flagged and m.regime not in {f.regime for f in flagged}
                         and m.severity > FLAG + 1.0]
            c.explains = bool(fixed_all and not new_flags)
            if c.explains and c.k > 0 and c.change and max(c.change.values()) < MIN_OWN_CHANGE:
                c.explains = False
                c.note = (c.note + "; " if c.note else "") + (
                    f"not significant: it changes the model by {max(c.change.values()):.2f} tolerance at most "
                    f"(< {MIN_OWN_CHANGE:g}) — within a normal specimen's variation")
            if c.explains:
                sig, why = effects.get(c.name).significant(c.params, aligned)
                if not sig:
                    c.explains = False
                    c.note = (c.note + "; " if c.note else "") + "not significant: " + why
    if not flagged:
        return _predicted_when_unflagged(before, baseline, cands, aligned)
    ok = [c for c in cands if c.explains and c.delta_bic > DELTA_BIC_MIN]
    # the flagged mismatch is reproduced by an effect whose size is within the normal variation
    # of a specimen (e.g. GF within its scatter, :meth:`Effect.significant`): the baseline with
    # its own parameters moved within their normal uncertainty fits, so nothing is missing — the
    # tolerance was too tight for this record, and a false alarm is worse than a miss.  It wins
    # when no significant candidate explains the mismatch, or when it scores at least as well as
    # the best one that does
    normal = [c for c in cands if c.delta_bic > DELTA_BIC_MIN and "not significant" in c.note
              and _explains_ignoring_significance(c, flagged)]
    if ok:
        best = max(ok, key=lambda c: c.delta_bic)
        # what the located regimes say comes before what the BIC gains on top (the BIC sums the
        # whole load curve, where every candidate also fits some of the specimen's own deviation
        # from the baseline): a candidate that flags a regime the baseline had within tolerance
        # contradicts the record there, and one that explains every flagged regime (marginal ones
        # too) accounts for more of the located mismatch than one that leaves some (:func:`_cleanest`)
        best = _cleanest(ok, flagged, best)
        # a prediction with no free parameter (self_weight with the record's density) that the
        # data do not tell apart from the best fitted candidate is the answer: it risked being
        # wrong and was not, where a fitted one could bend to the data (Popper; Jefferys & Berger
        # 1992, "Ockham's razor and Bayesian analysis", Am. Sci. 80:64)
        zero = [c for c in ok if c.k == 0 and best.delta_bic - c.delta_bic < AMBIGUOUS_BIC_GAP]
        if zero and best.k > 0:
            best = max(zero, key=lambda c: c.delta_bic)
        # a KNOWN load is not a hypothesis: the self weight of a beam whose density the record
        # states is there whether or not the baseline has it.  Corrected for it first (no free
        # parameter), when the baseline is then within tolerance in every regime there is nothing
        # left for a fitted effect to explain — what a fitted rival gains beyond that is model
        # error, not missing physics
        # (and it must be what removes the flags: each flagged regime moves by at least
        # KNOWN_LOAD_MOVE tolerance — a known load too small to matter cannot be what explains a
        # mismatch; its size is checked by Effect.significant too)
        sev0 = {m.regime: m.severity for m in flagged}
        # (what it leaves may be marginal, FLAG..FLAG+1: one regime of a normal specimen at two
        # tolerances is expected about a third of the time — see the marginal-flags rule below)
        known = [c for c in ok if c.k == 0 and c.name in KNOWN_LOADS
                 and all(m.severity < FLAG + 1.0 for m in c.mismatch_after if m.flagged)
                 and all(sev0[m.regime] - m.severity >= KNOWN_LOAD_MOVE for m in c.mismatch_after
                         if m.regime in sev0 and not m.flagged)]
        if known:
            best = max(known, key=lambda c: c.delta_bic)
            left = [m for m in best.mismatch_after if m.flagged]
            best.note = (best.note + "; " if best.note else "") + ("known load: nothing flagged once it is in" if not left
                                                                   else "known load: only marginal flags left")
            return best.name, best, (f"the known {best.name} (no free parameter, ΔBIC = {best.delta_bic:.1f} > "
                                     f"{DELTA_BIC_MIN:g}) leaves every regime within tolerance" if not left else
                                     f"the known {best.name} (no free parameter, ΔBIC = {best.delta_bic:.1f} > "
                                     f"{DELTA_BIC_MIN:g}) leaves only marginal flags ("
                                     + ", ".join(f"{m.regime} {m.severity:.2f}" for m in left)
                                     + f" < {FLAG + 1:g} tolerances), as a normal specimen may show")
        # an effect the record itself predicts (Effect.predicted: a stated loading rate whose MC2010
        # strength gain is beyond the normal scatter, a stated density on a long beam) and that
        # explains the flagged mismatch is preferred to a fitted hypothesis the record does not
        # state: it is physically there, whatever a rival gains on top in model error
        pred = [c for c in ok if c.predicted]
        if pred and not best.predicted:
            pb = max(pred, key=lambda c: c.delta_bic)
            pb.note = (pb.note + "; " if pb.note else "") + "predicted by the record"
            if not (normal and max(c.delta_bic for c in normal) >= pb.delta_bic):
                return pb.name, pb, (f"the record predicts {pb.name} (its size follows from what the record states) "
                                     f"and it explains the flagged regimes (ΔBIC = {pb.delta_bic:.1f} > "
                                     f"{DELTA_BIC_MIN:g}); {best.name} fits better by {best.delta_bic - pb.delta_bic:.1f} "
                                     f"in BIC but is a hypothesis the record does not state")
        if normal and max(c.delta_bic for c in normal) >= best.delta_bic:
            return _normal_variation(normal)
        pref = [n for n in best.note.split("; ") if n.startswith("preferred to ")]
        return best.name, best, (f"ΔBIC = {best.delta_bic:.1f} > {DELTA_BIC_MIN:g} and it explains the flagged regimes"
                                 + (f"; {pref[0]}" if pref else ""))
    if normal:
        return _normal_variation(normal)
    part = _partly_explaining(before, cands, aligned)
    if part is not None:
        kl = _known_load_instead(part, flagged, cands, aligned)
        if kl is not None:
            return kl
        c, frac, left = part
        c.note = (c.note + "; " if c.note else "") + f"explains {frac:.0%} of the mismatch"
        return c.name, c, (f"no candidate removes every flag, but {c.name} removes {frac:.0%} of the mismatch beyond "
                           f"one tolerance (ΔBIC = {c.delta_bic:.1f}); left: {', '.join(left) or 'nothing flagged'} — "
                           f"its form differs from the record's there (another simulator's or the lab's model "
                           f"error), or a second effect is present")
    def resolves_a_flag(c):
        after = {m.regime: m.severity for m in c.mismatch_after}
        return any(after.get(m.regime, 0.0) < FLAG for m in flagged)
    if all(m.severity < FLAG + 1.0 for m in flagged) and not any(
            c.delta_bic > DELTA_BIC_MIN and resolves_a_flag(c) for c in cands):
        # only marginal flags (2–3 tolerances) and no candidate that resolves one of them gains
        # decisively (ΔBIC > DELTA_BIC_MIN; what a candidate gains elsewhere is not evidence for
        # the flagged mismatch): with
        # some eight regimes compared, one of them at 2 tolerances is expected on a normal
        # specimen about a third of the time (1 − 0.954⁸); at 3 tolerances, 2 % (1 − 0.9973⁸)
        return "none", None, ("only marginal flags (" + ", ".join(f"{m.regime} {m.severity:.2f}" for m in flagged)
                              + f" < {FLAG + 1:g} tolerances) and no candidate that resolves one improves "
                                f"the fit decisively (ΔBIC > {DELTA_BIC_MIN:g}): within the chance of one regime of a normal "
                                f"specimen reaching {FLAG:g} tolerances")
    dom = _dominant_partial(before, flagged, cands, aligned)
    if dom is not None:
        return dom
    if cands:
        b = max(cands, key=lambda c: c.delta_bic)
        why = (f"best candidate {b.name}: ΔBIC = {b.delta_bic:.1f}, explains flagged regimes: {b.explains}")
    else:
        why = "no candidate could be tried"
    return "unexplained", None, why


def _new_flags(c: CandidateFit, flagged: list[Mismatch]) -> list[Mismatch]:
    """Regimes the candidate flags (severity >= FLAG) that the baseline had within tolerance."""
    prev = {m.regime for m in flagged}
    return [m for m in (c.mismatch_after or []) if m.flagged and m.regime not in prev]


def _left_unexplained(c: CandidateFit, flagged: list[Mismatch]) -> list[Mismatch]:
    """The baseline's flagged regimes that the candidate leaves above what counts as explained
    for a clear flag, max(FLAG, min(half, EXPLAINED_MAX)) — marginal flags (FLAG .. FLAG + 1)
    included, which the explaining rule lets a candidate leave where they were."""
    after = {m.regime: m for m in (c.mismatch_after or [])}
    return [after[m.regime] for m in flagged if m.regime in after
            and after[m.regime].severity > max(FLAG, min(0.5 * m.severity, EXPLAINED_MAX))]


def _cleanest(ok: list[CandidateFit], flagged: list[Mismatch], best: CandidateFit) -> CandidateFit:
    """Among the explaining candidates ``ok``, the best-scoring one that flags no regime the
    baseline had within tolerance (:func:`_new_flags`: e.g. a flaw whose notch makes the net
    stiffness 3 tolerances too soft where the baseline matched it), and among those the
    best-scoring one that explains every flagged regime, the marginal ones too, by the clear-flag
    standard (:func:`_left_unexplained`); ``best`` when it already is one.  The explaining rule
    (:func:`decide`) lets an explanation add a marginal flag (FLAG .. FLAG + 1) or leave one where
    it was; when a rival explains the same mismatch without doing so, the rival is the answer,
    whatever the first gains in BIC elsewhere on the curve (a weak section and a shallow notch
    differ in BIC by what each absorbs of the specimen's own deviation from the baseline)."""
    pool = [c for c in ok if not _new_flags(c, flagged)] or ok
    pool = [c for c in pool if not _left_unexplained(c, flagged)] or pool
    if best in pool:
        return best
    chosen = max(pool, key=lambda c: c.delta_bic)
    new = _new_flags(best, flagged)
    chosen.note = (chosen.note + "; " if chosen.note else "") + (
        f"preferred to {best.name} (ΔBIC {best.delta_bic:.1f}), which "
        + ("flags " + ", ".join(f"{m.regime} {m.severity:.2f}" for m in new)
           + " that the baseline had within tolerance" if new else
           "leaves " + ", ".join(f"{m.regime} {m.severity:.2f}" for m in _left_unexplained(best, flagged))
           + " flagged"))
    return chosen


def _predicted_when_unflagged(before: list[Mismatch], baseline: CandidateFit, cands: list[CandidateFit],
                              aligned: Aligned) -> tuple[str, CandidateFit | None, str]:
    """No regime is flagged: only an effect the record itself predicts (:meth:`Effect.predicted`:
    the self weight of a stated density, the rate effect of a stated loading rate, each beyond
    the normal variation) can still be the answer — a prediction tested against the baseline, not
    a fit looking for a mismatch.  It is when it is significant at its fitted size, improves the
    BIC by more than DELTA_BIC_MIN, moves some regime at least one tolerance towards the record,
    makes none worse by more than 0.5 to beyond WORSE_FLOOR = 1.5 tolerances and flags none.  Fitted effects are not tried (on null
    records a 1–2-parameter effect gains up to ΔBIC ≈ 50 by fitting normal variation)."""
    sev0 = {m.regime: m.severity for m in before}
    ok = []
    for c in cands:
        if not c.predicted:
            continue
        c.mismatch_after = locate(aligned, c.comparison)
        c.change = own_change(before, c.mismatch_after, c, baseline, aligned)
        after = {m.regime: m.severity for m in c.mismatch_after}
        sig, why = effects.get(c.name).significant(c.params, aligned)
        moved = any(sev0[r] - v >= 1.0 for r, v in after.items() if r in sev0)
        # worse: a regime pushed up by more than half a tolerance to beyond WORSE_FLOOR (a regime
        # that stays within WORSE_FLOOR tolerances is not made wrong by the prediction)
        worse = any(v > max(sev0.get(r, 0.0) + 0.5, WORSE_FLOOR) for r, v in after.items())
        c.explains = bool(sig and moved and not worse and not any(m.flagged for m in c.mismatch_after))
        if not sig:
            c.note = (c.note + "; " if c.note else "") + "not significant: " + why
        if c.explains and c.delta_bic > DELTA_BIC_MIN:
            ok.append(c)
    if not ok:
        return "none", None, "the baseline is within tolerance in every regime"
    best = max(ok, key=lambda c: c.delta_bic)
    best.note = (best.note + "; " if best.note else "") + "predicted by the record, tested with no regime flagged"
    return best.name, best, (f"no regime is flagged, but the record predicts {best.name} (its size is fixed by "
                             f"the record) and it fits better by ΔBIC = {best.delta_bic:.1f} > {DELTA_BIC_MIN:g}, "
                             f"moving the mismatch at least one tolerance towards the record")


#: fraction of the mismatch beyond one tolerance, Σ_regimes max(0, severity − 1)², that a
#: candidate must remove to be named when none removes every flag (:func:`_partly_explaining`)
PARTLY_EXPLAINED = 0.8


def _excess(ms) -> float:
    return float(sum(max(0.0, m.severity - 1.0) ** 2 for m in ms))


def _significant_fits(cands: list[CandidateFit], aligned: Aligned | None) -> list[CandidateFit]:
    """Candidates that gain decisively (ΔBIC > DELTA_BIC_MIN), were located after the fit, and
    whose fitted size is beyond the normal variation (:meth:`Effect.significant`, and not marked
    "not significant" by :func:`decide`)."""
    return [c for c in cands if c.delta_bic > DELTA_BIC_MIN and c.mismatch_after and "not significant" not in c.note
            and effects.get(c.name).significant(c.params, aligned)[0]]


def _partly_explaining(before: list[Mismatch], cands: list[CandidateFit], aligned: Aligned | None = None):
    """The best-scoring significant candidate (ΔBIC > DELTA_BIC_MIN) that removes at least
    PARTLY_EXPLAINED of the mismatch beyond one tolerance, E = Σ_regimes max(0, severity − 1)²
    (every regime, new ones included), when none removes every flag: the record's simulator (or
    the specimen) is not the baseline, so a candidate of the right physics can leave part of a
    large mismatch (the shape of a flaw's or a damaged layer's curve is not the surrogate's).
    Returns (fit, fraction removed, regimes still flagged) or None."""
    e0 = _excess(before)
    if e0 <= 0.0:
        return None
    best = None
    for c in _significant_fits(cands, aligned):
        frac = 1.0 - _excess(c.mismatch_after) / e0
        if frac >= PARTLY_EXPLAINED and (best is None or c.delta_bic > best[0].delta_bic):
            best = (c, frac, [m.regime for m in c.mismatch_after if m.flagged])
    return best


#: a candidate that removes at least this fraction of a CLEAR mismatch (some regime >= FLAG + 1)
#: and beats every other significant candidate by more than AMBIGUOUS_BIC_GAP is named, as a
#: partial explanation, rather than ``unexplained`` (see :func:`_dominant_partial`)
HALF_EXPLAINED = 0.5


def _dominant_partial(before: list[Mismatch], flagged: list[Mismatch], cands: list[CandidateFit],
                      aligned: Aligned | None):
    """The last resort before ``unexplained``: a significant candidate that removes at least
    HALF_EXPLAINED of the mismatch beyond one tolerance (:func:`_excess`, new regimes included)
    of a record with a clearly flagged regime (>= FLAG + 1), brings one such regime within
    tolerance (below FLAG), and that no other significant
    candidate comes within AMBIGUOUS_BIC_GAP of, helps — ``unexplained`` is for a record no
    candidate helps.  What it leaves is said: its form differs from the record's there, or a
    second effect is present.  Records with only marginal flags never get here with an effect
    (the marginal-flags rule of :func:`decide` answers ``none`` first).  None otherwise."""
    if not any(m.severity >= FLAG + 1.0 for m in flagged):
        return None
    e0 = _excess(before)
    if e0 <= 0.0:
        return None
    sig = sorted(_significant_fits(cands, aligned), key=lambda c: -c.delta_bic)
    if not sig:
        return None
    c = sig[0]
    if len(sig) > 1 and c.delta_bic - sig[1].delta_bic <= AMBIGUOUS_BIC_GAP:
        return None
    frac = 1.0 - _excess(c.mismatch_after) / e0
    after = {m.regime: m.severity for m in c.mismatch_after}
    if frac < HALF_EXPLAINED or not any(after.get(m.regime, 0.0) < FLAG for m in flagged if m.severity >= FLAG + 1.0):
        return None  # (and it must bring a clearly flagged regime within tolerance: easing every flag explains none)
    left = [m.regime for m in c.mismatch_after if m.flagged]
    c.note = (c.note + "; " if c.note else "") + f"explains {frac:.0%} of the mismatch (partial)"
    rival = (f"; the next candidate, {sig[1].name}, scores {c.delta_bic - sig[1].delta_bic:.1f} worse in BIC"
             if len(sig) > 1 else "")
    return c.name, c, (f"no candidate removes every flag or {PARTLY_EXPLAINED:.0%} of the mismatch, but {c.name} "
                       f"removes {frac:.0%} of it beyond one tolerance (ΔBIC = {c.delta_bic:.1f}){rival}; left: "
                       f"{', '.join(left) or 'nothing flagged'} — a partial explanation: its form differs from "
                       f"the record's there, or a second effect is present")


def _known_load_instead(part, flagged: list[Mismatch], cands: list[CandidateFit], aligned: Aligned | None):
    """When the best partly explaining candidate leaves flagged regimes, a known load (k = 0, in
    KNOWN_LOADS, ΔBIC > DELTA_BIC_MIN, significant) that moves every other flagged regime below
    FLAG and leaves flagged only regimes the rival leaves flagged too is the answer: the rival
    explains nothing the known load does not (a stiffness off by a specimen's own modulus is left
    by both); what it gains is in the regimes the known load already brings within tolerance,
    with free parameters.  None otherwise."""
    best, frac, left = part
    if best.k == 0 and best.name in KNOWN_LOADS:
        return None
    left_r = {m.regime for m in best.mismatch_after if m.flagged}
    sev0 = {m.regime: m.severity for m in flagged}
    e0 = _excess([m for m in flagged])
    for c in sorted(cands, key=lambda c: -c.delta_bic):
        if not (c.k == 0 and c.name in KNOWN_LOADS and c.delta_bic > DELTA_BIC_MIN and c.mismatch_after):
            continue
        if "not significant" in c.note or not effects.get(c.name).significant(c.params, aligned)[0]:
            continue
        still = {m.regime for m in c.mismatch_after if m.flagged}
        if not still <= left_r:
            continue
        moved = [r for r in sev0 if r not in still]
        after = {m.regime: m.severity for m in c.mismatch_after}
        if not moved or any(sev0[r] - after.get(r, 0.0) < KNOWN_LOAD_MOVE for r in moved):
            continue
        f = 1.0 - _excess(c.mismatch_after) / e0 if e0 > 0 else 0.0
        c.note = (c.note + "; " if c.note else "") + f"known load; leaves only what {best.name} leaves too"
        return c.name, c, (f"the known {c.name} (no free parameter, ΔBIC = {c.delta_bic:.1f} > {DELTA_BIC_MIN:g}) "
                           f"brings {', '.join(moved)} within tolerance ({f:.0%} of the mismatch); what it leaves "
                           f"({', '.join(sorted(still))}) {best.name} leaves too, so {best.name}'s better score "
                           f"(ΔBIC = {best.delta_bic:.1f}) is in regimes already explained, with free parameters")
    return None


def _normal_variation(normal: list[CandidateFit]) -> tuple[str, None, str]:
    b = max(normal, key=lambda c: c.delta_bic)
    return "none", None, (f"the flagged mismatch is within normal variation: {b.name} "
                          f"({', '.join(f'{k} = {v:.3g}' for k, v in b.params.items())}) reproduces it "
                          f"(ΔBIC = {b.delta_bic:.1f}) but {b.note.split('not significant: ')[-1]}")


def _explains_ignoring_significance(c: CandidateFit, flagged: list[Mismatch]) -> bool:
    after = {m.regime: m.severity for m in c.mismatch_after}
    return all(after.get(m.regime, 0.0) < FLAG for m in flagged)


def runner_up(chosen: CandidateFit | None, cands: list[CandidateFit]) -> dict | None:
    """The best other candidate that also explains the mismatch (ΔBIC > DELTA_BIC_MIN), with the
    BIC gap to the chosen one, the evidence ratio exp(gap/2) (BIC ≈ −2·ln marginal likelihood:
    the Bayes factor of the chosen over it), ``ambiguous`` (gap < AMBIGUOUS_BIC_GAP: the data
    do not tell the two apart) and ``not_told_apart``: every rival within that gap.  None when there is no chosen effect or no rival."""
    if chosen is None:
        return None
    rivals = [c for c in cands if c is not chosen and c.explains and c.delta_bic > DELTA_BIC_MIN]
    if not rivals:
        return None
    r = max(rivals, key=lambda c: c.delta_bic)
    gap = float(chosen.delta_bic - r.delta_bic)
    return {"name": r.name, "bic_gap": gap, "evidence_ratio": float(math.exp(min(gap, 1400.0) / 2.0)),
            # (a negative gap: the chosen one won by a rule, not by the BIC — a rival that
            # flags a regime the baseline had right, :func:`_cleanest`; ambiguous within the gap)
            "ambiguous": bool(abs(gap) < AMBIGUOUS_BIC_GAP),
            "parameters": {k: float(v) for k, v in r.params.items()},
            "not_told_apart": [c.name for c in sorted(rivals, key=lambda c: -c.delta_bic)
                               if abs(chosen.delta_bic - c.delta_bic) < AMBIGUOUS_BIC_GAP]}
