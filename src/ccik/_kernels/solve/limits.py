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
on the slabs). The projections track the displacements through ``gram`` (K operations
per slab); a point they leave inside the tightened limits is inside the limits, the
rounding of turning z back into a configuration being far below the margin. If they
have not converged, or rounding leaves the point outside, the iterate is pulled back
along the straight line in z towards the previous, feasible iterate (bisection), which
is feasible on the whole segment by convexity. Every iterate therefore stays within the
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
SEG_ACT_W = 5  # the largest coefficient of the segment's bending vector in any actuator row
SEG_ACT_L = 6  # and of its length change
SEG_RADIUS = 7  # the body's radius (the scene's clearance: ccik._kernels.solve.collisions)
N_SEG = 8

ACT_LO = 0
ACT_HI = 1
ACT_LO_T = 2
ACT_HI_T = 3
ACT_FIRST = 4  # the segments a displacement depends on: ACT_FIRST..ACT_LAST
ACT_LAST = 5
N_ACT = 6

ACTIVE = 1.0 - 1e-9  # a kappa within this factor of its cap is on the bound
ACTIVE_SLAB = 1e-9  # a displacement within this fraction of its range of a bound is on it

MAX_SWEEPS = 100
BISECTIONS = 60

LimitArrays = namedtuple("LimitArrays", "segments matrix bounds gram")
"""``segments`` (n, N_SEG), ``matrix`` (K, 3n), ``bounds`` (K, N_ACT) and ``gram``
(K, K) in kernel units (rows of ``bounds``: the limits, the tightened limits, the first
and last segment the displacement depends on; ``gram = M P M^T``, P keeping the
coordinates that may move: the bending vectors and free lengths); K = 0 for no
actuator limits."""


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
def has_own_limits(limits):
    """Whether the robot itself has a limit to keep (a finite bending or curvature
    bound, an extensible segment, an actuator limit), not only a scene's clearance,
    which also compiles and sets the limits (:mod:`ccik._kernels.solve.variants`): without
    one, clamping and the segments' active set change nothing."""
    seg = limits.segments
    if limits.matrix.shape[0] > 0:
        return True
    for i in range(seg.shape[0]):
        if (seg[i, SEG_FREE] != 0.0 or not math.isinf(seg[i, SEG_BENDING])
                or not math.isinf(seg[i, SEG_CURVATURE])):
            return True
    return False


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
        active[k] = 0.0


@njit(cache=True)
def hold_actuators(J, x, dy, limits, scratch, cache):
    """Active set of the actuator limits: for every displacement on one of its bounds
    whose linearised change ``c . dy`` points outward, project its gradient ``c`` out
    of the Jacobian (``J <- J (I - q q^T)``, ``q`` the gradient orthonormalised against
    the frozen variables and the constraints already held), so the recomputed step
    ``dy`` (m,) moves along that bound; returns whether one was newly held. ``limits``:
    the :class:`LimitArrays`; of ``scratch`` (a
    :class:`ccik._kernels.solve.workspace.LimitScratch`), ``disp`` holds the
    displacements of ``x`` (as :func:`enforce_limits` leaves them), ``active`` (K,)
    (1.0: held) and ``q`` (K, 3n) persist over one iteration (reset by
    :func:`reset_actuator_set`), ``c`` (3n,) is scratch; ``cache`` is the frames' cache
    of ``x``."""
    matrix, bounds = limits.matrix, limits.bounds
    active, c, q, disp = scratch.active, scratch.c, scratch.q, scratch.disp
    n = x.shape[0] // 3
    m = dy.shape[0]
    changed = False
    for k in range(matrix.shape[0]):
        if active[k] != 0.0:
            continue
        side = _side(disp, bounds, k)
        if side == 0:
            continue
        _constraint_gradient(matrix, k, x, n, m, cache, c)
        rate = 0.0
        for j in range(m):
            rate += c[j] * dy[j]
        if side * rate <= 0.0:
            continue
        zero_frozen(J, c, m)  # frozen variables are held already
        for h in range(matrix.shape[0]):  # Gram-Schmidt against the held ones
            if active[h] != 0.0:
                remove_component(c, q[h], m)
        active[k] = 1.0
        if hold_direction(J, c, q[k], m):
            changed = True
    return changed


@njit(cache=True, inline="always")
def zero_frozen(J, c, m):
    """Zero the entries of the gradient ``c`` (m,) of variables whose Jacobian column is
    zero (frozen: held already)."""
    for j in range(m):
        col = 0.0
        for r in range(6):
            col += abs(J[r, j])
        if col == 0.0:
            c[j] = 0.0


@njit(cache=True, inline="always")
def remove_component(c, q, m):
    """``c -= (q . c) q`` for a unit ``q`` (m,): one Gram-Schmidt step."""
    dot = 0.0
    for j in range(m):
        dot += q[j] * c[j]
    for j in range(m):
        c[j] -= dot * q[j]


@njit(cache=True, inline="always")
def hold_direction(J, c, q_row, m):
    """Hold the constraint of gradient ``c`` (m,; orthogonal to those held): its unit
    direction into ``q_row`` and ``J <- J (I - q q^T)``, so a step recomputed from J does
    not move along it; False (nothing held) when ``c`` is below 1e-12."""
    norm = 0.0
    for j in range(m):
        norm += c[j] * c[j]
    norm = math.sqrt(norm)
    if norm <= 1e-12:
        return False
    for j in range(m):
        q_row[j] = c[j] / norm
    for r in range(6):
        acc = 0.0
        for j in range(m):
            acc += J[r, j] * q_row[j]
        for j in range(m):
            J[r, j] -= acc * q_row[j]
    return True


@njit(cache=True)
def _constraint_gradient(matrix, k, x, n, m, cache, c):
    """Gradient of displacement k with respect to the step's unknowns: ``(kappa, phi)``
    (m = 2n), or ``(theta, phi, l)`` with free lengths (m = 3n); ``cache`` holds the
    sines and cosines of the planes of ``x`` (:func:`ccik._kernels.geometry.chain.chain_frames`)."""
    for i in range(n):
        ell = x[2 * n + i]
        theta = x[i] * ell
        sp = cache[i, 3]
        cp = cache[i, 4]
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
    to_z_segments(x, n, L, z, 0, n)


@njit(cache=True, inline="always")
def to_z_segments(x, n, L, z, start, stop):
    """:func:`to_z` for the segments ``start..stop-1`` only."""
    for i in range(start, stop):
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
        theta = math.sqrt(z[n + i] * z[n + i] + z[2 * n + i] * z[2 * n + i])
        x[2 * n + i] = ell
        x[i] = theta / ell
        if theta > 0.0:
            x[n + i] = math.atan2(z[2 * n + i], z[n + i])


@njit(cache=True, inline="always")
def _displacement(matrix, bounds, k, z):
    """``matrix[k] @ z`` over the segments the row depends on (a tendon of segment i
    runs through segments 1..i, a chamber through its own)."""
    n = z.shape[0] // 3
    acc_l = 0.0
    acc_x = 0.0
    acc_y = 0.0
    for s in range(int(bounds[k, ACT_FIRST]), int(bounds[k, ACT_LAST]) + 1):
        acc_l += matrix[k, s] * z[s]
        acc_x += matrix[k, n + s] * z[n + s]
        acc_y += matrix[k, 2 * n + s] * z[2 * n + s]
    return acc_l + acc_x + acc_y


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
        theta2 = z[n + i] * z[n + i] + z[2 * n + i] * z[2 * n + i]
        if theta2 > cap * cap:
            f = cap / math.sqrt(theta2)
            z[n + i] *= f
            z[2 * n + i] *= f
            moved = True
    return moved


@njit(cache=True)
def _project(z, n, L, seg, matrix, bounds, gram, disp):
    """Alternating projections of ``z`` onto the tightened limits; True if it ends
    inside all of them. ``disp`` holds the displacements of ``z`` on entry and is kept
    up to date: projecting onto slab k moves z along row k, which changes displacement
    h by ``gram[h, k]`` per unit (K operations, not K x 3n)."""
    K = matrix.shape[0]
    for _ in range(MAX_SWEEPS):
        moved = False
        for k in range(K):
            d = disp[k]
            if d < bounds[k, ACT_LO_T]:
                target = bounds[k, ACT_LO_T]
            elif d > bounds[k, ACT_HI_T]:
                target = bounds[k, ACT_HI_T]
            else:
                continue
            if gram[k, k] == 0.0:
                continue
            coef = (target - d) / gram[k, k]
            for s in range(int(bounds[k, ACT_FIRST]), int(bounds[k, ACT_LAST]) + 1):
                if seg[s, SEG_FREE] != 0.0:
                    z[s] += coef * matrix[k, s]
                z[n + s] += coef * matrix[k, n + s]
                z[2 * n + s] += coef * matrix[k, 2 * n + s]
            for h in range(K):
                disp[h] += coef * gram[h, k]
            moved = True
        if _project_segment_sets(z, n, L, seg):
            moved = True
            actuators_within(z, matrix, bounds, ACT_LO, ACT_HI, disp)
        if not moved:
            return True
    return False


@njit(cache=True)
def _within(x, n, L, seg, matrix, bounds, z, disp):
    clamp_segments(x, n, seg)
    to_z(x, n, L, z)
    return actuators_within(z, matrix, bounds, ACT_LO, ACT_HI, disp)


@njit(cache=True, inline="always")
def enforce_limits(x, anchor, L, limits, scratch):
    """Move ``x`` (3n,) within every limit (:class:`LimitArrays`); ``anchor`` is a
    configuration within them (the previous iterate); ``L`` (n,) the nominal lengths.
    ``scratch`` is a :class:`ccik._kernels.solve.workspace.LimitScratch`: ``z`` (3n,),
    ``reach`` (n + 1,), ``za``, ``zt``, ``xt`` (3n,) scratch, ``disp``, ``slack`` (K,).
    Returns whether an actuator displacement is on a bound (``disp`` then holds the
    displacements of the final ``x`` on or near a bound, read by
    :func:`hold_actuators`). Inlined into the solver's loop.

    ``slack`` (K,) saves evaluating displacements far from their bounds: it holds how
    far each is known to stay inside its on-bound band (<= 0: unknown or on its bound;
    :func:`enforce_limits_afresh` when ``anchor`` is not the configuration last passed
    here).
    Displacement k moves by at most the sum over its segments s of
    ``SEG_ACT_W |dw_s| + SEG_ACT_L |dl_s|``, with
    ``|dw_s|^2 <= d theta_s^2 + max(theta_s theta'_s, 0) d phi_s^2``
    (:func:`movement_reach`); while that stays below its slack it is not evaluated."""
    n = L.shape[0]
    seg = limits.segments
    clamp_segments(x, n, seg)
    matrix = limits.matrix
    K = matrix.shape[0]
    if K == 0:
        return False
    bounds = limits.bounds
    z, disp, slack, reach = scratch.z, scratch.disp, scratch.slack, scratch.reach
    movement_reach(x, anchor, n, seg, reach)
    known = 0  # z holds the segments below this one
    on_bound = False
    for k in range(K):
        last = int(bounds[k, ACT_LAST])
        moved = reach[last + 1] - reach[int(bounds[k, ACT_FIRST])]
        if moved < slack[k]:
            slack[k] -= moved
            continue
        if last >= known:
            to_z_segments(x, n, L, z, known, last + 1)
            known = last + 1
        d = _displacement(matrix, bounds, k, z)
        disp[k] = d
        if d < bounds[k, ACT_LO] or d > bounds[k, ACT_HI]:
            to_z_segments(x, n, L, z, known, n)
            return restore_limits(x, anchor, L, limits, scratch)
        slack[k] = _band_distance(d, bounds, k)
        on_bound = on_bound or slack[k] <= 0.0
    return on_bound


@njit(cache=True)
def restore_limits(x, anchor, L, limits, scratch):
    """:func:`enforce_limits` for an ``x`` outside an actuator limit (``scratch.z`` its
    z): project, else pull back towards ``anchor``."""
    n = L.shape[0]
    seg, matrix, bounds, gram = limits
    z, za, zt, xt, disp, slack = (scratch.z, scratch.za, scratch.zt, scratch.xt,
                                  scratch.disp, scratch.slack)
    actuators_within(z, matrix, bounds, ACT_LO, ACT_HI, disp)
    if _project(z, n, L, seg, matrix, bounds, gram, disp):
        # Inside the tightened limits: x, z's configuration, is inside the limits, as
        # the rounding of from_z (and of to_z after it: relative ~1e-16) is far below
        # their margin (relative 1e-12); disp stays within 1e-16 of x's displacements.
        from_z(z, n, L, x)
        clamp_segments(x, n, seg)
        return _settle(disp, bounds, slack)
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
def enforce_limits_afresh(x, anchor, L, limits, scratch):
    """:func:`enforce_limits` with every displacement evaluated: for a return to an
    earlier iterate, where ``anchor`` is not the last iterate."""
    slack = scratch.slack
    for k in range(slack.shape[0]):
        slack[k] = -1.0
    return enforce_limits(x, anchor, L, limits, scratch)


@njit(cache=True)
def enforce_limits_from_straight(x, L, limits, scratch):
    """:func:`enforce_limits_afresh` anchored at the straight robot
    (:func:`straight_anchor`, in ``scratch.anchor``): for a start or a restart."""
    straight_anchor(x, L.shape[0], L, scratch.anchor)
    return enforce_limits_afresh(x, scratch.anchor, L, limits, scratch)


@njit(cache=True, inline="always")
def movement_reach(x, anchor, n, seg, reach):
    """``reach[s]`` = a bound on how far segments 0..s-1 move any displacement from
    ``anchor`` to ``x`` (prefix sums, so a row over segments a..b moves by at most
    ``reach[b + 1] - reach[a]``).

    The bending vector ``w = theta (cos phi, sin phi)`` of a segment moves by
    ``|dw|^2 = d theta^2 + 2 theta theta' (1 - cos d phi)``, and ``1 - cos t <= t^2 / 2``:
    ``|dw| <= sqrt(d theta^2 + max(theta theta', 0) d phi^2)`` (at most ``|d theta| +
    |theta| |d phi|``, and up to sqrt 2 less), with no sine or cosine. Its rounding
    (relative ~1e-16) is far below the limits' margin."""
    reach[0] = 0.0
    for s in range(n):
        ta = anchor[s] * anchor[2 * n + s]
        tx = x[s] * x[2 * n + s]
        dt = tx - ta
        dp = x[n + s] - anchor[n + s]
        dw = math.sqrt(dt * dt + max(ta * tx, 0.0) * (dp * dp))
        reach[s + 1] = reach[s] + (seg[s, SEG_ACT_W] * dw
                                   + seg[s, SEG_ACT_L] * abs(x[2 * n + s] - anchor[2 * n + s]))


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
def _band_distance(d, bounds, k):
    """How far displacement ``d`` of row k is inside its on-bound band (<= 0: on it)."""
    tol = ACTIVE_SLAB * (bounds[k, ACT_HI] - bounds[k, ACT_LO])
    return min(d - (bounds[k, ACT_LO_T] + tol), (bounds[k, ACT_HI_T] - tol) - d)


@njit(cache=True, inline="always")
def _settle(disp, bounds, slack):
    """Record in ``slack`` how far each displacement of ``disp`` is from its on-bound
    band; returns whether one is on a bound."""
    on_bound = False
    for k in range(disp.shape[0]):
        slack[k] = _band_distance(disp[k], bounds, k)
        on_bound = on_bound or slack[k] <= 0.0
    return on_bound


@njit(cache=True)
def straight_anchor(x, n, L, anchor):
    """The straight robot at its nominal lengths (within every limit), planes of ``x``."""
    for i in range(n):
        anchor[i] = 0.0
        anchor[n + i] = x[n + i]
        anchor[2 * n + i] = L[i]
