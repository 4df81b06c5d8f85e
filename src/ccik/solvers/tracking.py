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
from ccik.solvers.status import Status
from ccik.solvers.targets import as_targets

if TYPE_CHECKING:
    from ccik._kernels.drivers.solve_batch import Outputs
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
    from ccik._kernels.drivers import solve_flat as flat
    from ccik._kernels.drivers.solve_batch import Outputs
    from ccik.solvers.redundancy import resolve
    from ccik.solvers.solve import batch_result
    from ccik.solvers.solver import Solver

    TD = as_targets(targets, "targets", solver.task, 3)
    if TD.ndim != 3 or TD.shape[0] == 0:
        raise ShapeError(f"targets must be a non-empty path of shape (N, 4, 4); got shape "
                         f"{TD.shape}")
    opts = solver.options
    warm = Solver(solver.robot, solver.method, opts.replace(lm=_no_restarts(opts)),
                  secondary=solver.secondary)
    robot = solver.robot
    n = robot.n_segments
    N = TD.shape[0]
    T = len(opts.recorded_tols)
    out = Outputs(np.empty((N, 3 * n)), np.empty((N, T), dtype=np.int64),
                  np.empty((N, T), dtype=np.int64), np.empty((1, 0, 3 * n + 1)),
                  np.empty(N, dtype=np.int64), np.empty(N, dtype=np.int64), np.empty((N, 4)))
    warm_ok = np.empty(N, dtype=bool)
    rng = np.random.default_rng(0)
    warm._set_start(kappa0, phi0)
    start = warm._start.copy()  # the start as validated
    for k in range(N):
        warm._put_target(TD[k])
        code = warm._call(flat.START_WARM if k > 0 else flat.START_GIVEN)
        warm._has_answer = True
        warm_ok[k] = code == Status.CONVERGED
        if warm_ok[k] and solver.secondary is None:
            out.x[k] = warm._x
            out.first_hit[k] = warm._hits[:T]
            out.pose_first_hit[k] = warm._hits[T:2 * T]
            out.status[k] = code
            out.iterations[k] = warm._ibuf[flat.I_ITERATIONS]
            out.measures[k] = warm._measures[:4]
            continue
        result = warm._result(code)
        if warm_ok[k]:
            result = resolve(warm, result)
        else:
            last = out.x[k - 1] if k > 0 else start
            result = _nearest_solution(solver, TD[k], last, result, rng)
            warm._remember(result)
        _store(out, k, result, opts.recorded_tols)
    solver._remember_configuration(out.x[-1])
    x = out.x
    w = bending_vectors(x[:, :n], x[:, n:2 * n], x[:, 2 * n:])
    w0 = bending_vectors(start[:n], start[n:2 * n], start[2 * n:])
    steps = np.diff(np.concatenate([w0[None], w]), axis=0)
    step_change = np.linalg.norm(steps, axis=2).max(axis=1)
    step_change.flags.writeable = False
    warm_ok.flags.writeable = False
    return TrackResult(batch_result(robot, solver.method, opts, out, False), warm_ok,
                       step_change)


def _store(out: Outputs, k: int, result: IKResult, tols: tuple[float, ...]) -> None:
    """Row k of ``out`` from ``result``."""
    n = result.kappa.shape[0]
    out.x[k, :n] = result.kappa
    out.x[k, n:2 * n] = result.phi
    out.x[k, 2 * n:] = result.lengths
    out.first_hit[k] = [-1 if result.first_hit[t] is None else result.first_hit[t]
                        for t in tols]
    out.pose_first_hit[k] = [-1 if result.pose_first_hit[t] is None
                             else result.pose_first_hit[t] for t in tols]
    out.status[k] = int(result.status)
    out.iterations[k] = result.iterations
    out.measures[k] = (result.error, result.length_error, result.position_error,
                       result.rotation_error)


def _no_restarts(opts: SolveOptions) -> LMOptions:
    """lm's options with restarts off: a stall is never declared."""
    return replace(opts.lm, patience=opts.max_iter)


def _nearest_solution(solver: Solver, target: np.ndarray, last: np.ndarray,
                      failed: IKResult, rng: np.random.Generator) -> IKResult:
    """The successful answer nearest the configuration ``last`` (3n,) (in bending
    vectors) among solves from it (with restarts) and random starts; ``failed`` if none."""
    n = solver.robot.n_segments
    L = solver.robot.lengths
    start_k = np.empty((FALLBACK_SEEDS + 1, n))
    start_p = np.empty((FALLBACK_SEEDS + 1, n))
    start_k[0], start_p[0] = last[:n], last[n:2 * n]
    start_k[1:] = rng.uniform(0.0, np.pi / 2, (FALLBACK_SEEDS, n)) / L
    start_p[1:] = rng.uniform(-np.pi, np.pi, (FALLBACK_SEEDS, n))
    batch = solver.solve_batch(np.repeat(target[None], FALLBACK_SEEDS + 1, axis=0),
                               start_k, start_p, threads=1)
    if not batch.success.any():
        return failed
    previous = bending_vectors(last[:n], last[n:2 * n], last[2 * n:])
    w = bending_vectors(batch.kappa, batch.phi, batch.lengths)
    distance = np.linalg.norm(w - previous, axis=2).sum(axis=1)
    distance[~batch.success] = np.inf
    return batch[int(np.argmin(distance))]
