"""The paper's Fig. "Fig": success at two iteration limits, grouped by n."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ccik.report.style import method_color, new_figure, styled
from ccik.study.data import StudyData
from ccik.study.stats import wilson_bounds


@styled
def success_bars(data: StudyData, limits: tuple[int, ...] = (30, 500), tol: float = 1e-4,
                 criterion: str = "success") -> Figure:
    """Grouped bars across n, one bar per method, with 95% Wilson error bars."""
    p = data.protocol
    j = data.tol_index(tol)
    methods = list(p.methods)
    ns = list(p.segments)
    fig = new_figure(5.0 * len(limits), 3.6)
    axes = fig.subplots(1, len(limits), squeeze=False, sharey=True)[0]
    width = 0.8 / len(methods)
    x = np.arange(len(ns))
    for ax, limit, letter in zip(axes, limits, "abcdef", strict=False):
        for i, method in enumerate(methods):
            rates, lows, highs = [], [], []
            for n in ns:
                runs = data.runs(n, method)
                ok = int(runs.solved(limit, j, criterion).sum())
                total = len(runs.trial)
                lo, hi = wilson_bounds(np.array(ok), total)
                rates.append(100 * ok / total)
                lows.append(100 * ok / total - 100 * float(lo))
                highs.append(100 * float(hi) - 100 * ok / total)
            ax.bar(x + (i - (len(methods) - 1) / 2) * width, rates, width,
                   color=method_color(method), label=method,
                   yerr=np.clip(np.array([lows, highs]), 0.0, None), capsize=2,
                   error_kw={"linewidth": 0.8})
        ax.set_xticks(x, [str(n) for n in ns])
        ax.set_xlabel("number of segments n")
        ax.set_ylabel("success rate [%]")
        ax.set_ylim(0, 105)
        ax.set_title(f"({letter}) within {limit} iterations, tol {tol:g}")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(methods))
    return fig
