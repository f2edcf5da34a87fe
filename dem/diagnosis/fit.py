"""Refit each candidate effect and choose between them by their marginal likelihoods.

The statistical model of a record (what :func:`neg2_log_lik` computes).  The residual vector of
:func:`locate.compare` (record − model: load vs crosshead on the rising grid, the post-peak
samples, load vs net deflection on the rising branch, the peak load and the displacement at peak)
is

    r = δ + ε,   ε ~ N(0, noise²·I)  (the record's own load noise, :attr:`Aligned.noise_N`),
    δ ~ AR(1) within each curve segment, marginal sd s_δ, lag-1 correlation ρ, heavy-tailed
        (Student-t) innovations,

the model discrepancy δ: how a calibrated baseline differs from a normal specimen of another
simulator or of the lab (packing scatter, the surrogate's form).  It is **learned from the
references** (:func:`discrepancy_from_references`).  With two or more, δ = peak·μ + η: μ, the
references' mean residual after their calibration (each of its own peak,
:class:`MeanDiscrepancy`), is the part every normal specimen shares — the surrogate's form of the
curve, the machine, the shared conditions — and is taken off the record's residual, so that only
what differs between the record and its references is evidence (Kennedy & O'Hagan 2001, JRSS B
63:425, a discrepancy with a mean; here its mean is estimated from the references, not given a
prior); η, the specimen's own part, has s_δ = the rms of the references' residuals about μ with
the n/(n − 1) of a sample variance (at least CURVE_MODEL_ERROR) and ρ their pooled lag-1
autocorrelation, its variance s_δ²·(1 + 1/n) for a record (μ's own error from n references).
With one reference: no mean, s_δ the rms of its residual; without references the stated
defaults DEFAULT_DISCREPANCY.  With
σ² = noise² + s_δ² (s_δ²·(1 + 1/n) with a mean) and ρ' = ρ·s_δ²/σ² (the same) each segment is an
AR(1) process whose first value is Gaussian with variance σ² and whose innovations
eᵢ = xᵢ − ρ'xᵢ₋₁ are Student-t with ν = STUDENT_NU = 4 degrees of freedom (Lange, Little & Taylor
1989, JASA 84:881, "Robust statistical modeling using the t distribution": ν = 4 as the robust
default) whose scale is the Gaussian AR(1)'s innovation sd √((1 − ρ'²)σ²):

    −2 ln L = x₀²/σ² + Σᵢ (ν + 1)·ln(1 + zᵢ²/ν),   zᵢ² = eᵢ²/((1 − ρ'²)σ²)

(the normalising constants are the same for every candidate and left out; ν = ∞ gives the
Gaussian AR(1) quadratic form [x₀² + Σ eᵢ²/(1 − ρ'²)]/σ²).  Why heavy tails: a record's
post-peak branch drops in steps (a snap-back through the crosshead, a ligament breaking), and a
model that puts a drop a little earlier or later than the record leaves one innovation of the
size of the drop.  Gaussian innovations charge it quadratically — a 30 % drop against a 9 %
discrepancy at ρ' = 0.988 costs about 480 units of −2 ln L — so any candidate that happens to
move a drop beat the null on normal beams (the false alarms of the YADE benchmark's dev split);
t innovations charge it logarithmically, and a misfit that persists along the curve (what an
effect makes) is still charged about quadratically ((ν + 1)/ν = 1.25 times the Gaussian's for
small innovations).  The scale, not the variance, is the AR(1)'s: a t of the same variance (scale²
(ν − 2)/ν of it) is 2.5 times sharper than the Gaussian near zero, and on the dev split it named
33 of 138 normal beams against 15 (tried 2026-12-22, not taken).  The peak load and the
displacement at peak are one Gaussian observation each with variance σ².
The record's crack position is one more Gaussian observation: χ²_crack = (distance from where
the model cracks / (0.1·depth))² (:func:`locate.compare`; the governing crack is the one outside
the middle third when the record has one, :func:`dem.diagnosis.simulator.governing_crack`).

Each candidate c has parameters θ in their physical bounds (the search coordinate u ∈ [0, 1]ᵏ,
log-scaled where the effect says) with the prior of its module (:meth:`Effect.prior_penalty`,
p_u(u) ∝ exp(−½·penalty), normalised on the unit cube; uniform in u when the module states
none).  Its marginal likelihood by Laplace's method (Kass & Raftery 1995, JASA 90:773, eq. 4):

    ln Z_c = −g(û) + (k/2)·ln 2π − ½·ln det ∇²g(û),   g(u) = ½·(−2 ln L(u) + χ²_crack(u)) − ln p_u(u),

û the refit's optimum of g (the refit minimises g itself), ∇²g by central differences in u;
ln Z_c is capped at the maximised log likelihood (the prior integrates to 1: Z ≤ L_max — what a
mode on a bound or a flat direction would otherwise overstate).  The baseline (``none``)
integrates over a normal specimen's own variation: its tensile strength and fracture energy
factors, with priors from the ASTM C78 precision statement and fib MC2010's GF scatter
(:class:`dem.diagnosis.effects.specimen.SpecimenVariation`), by the same Laplace step — what a
normal specimen varies by is not evidence for an effect.  Prior model probabilities: ½ for ``none`` (the baseline is complete), ½
shared equally by the candidates; the posterior P(c | record) ∝ π_c·Z_c is reported for each.

Decision (:func:`decide`): the candidate of the largest Z.  ``none`` when its Bayes factor over
the baseline is below the stated factor, 2·ln B < TWO_LN_B_MIN = 10 ("very strong" on Kass &
Raftery's scale, B ≈ 150: a false alarm is treated as worse than a miss).  ``unexplained`` when
it passes that but still leaves a located mismatch: some regime of :func:`locate.locate` at least
FLAG + 1 tolerances off after it and not brought below half of what it was (the candidate is then
reported as the best partial one).  The
runner-up is reported with its Bayes factor; below 2·ln B = AMBIGUOUS_2LNB = 6 between the two the
answer says the data do not tell them apart.  The decision reads numbers only (evidences,
severities), never a note's text.  For the reports, ``bic`` holds −2·ln Z and ``delta_bic``
2·ln B against the baseline.

Refit: quick_fit where the effect has one as the start, then a bounded search of g in the unit
cube with at most ``budget`` simulator calls (1 parameter: scipy's bounded Brent; 2 or more: a
3ᵏ grid then bounded Nelder–Mead).  Parameter uncertainty: cov_u = (∇²g)⁻¹.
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
from .locate import FLAG, N_GRID, N_GRID_DEFL, PEAK_WEIGHT, Aligned, Comparison, Mismatch, compare, locate
from .simulator import SimCurve, SimInput, Simulator, measure

__all__ = ["Evaluator", "CandidateFit", "Discrepancy", "MeanDiscrepancy", "DEFAULT_DISCREPANCY",
           "discrepancy_from_references", "mean_from_references",
           "neg2_log_lik", "refit", "score_all", "decide", "runner_up", "TWO_LN_B_MIN", "AMBIGUOUS_2LNB"]

#: 2·ln(Bayes factor) over the baseline below which the answer is ``none`` (Kass & Raftery 1995:
#: > 10 is "very strong" evidence)
TWO_LN_B_MIN = 10.0
#: 2·ln(Bayes factor) between the answer and the runner-up below which the two are reported as
#: not told apart (Kass & Raftery: 2–6 is "positive", not "strong")
AMBIGUOUS_2LNB = 6.0
#: prior probability of ``none`` (the baseline is complete); the candidates share the rest equally
PRIOR_NONE = 0.5
#: degrees of freedom of the Student-t innovations of the discrepancy's AR(1) (module docstring;
#: Lange, Little & Taylor 1989, JASA 84:881); math.inf gives Gaussian innovations
STUDENT_NU = 4.0


@dataclass(frozen=True)
class MeanDiscrepancy:
    """The part of the model discrepancy every normal specimen shares: the references' mean
    residual after their calibration, each of its own peak (record − model; what the calibrated
    baseline gets wrong alike on every specimen of the batch — the surrogate's form of the curve,
    the machine, the shared conditions).  A record's residual is taken about it (r − peak·μ) before
    its likelihood: only what differs between the record and its references is evidence.

    rising : (N_GRID,) on the rising crosshead grid (the same relative positions, 0 … the peak's
        displacement, on every record); post_u_m, post : the post-peak branch against the
        displacement after the half-drop point [m] (0 outside the references' common range);
    defl : (N_GRID_DEFL,) on the net-deflection grid, or () when a reference has none;
    peak : the two peak observations (peak load, displacement at peak); n : references."""

    rising: tuple
    post_u_m: tuple
    post: tuple
    defl: tuple
    peak: tuple
    n: int

    def to_dict(self) -> dict:
        return {"rising": list(self.rising), "post_u_m": list(self.post_u_m), "post": list(self.post),
                "defl": list(self.defl), "peak": list(self.peak), "n": self.n}

    @classmethod
    def from_dict(cls, d: dict | None) -> "MeanDiscrepancy | None":
        if not d:
            return None
        return cls(tuple(d["rising"]), tuple(d["post_u_m"]), tuple(d["post"]), tuple(d["defl"]), tuple(d["peak"]),
                   int(d["n"]))

    def of(self, aligned: Aligned, lengths: tuple) -> tuple[list[np.ndarray], np.ndarray]:
        """The mean residual [N] at the record's own segment samples (lengths: of its rising,
        post-peak and net-deflection segments) and at its two peak observations."""
        pk = aligned.peak_N
        n0, n1, n2 = lengths
        out = [_resample(self.rising, n0) * pk]
        if n1 and self.post_u_m and aligned.post_x_m is not None:
            u = np.asarray(aligned.post_x_m, float) - aligned.x_half_m
            out.append(np.interp(u, self.post_u_m, self.post, left=0.0, right=0.0) * pk)
        else:
            out.append(np.zeros(n1))
        out.append(_resample(self.defl, n2) * pk if self.defl else np.zeros(n2))
        return out, np.asarray(self.peak, float) * pk


def _resample(v, n: int) -> np.ndarray:
    """``v`` (on equally spaced relative positions 0 … 1) at ``n`` such positions."""
    v = np.asarray(v, float)
    if n == len(v):
        return v
    if n == 0 or len(v) == 0:
        return np.zeros(n)
    return np.interp(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, len(v)), v)


@dataclass(frozen=True)
class Discrepancy:
    """The model discrepancy of the likelihood, per curve segment (rising crosshead grid,
    post-peak samples, net-deflection grid): marginal sd (of the record's peak) and lag-1
    correlation on the segment's samples, with where they came from; with references also its
    mean (:class:`MeanDiscrepancy`), the sd then being the specimen-to-specimen part about it.
    The two peak observations take the rising segment's sd."""

    sd_rel: tuple = (0.05, 0.05, 0.05)
    rho: tuple = (0.9, 0.9, 0.9)
    source: str = "default"
    mean: MeanDiscrepancy | None = None

    def to_dict(self) -> dict:
        return {"sd_of_peak": list(self.sd_rel), "rho": list(self.rho), "segments": list(SEGMENTS),
                "source": self.source, "mean_from_references": self.mean is not None}

    def at_least(self, other: "Discrepancy", why: str) -> "Discrepancy":
        return Discrepancy(tuple(max(a, b) for a, b in zip(self.sd_rel, other.sd_rel)), self.rho,
                           f"{self.source}; {why}", self.mean)

    def without_mean(self, why: str) -> "Discrepancy":
        return Discrepancy(self.sd_rel, self.rho, f"{self.source}; {why}") if self.mean is not None else self


SEGMENTS = ("rising", "post_peak", "net_deflection")
#: model-error floor of each segment, of the peak load: the default pre-peak allowance
#: (locate.Allowance); two references cannot show less than that reliably
CURVE_MODEL_ERROR = 0.03
#: without references: s_δ = 5 % of the peak (the specimen scatter of the modulus of rupture,
#: ASTM C78 precision, 5.7 %, rounded) and ρ = 0.9 on the grid (a smooth misfit)
DEFAULT_DISCREPANCY = Discrepancy((0.05, 0.05, 0.05), (0.9, 0.9, 0.9), "default (no references)")
RHO_MAX = 0.995


def _segments(cmp: Comparison) -> tuple[list[np.ndarray], np.ndarray]:
    """The curve segments of a comparison's residual (rising crosshead grid, post-peak samples,
    net-deflection grid; empty where the record has none) and the two peak observations (peak
    load, displacement at peak)."""
    r = np.asarray(cmp.residual, float)
    n0, n1 = cmp.n_crosshead, len(cmp.post_residual)
    tail = PEAK_WEIGHT + PEAK_WEIGHT // 2
    segs = [r[:n0], r[n0:n0 + n1], r[n0 + n1:max(n0 + n1, len(r) - tail)]]
    peak = np.array([r[len(r) - tail], r[len(r) - 1]]) if len(r) >= tail else np.zeros(0)
    return segs, peak


#: points of the common post-peak axis of :func:`mean_from_references`
N_POST_MEAN = 200


def mean_from_references(cmps: list[Comparison], aligned: list[Aligned]) -> MeanDiscrepancy | None:
    """The references' mean residual after their calibration, each of its own peak
    (:class:`MeanDiscrepancy`): elementwise on the rising and net-deflection grids (the same
    relative positions on every record), on a common axis of displacement after the half drop for
    the post-peak samples (the range every reference covers).  None with fewer than 2 references
    (one reference's residual is its own scatter as much as a shared error)."""
    if len(cmps) < 2:
        return None
    segs = [(_segments(c), al.peak_N) for c, al in zip(cmps, aligned)]
    rising = np.mean([_resample(sg[0][0] / pk, N_GRID) for sg, pk in segs], axis=0)
    peak = np.mean([sg[1] / pk for sg, pk in segs], axis=0) if all(len(sg[1]) == 2 for sg, _ in segs) else np.zeros(2)
    defl = ()
    if all(len(sg[0][2]) for sg, _ in segs):
        defl = tuple(np.mean([_resample(sg[0][2] / pk, N_GRID_DEFL) for sg, pk in segs], axis=0))
    post_u, post = (), ()
    us = [np.asarray(al.post_x_m, float) - al.x_half_m if al.post_x_m is not None and len(al.post_x_m) > 1 else None
          for al in aligned]
    if all(u is not None for u in us):
        lo, hi = max(float(u.min()) for u in us), min(float(u.max()) for u in us)
        if hi > lo:
            ax = np.linspace(lo, hi, N_POST_MEAN)
            post = tuple(np.mean([np.interp(ax, u, sg[0][1] / pk) for u, (sg, pk) in zip(us, segs)], axis=0))
            post_u = tuple(ax)
    return MeanDiscrepancy(tuple(rising), post_u, post, defl, tuple(peak), len(cmps))


def discrepancy_from_references(cmps: list[Comparison], peaks_N: list[float],
                                aligned: list[Aligned] | None = None) -> Discrepancy:
    """s_δ and ρ per segment from the references' comparisons after their calibration.

    Without ``aligned`` (or with fewer than 2 references): s_δ = rms of the segment's residuals
    over each record's peak (at least CURVE_MODEL_ERROR), ρ = the pooled lag-1 autocorrelation
    Σ xᵢxᵢ₋₁ / Σ xᵢ² (clipped to [0, RHO_MAX]); the default where no reference has the segment.
    With ``aligned`` of 2 or more references: the mean residual μ (:func:`mean_from_references`)
    is the discrepancy's shared part, and s_δ, ρ are those of the residuals about it, s_δ² with
    the n/(n − 1) of a sample variance about a sample mean (at least CURVE_MODEL_ERROR)."""
    if not cmps:
        return DEFAULT_DISCREPANCY
    mu = mean_from_references(cmps, aligned) if aligned is not None else None
    sds, rhos = [], []
    for j in range(len(SEGMENTS)):
        ss, n, num, den = 0.0, 0, 0.0, 0.0
        for k, (c, pk) in enumerate(zip(cmps, peaks_N)):
            segs, _ = _segments(c)
            x = segs[j]
            if mu is not None:
                x = x - mu.of(aligned[k], tuple(len(v) for v in segs))[0][j]
            x = x / pk
            ss += float(np.dot(x, x))
            n += len(x)
            if len(x) > 1:
                num += float(np.dot(x[1:], x[:-1]))
                den += float(np.dot(x[:-1], x[:-1]))
        if n == 0:
            sds.append(DEFAULT_DISCREPANCY.sd_rel[j])
            rhos.append(DEFAULT_DISCREPANCY.rho[j])
            continue
        corr = mu.n / (mu.n - 1.0) if mu is not None else 1.0
        sds.append(max(math.sqrt(corr * ss / n), CURVE_MODEL_ERROR))
        rhos.append(min(max(num / den if den > 0 else 0.0, 0.0), RHO_MAX))
    about = " about their mean residual" if mu is not None else ""
    return Discrepancy(tuple(sds), tuple(rhos), f"{len(cmps)} reference(s): rms{about} " + ", ".join(
        f"{s} {100 * v:.1f} %" for s, v in zip(SEGMENTS, sds)) + " of the peak, lag-1 correlation "
        + ", ".join(f"{v:.3f}" for v in rhos), mu)


def _discrepancy(aligned) -> Discrepancy:
    return getattr(aligned, "discrepancy", None) or DEFAULT_DISCREPANCY


def _ar1(x: np.ndarray, s2: float, rho: float, nu: float = STUDENT_NU) -> float:
    """−2 ln L (constants left out) of one segment: x₀ Gaussian of variance s2, the innovations
    xᵢ − ρxᵢ₋₁ Student-t with ``nu`` degrees of freedom and scale √((1 − ρ²)·s2) (Gaussian of that
    sd for nu = inf); module docstring."""
    if len(x) == 0:
        return 0.0
    q = float(x[0] ** 2) / s2
    if len(x) > 1:
        e = x[1:] - rho * x[:-1]
        z2 = e * e / ((1.0 - rho * rho) * s2)
        if math.isinf(nu):
            q += float(np.sum(z2))
        else:
            q += float(np.sum((nu + 1.0) * np.log1p(z2 / nu)))
    return q


def neg2_log_lik(cmp: Comparison, aligned: Aligned, nu: float = STUDENT_NU) -> float:
    """−2·ln L of a comparison without its constant (module docstring): the AR(1) of each curve
    segment (Student-t innovations with ``nu`` degrees of freedom; Gaussian for nu = inf) with its
    own σ² = noise² + (s_δ·peak)² and ρ' = ρ·s_δ²/σ², plus the two peak observations with the
    rising segment's σ²."""
    d = _discrepancy(aligned)
    segs, peak = _segments(cmp)
    infl = 1.0
    if d.mean is not None:  # about the shared part; its estimate from n references adds s_δ²/n
        mseg, mpeak = d.mean.of(aligned, tuple(len(x) for x in segs))
        segs = [x - m for x, m in zip(segs, mseg)]
        if len(peak) == len(mpeak):
            peak = peak - mpeak
        infl = 1.0 + 1.0 / d.mean.n
    q = 0.0
    for j, x in enumerate(segs):
        sd = d.sd_rel[j] * aligned.peak_N
        s2d = infl * sd * sd
        s2 = aligned.noise_N ** 2 + s2d
        q += _ar1(x, s2, d.rho[j] * s2d / s2, nu)
        if j == 0:
            q += float(np.dot(peak, peak)) / s2
    return q


def _neg2_log_lik_crack(cmp: Comparison, aligned: Aligned) -> float:
    return neg2_log_lik(cmp, aligned) + (cmp.crack_chi2 if CRACK_IN_FIT else 0.0)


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
        else:
            raw = self.simulator.simulate(effect.apply(self.base_input, params))
            self.calls += 1
        if effect is not None:
            C += float(params.get("compliance_m_per_N", 0.0))
        cur = measure(raw, self.base_input.rate_m_per_s, C, control=self.base_input.control)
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
    #: −2·ln Z (the module docstring) and 2·ln B against the baseline
    bic: float = float("nan")
    delta_bic: float = float("nan")
    mismatch_after: list[Mismatch] = field(default_factory=list)
    explains: bool = False
    note: str = ""
    prior_chi2: float = 0.0
    #: the record itself fixes the effect's size (Effect.predicted)
    predicted: bool = False
    #: the candidate's own change from the baseline per regime, in the regime's tolerances
    change: dict = field(default_factory=dict)
    #: fitted parameters that ended on their physical bounds
    at_bound: list = field(default_factory=list)
    #: maximised log likelihood (crack included), its Laplace log evidence, posterior probability
    log_lik: float = float("nan")
    log_evidence: float = float("nan")
    posterior: float = float("nan")
    #: −ln p_u at the optimum, ln det of ∇²g (None: not positive definite)
    neg_log_prior: float = 0.0
    log_det_hessian: float | None = None
    #: number of searched parameters (those the Laplace step integrates over)
    n_search: int = 0

    def summary(self) -> dict:
        return {"name": self.name, "enters": self.enters,
                "parameters": {k: {"value": v, "uncertainty": self.uncertainty.get(k), "at_bound": k in self.at_bound}
                               for k, v in self.params.items()},
                "k": self.k, "simulator_calls": self.calls, "rss_N2": self.rss, "bic": self.bic,
                "delta_bic": self.delta_bic, "log_likelihood": self.log_lik, "log_evidence": self.log_evidence,
                "two_ln_bayes_factor": self.delta_bic, "posterior": self.posterior,
                "explains_mismatch": self.explains,
                "rmse_N": self.comparison.metrics["rmse_N"],
                "peak_error_percent": self.comparison.metrics["peak_error_percent"],
                "severity_after": {m.regime: m.severity for m in self.mismatch_after},
                "change_in_tolerances": self.change, "predicted": self.predicted, "prior_penalty": self.prior_chi2,
                "note": self.note}


def _rss(c: Comparison) -> float:
    return float(np.dot(c.residual, c.residual))


def _prior_u(effect: effects.Effect, plist, fixed):
    """−ln p_u(u) of the effect's prior in the unit cube: exp(−½·prior_penalty) normalised by a
    grid quadrature (101 points for one parameter, 31ᵏ for more)."""
    k = len(plist)
    if k == 0:
        return lambda u: 0.0

    def pen(u):
        p = dict(fixed)
        for par, uu in zip(plist, u):
            p[par.name] = par.from_unit(uu)
        return float(effect.prior_penalty(p))

    m = 101 if k == 1 else 31 if k == 2 else 9
    g = (np.arange(m) + 0.5) / m
    pts = np.array(np.meshgrid(*[g] * k)).reshape(k, -1).T
    vals = np.array([pen(u) for u in pts])
    if not np.any(vals):
        return lambda u: 0.0
    lo = float(np.min(vals))
    lnorm = math.log(float(np.mean(np.exp(-0.5 * (vals - lo))))) - 0.5 * lo
    return lambda u: 0.5 * pen(u) + lnorm


def refit(effect: effects.Effect, ev: Evaluator, budget: int = 40) -> CandidateFit:
    """Fit ``effect``'s parameters within their bounds with at most ``budget`` simulator calls:
    minimise g(u) = ½·(−2 ln L + χ²_crack) − ln p_u(u) (module docstring), then Laplace."""
    rec, inp, al = ev.record, ev.base_input, ev.aligned
    plist = effect.params(inp, rec)
    fixed = effect.fixed(inp, rec)
    calls0 = ev.calls
    note = ""
    nlp = _prior_u(effect, plist, fixed)

    def full(theta_u):
        p = dict(fixed)
        for par, u in zip(plist, theta_u):
            p[par.name] = par.from_unit(u)
        return p

    def g(theta_u):
        c = ev.comparison(effect, full(theta_u))
        return 0.5 * _neg2_log_lik_crack(c, al) + nlp(theta_u)

    def obj(theta_u):
        if ev.calls - calls0 >= budget:
            raise BudgetExceeded
        return g(theta_u)

    best_u = np.array([par.to_unit(par.default) for par in plist])
    qf = effect.quick_fit(ev)
    if qf is not None:
        best_u = np.array([par.to_unit(qf.get(par.name, par.default)) for par in plist])
        note = "quick_fit"
    best = [g(best_u if plist else []), best_u.copy()]

    def tracked(u):
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        v = obj(u)
        if v < best[0]:
            best[0], best[1] = v, u.copy()
        return v

    try:
        if len(plist) == 1:
            minimize_scalar(lambda u: tracked([u]), bounds=(0.0, 1.0), method="bounded",
                            options={"maxiter": max(3, budget - 6), "xatol": 2e-3})
            note = (note + "+" if note else "") + "bounded Brent"
        elif len(plist) >= 2:
            grid = [0.15, 0.5, 0.85]
            for gg in np.array(np.meshgrid(*[grid] * len(plist))).reshape(len(plist), -1).T:
                tracked(gg)
            minimize(tracked, best[1], method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(plist),
                     options={"maxfev": max(4, budget - 3 ** len(plist) - 2 * len(plist) ** 2 - 2),
                              "xatol": 2e-3, "fatol": 1e-3, "initial_simplex": _simplex(best[1])})
            note = (note + "+" if note else "") + "3^k grid + Nelder-Mead"
    except BudgetExceeded:
        note += " (budget reached)"
    u = best[1]
    params = full(u)
    cmp = ev.comparison(effect, params)
    unc, logdet = _laplace(plist, u, g)
    k = len(plist) + effect.n_observed_params(inp, rec)
    at_bound = [par.name for par, uu in zip(plist, u) if uu <= 0.01 or uu >= 0.99]
    if at_bound:
        note = (note + "; " if note else "") + "on its bound: " + ", ".join(at_bound)
    fit = CandidateFit(effect.name, effect.enters, {kk: float(v) for kk, v in params.items()}, unc, k,
                       ev.calls - calls0, _rss(cmp), len(cmp.residual), cmp.crack_chi2, cmp,
                       ev.measured(effect, params), note=note, prior_chi2=float(effect.prior_penalty(params)),
                       at_bound=at_bound)
    fit.log_lik = -0.5 * _neg2_log_lik_crack(cmp, al)
    fit.neg_log_prior = float(nlp(u)) if plist else 0.0
    fit.log_det_hessian = logdet
    fit.n_search = len(plist)
    return fit


def _simplex(u0):
    k = len(u0)
    S = [np.array(u0, float)]
    for i in range(k):
        e = np.array(u0, float)
        e[i] = e[i] + 0.2 if e[i] < 0.8 else e[i] - 0.2
        S.append(e)
    return np.array(S)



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

def own_change(before: list[Mismatch], after: list[Mismatch], c: CandidateFit, baseline: CandidateFit,
               aligned: Aligned) -> dict:
    """How much a candidate changes the model itself, per regime, in that regime's tolerance
    (the tolerance of :func:`dem.diagnosis.locate.locate`, value/severity): |signed error after −
    before| / tolerance for the stiffness, peak and peak-displacement regimes; for the curve
    regimes the rms of the change of the residual (= the model's own change) over the tolerance.
    Reported with each candidate (``change_in_tolerances``); the decision does not use it."""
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



def _laplace(plist, u, g, h: float = 0.02):
    """(σ of each parameter, ln det ∇²g) at u from central differences of g in u (cov_u = H⁻¹);
    NaN σ and None when H is not positive definite."""
    k = len(plist)
    if k == 0:
        return {}, 0.0
    try:
        f0 = g(u)
        H = np.zeros((k, k))
        for i in range(k):
            e = np.zeros(k)
            e[i] = h
            up, um = np.clip(u + e, 0, 1), np.clip(u - e, 0, 1)
            hp, hm = up[i] - u[i], u[i] - um[i]
            fp, fm = g(up), g(um)
            if hp > 0 and hm > 0:
                H[i, i] = 2 * (fp * hm + fm * hp - f0 * (hp + hm)) / (hp * hm * (hp + hm))
            else:  # on a bound: one-sided second difference
                s = 1.0 if hp > 0 else -1.0
                H[i, i] = (g(np.clip(u + 2 * s * e, 0, 1)) - 2 * g(np.clip(u + s * e, 0, 1)) + f0) / (h * h)
        for i in range(k):
            for j in range(i + 1, k):
                ei = np.zeros(k); ei[i] = h
                ej = np.zeros(k); ej[j] = h
                fij = g(np.clip(u + ei + ej, 0, 1))
                H[i, j] = H[j, i] = (fij - g(np.clip(u + ei, 0, 1)) - g(np.clip(u + ej, 0, 1)) + f0) / (h * h)
        sign, logdet = np.linalg.slogdet(H)
        if sign <= 0 or not np.isfinite(logdet):
            raise np.linalg.LinAlgError
        cov = np.linalg.inv(H)
        sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        if not np.all(np.isfinite(sd)) or np.any(np.diag(cov) <= 0):
            raise np.linalg.LinAlgError
    except (np.linalg.LinAlgError, ValueError):
        return {p.name: float("nan") for p in plist}, None
    return {p.name: float(abs(p.d_du(ui)) * s) for p, ui, s in zip(plist, u, sd)}, float(logdet)


def log_evidence(c: CandidateFit) -> float:
    """Laplace ln Z of a fit (module docstring), capped at its maximised log likelihood; when the
    Hessian is not positive definite (a flat or rising direction at a bound) the cap minus the
    unit-information Occam factor ½·k·ln n_eff of the residual."""
    m = getattr(c, "n_search", 0)
    if m == 0:
        return c.log_lik
    if c.log_det_hessian is None:
        n_eff = max(2.0, effective_sample_size(np.asarray(c.comparison.residual, float)))
        return c.log_lik - c.neg_log_prior - 0.5 * m * math.log(n_eff)
    lz = c.log_lik - c.neg_log_prior + 0.5 * m * math.log(2 * math.pi) - 0.5 * c.log_det_hessian
    return min(lz, c.log_lik)


def score_all(baseline: CandidateFit, cands: list[CandidateFit], aligned: Aligned,
              null: CandidateFit | None = None) -> float:
    """Fill each fit's log_lik (the baseline's), log_evidence, posterior, bic = −2·ln Z and
    delta_bic = 2·ln B against the baseline.  ``null``: the refit of the null's nuisance
    parameters (:class:`dem.diagnosis.effects.specimen.SpecimenVariation`); the baseline's
    evidence is then its Laplace evidence, else the baseline's likelihood.  Returns the
    discrepancy's effective sample size of the rising grid, n·(1 − ρ')/(1 + ρ') (reported)."""
    baseline.log_lik = -0.5 * _neg2_log_lik_crack(baseline.comparison, aligned)
    baseline.log_evidence = baseline.log_lik if null is None else log_evidence(null)
    for c in cands:
        c.log_evidence = log_evidence(c)
    m = max(len(cands), 1)
    lp = [math.log(PRIOR_NONE) + baseline.log_evidence] + [math.log((1 - PRIOR_NONE) / m) + c.log_evidence
                                                             for c in cands]
    top = max(lp)
    w = np.exp(np.array(lp) - top)
    w /= w.sum()
    for c, p in zip([baseline] + cands, w):
        c.posterior = float(p)
        c.bic = -2.0 * c.log_evidence
        c.delta_bic = 2.0 * (c.log_evidence - baseline.log_evidence)
    d = _discrepancy(aligned)
    sd = d.sd_rel[0] * aligned.peak_N
    rho = d.rho[0] * sd * sd / (aligned.noise_N ** 2 + sd * sd)
    return float(baseline.comparison.n_crosshead * (1 - rho) / (1 + rho))


def _left(c: CandidateFit, before: list[Mismatch]) -> list[Mismatch]:
    """The located mismatch a candidate leaves: regimes at least FLAG + 1 tolerances off after it
    that it did not bring to below half of what they were (new ones included)."""
    b = {m.regime: m.severity for m in before}
    return [m for m in c.mismatch_after if m.severity >= FLAG + 1.0 and m.severity > 0.5 * b.get(m.regime, 0.0)]


def decide(before: list[Mismatch], baseline: CandidateFit, cands: list[CandidateFit],
           aligned: Aligned) -> tuple[str, CandidateFit | None, str]:
    """The decision of the module docstring (after :func:`score_all`).  Returns (effect name,
    chosen fit, reason); the chosen fit is the best candidate for an effect, None for ``none``,
    and the best partial candidate for ``unexplained``."""
    for c in cands:
        c.mismatch_after = locate(aligned, c.comparison)
        c.change = own_change(before, c.mismatch_after, c, baseline, aligned)
        c.explains = bool(c.delta_bic >= TWO_LN_B_MIN and not _left(c, before))
    p0 = baseline.posterior
    if not cands:
        return "none", None, "no candidate could be tried"
    best = max(cands, key=lambda c: c.log_evidence)
    if best.delta_bic < TWO_LN_B_MIN:
        return "none", None, (f"no candidate beats the baseline by the stated Bayes factor: the best, {best.name}, "
                              f"has 2·ln B = {best.delta_bic:.1f} < {TWO_LN_B_MIN:g}; P(none | record) = {p0:.3f}")
    left = _left(best, before)
    if left:
        return "unexplained", best, (
            f"the best candidate, {best.name} (2·ln B = {best.delta_bic:.1f} over the baseline, posterior "
            f"{best.posterior:.3f}), still leaves " + ", ".join(f"{m.regime} {m.severity:.1f}" for m in left)
            + f" tolerances off (≥ {FLAG + 1:g}, and not halved): a located mismatch it does not explain")
    return best.name, best, (f"2·ln B = {best.delta_bic:.1f} ≥ {TWO_LN_B_MIN:g} over the baseline (Laplace marginal "
                             f"likelihoods), posterior probability {best.posterior:.3f}, and no regime left "
                             f"≥ {FLAG + 1:g} tolerances off")


def runner_up(chosen: CandidateFit | None, cands: list[CandidateFit]) -> dict | None:
    """The candidate of the next largest evidence, with bic_gap = 2·ln B of the chosen over it,
    the Bayes factor (evidence_ratio), ``ambiguous`` (gap < AMBIGUOUS_2LNB) and ``not_told_apart``:
    every rival within that gap.  None without a chosen fit or a rival."""
    if chosen is None:
        return None
    rivals = [c for c in cands if c is not chosen and math.isfinite(c.delta_bic)]
    if not rivals:
        return None
    r = max(rivals, key=lambda c: c.delta_bic)
    gap = float(chosen.delta_bic - r.delta_bic)
    return {"name": r.name, "bic_gap": gap, "evidence_ratio": float(math.exp(min(gap, 1400.0) / 2.0)),
            "posterior": r.posterior, "ambiguous": bool(abs(gap) < AMBIGUOUS_2LNB),
            "parameters": {k: float(v) for k, v in r.params.items()},
            "not_told_apart": [c.name for c in sorted(rivals, key=lambda c: -c.delta_bic)
                               if abs(chosen.delta_bic - c.delta_bic) < AMBIGUOUS_2LNB]}
