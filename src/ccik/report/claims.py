"""The paper's quantitative claims, each measured from stored results with a verdict.

Rules are fixed in code, before any result is seen, and stated in each
claim's "rule" field. Methods are compared on the same targets, so
differences of success rates are paired: significance is McNemar's exact
test on the discordant trials (p < 0.01), and intervals are 95% normal
intervals of the paired difference. Claims are measured under the paper's
own criterion (pose only) and, where it differs, also under ccik's (pose and
lengths back at L). The validation case's claims are judged on the share of runs from
starts perturbed at rounding level (:mod:`ccik.experiments.perturbation`) that bear
them out, with its 95% Wilson interval (:func:`share_verdict`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import binomtest, wilcoxon

import ccik
from ccik.experiments.perturbation import RUNS, SIZE
from ccik.experiments.validation_case import BETAS, ValidationCase
from ccik.report.numbers import share, signed
from ccik.study.data import StudyData
from ccik.study.stats import wilson_interval

HOLDS, PARTLY, FAILS, NA = "holds", "partly", "does not hold", "not testable"
ALPHA = 0.01
GAIN_CLAIM = "VVL gives up to a 20% increase in success rate over the benchmark Jacobian"
ITERATIONS_CLAIM = "40-80% fewer iterations on average at equal accuracy (1e-4 to 1e-8)"
THIRTY_CLAIM = "VVL (lengths L/3) converges within 30 iterations"
HEADLINE_CLAIMS = (GAIN_CLAIM, ITERATIONS_CLAIM, THIRTY_CLAIM)
"""The paper's headline numbers: up to +20% success, 40-80% fewer iterations, VVL within
30 iterations on the validation case."""


@dataclass(frozen=True)
class Claim:
    """One row of the claims table."""

    source: str
    claim: str
    measurement: str
    rule: str
    verdict: str
    value: float = math.nan
    """The number the verdict mostly rests on, larger = closer to the claim (a sweep ranks
    settings of equal verdict by it); NaN where the verdict is all there is."""
    short: str = ""
    """That number in a few words (the sweep's table of headline claims)."""


@dataclass(frozen=True)
class Paired:
    """Paired comparison of two methods' successes on the same trials."""

    delta_pp: float
    low_pp: float
    high_pp: float
    p_value: float

    @property
    def better(self) -> bool:
        return self.delta_pp > 0 and self.p_value < ALPHA

    @property
    def worse(self) -> bool:
        return self.delta_pp < 0 and self.p_value < ALPHA

    def text(self) -> str:
        return (f"{signed(self.delta_pp, ' pp', 1)} [{signed(self.low_pp, '', 1)}, "
                f"{signed(self.high_pp, '', 1)}]")


def paired(a: np.ndarray, b: np.ndarray) -> Paired:
    """a minus b on the same trials: difference [pp], 95% interval, McNemar p."""
    n = a.size
    only_a = int(np.sum(a & ~b))
    only_b = int(np.sum(~a & b))
    d = (only_a - only_b) / n
    var = max((only_a + only_b) / n - d * d, 0.0) / n
    half = 1.959963984540054 * math.sqrt(var)
    p = binomtest(only_a, only_a + only_b).pvalue if only_a + only_b else 1.0
    return Paired(100 * d, 100 * (d - half), 100 * (d + half), float(p))


class ClaimMeasures:
    """Shared measurements for the claims of one study."""

    def __init__(self, data: StudyData) -> None:
        self.data = data
        self.p = data.protocol
        self.limits = sorted(self.p.iteration_limits)
        self.tols = list(self.p.tolerances)
        self.big = max(self.limits)
        self.loose = self.tols.index(max(self.tols))

    def ok(self, n: int, method: str, limit: int, j: int, criterion: str = "pose") -> np.ndarray:
        return self.data.runs(n, method).solved(limit, j, criterion)

    def compare(self, n: int, a: str, b: str, limit: int, j: int,
                criterion: str = "pose") -> Paired:
        return paired(self.ok(n, a, limit, j, criterion), self.ok(n, b, limit, j, criterion))

    def rate(self, n: int, method: str, limit: int, j: int, criterion: str = "pose") -> float:
        return 100 * float(self.ok(n, method, limit, j, criterion).mean())

    def _both(self, n: int, a: str, b: str, j: int,
              criterion: str) -> tuple[np.ndarray, np.ndarray]:
        ra, rb = self.data.runs(n, a), self.data.runs(n, b)
        ha = (ra.first_hit if criterion == "success" else ra.pose_first_hit)[:, j]
        hb = (rb.first_hit if criterion == "success" else rb.pose_first_hit)[:, j]
        both = (ha >= 0) & (hb >= 0)
        return ha[both], hb[both]

    def iteration_change(self, n: int, a: str, b: str, j: int, criterion: str = "pose") -> float:
        """Mean iterations of a vs b [%] on the trials both solved within the largest limit."""
        ha, hb = self._both(n, a, b, j, criterion)
        if ha.size == 0:
            return math.nan
        return float(100 * (ha.mean() - hb.mean()) / hb.mean())

    def capped_iteration_change(self, n: int, a: str, b: str, j: int,
                                criterion: str = "pose") -> float:
        """Mean iterations of a vs b [%] over all trials, failures counted at the largest limit."""
        means = []
        for method in (a, b):
            runs = self.data.runs(n, method)
            hits = (runs.first_hit if criterion == "success" else runs.pose_first_hit)[:, j]
            means.append(np.where(hits >= 0, hits, self.big).mean())
        return float(100 * (means[0] - means[1]) / means[1])

    def fewer_iterations(self, n: int, a: str, b: str, j: int, criterion: str = "pose") -> bool:
        """a needs significantly fewer iterations than b on the trials both solved
        (Wilcoxon signed-rank, one-sided, p < ALPHA)."""
        ha, hb = self._both(n, a, b, j, criterion)
        diff = ha - hb
        if ha.size < 10 or not np.any(diff):
            return False
        return bool(wilcoxon(ha, hb, alternative="less", zero_method="wilcox").pvalue < ALPHA)


def _untestable(said: tuple[str, str], why: str) -> Claim:
    """The claim ``said`` = (source, claim), not testable on this study's data because
    ``why``."""
    return Claim(*said, why, "-", NA)


def _has(p: StudyData, *methods: str) -> bool:
    return all(m in p.protocol.methods for m in methods)


def claim_success_gain(m: ClaimMeasures) -> Claim:
    cells = [(n, lim, j, m.compare(n, "vvl", "jacobian", lim, j)) for n in m.p.segments
             for lim in m.limits for j in range(len(m.tols))]
    best = max(cells, key=lambda c: c[3].delta_pp)
    worse = [c for c in cells if c[3].worse]
    ours = max(m.compare(n, "vvl", "jacobian", lim, j, "success").delta_pp
               for n in m.p.segments for lim in m.limits for j in range(len(m.tols)))
    n, lim, j, d = best
    measurement = (f"largest gain {d.text()} at n = {n}, {lim} iterations, tol {m.tols[j]:g} "
                   f"(ccik's criterion: {ours:+.1f} pp); vvl significantly worse than jacobian "
                   f"in {len(worse)} of {len(cells)} settings"
                   + (f", e.g. n = {worse[0][0]}: {worse[0][3].text()}" if worse else ""))
    verdict = (HOLDS if d.delta_pp >= 15 and not worse else
               PARTLY if d.delta_pp >= 5 else FAILS)
    return Claim("abstract", GAIN_CLAIM, measurement,
                 "holds: largest gain >= 15 pp and vvl never significantly worse; partly: "
                 "largest gain >= 5 pp; else does not hold", verdict, d.delta_pp,
                 f"{signed(d.delta_pp, ' pp', 1)}")


def claim_fewer_iterations(m: ClaimMeasures) -> Claim:
    said = ("abstract", ITERATIONS_CLAIM)
    changes = {(n, j): m.iteration_change(n, "vvl", "jacobian", j)
               for n in m.p.segments for j in range(len(m.tols))}
    vals = np.array([v for v in changes.values() if not math.isnan(v)])
    if vals.size == 0:
        return _untestable(said, "no trial solved by both vvl and jacobian at any tolerance: "
                           "iterations cannot be compared")
    in_range = int(np.sum((vals <= -40) & (vals >= -80)))
    reduced = int(np.sum(vals <= -20))
    increased = int(np.sum(vals > 0))
    capped = [m.capped_iteration_change(n, "vvl", "jacobian", j)
               for n in m.p.segments for j in range(len(m.tols))]
    measurement = (f"mean iterations of vvl vs jacobian on trials both solve (<= {m.big} "
                   f"iterations): median change {signed(np.median(vals))} (range "
                   f"{signed(vals.min())} to {signed(vals.max())}); a 40-80% reduction in "
                   f"{in_range} of {vals.size} (n, tol) settings, an increase in {increased}. "
                   f"Counting every failure as {m.big} iterations instead: median change "
                   f"{signed(np.median(capped))} (range {signed(min(capped))} to "
                   f"{signed(max(capped))})")
    verdict = (HOLDS if in_range >= vals.size / 2 and increased == 0 else
               PARTLY if reduced > 0 else FAILS)
    return Claim(*said, measurement,
                 "holds: a 40-80% reduction in at least half of the (n, tol) settings and no "
                 "increase; partly: a >= 20% reduction somewhere", verdict,
                 -float(np.median(vals)), signed(np.median(vals)))


def claim_three_segments_dls(m: ClaimMeasures) -> Claim:
    said = ("results", "the 3-segment case is an outlier where DLS improves success most, "
            "over both the benchmark and VVL")
    j, lim = m.loose, m.big
    gains = {n: m.compare(n, "dls", "jacobian", lim, j) for n in m.p.segments}
    if 3 not in gains:
        return _untestable(said, "n = 3 not in the study")
    top = max(gains, key=lambda n: gains[n].delta_pp)
    vs_vvl = m.compare(3, "dls", "vvl", lim, j)
    measurement = (f"dls vs jacobian at {lim} iterations, tol {m.tols[j]:g}: n = 3 "
                   f"{gains[3].text()}; largest gain at n = {top}; dls vs vvl at n = 3 "
                   f"{vs_vvl.text()}")
    verdict = (HOLDS if top == 3 and gains[3].better and vs_vvl.better else
               PARTLY if gains[3].better else FAILS)
    return Claim(*said, measurement,
                 "holds: n = 3 has dls's largest gain, significant against jacobian and vvl; "
                 "partly: significant against jacobian only", verdict)


def claim_monotone_in_n(m: ClaimMeasures) -> Claim:
    said = ("results", "success rises monotonically with the number of segments for n >= 3")
    j, lim = m.loose, m.big
    ns = [n for n in m.p.segments if n >= 3]
    if len(ns) < 2:
        return _untestable(said, f"the study has {len(ns)} segment count(s) >= 3; a trend "
                           "needs two")
    mono = []
    texts = []
    for method in [mm for mm in ("jacobian", "dls", "vvl") if mm in m.p.methods]:
        drops = [(a, b) for a, b in itertools.pairwise(ns)
                 if m.rate(b, method, lim, j) < m.rate(a, method, lim, j)
                 and _significant_drop(m, method, a, b, lim, j)]
        mono.append(not drops)
        rates = ", ".join(f"{m.rate(n, method, lim, j):.1f}" for n in ns)
        texts.append(f"{method}: {rates}" + (f" (drop {drops[0][0]}->{drops[0][1]})"
                                             if drops else ""))
    if not mono:
        return _untestable(said, "none of the paper's methods (jacobian, dls, vvl) in the study")
    measurement = (f"success [%] at {lim} iterations, tol {m.tols[j]:g}, n = "
                   f"{ns[0]}..{ns[-1]}: " + "; ".join(texts))
    verdict = HOLDS if all(mono) else PARTLY if any(mono) else FAILS
    return Claim(*said, measurement,
                 "holds: no significant drop from n to n + 1 for any method; partly: for some "
                 "methods", verdict)


def _significant_drop(m: ClaimMeasures, method: str, a: int, b: int, lim: int, j: int) -> bool:
    ka = int(m.ok(a, method, lim, j).sum())
    kb = int(m.ok(b, method, lim, j).sum())
    na, nb = m.ok(a, method, lim, j).size, m.ok(b, method, lim, j).size
    pooled = (ka + kb) / (na + nb)
    se = math.sqrt(pooled * (1 - pooled) * (1 / na + 1 / nb)) or 1e-12
    return (ka / na - kb / nb) / se > 2.576  # one-sided z test at 0.5%


def claim_two_segments(m: ClaimMeasures) -> Claim:
    said = ("results", "with 2 segments all methods do well, and VVL converges more often "
            "with fewer iterations")
    if 2 not in m.p.segments:
        return _untestable(said, "n = 2 not in the study")
    j = m.loose
    rates = {meth: m.rate(2, meth, m.big, j) for meth in m.p.methods}
    its = [m.iteration_change(2, "vvl", "jacobian", jj) for jj in range(len(m.tols))]
    fewer = [m.fewer_iterations(2, "vvl", "jacobian", jj) for jj in range(len(m.tols))]
    cells = [m.compare(2, "vvl", "jacobian", lim, jj) for lim in m.limits
             for jj in range(len(m.tols))]
    worse = sum(c.worse for c in cells)
    better = sum(c.better for c in cells)
    high = all(r >= 90 for r in rates.values())
    measurement = ("success at " + f"{m.big} iterations, tol {m.tols[j]:g}: "
                   + ", ".join(f"{k} {v:.1f}%" for k, v in rates.items())
                   + "; vvl vs jacobian mean iterations on trials both solve: "
                   + ", ".join(signed(v, "%", 1) + (" (significant)" if f else "")
                               for v, f in zip(its, fewer, strict=True))
                   + f" by tolerance; vvl success significantly higher in {better} and lower "
                   f"in {worse} of {len(cells)} settings")
    verdict = HOLDS if high and all(fewer) and better and not worse else \
        PARTLY if high else FAILS
    return Claim(*said, measurement,
                 "holds: all >= 90%, vvl significantly fewer iterations (Wilcoxon, p < 0.01) at "
                 "every tolerance, significantly higher success somewhere and lower nowhere; "
                 "partly: all >= 90%", verdict)


def claim_boundary(m: ClaimMeasures, quantile: float = 0.8) -> Claim:
    j, lim = m.loose, m.big
    clusters, removed, tested, having, texts = 0, 0, 0, 0, []
    for n in m.p.segments:
        tips = m.data.target_tips(n)
        r = np.linalg.norm(tips, axis=1)
        outer = r >= np.quantile(r, quantile)
        if outer.all() or not outer.any():
            texts.append(f"n = {n}: too few trials to split")
            continue
        tested += 1
        fail_j = ~m.ok(n, "jacobian", lim, j)
        fail_v = ~m.ok(n, "vvl", lim, j)
        rate_out = fail_j[outer].mean()
        rate_in = fail_j[~outer].mean()
        clusters += int(rate_out > 1.5 * rate_in)
        outer_j = int(fail_j[outer].sum())
        if outer_j == 0:
            texts.append(f"n = {n}: no outer failures")
            continue
        having += 1
        cut = 1 - fail_v[outer].sum() / outer_j
        removed += int(cut >= 0.25)
        change = (f"vvl removes {100 * cut:.0f}%" if cut >= 0 else
                  f"vvl adds {-100 * cut:.0f}% more")
        texts.append(f"n = {n}: {100 * rate_out:.0f}% vs {100 * rate_in:.0f}%, {change}")
    half = tested / 2
    # the removal is judged among the n that have outer failures to remove (issue 26,
    # item 20: an n without any counted against it)
    removes = having > 0 and removed > having / 2
    measurement = (f"jacobian failure rate in the outer {100 * (1 - quantile):.0f}% of targets "
                   f"by distance from the base vs the rest, and the share of those outer "
                   f"failures vvl removes: " + "; ".join(texts))
    verdict = (NA if tested == 0 else HOLDS if clusters > half and removes else
               PARTLY if clusters > half or removes else FAILS)
    return Claim("abstract, results", "failures cluster near the workspace boundary and VVL "
                 "removes many of them", measurement,
                 "boundary = the outer quintile of target distance from the base; holds: "
                 "outer failure rate > 1.5x the inner one for most n, and vvl removes >= "
                 "25% of outer failures for most n that have any; partly: one of the two",
                 verdict)


def claim_dls_no_help(m: ClaimMeasures) -> Claim:
    j, lim = m.loose, m.big
    better = [n for n in m.p.segments if m.compare(n, "dls", "jacobian", lim, j).better]
    measurement = (f"dls significantly better than jacobian at {lim} iterations, tol "
                   f"{m.tols[j]:g}, for n in {better or 'none'} of {list(m.p.segments)}")
    verdict = HOLDS if len(better) <= len(m.p.segments) / 3 else \
        PARTLY if len(better) <= 2 * len(m.p.segments) / 3 else FAILS
    return Claim("results", "DLS does not significantly reduce failures for most segment "
                 "numbers", measurement,
                 "holds: significant gain for at most a third of the n; partly: at most two "
                 "thirds", verdict)


def claim_early_iterations(m: ClaimMeasures) -> Claim:
    said = ("results (fig1)", "VVL persistently achieves higher success at low iteration "
            "limits (n = 2, 3, 5)")
    ns = [n for n in (2, 3, 5) if n in m.p.segments]
    if not ns:
        return _untestable(said, "none of n = 2, 3, 5 in the study")
    early = [lim for lim in m.limits if lim <= 60] or m.limits[:1]
    cells = [m.compare(n, "vvl", "jacobian", lim, j) for n in ns for lim in early
             for j in range(len(m.tols))]
    better = sum(c.better for c in cells)
    worse = sum(c.worse for c in cells)
    measurement = (f"vvl vs jacobian at {early} iterations for n in {ns}, every tolerance: "
                   f"significantly better in {better}, worse in {worse} of {len(cells)}")
    verdict = HOLDS if better > 0 and worse == 0 else PARTLY if better > worse else FAILS
    return Claim(*said, measurement,
                 "holds: better somewhere, never worse; partly: better more often than worse",
                 verdict)


def claim_all_but_three(m: ClaimMeasures) -> Claim:
    said = ("results", "except for 3 segments, VVL substantially improves success for every n")
    j, lim = m.loose, m.big
    ns = [n for n in m.p.segments if n != 3]
    if not ns:
        return _untestable(said, "the study has no n other than 3")
    subst = [n for n in ns if m.compare(n, "vvl", "jacobian", lim, j).better
             and m.compare(n, "vvl", "jacobian", lim, j).delta_pp >= 5]
    texts = [f"n = {n}: {m.compare(n, 'vvl', 'jacobian', lim, j).text()}" for n in ns]
    measurement = (f"vvl vs jacobian at {lim} iterations, tol {m.tols[j]:g}: " + "; ".join(texts))
    verdict = HOLDS if len(subst) == len(ns) else PARTLY if subst else FAILS
    return Claim(*said, measurement,
                 "holds: a significant gain >= 5 pp for every n except 3; partly: for some",
                 verdict)


MAJORITY = 0.5
"""A claim about the validation case holds when the share of perturbed runs bearing it
out is, with 95% confidence, above this."""


def share_rule(bearing: str) -> str:
    """The rule of :func:`share_verdict`, as the claims table states it, for runs that
    ``bearing`` (e.g. "converge within 30 iterations")."""
    return (f"judged on {RUNS} runs from starts perturbed by {SIZE:g} relative (one run is "
            f"chaotic at rounding level); holds: the 95% Wilson interval of the share of runs "
            f"that {bearing} lies above {MAJORITY:g}; partly: at least one does; else does "
            "not hold")


def share_verdict(k: int, n: int) -> str:
    """The verdict of a validation-case claim borne out by ``k`` of ``n`` perturbed runs
    (:func:`share_rule`; not testable without runs)."""
    if n == 0:
        return NA
    low, _ = wilson_interval(k, n)
    return HOLDS if low > MAJORITY else PARTLY if k > 0 else FAILS


def _spread(runs: tuple[ccik.IKResult, ...]) -> str:
    """How many of ``runs`` converge, and in how many iterations."""
    its = [r.iterations for r in runs if r.success]
    text = f"converged in {share(len(its), len(runs))}"
    if its and min(its) == max(its):
        text += f", in {its[0]} iterations"
    elif its:
        text += (f", in {min(its)}-{max(its)} iterations (median "
                 f"{float(np.median(its)):g})")
    return text


def claim_validation(case: ValidationCase) -> list[Claim]:
    sweep = case.sweep
    jac, away, vvl = case.mechanism
    dead = sum(r.coiled and not r.success for r in away.around)
    fast = sum(r.success and r.iterations <= 30 for r in vvl.around)
    nominal = away.result
    out = [
        Claim("validation", "the benchmark Jacobian reaches 1e-8 from rest in 81 iterations",
              f"{jac.result.iterations} iterations at beta = {case.beta:g}, from the straight "
              "start; at beta " + ", ".join(f"{b:g}: {_its(sweep.get(('jacobian', b)))}"
                                            for b in BETAS),
              "the count depends on beta, which the paper does not give", NA),
        Claim("validation", "from another start the Jacobian deadlocks (coils), residual 0.304",
              f"runs from {len(away.around)} starts around one bending away from the target: "
              f"coiled and not converged in {share(dead, len(away.around))}; "
              f"{_spread(away.around)}. The unperturbed run: coiled at the end = "
              f"{nominal.coiled} (max bending {nominal.max_bending:.3g} rad), residual "
              f"{nominal.error:.3g} after {nominal.iterations} iterations",
              "the paper's start is not given, ccik's bends away from the target; "
              + share_rule("end coiled and not converged"),
              share_verdict(dead, len(away.around)), _fraction(dead, len(away.around))),
        Claim("validation", THIRTY_CLAIM,
              f"{vvl.label.split(', ')[-1].replace('lengths', 'vvl with lengths')} at beta = "
              f"{case.beta:g}, runs from {len(vvl.around)} starts around the "
              f"straight one: within 30 iterations in {share(fast, len(vvl.around))}; "
              f"{_spread(vvl.around)}. The unperturbed run: {_its(vvl.result)}",
              share_rule("converge within 30 iterations"),
              share_verdict(fast, len(vvl.around)), _fraction(fast, len(vvl.around)),
              f"{fast} of {len(vvl.around)} within 30 (unperturbed: {_its(vvl.result)})"),
    ]
    return out


def _fraction(k: int, n: int) -> float:
    return k / n if n else math.nan


def _its(res: ccik.IKResult | None) -> str:
    if res is None:
        return "-"
    return f"{res.iterations}" if res.success else f"fails (e_V {res.error:.2g})"


def all_claims(data: StudyData, case: ValidationCase | None) -> list[Claim]:
    """Every claim that the study's methods allow testing (the validation case's from
    its runs ``case``; none of them when it is None, its outputs not stored)."""
    m = ClaimMeasures(data)
    validation = [] if case is None else claim_validation(case)
    absent = [f"{n} x {method}" for n in data.protocol.segments
              for method in data.protocol.methods if not data.has(n, method)]
    if absent:  # a partial study: comparisons would mix different trials
        return [Claim("study", "the paper's claims", f"no stored trials for {', '.join(absent)}"
                      " (a partial study, see the top of the report)", "-", NA),
                *validation]
    claims: list[Claim] = []
    if _has(data, "vvl", "jacobian"):
        claims += [claim_success_gain(m), claim_fewer_iterations(m), claim_boundary(m),
                   claim_early_iterations(m), claim_all_but_three(m)]
    if _has(data, "dls", "jacobian", "vvl"):
        claims.append(claim_three_segments_dls(m))
    if _has(data, "dls", "jacobian"):
        claims.append(claim_dls_no_help(m))
    claims += [claim_monotone_in_n(m)]
    if _has(data, "jacobian", "vvl", "dls"):
        claims.append(claim_two_segments(m))
    claims += validation
    return claims
