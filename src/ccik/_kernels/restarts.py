"""lm's seeded restarts: when the error stalls, start again from a random configuration.

The run restarts when ``e_V`` has not halved for ``patience`` iterations. Restart
number r of a seed draws bending angles uniform in ``[-range, range]`` (``range`` the
smaller of the restart range and the bending limit) and planes uniform in
``[-pi, pi)`` from :func:`ccik._kernels.counter_rng.uniform`, so a target's restarts
depend only on the target and the seed, never on the batch or thread.
"""

import math

from numba import njit

from ccik._kernels.counter_rng import uniform
from ccik._kernels.params import (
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


@njit(cache=True)
def reset_stall(stall):
    stall[STALL_BEST] = math.inf
    stall[STALL_COUNT] = 0.0
    stall[STALL_RESTARTS] = 0.0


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
def restart_configuration(x, n, L, seed, restart, restart_range):
    """Overwrite kappa, phi of ``x`` with restart number ``restart`` of ``seed``:
    bending angles uniform in [-restart_range, restart_range], planes in [-pi, pi)."""
    base = restart * 2 * n
    for i in range(n):
        theta = restart_range * (2.0 * uniform(seed, base + 2 * i) - 1.0)
        x[i] = theta / L[i]
        x[n + i] = math.pi * (2.0 * uniform(seed, base + 2 * i + 1) - 1.0)


@njit(cache=True)
def restart(stall, x, n, L, params):
    """Take the next restart: new kappa, phi in ``x``, the stall record reset."""
    stall[STALL_RESTARTS] += 1.0
    restart_configuration(x, n, L, int(params[PARAM_LM_SEED]), int(stall[STALL_RESTARTS]),
                          min(params[PARAM_LM_RESTART_RANGE], params[PARAM_LM_BENDING_LIMIT]))
    stall[STALL_BEST] = math.inf
    stall[STALL_COUNT] = 0.0
