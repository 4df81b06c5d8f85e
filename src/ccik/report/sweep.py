"""Write a sweep's ``report.md``: the paper's claims at every grid point, the heat map of
vvl's gain, and the answer to "does some setting make the paper's claims hold?".

Every verdict is the study report's (the fixed rules of :mod:`ccik.report.claims`),
applied to each grid point's stored results and stored validation case (``ccik sweep``
computes it into each point's ``experiments/``); nothing here chooses a rule or solves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ccik.errors import StudyError
from ccik.experiments.stored import load_runs
from ccik.report.claims import (
    FAILS,
    GAIN_CLAIM,
    HEADLINE_CLAIMS,
    HOLDS,
    ITERATIONS_CLAIM,
    NA,
    PARTLY,
    THIRTY_CLAIM,
    Claim,
    ClaimMeasures,
    Paired,
    all_claims,
)
from ccik.report.figures.sweep_gain import sweep_gain
from ccik.report.numbers import signed
from ccik.report.writer import REPORT_FILE, claims_table
from ccik.study.data import StudyData
from ccik.study.stats import mcnemar_detectable, mcnemar_power
from ccik.study.storage import write_text_file
from ccik.study.sweep import SweepPoint, SweepStore, open_sweep

HEATMAP_FILE = "gain_heatmap.png"
DETECT_PP = 5.0
"""The paired difference [pp] whose power the report states."""
_RANK = {HOLDS: 3, PARTLY: 2, FAILS: 1, NA: 0}


@dataclass(frozen=True)
class PointOutcome:
    """What one grid point's stored results say."""

    point: SweepPoint
    claims: tuple[Claim, ...]
    """The claims table of the point (empty when it has no complete chunk)."""
    gains: dict[int, Paired]
    """n -> vvl minus jacobian (paper's criterion) at the largest limit, loosest tol."""
    discordant: dict[int, float]
    """n -> fraction of trials that exactly one of vvl and jacobian solves there."""
    trials: dict[int, int]
    """n -> stored trials."""
    missing: tuple[str, ...]
    """Planned chunks absent or failing their checks."""
    unstored: tuple[str, ...] = ()
    """Experiments whose stored outputs are absent or fail their checks (their claims are
    not judged)."""

    def verdict(self, claim: str) -> Claim | None:
        """The row of ``claim`` (its text), if judged here."""
        return next((c for c in self.claims if c.claim == claim), None)

    def holds(self, claim: str) -> bool:
        row = self.verdict(claim)
        return row is not None and row.verdict == HOLDS


def measure_point(point: SweepPoint, root: Path) -> PointOutcome:
    """The claims and the gains of one grid point's results directory."""
    try:
        data = StudyData(root)
        missing = data.missing
    except StudyError:
        return PointOutcome(point, (), {}, {}, {}, ("all",))
    if missing:  # not judged: the methods' trials would not be the same
        return PointOutcome(point, (), {}, {}, {}, missing)
    p = data.protocol
    runs = load_runs(data)
    claims = tuple(all_claims(data, runs.validation))
    m = ClaimMeasures(data)
    gains, discordant, trials = {}, {}, {}
    for n in p.segments:
        if data.has(n, "vvl") and data.has(n, "jacobian"):
            a, b = m.ok(n, "vvl", m.big, m.loose), m.ok(n, "jacobian", m.big, m.loose)
            if a.size == b.size:
                gains[n] = m.compare(n, "vvl", "jacobian", m.big, m.loose)
                discordant[n] = float(np.mean(a != b))
                trials[n] = int(a.size)
    return PointOutcome(point, claims, gains, discordant, trials, missing, tuple(runs.absent))


def measure(store: SweepStore) -> list[PointOutcome]:
    """Every grid point's outcome."""
    return [measure_point(p, store.point_root(p)) for p in store.grid.points]


def write_sweep_report(root: Path, *, figures: bool = True) -> Path:
    """Write ``root/report.md`` (and the heat map beside it) from a sweep directory."""
    store = open_sweep(Path(root))
    outcomes = measure(store)
    try:
        return _write(store, outcomes, figures)
    except OSError as exc:
        raise StudyError(f"cannot write the sweep report into {root} "
                         f"({exc.strerror or exc})") from exc


def _write(store: SweepStore, outcomes: list[PointOutcome], figures: bool) -> Path:
    grid, base = store.grid, store.grid.base
    limit, tol = max(base.iteration_limits), max(base.tolerances)
    incomplete = [o for o in outcomes if o.missing]
    lines = [f"# ccik sweep report: {store.root.name}", ""]
    if incomplete:
        lines += [f"**Partial sweep**: {len(incomplete)} of {len(outcomes)} grid points lack "
                  f"chunks (e.g. {incomplete[0].point.name}); their claims are not judged and "
                  f"their heat-map cells are blank. Rerun `ccik sweep` with the same options "
                  f"to complete them.", ""]
    unstored = [o for o in outcomes if o.unstored]
    if unstored:
        lines += [f"**Missing experiments**: {len(unstored)} of {len(outcomes)} grid points "
                  f"lack their stored {', '.join(unstored[0].unstored)} (e.g. "
                  f"{unstored[0].point.name}); the claims of the validation case are not "
                  f"judged there. Rerun `ccik sweep` with the same options to compute them "
                  f"(the chunks are kept).", ""]
    lines += _setting(store)
    lines += ["## The answer", "", *_answer(outcomes), ""]
    lines += _best_per_claim(outcomes)
    lines += _power(outcomes)
    lines += _headline_table(outcomes)
    if figures:
        fig = sweep_gain(grid, {o.point.name: o.gains for o in outcomes}, limit, tol)
        fig.savefig(store.root / HEATMAP_FILE, dpi=150)
        lines += ["## vvl's gain over the benchmark Jacobian", "",
                  f"![vvl minus jacobian success]({HEATMAP_FILE})", "",
                  f"vvl minus jacobian success rate [percentage points] within {limit} "
                  f"iterations at tol {tol:g} (the paper's pose criterion), on the same "
                  f"targets; a dot marks a significant difference (McNemar, p < 0.01).", ""]
    lines += _every_claim(outcomes)
    path = store.root / REPORT_FILE
    write_text_file(path, "\n".join(lines))
    return path


def _setting(store: SweepStore) -> list[str]:
    grid, base = store.grid, store.grid.base
    return [
        "## The grid", "",
        f"{len(grid.points)} grid points, each a normal study directory under "
        f"`{store.root}/points/` (`ccik report` writes a full report of any of them): "
        f"beta in {{{', '.join(f'{b:g}' for b in grid.betas)}}} x theta ~ "
        + " or ".join(f"U({lo:.4g}, {hi:.4g})" for lo, hi in grid.theta_ranges)
        + " x vvl lengths from "
        + ", ".join(f"{r:.4g} L" for r in grid.length_ratios)
        + f". Every point: n = {', '.join(map(str, base.segments))}, methods "
        f"{', '.join(base.methods)}, {base.groups} x {base.trials:,} targets per n, iteration "
        f"limits {list(base.iteration_limits)}, tolerances {list(base.tolerances)}, straight "
        f"start, the paper's conventions (success by e_V, raw last iterate); "
        f"{grid.solves:,} solves in all. All points share the seed {base.seed}: points with "
        "the same theta range solve the same targets, so beta and the vvl ratio are "
        "compared on identical problems. The validation-case claims run the paper's "
        "4-segment example with each point's beta and vvl ratio.", "",
        "Each verdict follows the study report's fixed rules (`ccik/report/claims.py`, listed "
        "at the end), written before any sweep was run; a sweep only applies them at more "
        "settings. With many settings, some verdicts can flip by chance near a rule's "
        "threshold: read a claim that holds at one isolated setting with that in mind.", ""]


RANKING = ("a claim's best setting, in the answer and in the table alike, is the one with "
           "the best verdict (holds, then partly, then does not hold), and among those the "
           "one whose headline number is closest to the claim: the largest gain, the largest "
           "median reduction of iterations, the largest share of perturbed runs that bear the "
           "claim out; settings that tie on both are counted")
"""The one ranking of the settings for each claim (the report prints it)."""


def _key(claim: Claim) -> tuple[int, float]:
    return _RANK[claim.verdict], -math.inf if math.isnan(claim.value) else claim.value


def _ranked(outcomes: list[PointOutcome], claim: str) -> list[tuple[PointOutcome, Claim]]:
    """Points with the claim, best first by :data:`RANKING`."""
    found = [(o, c) for o in outcomes if not o.missing and (c := o.verdict(claim)) is not None]
    return sorted(found, key=lambda oc: _key(oc[1]), reverse=True)


def _best(ranked: list[tuple[PointOutcome, Claim]]) -> str:
    """The best setting of :func:`_ranked`'s list, with its verdict, or how many tie."""
    o, c = ranked[0]
    ties = sum(_key(cc) == _key(c) for _, cc in ranked)
    return (f"{o.point.label} ({c.verdict})" if ties == 1
            else f"any of {ties} ({c.verdict}), e.g. {o.point.label}")


def _count(pairs: list[tuple[PointOutcome, Claim]], verdict: str) -> int:
    return sum(c.verdict == verdict for _, c in pairs)


def _answer(outcomes: list[PointOutcome]) -> list[str]:
    complete = [o for o in outcomes if o.claims and not o.missing]
    if not complete:
        return ["No grid point has complete results yet."]
    total = len(complete)
    gain = _ranked(complete, GAIN_CLAIM)
    its = _ranked(complete, ITERATIONS_CLAIM)
    thirty = _ranked(complete, THIRTY_CLAIM)
    text = [f"Here and below, {RANKING}."]
    if gain:
        largest = max(gain, key=lambda oc: oc[1].value)
        twenty = [(oo, cc) for oo, cc in gain if cc.value >= 20]
        text.append(
            f"**Up to +20% success.** The largest vvl-over-jacobian gain anywhere in the "
            f"grid is {signed(largest[1].value, ' points', 1)} ({largest[0].point.label}); a "
            f"gain of 20 points or more appears at {len(twenty)} of {total} settings"
            + (f", {_count(twenty, HOLDS)} of them without vvl being significantly worse "
               "than jacobian anywhere else in the setting (the rule's other half)"
               if twenty else "")
            + f". The claim holds at {_count(gain, HOLDS)} of {total} settings and partly "
            f"at {_count(gain, PARTLY)}; best: {_best(gain)}, {gain[0][1].short}.")
    measured = [(oo, cc) for oo, cc in its if not math.isnan(cc.value)]
    if measured:
        lowest = max(measured, key=lambda oc: oc[1].value)
        text.append(
            f"**40-80% fewer iterations.** It holds at {_count(its, HOLDS)} of {total} "
            f"settings and partly at {_count(its, PARTLY)}; best: {_best(its)}, median "
            f"change of vvl's mean iterations against jacobian's {its[0][1].short}. The "
            f"lowest median change anywhere is {lowest[1].short} ({lowest[0].point.label}; "
            f"{lowest[1].verdict}).")
    if thirty:
        within = [o.point for o, c in thirty if c.verdict == HOLDS]
        betas = sorted({p.beta for p in within})
        text.append(
            f"**VVL within 30 iterations** (the validation case, on perturbed starts). It "
            f"holds at {len(within)} of {total} settings"
            + (f" (beta {', '.join(f'{b:g}' for b in betas)})" if within else "")
            + f" and partly at {_count(thirty, PARTLY)}; best: {_best(thirty)}, "
            f"{thirty[0][1].short}.")
    counts = {o.point.name: sum(o.holds(h) for h in HEADLINE_CLAIMS) for o in complete}
    top = max(counts.values())
    best = [o for o in complete if counts[o.point.name] == top]
    if top == len(HEADLINE_CLAIMS):
        text.append(f"**Together.** All three headline claims hold at "
                    f"{'; '.join(o.point.label for o in best)}.")
    else:
        def held(o: PointOutcome) -> str:
            names = [short for short, h in zip(("+20% success", "fewer iterations",
                                                "within 30"), HEADLINE_CLAIMS, strict=True)
                     if o.holds(h)]
            return ", ".join(names) or "none"

        examples = "; ".join(f"{o.point.label}: {held(o)}" for o in best[:4])
        text.append(f"**Together.** No single setting makes the three headline claims hold "
                    f"together: the most any setting reaches is {top} of 3, at {len(best)} of "
                    f"{total} settings ({examples}{'; ...' if len(best) > 4 else ''}).")
    return ["\n\n".join(text)]


def _best_per_claim(outcomes: list[PointOutcome]) -> list[str]:
    """A row per claim: at how many settings it holds, and the best setting with what was
    measured there."""
    complete = [o for o in outcomes if o.claims and not o.missing]
    if not complete:
        return []
    lines = ["### The best setting for each claim", "",
             f"Over the {len(complete)} settings with complete results; {RANKING}.",
             "", "| claim | holds at | partly at | best setting | measured there |",
             "| --- | --- | --- | --- | --- |"]
    for claim in (c.claim for c in complete[0].claims):
        ranked = _ranked(complete, claim)
        if not ranked:
            continue
        lines.append(f"| {claim} | {_count(ranked, HOLDS)} | {_count(ranked, PARTLY)} | "
                     f"{_best(ranked)} | {ranked[0][1].measurement} |")
    lines.append("")
    return lines


def _power(outcomes: list[PointOutcome]) -> list[str]:
    cells = [(o, n) for o in outcomes for n in o.gains]
    if not cells:
        return []
    trials = min(o.trials[n] for o, n in cells)
    disc = [o.discordant[n] for o, n in cells]
    delta = DETECT_PP / 100
    powers = [mcnemar_power(o.trials[n], max(o.discordant[n], delta), delta) for o, n in cells]
    detectable = [mcnemar_detectable(o.trials[n], o.discordant[n]) for o, n in cells]
    worst = max(detectable)
    return [
        "## Power", "",
        f"{trials:,} or more paired targets per (setting, n). vvl and jacobian disagree on "
        f"{100 * min(disc):.0f}% to {100 * max(disc):.0f}% of them (at the heat map's limit and "
        f"tolerance). With that, McNemar's test at p < 0.01 finds a {DETECT_PP:g}-point "
        f"difference with power {math.floor(100 * min(powers))}% or more (median "
        f"{math.floor(100 * float(np.median(powers)))}%; Connor's normal approximation), and "
        f"at 80% power it detects differences of {math.ceil(1000 * worst) / 10:.1f} points "
        "or more in every (setting, n)"
        + ("" if min(powers) >= 0.8 else
           " -- too few targets for the question: use `--preset full`") + ".", ""]


def _headline_table(outcomes: list[PointOutcome]) -> list[str]:
    lines = ["## Headline claims at every setting", "",
             "| beta | theta range | vvl start | +20% success: largest gain | 40-80% fewer "
             "iterations: median change | within 30: vvl from perturbed starts of the validation "
             "case | claims holding |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for o in outcomes:
        p = o.point
        if not o.claims or o.missing:
            lines.append(f"| {p.beta:g} | U({p.theta_range[0]:.3g}, {p.theta_range[1]:.3g}) | "
                         f"{p.length_ratio:.3g} L | (incomplete) | | | |")
            continue
        cols = [", ".join(x for x in (c.short, c.verdict) if x) if c else "-"
                for c in (o.verdict(h) for h in HEADLINE_CLAIMS)]
        testable = [c for c in o.claims if c.verdict != NA]
        held = sum(c.verdict == HOLDS for c in testable)
        lines.append(f"| {p.beta:g} | U({p.theta_range[0]:.3g}, {p.theta_range[1]:.3g}) | "
                     f"{p.length_ratio:.3g} L | {' | '.join(cols)} | {held} of "
                     f"{len(testable)} |")
    lines.append("")
    return lines


def _every_claim(outcomes: list[PointOutcome]) -> list[str]:
    lines = ["## Every claim at every setting", ""]
    rules: list[Claim] = []
    for o in outcomes:
        if not o.claims:
            continue
        rules = rules or list(o.claims)
        lines += [f"<details><summary>{o.point.label}</summary>", "",
                  *claims_table(list(o.claims)), "", "</details>", ""]
    if rules:
        lines += ["Rules (the same at every setting):", ""]
        lines += [f"- {c.claim}: {c.rule}" for c in rules]
        lines.append("")
    return lines
