"""The summary of a batch of solves that the experiments report."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import ccik


@dataclass(frozen=True)
class Outcome:
    """Success of one method or variant on a set of targets (ccik's criterion); NaN
    throughout for no targets."""

    within_short: float
    """Solved within the short limit [%]."""
    within_long: float
    """Solved within the long limit [%]."""
    median_iterations: float
    """Median iterations of the solved (NaN if none)."""
    coiled_solutions: float
    """Share of the solutions that are coiled [%] (NaN if none)."""


def outcome(batch: ccik.BatchResult, tol_index: int, limits: tuple[int, int]) -> Outcome:
    """:class:`Outcome` of ``batch`` at the recorded tolerance ``tol_index`` within the
    (short, long) iteration ``limits``."""
    hits = batch.first_hit[:, tol_index]
    if hits.size == 0:  # no targets (a partial study lacks them): nothing measured
        return Outcome(math.nan, math.nan, math.nan, math.nan)
    ok_short = (hits >= 0) & (hits <= limits[0])
    ok_long = (hits >= 0) & (hits <= limits[1])
    med = float(np.median(hits[ok_long])) if ok_long.any() else math.nan
    coiled = float(batch.coiled[batch.success].mean()) if batch.success.any() else math.nan
    return Outcome(100 * ok_short.mean(), 100 * ok_long.mean(), med, 100 * coiled)


def solve_outcome(robot: ccik.Robot, targets: np.ndarray, method: str,
                  options: ccik.SolveOptions, short_limit: int = 100) -> Outcome:
    """Solve ``targets`` and summarise at ``options.tol`` within ``short_limit`` and
    ``options.max_iter`` iterations."""
    batch = ccik.solve_batch(robot, targets, method, options)
    return outcome(batch, batch.tols.index(options.tol), (short_limit, options.max_iter))
