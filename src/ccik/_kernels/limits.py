"""Keeping every iterate of an IK solve within the robot's limits.

Segment limits (rows of ``segments`` (n, N_SEG), kernel units, already tightened by
the relative margin of :data:`ccik.limits.MARGIN`): a bound on the bending angle
``|kappa_i l_i|``, on the curvature ``|kappa_i|``, and for an extensible segment
(``SEG_FREE``) a length range. They are kept by clamping: the length into its range,
then kappa to ``+-min(bending / l, curvature)``; and a variable on its bound whose
step points outward is left out of the step (:func:`freeze_blocked`, an active set),
so the others move along the bound instead of being clamped back.

Actuator limits are linear in ``z = [l - L (n), w_x (n), w_y (n)]``, where
``w = kappa l (cos phi, sin phi)`` is the bending angle as a vector
(:mod:`ccik.actuators.routing`): displacement k is ``matrix[k] @ z`` and must lie in
``[bounds[k, LO], bounds[k, HI]]``. In z every limit is convex (slabs, discs
``|w_i| <= min(bending_i, curvature_i l_i)``, length boxes), so a point violating
them is moved to a feasible one by alternating projections onto the slabs (moving
only free coordinates: the lengths of inextensible segments stay) and onto the
segment sets, aimed at the slabs tightened to ``[LO_T, HI_T]``. If that has not
converged, or rounding leaves the point outside, the iterate is pulled back along the
straight line in z towards the previous, feasible iterate (bisection), which is
feasible on the whole segment by convexity. Every iterate therefore stays within the
limits, converged or not.
"""

import math
from collections import namedtuple

from numba import njit

SEG_BENDING = 0
SEG_CURVATURE = 1
SEG_LMIN = 2
SEG_LMAX = 3
SEG_FREE = 4
N_SEG = 5

ACT_LO = 0
ACT_HI = 1
ACT_LO_T = 2
ACT_HI_T = 3
N_ACT = 4

ACTIVE = 1.0 - 1e-9  # a kappa within this factor of its cap is on the bound
MAX_SWEEPS = 100
BISECTIONS = 60

LimitArrays = namedtuple("LimitArrays", "segments matrix bounds")
"""``segments`` (n, N_SEG), ``matrix`` (K, 3n) and ``bounds`` (K, N_ACT) in kernel
units; K = 0 for no actuator limits."""


@njit(cache=True)
def clamp_segments(x, n, seg):
    """Clamp the lengths of extensible segments into their ranges, then every kappa
    to its bending and curvature bounds; returns whether anything moved."""
    moved = False
    for i in range(n):
        if seg[i, SEG_FREE] != 0.0:
            ell = x[2 * n + i]
            if ell < seg[i, SEG_LMIN]:
                x[2 * n + i] = seg[i, SEG_LMIN]
                moved = True
            elif ell > seg[i, SEG_LMAX]:
                x[2 * n + i] = seg[i, SEG_LMAX]
                moved = True
        cap = min(seg[i, SEG_BENDING] / abs(x[2 * n + i]), seg[i, SEG_CURVATURE])
        if x[i] > cap:
            x[i] = cap
            moved = True
        elif x[i] < -cap:
            x[i] = -cap
            moved = True
    return moved


@njit(cache=True)
def freeze_blocked(J, x, dy, n, m, seg):
    """Active set: zero the Jacobian column of every variable that sits on one of its
    segment bounds while the step ``dy`` pushes it further out; returns whether a
    column was newly zeroed (the step is then recomputed without it)."""
    changed = False
    for i in range(n):
        cap = min(seg[i, SEG_BENDING] / abs(x[2 * n + i]), seg[i, SEG_CURVATURE])
        if abs(x[i]) >= cap * ACTIVE and dy[i] * x[i] > 0.0:
            changed = _zero_column(J, i) or changed
        if m > 2 * n and seg[i, SEG_FREE] != 0.0:
            ell = x[2 * n + i]
            step = dy[2 * n + i]
            if ((ell <= seg[i, SEG_LMIN] and step < 0.0)
                    or (ell >= seg[i, SEG_LMAX] and step > 0.0)):
                changed = _zero_column(J, 2 * n + i) or changed
    return changed


@njit(cache=True)
def truncate_step(x, dy, n, m, seg, step):
    """Shorten the step ``step * dy`` so that no variable crosses a segment bound
    (the first bound reached stops it; that variable is then active), instead of
    clamping the step's end, which would distort its direction."""
    alpha = 1.0
    for i in range(n):
        cap = min(seg[i, SEG_BENDING] / abs(x[2 * n + i]), seg[i, SEG_CURVATURE])
        alpha = _fraction(x[i], step * dy[i], -cap, cap, alpha)
        if m > 2 * n and seg[i, SEG_FREE] != 0.0:
            alpha = _fraction(x[2 * n + i], step * dy[2 * n + i], seg[i, SEG_LMIN],
                              seg[i, SEG_LMAX], alpha)
    if alpha < 1.0:
        for j in range(m):
            dy[j] *= alpha


@njit(cache=True)
def _fraction(v, dv, lo, hi, alpha):
    """The largest ``a <= alpha`` keeping ``v + a dv`` in ``[lo, hi]`` (v inside)."""
    end = v + alpha * dv
    if end > hi and dv > 0.0:
        return max(0.0, (hi - v) / dv)
    if end < lo and dv < 0.0:
        return max(0.0, (lo - v) / dv)
    return alpha


@njit(cache=True)
def _zero_column(J, j):
    nonzero = False
    for r in range(6):
        if J[r, j] != 0.0:
            nonzero = True
            J[r, j] = 0.0
    return nonzero


@njit(cache=True)
def to_z(x, n, L, z):
    """``z = [l - L, w_x, w_y]`` of the configuration ``x``."""
    for i in range(n):
        ell = x[2 * n + i]
        theta = x[i] * ell
        z[i] = ell - L[i]
        z[n + i] = theta * math.cos(x[n + i])
        z[2 * n + i] = theta * math.sin(x[n + i])


@njit(cache=True)
def from_z(z, n, L, x):
    """The configuration of ``z`` into ``x`` (a straight segment keeps its phi)."""
    for i in range(n):
        ell = L[i] + z[i]
        theta = math.hypot(z[n + i], z[2 * n + i])
        x[2 * n + i] = ell
        x[i] = theta / ell
        if theta > 0.0:
            x[n + i] = math.atan2(z[2 * n + i], z[n + i])


@njit(cache=True)
def _displacement(matrix, k, z):
    acc = 0.0
    for j in range(z.shape[0]):
        acc += matrix[k, j] * z[j]
    return acc


@njit(cache=True)
def actuators_within(z, matrix, bounds, lo, hi):
    """Whether every displacement lies within columns ``lo``, ``hi`` of ``bounds``."""
    for k in range(matrix.shape[0]):
        d = _displacement(matrix, k, z)
        if d < bounds[k, lo] or d > bounds[k, hi]:
            return False
    return True


@njit(cache=True)
def _project_segment_sets(z, n, L, seg):
    moved = False
    for i in range(n):
        if seg[i, SEG_FREE] != 0.0:
            e = z[i]
            if e < seg[i, SEG_LMIN] - L[i]:
                z[i] = seg[i, SEG_LMIN] - L[i]
                moved = True
            elif e > seg[i, SEG_LMAX] - L[i]:
                z[i] = seg[i, SEG_LMAX] - L[i]
                moved = True
        cap = min(seg[i, SEG_BENDING], seg[i, SEG_CURVATURE] * (L[i] + z[i]))
        theta = math.hypot(z[n + i], z[2 * n + i])
        if theta > cap:
            f = cap / theta
            z[n + i] *= f
            z[2 * n + i] *= f
            moved = True
    return moved


@njit(cache=True)
def _project(z, n, L, seg, matrix, bounds):
    """Alternating projections of ``z`` onto the tightened limits; True if it ends
    inside all of them."""
    for _ in range(MAX_SWEEPS):
        moved = False
        for k in range(matrix.shape[0]):
            d = _displacement(matrix, k, z)
            if d < bounds[k, ACT_LO_T]:
                target = bounds[k, ACT_LO_T]
            elif d > bounds[k, ACT_HI_T]:
                target = bounds[k, ACT_HI_T]
            else:
                continue
            g2 = 0.0
            for j in range(z.shape[0]):
                if j >= n or seg[j, SEG_FREE] != 0.0:
                    g2 += matrix[k, j] * matrix[k, j]
            if g2 == 0.0:
                continue
            coef = (target - d) / g2
            for j in range(z.shape[0]):
                if j >= n or seg[j, SEG_FREE] != 0.0:
                    z[j] += coef * matrix[k, j]
            moved = True
        if _project_segment_sets(z, n, L, seg):
            moved = True
        if not moved:
            return True
    return False


@njit(cache=True)
def _within(x, n, L, seg, matrix, bounds, z):
    clamp_segments(x, n, seg)
    to_z(x, n, L, z)
    return actuators_within(z, matrix, bounds, ACT_LO, ACT_HI)


@njit(cache=True)
def enforce_limits(x, anchor, n, L, limits, z, za, zt, xt):
    """Move ``x`` (3n,) within every limit; ``anchor`` is a configuration within them
    (the previous iterate). ``z``, ``za``, ``zt``, ``xt`` (3n,) are scratch."""
    seg, matrix, bounds = limits
    clamp_segments(x, n, seg)
    if matrix.shape[0] == 0:
        return
    to_z(x, n, L, z)
    if actuators_within(z, matrix, bounds, ACT_LO, ACT_HI):
        return
    _project(z, n, L, seg, matrix, bounds)
    from_z(z, n, L, x)
    if _within(x, n, L, seg, matrix, bounds, zt):
        return
    # Pull back towards the anchor along the segment in z (feasible near t = 0).
    to_z(anchor, n, L, za)
    lo, hi = 0.0, 1.0
    for _ in range(BISECTIONS):
        t = 0.5 * (lo + hi)
        for j in range(3 * n):
            zt[j] = za[j] + t * (z[j] - za[j])
            xt[j] = anchor[j]
        from_z(zt, n, L, xt)
        if _within(xt, n, L, seg, matrix, bounds, zt):
            lo = t
        else:
            hi = t
    for j in range(3 * n):
        zt[j] = za[j] + lo * (z[j] - za[j])
        xt[j] = anchor[j]
    if lo > 0.0:
        from_z(zt, n, L, xt)
        clamp_segments(xt, n, seg)
    for j in range(3 * n):
        x[j] = xt[j]


@njit(cache=True)
def straight_anchor(x, n, L, anchor):
    """The straight robot at its nominal lengths (within every limit), planes of ``x``."""
    for i in range(n):
        anchor[i] = 0.0
        anchor[n + i] = x[n + i]
        anchor[2 * n + i] = L[i]
