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

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik.errors import ShapeError
from ccik.solvers.bending import bending_vectors
from ccik.solvers.engine import START_GIVEN, START_WARM, Engine
from ccik.solvers.options import LMOptions, SolveOptions
from ccik.solvers.redundancy import Secondary, resolve, resolve_batch
from ccik.solvers.result import BatchResult, IKResult
from ccik.solvers.status import Status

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
        """The largest change of any bending vector from one answer to the next [rad]
        (``step_change[1:]``: the first answer's change from the start, which is as large
        as the start is far, is not a step of the path); 0 for a path of one target."""
        return float(self.step_change[1:].max()) if len(self) > 1 else 0.0

    @property
    def restarts(self) -> int:
        """Targets whose warm start failed (solved, if at all, after a restart)."""
        return int((~self.warm).sum())


def track(engine: Engine, secondary: Secondary | None, targets: ArrayLike,
          kappa0: ArrayLike | None, phi0: ArrayLike | None) -> TrackResult:
    """Solve ``targets`` (N, 4, 4) (or (N, 3) points for the position task) in order
    with ``engine``'s robot, method and options, pursuing ``secondary``; the first from
    ``kappa0``, ``phi0`` (default straight)."""
    TD = engine.targets(targets)
    if TD.shape[0] == 0:
        raise ShapeError(f"targets must be a non-empty path of shape (N, 4, 4); got shape "
                         f"{TD.shape}")
    warm = Engine(engine.robot, engine.method,
                  engine.options.replace(lm=_no_restarts(engine.options)), scene=engine.scene)
    n = engine.n
    N = TD.shape[0]
    rows = warm.rows(N)
    warm_ok = np.empty(N, dtype=bool)
    rng = np.random.default_rng(0)
    warm.set_start(kappa0, phi0)
    start = warm.start()  # the start as validated
    for k in range(N):
        warm.put_target(TD[k])
        code = warm.run(START_WARM if k > 0 else START_GIVEN)
        warm_ok[k] = code == Status.CONVERGED
        if warm_ok[k] and secondary is None:
            rows.take(k, code)
            continue
        result = warm.result(code)
        if warm_ok[k]:
            result = resolve(warm, secondary, result)
        else:
            last = rows.x[k - 1] if k > 0 else start
            result = _nearest_solution(engine, secondary, TD[k], last, result, rng)
            warm.remember(np.concatenate([result.kappa, result.phi, result.lengths]))
        rows.put(k, result)
    x = rows.x
    w = bending_vectors(x[:, :n], x[:, n:2 * n], x[:, 2 * n:])
    w0 = bending_vectors(start[:n], start[n:2 * n], start[2 * n:])
    steps = np.diff(np.concatenate([w0[None], w]), axis=0)
    step_change = np.linalg.norm(steps, axis=2).max(axis=1)
    step_change.flags.writeable = False
    warm_ok.flags.writeable = False
    return TrackResult(rows.result(), warm_ok, step_change)


def _no_restarts(opts: SolveOptions) -> LMOptions:
    """lm's options with restarts off: a stall is never declared."""
    return replace(opts.lm, patience=opts.max_iter)


def _nearest_solution(engine: Engine, secondary: Secondary | None, target: np.ndarray,
                      last: np.ndarray, failed: IKResult,
                      rng: np.random.Generator) -> IKResult:
    """The successful answer nearest the configuration ``last`` (3n,) (in bending
    vectors) among solves from it (with restarts) and random starts; ``failed`` if none."""
    n = engine.n
    L = engine.robot.lengths
    start_k = np.empty((FALLBACK_SEEDS + 1, n))
    start_p = np.empty((FALLBACK_SEEDS + 1, n))
    start_k[0], start_p[0] = last[:n], last[n:2 * n]
    start_k[1:] = rng.uniform(0.0, np.pi / 2, (FALLBACK_SEEDS, n)) / L
    start_p[1:] = rng.uniform(-np.pi, np.pi, (FALLBACK_SEEDS, n))
    TD = np.repeat(target[None], FALLBACK_SEEDS + 1, axis=0)
    batch = engine.solve_batch(TD, start_k, start_p, history=False, threads=1)
    if secondary is not None:
        batch = resolve_batch(engine, secondary, batch, TD)
    if not batch.success.any():
        return failed
    previous = bending_vectors(last[:n], last[n:2 * n], last[2 * n:])
    w = bending_vectors(batch.kappa, batch.phi, batch.lengths)
    distance = np.linalg.norm(w - previous, axis=2).sum(axis=1)
    distance[~batch.success] = np.inf
    return batch[int(np.argmin(distance))]
