"""Keeping the body clear of a scene's obstacles during an IK solve.

The scene is ``obstacles`` (M, N_OBSTACLE) rows (:mod:`ccik._kernels.geometry.clearance`)
in kernel units; the body's radius per segment is the segment limits' ``SEG_RADIUS``
column and the margin ``PARAM_MARGIN``. The clearance ``g_j`` of obstacle j is the
smallest signed distance from the body's surface to it, less the margin; a
configuration is clear when every ``g_j`` exceeds :data:`CERTIFY` (the branch and bound's
tolerance: the clearance computed is within it of the true one).

lm among obstacles runs in phases (:mod:`ccik._kernels.solve.loop`). A *free phase* steps as
in free space from its start (the start, then each restart), clear or not; its converged
answer is the solve's answer if it is clear. If it collides and the task is redundant,
:func:`push_step` moves it along the task's solutions out of the obstacles
(Levenberg-Marquardt on the task stacked with every overlap) until it is clear. If that
fails too, a *clear phase* starts again from the free phase's start, if that is clear, with
every iterate kept clear, like the limits keep every iterate within them:

- a restart is drawn until clear (:func:`ccik._kernels.solve.clear_start.clear_start`: lm's
  restart sequence, and once per solve the robot inserted into the scene from its base;
  none clear: a free phase from a fresh draw; nothing clear found in the budget:
  ``STATUS_COLLISION``);
- a step whose end is not clear is corrected by Gauss-Newton steps onto the violated
  and touching clearances (:func:`correct_onto_contacts`), else cut back along the
  straight line from the current (clear) iterate, each trial moved within the limits
  (:func:`keep_clear`);
- an obstacle in contact (``g_j`` within :data:`BAND`) whose distance the step would
  shrink is held (:func:`hold_contacts`): the gradient of ``g_j`` (the obstacle's outward
  normal at the closest point times that point's Jacobian) is projected out of the
  Jacobian, so the recomputed step slides along the obstacle (an active set, as for the
  actuator limits).

So every answer returned is clear, or says it is not: a free phase's iterates are never
returned unless clear, and the closest iterate kept is a clear one.

A segment far from an obstacle is not measured exactly: the arc lies within half its
length of its chord's midpoint, and a signed distance is 1-Lipschitz, so the distance
from the midpoint less half the length bounds it below (:func:`clearances`).
"""

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ccik._kernels.geometry.chain import chain_frames
from ccik._kernels.geometry.clearance import (
    CAPSULE,
    HALF_SPACE,
    KIND,
    MESH,
    SPHERE,
    TRIANGLE,
    arc_obstacle,
    arc_world,
    point_sdf,
    segment_frame,
)
from ccik._kernels.geometry.mesh import BOUND, CENTRE, face_normal, inside, mesh_point
from ccik._kernels.geometry.se3 import adjoint_apply
from ccik._kernels.geometry.segment import segment_columns
from ccik._kernels.linalg.cholesky import cholesky_solve
from ccik._kernels.solve.limits import (
    SEG_FREE,
    SEG_RADIUS,
    enforce_limits_afresh,
    hold_direction,
    remove_component,
    zero_frozen,
)
from ccik._kernels.solve.lm import lm_damping2

CERTIFY = 1e-10  # the clearance's tolerance in the loop [kernel length]
BAND = 1e-6  # a clearance within this of the margin is in contact [kernel length]
AIM = 0.5 * (CERTIFY + BAND)  # where a correction puts a violated clearance
BISECTIONS = 40
CORRECTIONS = 4

Contacts = namedtuple("Contacts", "g seg frac normal active q xt xs frame point c local glob "
                                   "table x_last Rs_last ps_last known x0 G b rows A S r y")
"""Scratch of the clearance constraints: per obstacle (M) its clearance ``g`` less the
margin (a lower bound when far), the segment and arc-length fraction of its closest point,
the obstacle's outward unit ``normal`` (M, 3) there, whether it is ``active`` (held) and its
held direction ``q`` (M, 3n); ``xt``, ``xs`` (3n,), ``frame`` (4, 3), ``point`` (3,),
``c`` (3n,), ``local`` (3, 6) and ``glob`` (6,) scratch; the last evaluation's per
segment and obstacle clearances (or lower bounds) ``table`` (n, M), configuration
``x_last`` (3n,) and frames ``Rs_last`` (n + 1, 3, 3), ``ps_last`` (n + 1, 3), valid when
``known[0]`` is 1 (:func:`clearances`); ``x0`` (3n,) the clear start of lm's free
phase (:mod:`ccik._kernels.solve.loop`); ``G`` (3n, 3n) scratch of :func:`push_step`,
``b`` (3n,) its and :func:`correct_onto_contacts`' step; ``rows``, ``r``, ``y`` (3n,),
``A`` and ``S`` (3n, 3n) scratch of :func:`correct_onto_contacts` (and of the insertion,
:func:`ccik._kernels.solve.clear_start.insert_robot`)."""


@njit(cache=True)
def contact_scratch(M, n):
    return Contacts(np.empty(M), np.zeros(M), np.zeros(M), np.zeros((M, 3)), np.zeros(M),
                    np.zeros((M, 3 * n)), np.empty(3 * n), np.empty(3 * n), np.empty((4, 3)),
                    np.empty(3), np.empty(3 * n), np.empty((3, 6)), np.empty(6),
                    np.empty((n, M)), np.empty(3 * n), np.empty((n + 1, 3, 3)),
                    np.empty((n + 1, 3)), np.zeros(1), np.empty(3 * n),
                    np.empty((3 * n, 3 * n)), np.empty(3 * n), np.empty(3 * n),
                    np.empty((3 * n, 3 * n)), np.empty((3 * n, 3 * n)), np.empty(3 * n),
                    np.empty(3 * n))


@njit(cache=True)
def outward_normal(obstacles, j, p, out):
    """The unit gradient of the signed distance of obstacle row ``j`` at the point ``p``
    (3,) into ``out``; zeros where it is not defined (``p`` on a sphere's centre, a
    capsule's axis). For a mesh: away from its nearest surface point (towards it from
    inside a closed mesh), or that triangle's face normal where ``p`` lies on it."""
    row = obstacles[j]
    kind = row[KIND]
    if kind == MESH:
        q = np.empty(3)
        d, t = mesh_point(obstacles, j, p[0], p[1], p[2], q, out)
        if d == 0.0:
            face_normal(obstacles[t], out)
            return
        sign = -1.0 if inside(obstacles, j, p[0], p[1], p[2]) else 1.0
        for i in range(3):
            out[i] = sign * (p[i] - q[i]) / d
        return
    if kind == HALF_SPACE:
        for i in range(3):
            out[i] = row[4 + i]
        return
    if kind == SPHERE:
        for i in range(3):
            out[i] = p[i] - row[1 + i]
    elif kind == CAPSULE:
        e0, e1, e2 = row[4] - row[1], row[5] - row[2], row[6] - row[3]
        w0, w1, w2 = p[0] - row[1], p[1] - row[2], p[2] - row[3]
        ee = e0 * e0 + e1 * e1 + e2 * e2
        u = 0.0 if ee == 0.0 else min(1.0, max(0.0, (w0 * e0 + w1 * e1 + w2 * e2) / ee))
        out[0], out[1], out[2] = w0 - u * e0, w1 - u * e1, w2 - u * e2
    else:  # box: outside, towards p from its nearest point; inside, the nearest face's
        local = np.empty(3)
        d0, d1, d2 = p[0] - row[1], p[1] - row[2], p[2] - row[3]
        for k in range(3):
            local[k] = d0 * row[7 + k] + d1 * row[10 + k] + d2 * row[13 + k]
        g = np.zeros(3)
        outside = False
        for k in range(3):
            e = abs(local[k]) - row[4 + k]
            if e > 0.0:
                outside = True
                g[k] = math.copysign(e, local[k])
        if not outside:
            best = 0
            for k in range(1, 3):
                if abs(local[k]) - row[4 + k] > abs(local[best]) - row[4 + best]:
                    best = k
            g[best] = math.copysign(1.0, local[best])
        for i in range(3):
            out[i] = row[7 + 3 * i] * g[0] + row[8 + 3 * i] * g[1] + row[9 + 3 * i] * g[2]
    norm = math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2])
    for i in range(3):
        out[i] = out[i] / norm if norm > 0.0 else 0.0


@njit(cache=True, inline="always")  # as a call: a tenth of a scene solve
def clearances(x, obstacles, seg, margin, frames, con):
    """Fill ``con`` with the clearances of ``x`` (3n,) (frames of ``x`` computed into
    ``frames``); returns ``(clear, in_contact)``: every clearance above :data:`CERTIFY`,
    and whether one is within :data:`BAND` (:func:`clearances_framed`)."""
    n = x.shape[0] // 3
    chain_frames(x, n, frames.Rs, frames.ps, frames.cache, frames.Rseg, frames.pseg)
    return clearances_framed(x, obstacles, seg, margin, frames, con)


@njit(cache=True, inline="always")  # as a call: a tenth of a scene solve
def clearances_framed(x, obstacles, seg, margin, frames, con):
    """:func:`clearances` where ``frames`` already are those of ``x``
    (:func:`clearances_within` :data:`BAND`)."""
    return clearances_within(x, obstacles, seg, margin, frames, con, BAND)


@njit(cache=True)
def clearances_within(x, obstacles, seg, margin, frames, con, band):
    """:func:`clearances_framed` with every clearance below ``band`` exact (the others
    may be lower bounds above it, the closest point of those not set).

    A segment and obstacle are measured exactly only when a lower bound does not already
    put them beyond ``band``: the larger of the distance from the chord's midpoint less
    half the segment's length, and the pair's value at the last evaluation less how far
    any point of the segment can have moved since (:func:`segment_movement`)."""
    n = x.shape[0] // 3
    Rs, ps = frames.Rs, frames.ps
    M = obstacles.shape[0]
    g, frame, point, table = con.g, con.frame, con.point, con.table
    known = con.known[0] != 0.0
    for j in range(M):
        g[j] = math.inf
    for k in range(n):
        kappa = x[k]
        length = x[2 * n + k]
        radius = seg[k, SEG_RADIUS]
        move = segment_movement(x, k, Rs, ps, con) if known else math.inf
        mid0 = 0.5 * (ps[k, 0] + ps[k + 1, 0])  # the chord's midpoint
        mid1 = 0.5 * (ps[k, 1] + ps[k + 1, 1])
        mid2 = 0.5 * (ps[k, 2] + ps[k + 1, 2])
        framed = False
        for j in range(M):
            if obstacles[j, KIND] == TRIANGLE:  # a mesh's: measured with its header
                table[k, j] = math.inf
                continue
            bound = table[k, j] - move if known else -math.inf
            if bound <= band:
                row = obstacles[j]
                kind = row[KIND]
                if kind == SPHERE:
                    dx, dy, dz = mid0 - row[1], mid1 - row[2], mid2 - row[3]
                    near = math.sqrt(dx * dx + dy * dy + dz * dz) - row[4]
                elif kind == HALF_SPACE:
                    near = ((mid0 - row[1]) * row[4] + (mid1 - row[2]) * row[5]
                            + (mid2 - row[3]) * row[6])
                elif kind == MESH:  # the ball holding it
                    dx = mid0 - row[CENTRE]
                    dy = mid1 - row[CENTRE + 1]
                    dz = mid2 - row[CENTRE + 2]
                    near = math.sqrt(dx * dx + dy * dy + dz * dz) - row[BOUND]
                else:
                    near = point_sdf(row, mid0, mid1, mid2)
                bound = max(bound, near - (0.5 * length + radius + margin))
            if bound >= g[j] or bound > band:
                table[k, j] = bound
                g[j] = min(g[j], bound)
                continue
            if not framed:
                segment_frame(Rs[k], ps[k], x[n + k], frame)
                framed = True
            d, s = arc_obstacle(obstacles, j, frame, kappa, length, CERTIFY)
            d -= radius + margin
            table[k, j] = d
            if d < g[j]:
                g[j] = d
                con.seg[j] = k
                con.frac[j] = s / length
                arc_world(frame, kappa, s, point)
                outward_normal(obstacles, j, point, con.normal[j])
    for j in range(3 * n):
        con.x_last[j] = x[j]
    for k in range(n + 1):
        for i in range(3):
            con.ps_last[k, i] = ps[k, i]
            for c in range(3):
                con.Rs_last[k, i, c] = Rs[k, i, c]
    con.known[0] = 1.0
    clear = True
    contact = False
    for j in range(M):
        if g[j] <= CERTIFY:
            clear = False
        if g[j] <= BAND:
            contact = True
    return clear, contact


@njit(cache=True, inline="always")
def segment_movement(x, k, Rs, ps, con):
    """A bound on how far any point of segment k moved from the last evaluation
    (``con.x_last``, its frames) to ``x`` (frames ``Rs``, ``ps``). The point at arc-length
    fraction f is ``o + R c(f l; kappa, phi)``, so it moved by at most
    ``|do| + |dR|_F l + |dc|``, and along the straight line between the two
    configurations ``|dc/dkappa| <= s^2 / 2``, ``|dc/dphi| = x(s) <= |kappa| s^2 / 2`` and
    ``|dc/dl| <= f`` (``c(s) = int_0^s (sin, cos)(kappa u) du``), with ``s <= l`` and
    kappa, l at their largest there."""
    n = x.shape[0] // 3
    xl, Rl, pl = con.x_last, con.Rs_last, con.ps_last
    do = 0.0
    dr = 0.0
    for i in range(3):
        do += (ps[k, i] - pl[k, i]) ** 2
        for c in range(3):
            dr += (Rs[k, i, c] - Rl[k, i, c]) ** 2
    length = x[2 * n + k]
    top = max(length, xl[2 * n + k])
    curve = max(abs(x[k]), abs(xl[k]))
    return (math.sqrt(do) + math.sqrt(dr) * length
            + 0.5 * top * top * (abs(x[k] - xl[k]) + curve * abs(x[n + k] - xl[n + k]))
            + abs(length - xl[2 * n + k]))


@njit(cache=True)
def keep_clear(x_new, x, L, limits, lim, obstacles, margin, frames, con):
    """Make ``x_new`` (within the limits) clear, given the clear iterate ``x``: first by
    up to :data:`CORRECTIONS` Gauss-Newton steps onto the violated and touching
    clearances (:func:`correct_onto_contacts`: aimed just inside the contact band, each
    moved within the limits, so the step keeps its progress along the obstacles), else by
    bisection on
    the straight line back towards ``x`` (each trial moved within the limits as
    :func:`ccik._kernels.solve.limits.enforce_limits_afresh` does). Returns ``(changed,
    on_bound, in_contact)``: whether it moved, the limits' on-bound flag of the final
    point (valid only if it moved) and whether an obstacle is in contact (``con`` holds
    the final point's clearances)."""
    seg = limits.segments
    clear, contact = clearances(x_new, obstacles, seg, margin, frames, con)
    if clear:
        return False, False, contact
    n = L.shape[0]
    m = x.shape[0]
    g = con.g
    for _ in range(CORRECTIONS):
        if not correct_onto_contacts(x_new, n, m, seg, frames, con):
            break
        on_bound = enforce_limits_afresh(x_new, x, L, limits, lim)
        clear, contact = clearances(x_new, obstacles, seg, margin, frames, con)
        if clear:
            return True, on_bound, contact
    # back towards x: regula falsi (Illinois) on the smallest clearance, bracketed by
    # x (clear) and x_new (not), aimed inside the contact band, bisection once the
    # bracket stops shrinking; lo stays clear
    xt = con.xt
    lo, hi = 0.0, 1.0
    g_lo = math.nan  # x's clearance: not known here (the first trial bisects)
    g_hi = _smallest(g)
    for _ in range(BISECTIONS):
        t = 0.5 * (lo + hi)
        if g_lo > g_hi:  # False while g_lo is NaN
            t = lo + (hi - lo) * (g_lo - AIM) / (g_lo - g_hi)
            if not lo < t < hi:
                t = 0.5 * (lo + hi)
        for j in range(m):
            xt[j] = x[j] + t * (x_new[j] - x[j])
        enforce_limits_afresh(xt, x, L, limits, lim)
        ok, _ = clearances(xt, obstacles, seg, margin, frames, con)
        value = _smallest(g)
        if ok:
            lo, g_lo = t, value
            if value <= BAND:
                break
            g_hi = 0.5 * (g_hi + AIM)  # Illinois: the stale end's weight halved
        else:
            hi, g_hi = t, value
    for j in range(m):
        x_new[j] = x[j] + lo * (x_new[j] - x[j])
    on_bound = enforce_limits_afresh(x_new, x, L, limits, lim)
    _, contact = clearances(x_new, obstacles, seg, margin, frames, con)
    return True, on_bound, contact


@njit(cache=True)
def correct_onto_contacts(x, n, m, seg, frames, con):
    """One Gauss-Newton correction of ``x`` (3n,; its frames and clearances in ``frames``
    and ``con``) onto every violated or touching clearance at once: the least-norm ``dx``
    with ``c_j . dx = AIM - g_j`` for each obstacle j with ``g_j`` < :data:`BAND` (the
    m = 3n most violated at most; inextensible lengths fixed), so a correction onto one
    obstacle does not push the body into another. Returns False when there is none to
    make (no gradient, or the rows are dependent)."""
    g, c, rows, A, r = con.g, con.c, con.rows, con.A, con.r
    k = smallest_rows(g, BAND, m, rows)
    for a in range(k):
        j = int(rows[a])
        contact_gradient(x, n, m, j, False, seg, frames, con)
        for i in range(n):
            if seg[i, SEG_FREE] == 0.0:
                c[2 * n + i] = 0.0  # an inextensible length stays
        for v in range(m):
            A[a, v] = c[v]
        r[a] = AIM - g[j]
    # a rounding's worth of damping: dependent rows stay solvable
    if not least_norm_step(A, r, k, m, -1e-12, con.S, con.y, con.b):
        return False
    for v in range(m):
        x[v] += con.b[v]
    return True


@njit(cache=True)
def smallest_rows(g, below, cap, rows):
    """Into ``rows``: the obstacles whose ``g`` is below ``below``, the ``cap`` smallest
    kept (in no particular order); returns how many."""
    k = 0
    for h in range(g.shape[0]):
        if not g[h] < below:
            continue
        if k < cap:
            rows[k] = h
            k += 1
            continue
        worst = 0
        for a in range(1, k):
            if g[int(rows[a])] > g[int(rows[worst])]:
                worst = a
        if g[h] < g[int(rows[worst])]:
            rows[worst] = h
    return k


@njit(cache=True)
def least_norm_step(A, r, k, m, damping, S, y, dx):
    """The damped least-norm ``dx`` (m,) of ``A dx = r`` (k rows of ``A``, ``r``):
    ``dx = A^T y`` with ``(A A^T + d I) y = r``, ``d`` = ``damping`` if it is >= 0,
    else ``-damping`` times the trace of ``A A^T``; scratch ``S`` (>= k, >= k), ``y``.
    Returns False when it has no solution (a zero or indefinite system)."""
    trace = 0.0
    for a in range(k):
        for b in range(a + 1):
            acc = 0.0
            for v in range(m):
                acc += A[a, v] * A[b, v]
            S[a, b] = acc
        trace += S[a, a]
    if not trace > 0.0:
        return False
    d = damping if damping >= 0.0 else -damping * trace
    for a in range(k):
        S[a, a] += d
        for b in range(a):
            S[b, a] = S[a, b]
    if not cholesky_solve(S, r, y, k):
        return False
    for v in range(m):
        acc = 0.0
        for a in range(k):
            acc += A[a, v] * y[a]
        dx[v] = acc
    return True


@njit(cache=True, inline="always")
def _smallest(g):
    out = math.inf
    for j in range(g.shape[0]):
        out = min(out, g[j])
    return out


@njit(cache=True)
def reset_contacts(con):
    for j in range(con.active.shape[0]):
        con.active[j] = 0.0


@njit(cache=True)
def hold_contacts(J, x, dy, free, seg, frames, con, held, held_q):
    """Active set of the clearances: for every obstacle in contact whose clearance the
    step ``dy`` (m,) shrinks to first order, project the clearance's gradient out of the
    Jacobian ``J`` (6, m) (orthonormalised against the frozen variables, the contacts
    already held and the actuator limits held, ``held`` (K,) flags of ``held_q`` (K, 3n)
    rows), so the recomputed step slides along it; returns whether one was newly held.
    ``frames`` must be those of ``x``."""
    n = x.shape[0] // 3
    m = dy.shape[0]
    M = con.g.shape[0]
    c, q, active = con.c, con.q, con.active
    changed = False
    for j in range(M):
        if active[j] != 0.0 or con.g[j] > BAND:
            continue
        contact_gradient(x, n, m, j, free, seg, frames, con)
        rate = 0.0
        for v in range(m):
            rate += c[v] * dy[v]
        if rate >= 0.0:
            continue
        zero_frozen(J, c, m)  # frozen variables are held already
        for h in range(held.shape[0]):
            if held[h] != 0.0:
                remove_component(c, held_q[h], m)
        for h in range(M):
            if active[h] != 0.0:
                remove_component(c, q[h], m)
        active[j] = 1.0
        if hold_direction(J, c, q[j], m):
            changed = True
    return changed


@njit(cache=True)
def contact_gradient(x, n, m, j, free, seg, frames, con):
    """The gradient of obstacle j's clearance with respect to the step's unknowns into
    ``con.c`` (m,): ``(kappa, phi)`` (m = 2n) or, with free lengths, ``(theta, phi, l)``
    (m = 3n, inextensible lengths 0). The closest point (segment k at the arc-length
    fraction ``con.frac[j]``) moves with the spatial twist of every earlier segment's
    variables and with segment k's own (its arc at a fixed fraction); its clearance by
    the normal's component of that motion (the closest point's own motion along the
    body does not change it to first order)."""
    Rs, ps, cache = frames.Rs, frames.ps, frames.cache
    c, local, glob, point, frame = con.c, con.local, con.glob, con.point, con.frame
    nrm = con.normal[j]
    k = int(con.seg[j])
    frac = con.frac[j]
    for v in range(m):
        c[v] = 0.0
    kappa = x[k]
    length = x[2 * n + k]
    s = frac * length
    segment_frame(Rs[k], ps[k], x[n + k], frame)
    arc_world(frame, kappa, s, point)
    for i in range(k):
        segment_columns(x[i], x[2 * n + i], cache[i], local[0], local[1], local[2])
        for col in range(3 if m > 2 * n else 2):
            adjoint_apply(Rs[i], ps[i], local[col], glob)
            w0, w1, w2 = glob[0], glob[1], glob[2]
            v0 = glob[3] + w1 * point[2] - w2 * point[1]
            v1 = glob[4] + w2 * point[0] - w0 * point[2]
            v2 = glob[5] + w0 * point[1] - w1 * point[0]
            c[col * n + i] = nrm[0] * v0 + nrm[1] * v1 + nrm[2] * v2
    # segment k's own variables, in the segment frame (b, a, t) of its base
    t = kappa * s
    if abs(t) < 1e-3:
        dxk = s * s * (0.5 - t * t / 8.0 + t ** 4 / 144.0)
        dzk = s * s * (-t / 3.0 + t ** 3 / 30.0)
    else:
        dxk = s * s * (math.sin(t) / t - (1.0 - math.cos(t)) / (t * t))
        dzk = s * s * (t * math.cos(t) - math.sin(t)) / (t * t)
    h = 0.5 * t
    sh = 1.0 - h * h / 6.0 if abs(h) < 1e-4 else math.sin(h) / h
    bend = s * h * sh * sh  # x(s)
    nb = nrm[0] * frame[1, 0] + nrm[1] * frame[1, 1] + nrm[2] * frame[1, 2]
    na = nrm[0] * frame[2, 0] + nrm[1] * frame[2, 1] + nrm[2] * frame[2, 2]
    nt = nrm[0] * frame[3, 0] + nrm[1] * frame[3, 1] + nrm[2] * frame[3, 2]
    c[k] = nb * dxk + nt * dzk
    c[n + k] = na * bend
    if m > 2 * n:
        c[2 * n + k] = frac * (nb * math.sin(t) + nt * math.cos(t))
    if free and m > 2 * n:  # to (theta, phi, l): at fixed theta a length change moves kappa
        for i in range(n):
            ell = x[2 * n + i]
            ck = c[i]
            c[i] = ck / ell
            if seg[i, SEG_FREE] != 0.0:
                c[2 * n + i] -= (x[i] / ell) * ck
            else:
                c[2 * n + i] = 0.0


@njit(cache=True)
def push_step(x, J, V, dy, free, seg, params, obstacles, margin, frames, con):
    """A step that pushes the body out of the obstacles it overlaps while keeping the
    task: Levenberg-Marquardt on the task's residual ``V`` (6,; Jacobian ``J`` (6, m),
    both at ``x``) stacked with one row per obstacle closer than :data:`BAND`, ``BAND -
    g_j`` (gradient ``c_j``), so ``(J^T J + sum c_j c_j^T + lambda^2 I) dy = J^T V +
    sum c_j (BAND - g_j)`` with lm's damping at the stacked residual's norm, into ``dy``
    (m,). For a redundant task from a solution that collides this moves along the
    solutions towards clear ones. Returns ``(solved, the stacked residual's norm)``;
    ``frames`` must be those of ``x``."""
    n = x.shape[0] // 3
    m = dy.shape[0]
    G, b, c = con.G, con.b, con.c
    clearances_framed(x, obstacles, seg, margin, frames, con)
    norm2 = 0.0
    for r in range(6):
        norm2 += V[r] * V[r]
    for i in range(m):
        acc = 0.0
        for r in range(6):
            acc += J[r, i] * V[r]
        b[i] = acc
        for k in range(i + 1):
            acc = 0.0
            for r in range(6):
                acc += J[r, i] * J[r, k]
            G[i, k] = acc
    for j in range(obstacles.shape[0]):
        if obstacles[j, KIND] == TRIANGLE or con.g[j] >= BAND:
            continue
        contact_gradient(x, n, m, j, free, seg, frames, con)
        gap = BAND - con.g[j]
        norm2 += gap * gap
        for i in range(m):
            b[i] += c[i] * gap
            for k in range(i + 1):
                G[i, k] += c[i] * c[k]
    damping2 = lm_damping2(params, math.sqrt(norm2))
    for i in range(m):
        G[i, i] += damping2
        for k in range(i):
            G[k, i] = G[i, k]
    return cholesky_solve(G, b, dy, m), math.sqrt(norm2)
