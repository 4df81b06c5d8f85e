"""An animated GIF of one IK run in 3D (``ccik demo --gif``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

import ccik
from ccik import paper_case
from ccik.report.style import FAILURE_COLOR, TARGET_COLOR, method_color, new_figure, styled
from ccik.solvers.result import COIL_ANGLE


@styled
def ik_animation(path: Path, res: ccik.IKResult, beta: float, frames: int = 60,
                 fps: int = 8, *, robot: ccik.Robot | None = None,
                 goal: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> None:
    """Write a GIF of the traced run ``res`` of the paper's validation case (from
    :func:`ccik.experiments.validation_case.traced_run` with step factor ``beta``), or of
    a run on ``robot`` towards the configuration ``goal`` = (kappa, phi, lengths).

    The backbone is drawn at every iteration up to the last (at most ``frames`` of them,
    evenly spaced, the first and the last always included, so a long run is shown to its
    end), the target in green, segments bent past the coil angle in vermillion (orange-red)
    with a legend; the title gives the iteration, e_V and the virtual lengths.
    """
    if robot is None:
        robot = paper_case.robot()
        goal = (paper_case.KAPPA, paper_case.PHI, robot.lengths)
    assert goal is not None
    method = res.method
    h = res.history
    if h is None:
        raise ValueError("ik_animation needs a run traced with history=True")
    assert h is not None
    shown = np.unique(np.linspace(0, res.iterations, min(frames, res.iterations + 1))
                      .round().astype(int))
    fig = new_figure(5.0, 5.0)
    ax = fig.add_subplot(projection="3d")
    goal_points = robot.backbone(*goal, points_per_segment=40)
    reach = 0.75 * robot.total_length
    unit = robot.unit or "L"

    def draw(frame: int) -> None:
        k = int(shown[frame])
        ax.clear()
        for i, line in enumerate(goal_points):
            ax.plot(*line.T, color=TARGET_COLOR, linewidth=2.2,
                    label="target configuration" if i == 0 else None)
        pts = robot.backbone(h.kappa[k], h.phi[k], np.maximum(h.lengths[k], 1e-9),
                             points_per_segment=40)
        labelled = set()
        for seg, line in enumerate(pts):
            coiled = bool(abs(h.kappa[k, seg] * h.lengths[k, seg]) > COIL_ANGLE)
            label = (f"coiled segment (|kappa l| > {COIL_ANGLE:.3g} rad)" if coiled
                     else f"{method} iterate")
            ax.plot(*line.T, color=FAILURE_COLOR if coiled else method_color(method),
                    linewidth=2.0, label=None if label in labelled else label)
            labelled.add(label)
        ax.legend(loc="upper left", fontsize=7, frameon=False)
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_zlim(-reach, reach)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel(f"x [{unit}]")
        ax.set_ylabel(f"y [{unit}]")
        ax.set_zlabel(f"z [{unit}]")
        lengths = np.array2string(h.lengths[k], precision=3)
        step = "full steps" if method == "lm" else f"beta {beta:g}"
        ax.set_title(f"{method}, {step}: iteration {k} of {res.iterations} "
                     f"({res.status.name}), e_V = {h.error[k]:.2e}\n"
                     f"lengths {lengths} {unit}", fontsize=8)

    anim = FuncAnimation(fig, draw, frames=len(shown), interval=1000 / fps)
    anim.save(str(path), writer=PillowWriter(fps=fps))
