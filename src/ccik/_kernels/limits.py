"""Keeping every iterate of an IK solve within the robot's limits.

Segment limits (rows of ``segments`` (n, N_SEG), kernel units, already tightened by
the relative margin of :data:`ccik.limits.MARGIN`): a bound on the bending angle
``|kappa_i l_i|``, on the curvature ``|kappa_i|``, and for an extensible segment
(``SEG_FREE``) a length range. They are kept by clamping: the length into its range,
then kappa to ``+-min(bending / l, curvature)`` (a projection: steps are taken in
full and their end clamped); and a variable on its bound whose step points outward is
left out of the step (:func:`freeze_blocked`, an active set), so the others move along
the bound instead of being clamped back. With free lengths the step is taken in
bending angles (:func:`bending_coordinates`), where the bending bound is a box.

Actuator limits are linear in ``z = [l - L (n), w_x (n), w_y (n)]``, where
``w = kappa l (cos phi, sin phi)`` is the bending angle as a vector
(:mod:`ccik.actuators.routing`): displacement k is ``matrix[k] @ z`` and must lie in
``[bounds[k, LO], bounds[k, HI]]``. In z every limit is convex (slabs, discs
``|w_i| <= min(bending_i, curvature_i l_i)``, length boxes), so a point violating
them is moved to a feasible one by alternating projections onto the slabs (moving
only free coordinates: the lengths of inextensible segments stay) and onto the
segment sets, aimed at the slabs tightened to ``[LO_T, HI_T]``; and a displacement
on a bound whose step points outward is held there to first order
(:func:`hold_actuators`: its gradient is projected out of the Jacobian, an active set
on the slabs). If the projections have not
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
ACT_FIRST = 4  # the segments a displacement depends on: ACT_FIRST..ACT_LAST
ACT_LAST = 5
N_ACT = 6

ACTIVE = 1.0 - 1e-9  # a kappa within this factor of its cap is on the bound
ACTIVE_SLAB = 1e-9  # a displacement within this fraction of its range of a bound is on it
# Layout of the slack record (3,) of enforce_limits: how far every displacement is known
# to stay inside its on-bound band (<= 0: unknown or on a bound), and the largest
# coefficients of a bending vector and of a length change in any displacement.
SLACK_LEFT = 0
SLACK_W = 1
SLACK_L = 2

MAX_SWEEPS = 100
BISECTIONS = 60

LimitArrays = namedtuple("LimitArrays", "segments matrix bounds")
"""``segments`` (n, N_SEG), ``matrix`` (K, 3n) and ``bounds`` (K, N_ACT) in kernel
units (rows of ``bounds``: the limits, the tightened limits, the first and last segment
the displacement depends on); K = 0 for no actuator limits."""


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
def bending_coordinates(J, x, n):
    """Turn the Jacobian in ``(kappa, phi, l)`` into one in ``(theta, phi, l)``,
    ``theta = kappa l`` the bending angle: ``J_theta = J_kappa / l`` and, at fixed
    theta, ``J_l' = J_l - (kappa / l) J_kappa``. With free lengths the bending bound
    is then a box on its own variable, not a curve coupling kappa and l, so the
    active set moves along it exactly."""
    for i in range(n):
        ell = x[2 * n + i]
        ratio = x[i] / ell
        for r in range(6):
            jk = J[r, i]
            J[r, i] = jk / ell
            J[r, 2 * n + i] -= ratio * jk


@njit(cache=True)
def descent_direction(J, V, m, out):
    """``out[:m] = J^T V``, the steepest descent direction of ``|V - J dx|^2`` at 0: the
    step's likely direction, used to hold actuator bounds before the step is computed
    (a bound it does not push against may still be held after, by the step itself)."""
    for j in range(m):
        acc = 0.0
        for r in range(6):
            acc += J[r, j] * V[r]
        out[j] = acc


@njit(cache=True)
def reset_actuator_set(active):
    for k in range(active.shape[0]):
        active[k] = False


@njit(cache=True)
def hold_actuators(J, x, dy, n, m, matrix, bounds, active, c, q, disp):
    """Active set of the actuator limits: for every displacement on one of its bounds
    whose linearised change ``c . dy`` points outward, project its gradient ``c`` out
    of the Jacobian (``J <- J (I - q q^T)``, ``q`` the gradient orthonormalised against
    the frozen variables and the constraints already held), so the recomputed step
    moves along that bound; returns whether one was newly held. ``disp`` holds the
    displacements of ``x`` (as :func:`enforce_limits` leaves them); ``active`` (K,)
    and ``q`` (K, 3n) persist over one iteration (reset by :func:`reset_actuator_set`)."""
    changed = False
    for k in range(matrix.shape[0]):
        if active[k]:
            continue
        side = _side(disp, bounds, k)
        if side == 0:
            continue
        _constraint_gradient(matrix, k, x, n, m, c)
        rate = 0.0
        for j in range(m):
            rate += c[j] * dy[j]
        if side * rate <= 0.0:
            continue
        for j in range(m):  # frozen variables are held already
            col = 0.0
            for r in range(6):
                col += abs(J[r, j])
            if col == 0.0:
                c[j] = 0.0
        for h in range(matrix.shape[0]):  # Gram-Schmidt against the held ones
            if active[h]:
                dot = 0.0
                for j in range(m):
                    dot += q[h, j] * c[j]
                for j in range(m):
                    c[j] -= dot * q[h, j]
        norm = 0.0
        for j in range(m):
            norm += c[j] * c[j]
        norm = math.sqrt(norm)
        active[k] = True
        if norm <= 1e-12:
            continue
        for j in range(m):
            q[k, j] = c[j] / norm
        for r in range(6):
            acc = 0.0
            for j in range(m):
                acc += J[r, j] * q[k, j]
            for j in range(m):
                J[r, j] -= acc * q[k, j]
        changed = True
    return changed


@njit(cache=True)
def _constraint_gradient(matrix, k, x, n, m, c):
    """Gradient of displacement k with respect to the step's unknowns: ``(kappa, phi)``
    (m = 2n), or ``(theta, phi, l)`` with free lengths (m = 3n)."""
    for i in range(n):
        ell = x[2 * n + i]
        theta = x[i] * ell
        cp = math.cos(x[n + i])
        sp = math.sin(x[n + i])
        gx = matrix[k, n + i]
        gy = matrix[k, 2 * n + i]
        scale = 1.0 if m > 2 * n else ell  # d theta / d kappa at fixed length
        c[i] = scale * (gx * cp + gy * sp)
        c[n + i] = theta * (gy * cp - gx * sp)
        if m > 2 * n:
            c[2 * n + i] = matrix[k, i]


@njit(cache=True)
def _zero_column(J, j):
    nonzero = False
    for r in range(6):
        if J[r, j] != 0.0:
            nonzero = True
            J[r, j] = 0.0
    return nonzero


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def _displacement(matrix, bounds, k, z):
    """``matrix[k] @ z`` over the segments the row depends on (a tendon of segment i
    runs through segments 1..i, a chamber through its own)."""
    n = z.shape[0] // 3
    acc = 0.0
    for s in range(int(bounds[k, ACT_FIRST]), int(bounds[k, ACT_LAST]) + 1):
        acc += (matrix[k, s] * z[s] + matrix[k, n + s] * z[n + s]
                + matrix[k, 2 * n + s] * z[2 * n + s])
    return acc


@njit(cache=True, inline="always")
def actuators_within(z, matrix, bounds, lo, hi, disp):
    """Whether every displacement lies within columns ``lo``, ``hi`` of ``bounds``;
    writes the displacements to ``disp`` (K,)."""
    inside = True
    for k in range(matrix.shape[0]):
        d = _displacement(matrix, bounds, k, z)
        disp[k] = d
        if d < bounds[k, lo] or d > bounds[k, hi]:
            inside = False
    return inside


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
            d = _displacement(matrix, bounds, k, z)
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
def _within(x, n, L, seg, matrix, bounds, z, disp):
    clamp_segments(x, n, seg)
    to_z(x, n, L, z)
    return actuators_within(z, matrix, bounds, ACT_LO, ACT_HI, disp)


@njit(cache=True)
def enforce_limits(x, anchor, n, L, limits, z, za, zt, xt, disp, slack):
    """Move ``x`` (3n,) within every limit; ``anchor`` is a configuration within them
    (the previous iterate). ``z``, ``za``, ``zt``, ``xt`` (3n,) are scratch. Returns
    whether an actuator displacement is on a bound; if so ``disp`` (K,) holds the
    displacements of the final ``x`` (read by :func:`hold_actuators`).

    ``slack`` (:func:`init_slack`) saves the displacements' evaluation (2n sines and
    cosines, K rows) while the iterate is far from every actuator bound: a displacement
    moves by at most ``SLACK_W sum |dw_s| + SLACK_L sum |dl_s|``, and
    ``|dw_s| <= |d theta_s| + |theta_s| |d phi_s|``, so while that bound stays below the
    distance left, ``x`` is inside without evaluating them. Set ``slack[SLACK_LEFT]``
    to -1 when ``anchor`` is not the configuration last passed here."""
    seg, matrix, bounds = limits
    clamp_segments(x, n, seg)
    if matrix.shape[0] == 0:
        return False
    if slack[SLACK_LEFT] > 0.0:
        moved = _movement_bound(x, anchor, n, slack)
        if moved < slack[SLACK_LEFT]:
            slack[SLACK_LEFT] -= moved
            return False
    to_z(x, n, L, z)
    if actuators_within(z, matrix, bounds, ACT_LO, ACT_HI, disp):
        return _settle(disp, bounds, slack)
    _project(z, n, L, seg, matrix, bounds)
    from_z(z, n, L, x)
    if _within(x, n, L, seg, matrix, bounds, zt, disp):
        return _settle(disp, bounds, slack)
    # Pull back towards the anchor along the segment in z (feasible near t = 0).
    to_z(anchor, n, L, za)
    lo, hi = 0.0, 1.0
    for _ in range(BISECTIONS):
        t = 0.5 * (lo + hi)
        for j in range(3 * n):
            zt[j] = za[j] + t * (z[j] - za[j])
            xt[j] = anchor[j]
        from_z(zt, n, L, xt)
        if _within(xt, n, L, seg, matrix, bounds, zt, disp):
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
    to_z(x, n, L, z)
    actuators_within(z, matrix, bounds, ACT_LO, ACT_HI, disp)
    return _settle(disp, bounds, slack)


@njit(cache=True)
def init_slack(matrix, n, slack):
    """The slack record of a solve: distance unknown, and the largest coefficients."""
    gw = 0.0
    gl = 0.0
    for k in range(matrix.shape[0]):
        for s in range(n):
            gw = max(gw, math.hypot(matrix[k, n + s], matrix[k, 2 * n + s]))
            gl = max(gl, abs(matrix[k, s]))
    slack[SLACK_LEFT] = -1.0
    slack[SLACK_W] = gw
    slack[SLACK_L] = gl


@njit(cache=True, inline="always")
def _movement_bound(x, anchor, n, slack):
    """An upper bound on how far any displacement moved from ``anchor`` to ``x``."""
    acc = 0.0
    for s in range(n):
        ta = anchor[s] * anchor[2 * n + s]
        tx = x[s] * x[2 * n + s]
        acc += (slack[SLACK_W] * (abs(tx - ta) + abs(ta) * abs(x[n + s] - anchor[n + s]))
                + slack[SLACK_L] * abs(x[2 * n + s] - anchor[2 * n + s]))
    return acc


@njit(cache=True, inline="always")
def _side(disp, bounds, k):
    """+1 (-1) if displacement k is on its upper (lower) bound, else 0."""
    tol = ACTIVE_SLAB * (bounds[k, ACT_HI] - bounds[k, ACT_LO])
    if disp[k] >= bounds[k, ACT_HI_T] - tol:
        return 1
    if disp[k] <= bounds[k, ACT_LO_T] + tol:
        return -1
    return 0


@njit(cache=True, inline="always")
def _settle(disp, bounds, slack):
    """Record in ``slack`` how far the displacements ``disp`` are from their on-bound
    bands; returns whether one is on a bound."""
    left = math.inf
    for k in range(disp.shape[0]):
        tol = ACTIVE_SLAB * (bounds[k, ACT_HI] - bounds[k, ACT_LO])
        left = min(left, disp[k] - (bounds[k, ACT_LO_T] + tol),
                   (bounds[k, ACT_HI_T] - tol) - disp[k])
    slack[SLACK_LEFT] = left
    return left <= 0.0


@njit(cache=True)
def straight_anchor(x, n, L, anchor):
    """The straight robot at its nominal lengths (within every limit), planes of ``x``."""
    for i in range(n):
        anchor[i] = 0.0
        anchor[n + i] = x[n + i]
        anchor[2 * n + i] = L[i]
