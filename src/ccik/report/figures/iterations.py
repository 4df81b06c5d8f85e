"""Beyond the paper: distribution of iterations-to-converge (ECDF) per method."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ccik.report.style import method_color, new_figure, styled
from ccik.study.data import StudyData


@styled
def iterations_ecdf(data: StudyData, tol: float = 1e-8) -> Figure:
    """Per n: the fraction of *all* trials converged by each iteration (ccik's
    criterion at ``tol``), with the median of the converged ones marked."""
    p = data.protocol
    j = data.tol_index(tol)
    ns = list(p.segments)
    cols = min(3, len(ns))
    rows = math.ceil(len(ns) / cols)
    fig = new_figure(4.0 * cols, 3.0 * rows)
    axes = fig.subplots(rows, cols, squeeze=False, sharey=True)
    for ax in axes.flat[len(ns):]:
        ax.set_visible(False)
    for ax, n in zip(axes.flat, ns, strict=False):
        medians = []
        for method in p.methods:
            runs = data.runs(n, method)
            hits = runs.first_hit[:, j]
            done = np.sort(hits[hits >= 0])
            if done.size == 0:
                continue
            frac = np.arange(1, done.size + 1) / len(hits)
            ax.step(np.maximum(done, 1), 100 * frac, where="post", color=method_color(method))
            medians.append(f"{method} {np.median(done):.0f}")
        ax.set_xscale("log")
        ax.set_xlim(1, p.max_iter)
        ax.set_ylim(0, 100)
        ax.set_title(f"{n} segments; medians: " + ", ".join(medians), fontsize=8)
        ax.set_xlabel("iterations to converge")
        ax.set_ylabel("trials converged [%]")
    handles = [Line2D([], [], color=method_color(m), label=m) for m in p.methods]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles))
    fig.suptitle(f"Iterations to converge (tol {tol:g}, pose and lengths); the curves end at "
                 "each method's success rate")
    return fig
