"""Following a path: targets solved in order, each warm-started from the previous answer.

:func:`track` (``Solver.track``) solves target k from the answer to target k - 1 with
lm's restarts switched off, so a continuous, reachable path stays on one branch of
solutions. Only when that warm start fails does it restart: it solves the target from
the previous answer with restarts and from :data:`FALLBACK_SEEDS` random starts, and
keeps the successful answer nearest the previous one (in bending vectors
``w_i = kappa_i l_i (cos phi_i, sin phi_i)``, where straight segments and the two
descriptions of one arc coincide). Each step's change is the largest ``|w_i - w'_i|``
over the segments [rad], reported per step and as a maximum.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik.errors import ShapeError
from ccik.solvers.options import LMOptions, SolveOptions
from ccik.solvers.result import BatchResult, IKResult
from ccik.solvers.targets import as_targets

if TYPE_CHECKING:
    from ccik.solvers.solver import Solver

FALLBACK_SEEDS = 16
"""Random starts tried (besides the previous answer) when a warm start fails."""


@dataclass(frozen=True)
class TrackResult:
    """Outcome of :meth:`ccik.Solver.track` over N targets, in path order."""

    batch: BatchResult
    """The answers (a :class:`ccik.BatchResult`: configurations, success, errors)."""
    warm: NDArray[np.bool_]
    """(N,) solved by the warm start alone, without a restart."""
    step_change: NDArray[np.float64]
    """(N,) largest change of a segment's bending vector from the previous answer (the
    start for the first target) [rad]."""

    def __len__(self) -> int:
        return len(self.batch)

    @property
    def success_rate(self) -> float:
        return self.batch.success_rate

    @property
    def max_step_change(self) -> float:
        """The largest per-step change of any bending vector [rad]."""
        return float(self.step_change.max()) if len(self) else 0.0

    @property
    def restarts(self) -> int:
        """Targets whose warm start failed (solved, if at all, after a restart)."""
        return int((~self.warm).sum())


def bending_vectors(kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike) -> np.ndarray:
    """``w = kappa l (cos phi, sin phi)`` (..., n, 2) [rad]."""
    theta = np.asarray(kappa) * np.asarray(lengths)
    return np.stack([theta * np.cos(phi), theta * np.sin(phi)], axis=-1)


def track(solver: Solver, targets: ArrayLike, kappa0: ArrayLike | None,
          phi0: ArrayLike | None) -> TrackResult:
    """Solve ``targets`` (N, 4, 4) (or (N, 3) points for the position task) in order;
    the first from ``kappa0``, ``phi0`` (default straight)."""
    from ccik.solvers.solver import Solver

    TD = as_targets(targets, "targets", solver.task, 3)
    if TD.ndim != 3 or TD.shape[0] == 0:
        raise ShapeError(f"targets must be a non-empty path of shape (N, 4, 4); got shape "
                         f"{TD.shape}")
    opts = solver.options
    no_restarts = opts.replace(lm=_no_restarts(opts))
    warm = Solver(solver.robot, solver.method, no_restarts, secondary=solver.secondary)
    robot = solver.robot
    lengths = robot.lengths
    rng = np.random.default_rng(0)
    n = robot.n_segments
    result = warm.solve(TD[0], kappa0, phi0)
    start = warm._start  # the start as validated
    previous = bending_vectors(start[:n], start[n:2 * n], lengths)
    results: list[IKResult] = []
    warm_ok: list[bool] = []
    changes: list[float] = []
    for k in range(TD.shape[0]):
        if k > 0:
            result = warm._step_result(TD[k])
        ok = result.success
        if not ok:
            result = _nearest_solution(solver, TD[k], results[-1] if results else None,
                                       result, previous, rng)
            warm._remember(result)
        w = bending_vectors(result.kappa, result.phi, result.lengths)
        changes.append(float(np.linalg.norm(w - previous, axis=1).max()))
        previous = w
        results.append(result)
        warm_ok.append(ok)
    solver._remember(results[-1])
    frozen_warm = np.array(warm_ok)
    frozen_warm.flags.writeable = False
    step_change = np.array(changes)
    step_change.flags.writeable = False
    return TrackResult(BatchResult.from_results(results, opts.recorded_tols), frozen_warm,
                       step_change)


def _no_restarts(opts: SolveOptions) -> LMOptions:
    """lm's options with restarts off: a stall is never declared."""
    return replace(opts.lm, patience=opts.max_iter)


def _nearest_solution(solver: Solver, target: np.ndarray, last: IKResult | None,
                      failed: IKResult, previous: np.ndarray,
                      rng: np.random.Generator) -> IKResult:
    """The successful answer nearest ``previous`` (bending vectors (n, 2)) among solves
    from the last answer (with restarts) and random starts; ``failed`` if none."""
    n = solver.robot.n_segments
    L = solver.robot.lengths
    start_k = np.empty((FALLBACK_SEEDS + 1, n))
    start_p = np.empty((FALLBACK_SEEDS + 1, n))
    if last is not None:
        start_k[0], start_p[0] = last.kappa, last.phi
    else:
        start_k[0], start_p[0] = 0.0, 0.0
    start_k[1:] = rng.uniform(0.0, np.pi / 2, (FALLBACK_SEEDS, n)) / L
    start_p[1:] = rng.uniform(-np.pi, np.pi, (FALLBACK_SEEDS, n))
    batch = solver.solve_batch(np.repeat(target[None], FALLBACK_SEEDS + 1, axis=0),
                               start_k, start_p, threads=1)
    if not batch.success.any():
        return failed
    w = bending_vectors(batch.kappa, batch.phi, batch.lengths)
    distance = np.linalg.norm(w - previous, axis=2).sum(axis=1)
    distance[~batch.success] = np.inf
    return batch[int(np.argmin(distance))]
