"""The paper's Fig. "fig1": success rate against the iteration limit, every n."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ccik.report.style import TOL_STYLES, method_color, new_figure, styled
from ccik.study.data import StudyData
from ccik.study.stats import wilson_bounds


def success_curve(hits: np.ndarray, max_iter: int) -> tuple[np.ndarray, np.ndarray]:
    """Iteration limits 0..max_iter and the count of trials met by each."""
    valid = hits[(hits >= 0) & (hits <= max_iter)]
    counts = np.bincount(valid, minlength=max_iter + 1)[: max_iter + 1]
    return np.arange(max_iter + 1), np.cumsum(counts)


@styled
def success_curves(data: StudyData, criterion: str = "success") -> Figure:
    """One panel per n: success [%] against the iteration limit, per method and
    tolerance, with 95% Wilson bands; pale vertical bars mark the protocol's
    limits (the tolerances' line styles include dotted)."""
    p = data.protocol
    ns = list(p.segments)
    cols = min(3, len(ns))
    rows = math.ceil(len(ns) / cols)
    fig = new_figure(4.0 * cols, 3.2 * rows)
    axes = fig.subplots(rows, cols, squeeze=False, sharey=True)
    for ax in axes.flat[len(ns):]:
        ax.set_visible(False)
    for ax, n in zip(axes.flat, ns, strict=False):
        for method in p.methods:
            if not data.has(n, method):
                continue
            runs = data.runs(n, method)
            hits = runs.first_hit if criterion == "success" else runs.pose_first_hit
            total = len(runs.trial)
            for j, _tol in enumerate(p.tolerances):
                x, k = success_curve(hits[:, j], p.max_iter)
                lo, hi = wilson_bounds(k, total)
                color = method_color(method)
                ax.fill_between(x[1:], 100 * lo[1:], 100 * hi[1:], color=color, alpha=0.15,
                                linewidth=0)
                ax.plot(x[1:], 100 * k[1:] / total, color=color,
                        linestyle=TOL_STYLES.get(j, "-"), linewidth=1.3)
        for limit in p.iteration_limits:
            ax.axvline(limit, color="0.88", linestyle="-", linewidth=3.0, zorder=0)
        ax.set_xscale("log")
        ax.set_xlim(1, p.max_iter)
        ax.set_ylim(0, 100)
        ax.set_title(f"{n} segments")
        ax.set_xlabel("iteration limit")
        ax.set_ylabel("success rate [%]")
    handles = [Line2D([], [], color=method_color(m), label=m) for m in p.methods]
    handles += [Line2D([], [], color="0.3", linestyle=TOL_STYLES.get(j, "-"),
                       label=f"tol {t:g}") for j, t in enumerate(p.tolerances)]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles))
    what = "pose and lengths back at L" if criterion == "success" else "pose only (the paper's)"
    fig.suptitle(f"Success rate against the iteration limit ({what}); bands: 95% Wilson")
    return fig
