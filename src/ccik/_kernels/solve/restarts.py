"""lm's seeded restarts: when the error stalls, start again from a random configuration.

The run restarts when ``e_V`` has not halved for ``patience`` iterations. Restart
number r of a seed draws bending angles uniform in ``[-range, range]`` (``range`` the
smaller of the restart range and the bending limit) and planes uniform in
``[-pi, pi)`` from :func:`ccik._kernels.solve.counter_rng.uniform`, so a target's restarts
depend only on the target and the seed, never on the batch or thread. Restarts lie
within the segment limits: angles within each segment's bounds, and the lengths of
extensible segments uniform in their ranges.
"""

import math

from numba import njit

from ccik._kernels.solve.counter_rng import uniform
from ccik._kernels.solve.limits import SEG_BENDING, SEG_CURVATURE, SEG_FREE, SEG_LMAX, SEG_LMIN
from ccik._kernels.solve.params import (
    PARAM_FREE_LENGTHS,
    PARAM_LM_BENDING_LIMIT,
    PARAM_LM_PATIENCE,
    PARAM_LM_RESTART_RANGE,
    PARAM_LM_SEED,
)

# Layout of the stall record (3,): best error since the last restart, iterations
# without halving it, restarts so far.
STALL_BEST = 0
STALL_COUNT = 1
STALL_RESTARTS = 2

# Counter offset of the lengths drawn for extensible segments, far from the angles'.
LENGTH_STREAM = 2**60


@njit(cache=True)
def reset_stall(stall):
    reset_progress(stall)
    stall[STALL_RESTARTS] = 0.0


@njit(cache=True, inline="always")
def reset_progress(stall):
    """Forget the stall record's progress (its best error and the steps since): a new
    search starts, and its first error is progress."""
    stall[STALL_BEST] = math.inf
    stall[STALL_COUNT] = 0.0


@njit(cache=True, inline="always")
def stalled(stall, err, params):
    """Update the stall record with ``err``; True when it is time to restart."""
    if err < 0.5 * stall[STALL_BEST]:
        stall[STALL_BEST] = err
        stall[STALL_COUNT] = 0.0
    else:
        stall[STALL_COUNT] += 1.0
    return stall[STALL_COUNT] >= params[PARAM_LM_PATIENCE]


@njit(cache=True)
def restart_configuration(x, n, L, seed, restart, restart_range, seg, free):
    """Overwrite ``x`` with restart number ``restart`` of ``seed``: bending angles
    uniform in ``[-range_i, range_i]`` (``restart_range``, or the segment's bending and
    curvature bounds ``seg`` if tighter), planes in [-pi, pi); with ``free`` lengths,
    an extensible segment's length uniform in its range (a separate stream)."""
    base = restart * 2 * n
    for i in range(n):
        if free and seg[i, SEG_FREE] != 0.0:
            u = uniform(seed, LENGTH_STREAM + restart * n + i)
            x[2 * n + i] = seg[i, SEG_LMIN] + u * (seg[i, SEG_LMAX] - seg[i, SEG_LMIN])
        ell = x[2 * n + i] if free else L[i]
        limit = min(restart_range, seg[i, SEG_BENDING], seg[i, SEG_CURVATURE] * ell)
        theta = limit * (2.0 * uniform(seed, base + 2 * i) - 1.0)
        x[i] = theta / ell
        x[n + i] = math.pi * (2.0 * uniform(seed, base + 2 * i + 1) - 1.0)


@njit(cache=True)
def restart(stall, x, n, L, params, seg):
    """Take the next restart: a new configuration in ``x`` (within the segment limits
    ``seg``; the caller enforces actuator limits), the stall record reset."""
    stall[STALL_RESTARTS] += 1.0
    restart_configuration(x, n, L, int(params[PARAM_LM_SEED]), int(stall[STALL_RESTARTS]),
                          min(params[PARAM_LM_RESTART_RANGE], params[PARAM_LM_BENDING_LIMIT]),
                          seg, params[PARAM_FREE_LENGTHS] != 0.0)
    reset_progress(stall)
