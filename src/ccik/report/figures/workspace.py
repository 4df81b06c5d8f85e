"""Where the targets lie and which failed (as the paper's workspace figures): target tips
in 3D, failed trials in vermillion."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ccik.report.style import FAILURE_COLOR, SUCCESS_COLOR, new_figure, styled
from ccik.study.data import StudyData


@styled
def workspace_failures(data: StudyData, limit: int = 500, tol: float = 1e-4,
                       group: int = 0, max_points: int = 10_000) -> Figure:
    """Rows: methods; columns: n. Blue: solved targets' tips; vermillion: failed ones
    (within ``limit`` iterations at ``tol``), for one group of trials as in the paper."""
    p = data.protocol
    j = data.tol_index(tol)
    methods, ns = list(p.methods), list(p.segments)
    fig = new_figure(2.6 * len(ns), 2.7 * len(methods))
    for r, method in enumerate(methods):
        for c, n in enumerate(ns):
            ax = fig.add_subplot(len(methods), len(ns), r * len(ns) + c + 1, projection="3d")
            runs = data.runs(n, method)
            pick = np.flatnonzero(runs.group == group)[:max_points]
            tips = data.target_tips(n)[pick]
            failed = ~runs.solved(limit, j)[pick]
            ok = ~failed
            size = float(np.clip(2000.0 / max(len(pick), 1), 0.3, 6.0))
            ax.scatter(*tips[ok].T, s=size, color=SUCCESS_COLOR, alpha=0.5, linewidths=0,
                       rasterized=True)
            ax.scatter(*tips[failed].T, s=2 * size, color=FAILURE_COLOR, alpha=0.85,
                       linewidths=0, rasterized=True)
            ax.set_title(f"{method}, n = {n}: {failed.sum()} of {len(pick)} failed", fontsize=8)
            ax.set_xlabel("x [L]", fontsize=7, labelpad=-8)
            ax.set_ylabel("y [L]", fontsize=7, labelpad=-8)
            ax.set_zlabel("z [L]", fontsize=7, labelpad=-8)
            ax.tick_params(labelsize=5, pad=-3)
            ax.view_init(elev=18, azim=-60)
    fig.suptitle(f"Target tips (blue) and failed trials (vermillion): {limit} iterations, "
                 f"tol {tol:g}, group {group}; lengths in units of the segment length L")
    return fig
