"""Beyond the paper: failures split into coiled and not coiled; coiled successes."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ccik.report.style import method_color, new_figure, styled
from ccik.study.data import StudyData


@styled
def failure_split(data: StudyData, limit: int = 500, tol: float = 1e-8) -> Figure:
    """Stacked bars per n and method: failed and coiled (some |kappa l| > 2 pi at the
    end, hatched), failed and not coiled (solid), as a share of all trials."""
    p = data.protocol
    j = data.tol_index(tol)
    methods, ns = list(p.methods), list(p.segments)
    fig = new_figure(7.5, 3.6)
    ax = fig.subplots()
    width = 0.8 / len(methods)
    x = np.arange(len(ns))
    for i, method in enumerate(methods):
        coiled, straight = [], []
        for n in ns:
            runs = data.runs(n, method)
            failed = ~runs.solved(limit, j)
            coiled.append(100 * np.mean(failed & runs.coiled))
            straight.append(100 * np.mean(failed & ~runs.coiled))
        pos = x + (i - (len(methods) - 1) / 2) * width
        color = method_color(method)
        ax.bar(pos, straight, width, color=color)
        ax.bar(pos, coiled, width, bottom=straight, color="white", edgecolor=color, hatch="////")
    ax.set_xticks(x, [str(n) for n in ns])
    ax.set_xlabel("number of segments n")
    ax.set_ylabel("failed trials [% of all]")
    ax.set_title(f"Failures within {limit} iterations at tol {tol:g}: coiled (hatched) or not")
    handles = [Patch(color=method_color(m), label=m) for m in methods]
    handles.append(Patch(facecolor="white", edgecolor="0.3", hatch="////", label="coiled"))
    ax.legend(handles=handles, loc="upper right")
    return fig


@styled
def criteria_comparison(data: StudyData, tol: float = 1e-8, limits: tuple[int, ...] = (30, 500),
                        ) -> Figure:
    """Success under ccik's criterion (pose and lengths; solid) next to the paper's
    (pose only; hatched), per n and method."""
    p = data.protocol
    j = data.tol_index(tol)
    methods, ns = list(p.methods), list(p.segments)
    fig = new_figure(5.5 * len(limits), 4.2)
    axes = fig.subplots(1, len(limits), squeeze=False, sharey=True)[0]
    width = 0.8 / (2 * len(methods))
    x = np.arange(len(ns))
    for ax, limit in zip(axes, limits, strict=True):
        for i, method in enumerate(methods):
            color = method_color(method)
            ours = [100 * data.runs(n, method).solved(limit, j).mean() for n in ns]
            pose = [100 * data.runs(n, method).solved(limit, j, "pose").mean() for n in ns]
            base = x + (2 * i - len(methods) + 0.5) * width
            ax.bar(base, ours, width, color=color)
            ax.bar(base + width, pose, width, color="white", edgecolor=color, hatch="\\\\\\\\")
        ax.set_xticks(x, [str(n) for n in ns])
        ax.set_xlabel("number of segments n")
        ax.set_ylabel("success rate [%]")
        ax.set_ylim(0, 105)
        ax.set_title(f"within {limit} iterations, tol {tol:g}")
    handles = [Patch(color=method_color(m), label=m) for m in methods]
    handles += [Patch(color="0.4", label="pose and lengths (ccik)"),
                Patch(facecolor="white", edgecolor="0.3", hatch="\\\\\\\\",
                      label="pose only (the paper)")]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=7,
               frameon=False)  # below the bars, not over them
    return fig
