"""A counter-based random generator (SplitMix64) for the solver's restarts.

``uniform(seed, index)`` depends only on its two arguments, so a target's
restart configurations are the same whatever batch or thread solves it.
"""

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_INV_2_53 = 1.0 / 9007199254740992.0


@njit(cache=True)
def splitmix64(z):
    """SplitMix64's output function (Steele, Lea and Flood, 2014) of a uint64."""
    z = z + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def uniform(seed, index):
    """A float in [0, 1) determined by the integers ``seed`` and ``index`` (both >= 0)."""
    z = splitmix64(splitmix64(np.uint64(seed)) ^ np.uint64(index))
    return float(z >> np.uint64(11)) * _INV_2_53
