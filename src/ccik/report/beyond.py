"""Beyond the paper: what makes lm work (ablations) and harder targets, computed live.

Ablations rerun variants of the methods on the first targets of the stored
study (group 0), so their numbers are comparable with the study's. The
harder range draws fresh seeded targets with theta_i ~ U(0, pi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import ccik
from ccik.report.data import StudyData
from ccik.study.sampling import joint_space_samples, targets_from_joints


@dataclass(frozen=True)
class Variant:
    """A method with options, as tried while designing lm."""

    label: str
    method: str
    options: dict[str, Any] = field(default_factory=dict)
    idea: str = ""


VARIANTS = [
    Variant("lm (auto)", "lm", {}, "ccik's method with its defaults"),
    Variant("lm without restarts", "lm", {"patience": 0}, "seeded restarts off"),
    Variant("lm without the bending bound", "lm", {"bending_limit": math.inf},
            "segments may coil"),
    Variant("lm, damping floor 1e-6", "lm", {"lm_floor": 1e-6},
            "the floor usually recommended for rigid arms"),
    Variant("lm, Sugihara's scale 1", "lm", {"lm_scale": 1.0}, "lambda = e_V^2 / 2 + 1e-12"),
    Variant("dls, full steps", "dls", {"beta": 1.0}, "fixed damping 0.01, beta = 1"),
    Variant("jacobian, full steps", "jacobian", {"beta": 1.0}, "Gauss-Newton, beta = 1"),
    Variant("vvl, full steps", "vvl", {"beta": 1.0}, "beta = 1"),
    Variant("vvl, beta 0.3", "vvl", {"beta": 0.3},
            "the step at which vvl solves the validation case"),
]


@dataclass(frozen=True)
class Outcome:
    """Success of one variant for one n, ccik's criterion."""

    within_100: float
    within_500: float
    median_iterations: float
    coiled_solutions: float


def _outcome(batch: ccik.BatchResult, tol_index: int, limits: tuple[int, int]) -> Outcome:
    hits = batch.first_hit[:, tol_index]
    ok_short = (hits >= 0) & (hits <= limits[0])
    ok_long = (hits >= 0) & (hits <= limits[1])
    med = float(np.median(hits[ok_long])) if ok_long.any() else math.nan
    coiled = float(batch.coiled[batch.success].mean()) if batch.success.any() else math.nan
    return Outcome(100 * ok_short.mean(), 100 * ok_long.mean(), med, 100 * coiled)


def study_targets(data: StudyData, n: int, count: int) -> np.ndarray:
    """The first ``count`` stored targets of (n, group 0), as poses."""
    runs = data.runs(n, data.protocol.methods[0])
    pick = np.flatnonzero(runs.group == 0)[:count]
    robot = data.protocol.robot(n)
    return targets_from_joints(robot, runs.theta[pick], runs.phi[pick])


def _run(data: StudyData, robot: ccik.Robot, targets: np.ndarray, method: str,
         options: dict[str, Any]) -> Outcome:
    """One method with the protocol's options (and overrides) at the smallest tolerance."""
    p = data.protocol
    tol = min(p.tolerances)
    batch = ccik.solve_batch(robot, targets, method, tol=tol, tols=[tol],
                             **{**p.solve_options(), **options})
    return _outcome(batch, 0, (100, max(p.iteration_limits)))


def ablation(data: StudyData, count: int) -> dict[tuple[str, int], Outcome]:
    """Every variant on the first ``count`` stored targets per n (tol = the smallest)."""
    p = data.protocol
    out = {}
    for n in p.segments:
        robot = p.robot(n)
        targets = study_targets(data, n, count)
        for v in VARIANTS:
            out[(v.label, n)] = _run(data, robot, targets, v.method, v.options)
    return out


def harder_targets(data: StudyData, count: int,
                   theta_range: tuple[float, float] = (0.0, math.pi),
                   ) -> dict[tuple[str, int], Outcome]:
    """Every study method on ``count`` fresh targets per n with theta ~ U(0, pi)."""
    p = data.protocol
    out = {}
    for n in p.segments:
        robot = p.robot(n)
        rng = np.random.default_rng(np.random.SeedSequence(p.seed, spawn_key=(n, 9999)))
        theta, phi = joint_space_samples(rng, count, n, theta_range, p.phi_range)
        targets = targets_from_joints(robot, theta, phi)
        for method in p.methods:
            out[(method, n)] = _run(data, robot, targets, method, {})
    return out


SCALES = (1e-3, 0.04, 1.0, 1e3)
"""Factors applied to the study's segment lengths in the scale table."""


def by_scale(data: StudyData, count: int) -> dict[tuple[float, int], Outcome]:
    """lm on the first ``count`` stored targets per n, the robot and targets scaled by
    each of :data:`SCALES` (the protocol's options, so at scale 1 it is the study)."""
    p = data.protocol
    out = {}
    for n in p.segments:
        base = p.robot(n)
        runs = data.runs(n, p.methods[0])
        pick = np.flatnonzero(runs.group == 0)[:count]
        for s in SCALES:
            robot = ccik.Robot(base.lengths * s)
            targets = targets_from_joints(robot, runs.theta[pick], runs.phi[pick])
            out[(s, n)] = _run(data, robot, targets, "lm", {})
    return out


def section(data: StudyData, count: int) -> list[str]:
    """The markdown section of the report."""
    p = data.protocol
    tol = min(p.tolerances)
    ns = list(p.segments)
    abl = ablation(data, count)
    hard = harder_targets(data, count)
    base = "lm (auto)"
    lines = [
        "## Beyond the paper: an IK that practically never fails", "",
        "ccik's `lm` (what `method=\"auto\"` and the default of `ccik.solve` run) is "
        "Levenberg-Marquardt with Sugihara's error-scaled damping "
        "`lambda = 0.1 e_V^2 / 2 + 1e-12` and full steps: strong damping far from a "
        "solution, Gauss-Newton near one. Every bending angle is kept within "
        "`|kappa_i l_i| <= 2 pi`, and when `e_V` has not halved for 15 iterations the run "
        "restarts from a random configuration drawn from a seed (bending angles in "
        "[-pi, pi]); restarts count as iterations, and the result depends only on the "
        "target and the seed.", "",
        f"Each variant below was tried while designing it, on the first {count} stored "
        f"targets of group 0 for every n (the study's targets), tol {tol:g}, ccik's "
        "criterion: success within 100 / 500 iterations [%], median iterations of the "
        "solved, and the share of solutions that are coiled [%].", "",
        "| variant | idea | " + " | ".join(f"n = {n}" for n in ns) + " |",
        "| --- | --- | " + " | ".join("---" for _ in ns) + " |"]
    for v in VARIANTS:
        cells = []
        for n in ns:
            o = abl[(v.label, n)]
            med = "-" if math.isnan(o.median_iterations) else f"{o.median_iterations:.0f}"
            coil = "-" if math.isnan(o.coiled_solutions) else f"{o.coiled_solutions:.0f}"
            cells.append(f"{o.within_100:.1f} / {o.within_500:.2f} / {med} / {coil}")
        lines.append(f"| {v.label} | {v.idea} | " + " | ".join(cells) + " |")
    worst = min(abl[(base, n)].within_500 for n in ns)
    worst_100 = min(abl[(base, n)].within_100 for n in ns)
    worst_med = max(abl[(base, n)].median_iterations for n in ns)

    def worst_case(label: str) -> str:
        n_min = min(ns, key=lambda n: abl[(label, n)].within_500)
        rate = abl[(label, n_min)].within_500
        return f"{label}: {rate:.2f}%" + (f" (n = {n_min})" if rate < 100.0 else " for every n")

    lines += ["", f"With its defaults lm solves at least {worst:.2f}% of these targets within "
              f"{max(p.iteration_limits)} iterations and {worst_100:.1f}% within 100 for every "
              f"n, with a median of at most {worst_med:.0f} iterations. The lowest success "
              f"within {max(p.iteration_limits)} iterations over n of each variant: "
              + "; ".join(worst_case(v.label) for v in VARIANTS[1:]) + ". (lm takes full "
              "steps and ignores beta.)", ""]
    lines += ["### Harder targets: theta ~ U(0, pi)", "",
              f"{count} fresh targets per n with bending angles up to pi (same protocol "
              "otherwise); success within 100 / 500 iterations [%], median iterations, coiled "
              "solutions [%]:", "",
              "| method | " + " | ".join(f"n = {n}" for n in ns) + " |",
              "| --- | " + " | ".join("---" for _ in ns) + " |"]
    for method in p.methods:
        cells = []
        for n in ns:
            o = hard[(method, n)]
            med = "-" if math.isnan(o.median_iterations) else f"{o.median_iterations:.0f}"
            coil = "-" if math.isnan(o.coiled_solutions) else f"{o.coiled_solutions:.0f}"
            cells.append(f"{o.within_100:.1f} / {o.within_500:.2f} / {med} / {coil}")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    lines.append("")
    lines += _scale_section(data, count)
    return lines


def _scale_section(data: StudyData, count: int) -> list[str]:
    ns = list(data.protocol.segments)
    table = by_scale(data, count)
    lines = ["### Any length unit", "",
             f"lm on the first {count} stored targets of group 0 per n, with the robot and "
             "its targets scaled by s (segment lengths s times the study's): the kernel works "
             "in lengths divided by the mean segment length, so a robot in metres, "
             "millimetres or unit lengths takes the same iterations. Success within 100 / 500 "
             "iterations [%] and median iterations:", "",
             "| scale s | " + " | ".join(f"n = {n}" for n in ns) + " |",
             "| --- | " + " | ".join("---" for _ in ns) + " |"]
    for s in SCALES:
        cells = []
        for n in ns:
            o = table[(s, n)]
            med = "-" if math.isnan(o.median_iterations) else f"{o.median_iterations:.0f}"
            cells.append(f"{o.within_100:.1f} / {o.within_500:.2f} / {med}")
        lines.append(f"| {s:g} | " + " | ".join(cells) + " |")
    lines.append("")
    return lines
