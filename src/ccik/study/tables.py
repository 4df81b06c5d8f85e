"""Terminal tables of a study summary."""

from __future__ import annotations

import math

import pandas as pd
from rich.console import Console
from rich.table import Table

from ccik.study.protocol import Protocol
from ccik.study.summary import versus


def _pct(rate: float, lo: float, hi: float) -> str:
    return f"{100 * rate:.1f} ({100 * lo:.1f}-{100 * hi:.1f})"


def print_summary(console: Console, summary: pd.DataFrame, protocol: Protocol) -> None:
    """Success rates with 95% Wilson intervals, iterations, and vvl vs jacobian."""
    limits = sorted(protocol.iteration_limits)
    s = summary[summary.criterion == "success"]
    for tol in protocol.tolerances:
        table = Table(title=f"Success rate % (95% Wilson interval), tol {tol:g}, pose and "
                            "lengths back at L, by iteration limit", title_justify="left")
        table.add_column("n", justify="right")
        table.add_column("method")
        for limit in limits:
            table.add_column(f"<= {limit}", justify="right")
        table.add_column("iterations mean / median", justify="right")
        for n in protocol.segments:
            for method in protocol.methods:
                rows = s[(s.n_segments == n) & (s.method == method) & (s.tol == tol)]
                if rows.empty:
                    continue
                cells = []
                for limit in limits:
                    r = rows[rows.max_iter == limit].iloc[0]
                    cells.append(_pct(r.success_rate, r.ci_low, r.ci_high))
                last = rows[rows.max_iter == max(limits)].iloc[0]
                its = ("-" if math.isnan(last.mean_iterations) else
                       f"{last.mean_iterations:.1f} / {last.median_iterations:.0f}")
                table.add_row(str(n), method, *cells, its)
            table.add_section()
        console.print(table)
    if {"vvl", "jacobian"} <= set(protocol.methods):
        v = versus(summary, "vvl", "jacobian")
        table = Table(title="vvl against jacobian: success change (percentage points) / mean "
                            "iterations change (%), by tolerance and iteration limit",
                      title_justify="left")
        table.add_column("n", justify="right")
        table.add_column("tol", justify="right")
        for limit in limits:
            table.add_column(f"<= {limit}", justify="right")
        for n in protocol.segments:
            for tol in protocol.tolerances:
                sel = v[(v.n_segments == n) & (v.tol == tol)]
                found = dict(zip(sel.max_iter.to_numpy().tolist(),
                                 zip(sel.delta_pp.to_numpy().tolist(),
                                     sel.delta_iterations_pct.to_numpy().tolist(), strict=True),
                                 strict=True))
                cells = []
                for limit in limits:
                    if limit not in found:
                        cells.append("-")
                        continue
                    pp, pct = found[limit]
                    it = "-" if math.isnan(pct) else f"{pct:+.0f}%"
                    cells.append(f"{pp:+.1f} / {it}")
                table.add_row(str(n), f"{tol:g}", *cells)
        console.print(table)
