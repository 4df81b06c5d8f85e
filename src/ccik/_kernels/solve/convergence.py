"""Convergence measures of an iterate and the tolerance table they are tested against.

Each iteration measures the error twist's norm ``e_V`` (dimensionless, lengths in
the robot's length unit), the tip's position error ``|p_D - p_e|`` [length], its
rotation error, the angle of ``R_D R_e^T``, which is ``|omega|`` of the error twist
[rad], and ``max |l - L|`` [length]. Row k of ``thresholds`` (T, 4) bounds these four
(columns ``BOUND_*``; ``inf`` = not tested): tolerance k is met by the pose when the
first three are below their bounds, and fully when the fourth is too. The row
``params[PARAM_MAIN_TOL]`` is the success criterion.
"""

import math

from numba import njit

BOUND_TWIST = 0
BOUND_POSITION = 1
BOUND_ROTATION = 2
BOUND_LENGTHS = 3
N_BOUNDS = 4


@njit(cache=True)
def tip_measures(V, pD, ps, n):
    """``(e_V, position error, rotation error)`` from the error twist ``V`` (see
    :func:`ccik._kernels.geometry.se3.error_twist`), the target position ``pD`` and the tip
    ``ps[n]`` of the frames."""
    rot2 = V[0] * V[0] + V[1] * V[1] + V[2] * V[2]
    err = math.sqrt(rot2 + V[3] * V[3] + V[4] * V[4] + V[5] * V[5])
    d0 = pD[0] - ps[n, 0]
    d1 = pD[1] - ps[n, 1]
    d2 = pD[2] - ps[n, 2]
    return err, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), math.sqrt(rot2)


@njit(cache=True)
def meets(thresholds, k, err, pos, rot):
    """Whether the pose measures meet the bounds of tolerance ``k``."""
    return (err < thresholds[k, BOUND_TWIST] and pos < thresholds[k, BOUND_POSITION]
            and rot < thresholds[k, BOUND_ROTATION])


@njit(cache=True)
def succeeds(thresholds, k, err, pos, rot, lerr):
    """Whether all four measures meet the bounds of tolerance ``k``."""
    return meets(thresholds, k, err, pos, rot) and lerr < thresholds[k, BOUND_LENGTHS]


@njit(cache=True)
def meets_every(thresholds, err, pos, rot, lerr):
    """Whether the measures meet every tolerance (:func:`record_hits` would be done)."""
    for k in range(thresholds.shape[0]):  # noqa: SIM110 (numba: no generators in all)
        if not succeeds(thresholds, k, err, pos, rot, lerr):
            return False
    return True


@njit(cache=True)
def distance_to_success(thresholds, k, err, pos, rot, lerr):
    """``max_j measure_j / bound_j`` over the finite bounds of row ``k`` (< 1: met)."""
    out = 0.0
    values = (err, pos, rot, lerr)
    for j in range(N_BOUNDS):
        bound = thresholds[k, j]
        if math.isfinite(bound):
            out = max(out, values[j] / bound)
    return out


@njit(cache=True)
def record_hits(thresholds, it, err, pos, rot, lerr, first_hit, pose_first_hit):
    """Record iteration ``it`` as the first hit of every tolerance it meets first;
    returns whether every tolerance has now been met fully."""
    done = True
    for k in range(thresholds.shape[0]):
        if meets(thresholds, k, err, pos, rot):
            if pose_first_hit[k] < 0:
                pose_first_hit[k] = it
            if first_hit[k] < 0 and lerr < thresholds[k, BOUND_LENGTHS]:
                first_hit[k] = it
        if first_hit[k] < 0:
            done = False
    return done
