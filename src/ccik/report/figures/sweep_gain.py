"""Heat maps of vvl's success gain over the benchmark Jacobian across a sweep's grid."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ccik.report.claims import Paired
from ccik.report.numbers import signed
from ccik.report.style import new_figure, styled
from ccik.study.sweep import SweepGrid, SweepPoint, ratio_text


@styled
def sweep_gain(grid: SweepGrid, gains: Mapping[str, Mapping[int, Paired]],
               limit: int, tol: float) -> Figure:
    """vvl minus jacobian success [pp] per (beta, n): a panel per (theta range, vvl length
    ratio). ``gains`` maps a point's name to its paired differences by n; cells without
    data are blank, significant ones (McNemar, p < 0.01) marked with a dot."""
    ns = list(grid.base.segments)
    rows, cols = grid.theta_ranges, grid.length_ratios
    values = [abs(d.delta_pp) for g in gains.values() for d in g.values()]
    vmax = max(5.0, 5.0 * math.ceil(max(values, default=5.0) / 5.0))
    fig = new_figure(2.2 + 2.6 * len(cols), 0.8 + 2.3 * len(rows))
    axes = np.atleast_2d(np.asarray(fig.subplots(len(rows), len(cols), squeeze=False,
                                                 sharex=True, sharey=True)))
    by_axes = {(p.theta_range, p.length_ratio, p.beta): p for p in grid.points}
    image = None
    for r, theta in enumerate(rows):
        for c, ratio in enumerate(cols):
            ax = axes[r, c]
            cells = np.full((len(grid.betas), len(ns)), np.nan)
            marks = np.zeros_like(cells, dtype=bool)
            for b, beta in enumerate(grid.betas):
                point: SweepPoint = by_axes[(theta, ratio, beta)]
                for k, n in enumerate(ns):
                    d = gains.get(point.name, {}).get(n)
                    if d is not None:
                        cells[b, k] = d.delta_pp
                        marks[b, k] = d.better or d.worse
            image = ax.imshow(cells, cmap="PuOr", vmin=-vmax, vmax=vmax, origin="lower",
                              aspect="auto")
            for b in range(len(grid.betas)):
                for k in range(len(ns)):
                    if not math.isnan(cells[b, k]):
                        text = signed(cells[b, k], "") + ("\u2022" if marks[b, k] else "")
                        ax.text(k, b, text, ha="center", va="center", fontsize=7,
                                color="white" if abs(cells[b, k]) > 0.6 * vmax else "black")
            ax.grid(False)
            ax.set_xticks(range(len(ns)), [str(n) for n in ns])
            ax.set_yticks(range(len(grid.betas)), [f"{b:g}" for b in grid.betas])
            ax.set_title(f"theta ~ U({theta[0]:.3g}, {theta[1]:.3g}), vvl {ratio_text(ratio)}")
            if r == len(rows) - 1:
                ax.set_xlabel("segments n")
            if c == 0:
                ax.set_ylabel("step factor beta")
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.8,
                     label=f"vvl - jacobian success [pp], {limit} iterations, tol {tol:g}")
    return fig
