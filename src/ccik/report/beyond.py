"""The report's "beyond the paper" section: lm's ablations, harder targets and units,
written from :class:`ccik.experiments.report_runs.ReportRuns` (a part whose outputs are
not stored is left out, with a line saying so)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ccik.experiments.ablations import VARIANTS
from ccik.experiments.outcome import Outcome
from ccik.experiments.report_runs import LMRuns
from ccik.experiments.scales import SCALES
from ccik.study.data import StudyData


def section(data: StudyData, runs: LMRuns) -> list[str]:
    """The markdown section of the report."""
    p = data.protocol
    ns = list(p.segments)
    count = runs.targets_per_n
    abl, hard = runs.ablation, runs.harder
    lm = p.options.lm
    lines = [
        "## Beyond the paper: an IK that practically never fails", "",
        "ccik's `lm` (what `method=\"auto\"` and the default of `ccik.solve` run) is "
        "Levenberg-Marquardt `dx = J^T (J J^T + lambda I)^-1 V_D` with Sugihara's "
        f"error-scaled damping `lambda = {lm.scale:g} e_V^2 / 2 + {lm.floor:g}` and full "
        "steps: strong damping far from a solution, Gauss-Newton near one. Every bending "
        f"angle is kept within `|kappa_i l_i| <= {lm.bending_limit:.4g}` rad, and when `e_V` "
        f"has not halved for {lm.patience} iterations the run restarts from a random "
        "configuration drawn from a seed (bending angles within "
        f"+-{min(lm.restart_range, lm.bending_limit):.4g} rad); restarts count as "
        "iterations, and the result depends only on the target and the seed.", ""]
    lines += (_ablation_section(data, abl, count) if abl is not None
              else _not_stored("Its ablations"))
    lines += ["### Harder targets: theta ~ U(0, pi)", ""]
    if hard is None:
        lines += _not_stored("This experiment")
    else:
        lines += [f"{count} fresh targets per n with bending angles up to pi (same protocol "
                  "otherwise); success within 100 / 500 iterations [%], median iterations, "
                  "coiled solutions [%]:", "",
                  *_grid(["method"], ns, [(m, m) for m in p.methods],
                         lambda method, n: _cell(hard[(method, n)])), ""]
    lines += _scale_section(data, runs.scales, count)
    return lines


def _not_stored(what: str) -> list[str]:
    return [f"{what}: not in the stored results (see the top of the report).", ""]


def _ablation_section(data: StudyData, abl: dict[tuple[str, int], Outcome],
                      count: int) -> list[str]:
    p = data.protocol
    tol = min(p.tolerances)
    ns = list(p.segments)
    base = "lm (auto)"
    lines = [
        f"Each variant below was tried while designing it, on the first {count} stored "
        f"targets of group 0 for every n (the study's targets), tol {tol:g}, ccik's "
        "criterion: success within 100 / 500 iterations [%], median iterations of the "
        "solved, and the share of solutions that are coiled [%].", "",
        *_grid(["variant", "idea"], ns, [(v.label, f"{v.label} | {v.idea}") for v in VARIANTS],
               lambda label, n: _cell(abl[(label, n)]))]
    worst = min(abl[(base, n)].within_long for n in ns)
    worst_100 = min(abl[(base, n)].within_short for n in ns)
    worst_med = max(abl[(base, n)].median_iterations for n in ns)

    def worst_case(label: str) -> str:
        n_min = min(ns, key=lambda n: abl[(label, n)].within_long)
        rate = abl[(label, n_min)].within_long
        return f"{label}: {rate:.2f}%" + (f" (n = {n_min})" if rate < 100.0 else " for every n")

    solves = ("every one" if worst == 100.0 else f"at least {worst:.2f}%")
    lines += ["", f"With its defaults lm solves {solves} of these targets within "
              f"{max(p.iteration_limits)} iterations and {worst_100:.1f}% within 100 for every "
              f"n, with a median of at most {worst_med:.0f} iterations. The lowest success "
              f"within {max(p.iteration_limits)} iterations over n of each variant: "
              + "; ".join(worst_case(v.label) for v in VARIANTS[1:]) + ". (lm takes full "
              "steps and ignores beta.)", ""]
    return lines


def _scale_section(data: StudyData, table: dict[tuple[float, int], Outcome] | None,
                   count: int) -> list[str]:
    ns = list(data.protocol.segments)
    if table is None:
        return ["### Any length unit", "", *_not_stored("This experiment")]
    lines = ["### Any length unit", "",
             f"lm on the first {count} stored targets of group 0 per n, with the robot and "
             "its targets scaled by s (segment lengths s times the study's): the kernel works "
             "in lengths divided by the mean segment length, so a robot in metres, "
             "millimetres or unit lengths takes the same iterations. Success within 100 / 500 "
             "iterations [%] and median iterations:", "",
             *_grid(["scale s"], ns, [(s, f"{s:g}") for s in SCALES],
                    lambda s, n: _cell(table[(s, n)], coiled=False)), ""]
    return lines


def _grid(first: list[str], ns: list[int], rows: list[tuple[Any, str]],
          cell: Callable[[Any, int], str]) -> list[str]:
    """A markdown table with the columns ``first`` then one per n; ``rows`` are
    ``(key, leading cells)`` and ``cell(key, n)`` fills the rest."""
    head = ["| " + " | ".join([*first, *(f"n = {n}" for n in ns)]) + " |",
            "|" + " --- |" * (len(first) + len(ns))]
    return head + [f"| {lead} | " + " | ".join(cell(key, n) for n in ns) + " |"
                   for key, lead in rows]


def _cell(o: Outcome, coiled: bool = True) -> str:
    """"short / long / median [/ coiled]" of one outcome, "-" for undefined values."""
    med = "-" if math.isnan(o.median_iterations) else f"{o.median_iterations:.0f}"
    text = f"{o.within_short:.1f} / {o.within_long:.2f} / {med}"
    if not coiled:
        return text
    coil = "-" if math.isnan(o.coiled_solutions) else f"{o.coiled_solutions:.0f}"
    return f"{text} / {coil}"
