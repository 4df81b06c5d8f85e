"""The paper's Fig. "mechanism": the 4-segment validation case as 3D backbones."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.axes3d import Axes3D

import ccik
from ccik import paper_case
from ccik.experiments.validation_case import CaseRun, ValidationCase, first_coiled
from ccik.report.style import FAILURE_COLOR, TARGET_COLOR, method_color, new_figure, styled
from ccik.solvers.result import COIL_ANGLE

SNAPSHOT_EVERY = 6
SNAPSHOT_UNTIL = 60


def _reach(robot: ccik.Robot, runs: tuple[CaseRun, ...]) -> tuple[np.ndarray, float]:
    """The centre (3,) and half-width of the smallest cube (with a 5% margin) holding the
    target and every drawn snapshot: the 3D panels share it, so they compare at one scale
    and the robot fills them (issue 26, item 22: a cube about the origin left it in a
    corner)."""
    pts = [robot.backbone(paper_case.KAPPA, paper_case.PHI).reshape(-1, 3)]
    for run in runs:
        h = run.result.history
        assert h is not None
        last = min(run.result.iterations, SNAPSHOT_UNTIL)
        for k in range(0, last + 1, SNAPSHOT_EVERY):
            pts.append(robot.backbone(h.kappa[k], h.phi[k], np.maximum(h.lengths[k], 1e-9))
                       .reshape(-1, 3))
    every = np.concatenate(pts)
    low, high = every.min(axis=0), every.max(axis=0)
    return (low + high) / 2, float(max(0.5, 1.05 * (high - low).max() / 2))


def _label_axes(ax: Axes3D, reach: tuple[np.ndarray, float]) -> None:
    ax.set_xlabel("x [L]")
    ax.set_ylabel("y [L]")
    ax.set_zlabel("z [L]")
    centre, half = reach
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.tick_params(labelsize=6)


def _draw(ax: Axes3D, robot: ccik.Robot, kappa: np.ndarray, phi: np.ndarray,
          lengths: np.ndarray, color: str, alpha: float, width: float) -> None:
    pts = robot.backbone(kappa, phi, np.maximum(lengths, 1e-9), points_per_segment=48)
    for seg, line in enumerate(pts):
        coiled = abs(kappa[seg] * lengths[seg]) > COIL_ANGLE
        ax.plot(*line.T, color=FAILURE_COLOR if coiled else color, alpha=1.0 if coiled else alpha,
                linewidth=width * (1.5 if coiled else 1.0))


def _target(ax: Axes3D, robot: ccik.Robot) -> None:
    pts = robot.backbone(paper_case.KAPPA, paper_case.PHI, points_per_segment=48)
    for line in pts:
        ax.plot(*line.T, color=TARGET_COLOR, linewidth=2.4)


def _snapshots(ax: Axes3D, robot: ccik.Robot, run: CaseRun) -> None:
    h = run.result.history
    assert h is not None
    last = min(run.result.iterations, SNAPSHOT_UNTIL)
    steps = list(range(0, last + 1, SNAPSHOT_EVERY))
    color = method_color(run.method)
    for i, k in enumerate(steps):
        _draw(ax, robot, h.kappa[k], h.phi[k], h.lengths[k], color,
              alpha=0.35 + 0.65 * i / max(len(steps) - 1, 1), width=1.3)
    _target(ax, robot)
    res = run.result
    outcome = (f"converged in {res.iterations} iterations" if res.success else
               f"not converged after {res.iterations}, e_V = {res.error:.3g}")
    if res.coiled:
        outcome += f", coiled (max |kappa l| = {res.max_bending:.3g} rad)"
    note = f"(every {SNAPSHOT_EVERY} iterations up to {last})"
    if run.method == "vvl":
        means = ", ".join(f"{h.lengths[k].mean():.2f}" for k in steps[:5])
        note = f"(every {SNAPSHOT_EVERY} iterations; mean length {means}, ... L)"
    ax.set_title(f"{run.label}\n{outcome}\n{note}", fontsize=8)


@styled
def mechanism(case: ValidationCase) -> Figure:
    """(a) target; (b) jacobian from the straight start; (c) jacobian from a start
    bending away from the target, coiled segments in vermillion; (d) the first coiled
    configuration; (e) vvl from the straight start with lengths L/3; (f) e_V and
    vvl's virtual lengths per iteration (the runs of ``case``)."""
    robot = paper_case.robot()
    runs = case.mechanism
    beta = case.beta
    reach = _reach(robot, runs)
    fig = new_figure(13.5, 8.6)
    ax = fig.add_subplot(2, 3, 1, projection="3d")
    _target(ax, robot)
    ax.set_title("(a) target: kappa = [pi/2, pi/3, pi/4, pi/5],\n"
                 "phi = [pi/5, pi/4, pi/2, 3pi/4], l = 1", fontsize=8)
    _label_axes(ax, reach)  # every 3D panel on the same axes
    for slot, (run, letter) in enumerate(zip((runs[0], runs[1]), "bc", strict=True)):
        ax = fig.add_subplot(2, 3, 2 + slot, projection="3d")
        _snapshots(ax, robot, run)
        ax.set_title(f"({letter}) " + ax.get_title(), fontsize=8)
        _label_axes(ax, reach)
    ax = fig.add_subplot(2, 3, 4, projection="3d")
    coiled_at = first_coiled(runs[1].result)
    h = runs[1].result.history
    assert h is not None
    k = coiled_at if coiled_at is not None else runs[1].result.iterations
    _draw(ax, robot, h.kappa[k], h.phi[k], h.lengths[k], method_color("jacobian"), 1.0, 1.6)
    _target(ax, robot)
    bend = np.abs(h.kappa[k] * h.lengths[k])
    ax.set_title(f"(d) deadlock: iteration {k} of (c),\nbending angles "
                 + ", ".join(f"{b:.1f}" for b in bend) + " rad", fontsize=8)
    _label_axes(ax, reach)
    ax = fig.add_subplot(2, 3, 5, projection="3d")
    _snapshots(ax, robot, runs[2])
    ax.set_title("(e) " + ax.get_title(), fontsize=8)
    _label_axes(ax, reach)
    ax = fig.add_subplot(2, 3, 6)
    for run, style in zip(runs, ("-", "--", "-"), strict=True):
        hist = run.result.history
        assert hist is not None
        ax.semilogy(hist.error, linestyle=style, color=method_color(run.method), label=run.label)
    ax.set_xlabel("iteration")
    ax.set_ylabel("pose error e_V")
    ax.set_xlim(0, 120)
    twin = ax.twinx()
    vh = runs[2].result.history
    assert vh is not None
    twin.plot(vh.lengths.mean(axis=1), color=method_color("vvl"), linestyle=":",
              label="vvl mean virtual length")
    twin.set_ylabel("vvl mean length [L]")
    twin.set_ylim(0, 1.2)
    twin.grid(False)
    ax.legend(loc="lower left", fontsize=7)
    twin.legend(loc="center right", fontsize=7)
    ax.set_title(f"(f) error per iteration (beta = {beta:g})", fontsize=8)
    fig.suptitle("The paper's validation case: snapshots every 6 iterations, target in green, "
                 "segments bent past 2 pi in vermillion")
    return fig
