"""Drivers of :func:`ccik._kernels.solve.loop.solve_one` over a batch of targets.

``solve_parallel`` spreads targets over numba's threads; ``solve_serial`` runs them
in order on the calling thread (used for a single target, where a parallel launch
costs more than the solve). Both call the same compiled ``solve_one`` on each target
with its own workspace, so a target's result is bitwise independent of the batch
size, its position and the thread count.
"""

from collections import namedtuple

import numpy as np
from numba import njit, prange

from ccik._kernels.solve.loop import solve_one
from ccik._kernels.solve.params import PARAM_FREE_LENGTHS
from ccik._kernels.solve.workspace import workspace_size

Problem = namedtuple("Problem", "lengths targets starts")
"""``lengths`` (n,), ``targets`` (N, 4, 4), ``starts`` (N, 3n), in the robot's units."""
Outputs = namedtuple("Outputs",
                     "x first_hit pose_first_hit history status iterations measures")
"""Arrays filled per target: ``x`` (N, 3n); ``first_hit``, ``pose_first_hit`` (N, T);
``history`` (N, max_iter + 1, 3n + 1) or (1, 0, 3n + 1) for none; ``status``,
``iterations`` (N,); ``measures`` (N, 4) = [e_V, length, position, rotation errors]."""


@njit(cache=True)
def _solve_target(t, problem, settings, out):
    h = out.history[t] if out.history.shape[1] > 0 else out.history[0]
    free = settings.params[PARAM_FREE_LENGTHS] != 0.0
    scratch = np.empty(workspace_size(settings.method, problem.lengths.shape[0], free,
                                      settings.matrix.shape[0]))
    st, it, err, lerr, pos, rot = solve_one(
        settings, problem.lengths, problem.targets[t], problem.starts[t], out.x[t],
        out.first_hit[t], out.pose_first_hit[t], h, scratch)
    out.status[t] = st
    out.iterations[t] = it
    out.measures[t, 0] = err
    out.measures[t, 1] = lerr
    out.measures[t, 2] = pos
    out.measures[t, 3] = rot


@njit(cache=True, parallel=True)
def solve_parallel(problem, settings, out, n_items):
    """Solve every target of ``problem`` into ``out``.

    Targets are dealt round-robin to ``n_items`` work items (a few per thread),
    which balances the load when iteration counts differ.
    """
    n_targets = problem.targets.shape[0]
    for item in prange(n_items):
        for t in range(item, n_targets, n_items):
            _solve_target(t, problem, settings, out)


@njit(cache=True)
def solve_serial(problem, settings, out):
    """As :func:`solve_parallel`, on the calling thread."""
    for t in range(problem.targets.shape[0]):
        _solve_target(t, problem, settings, out)
