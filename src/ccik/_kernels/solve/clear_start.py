"""A clear configuration to start from: drawn among lm's restarts, else the robot inserted.

:func:`clear_start` keeps a start that is clear, else draws lm's restarts until one is.
Where the clear configurations are a thin tube around one (a duct closed around the
body), no draw lands in it; the first search of a solve then inserts the robot
(:func:`insert_robot`), as one is pushed into a duct: from its base, segment by segment.
Segment k grows in steps of 1/:data:`GROWTH_STEPS` of its length (the segments after it
held straight at a vanishing length), and after each step a few Levenberg trials in a
trust region (:data:`SETTLE`, :data:`TRUST`) move the bending vectors ``l_i kappa_i (cos
phi_i, sin phi_i)`` (radians) of segments k - 1 and k to raise every clearance below a
cushion (:data:`CUSHION` of a growth step) towards it, until each is at least half the
cushion: the least squares of the hinge residuals ``cushion - g_j``, so walls on either
side balance and the tip keeps to the middle of a duct as it advances. Bending vectors,
not ``(kappa, phi)``: a straight segment bends in any plane, as the gradient along ``phi``
divided by ``kappa`` has a limit at ``kappa = 0`` (both vanish with it; ``kappa`` is kept
just above 0, :data:`VANISHING`). The grown robot is a start like a drawn one: moved
within the limits, and used only if clear.

An inextensible segment grows to its length. An extensible one grows towards its longest
and ends where it gets stuck (a growth step after which some clearance stays negative:
the duct turns there; the step is taken back), unless it is still shorter than its
shortest: then the segment before is taken back a growth step (up to :data:`RETRIES`
times) and this one grown again. While it grows, the junction with the segment before
(if extensible too) is a fifth unknown of the trials, moved along the body with both
bending angles kept, so the junction settles where the duct turns. Given the tip's target
point, the last segment ends at its clear growth step (within its limits) whose tip is
nearest it, tried from each of the segment before's last :data:`RETRIES` steps too, the
nearest of all kept. Once the inserted start's phases have failed, lm's later searches
that find nothing clear start free phases from fresh draws
(:mod:`ccik._kernels.solve.loop`), as they did before there was an insertion.

In the pipes of ``benchmarks/scene.py --scene pipe`` (a closed duct of boxes around the
whole body) the draws find no clear start from n = 4 on, and the insertion does (the
README's table).
"""

import math

import numpy as np
from numba import njit

from ccik._kernels.geometry.chain import chain_frames
from ccik._kernels.linalg.cholesky import cholesky_solve
from ccik._kernels.solve.collisions import (
    clearances,
    clearances_within,
    contact_gradient,
    smallest_rows,
)
from ccik._kernels.solve.limits import (
    SEG_FREE,
    SEG_LMAX,
    SEG_LMIN,
    enforce_limits_afresh,
    enforce_limits_from_straight,
)
from ccik._kernels.solve.restarts import restart

DRAWS = 200
KEPT, INSERTED, TRIED, FALLBACK = 0, 1, 2, 3  # how clear_start found its start
FEW_DRAWS = 10  # a restart's draws where the start's found none clear
GROWTH_STEPS = 8  # per segment
SETTLE = 8  # Levenberg-Marquardt trials after each growth step, at most
CUSHION = 0.25  # the clearance aimed at, in growth steps
ENOUGH = 0.5  # a growth step settles once every clearance is this share of the cushion
TRUST = 0.3  # the largest change of a segment's bending vector in one trial [rad]
DAMPING = 1e-3  # Levenberg's, relative to the mean squared gradient
RETRIES = 4  # growth steps taken back from the segment before, per segment
SHORTEST = 0.01  # the least a junction's move leaves of the growing segment, in growth steps
VANISHING = 1e-9  # a segment not yet grown: its length, and the least curvature (relative)


@njit(cache=True)
def clear_start(stall, x, fallback, L, params, limits, lim, obstacles, margin, frames, con,
                draws, insert, aim):
    """Make the start ``x`` (within the limits) clear: keep it if it is, else draw up to
    ``draws`` of lm's restarts (within the limits) until one is, else (if ``insert``: once
    a solve) insert the robot (:func:`insert_robot`; ``aim`` the tip's target point or
    empty), else take ``fallback`` (3n,; within
    the limits); returns ``(clear, on_bound, in_contact)`` of the result and how it was
    found: :data:`KEPT` (the start or a draw), :data:`INSERTED`, :data:`TRIED` (inserted,
    not clear, so the fallback) or :data:`FALLBACK` (the insertion is deterministic: once
    it ran, another would repeat it)."""
    seg = limits.segments
    n = L.shape[0]
    clear, contact = clearances(x, obstacles, seg, margin, frames, con)
    if clear:
        return True, enforce_limits_afresh(x, x, L, limits, lim), contact, KEPT
    for _ in range(draws):
        restart(stall, x, n, L, params, seg)
        on_bound = enforce_limits_from_straight(x, L, limits, lim)
        clear, contact = clearances(x, obstacles, seg, margin, frames, con)
        if clear:
            return True, on_bound, contact, KEPT
    if insert:
        insert_robot(x, L, seg, obstacles, margin, frames, con, aim)
        on_bound = enforce_limits_afresh(x, x, L, limits, lim)
        clear, contact = clearances(x, obstacles, seg, margin, frames, con)
        if clear:
            return True, on_bound, contact, INSERTED
    for j in range(3 * n):
        x[j] = fallback[j]
    on_bound = enforce_limits_afresh(x, x, L, limits, lim)
    clear, contact = clearances(x, obstacles, seg, margin, frames, con)
    return clear, on_bound, contact, TRIED if insert else FALLBACK


@njit(cache=True)
def insert_robot(x, L, seg, obstacles, margin, frames, con, aim):
    """Grow the robot into the scene from its base (the module's doc) into ``x`` (3n,;
    an inextensible segment at its length ``L`` (n,) at the end, an extensible one at the
    length it grew to; the limits not applied); returns whether it is clear. With a
    target point for the tip ``aim`` (3,; else empty), an extensible last segment ends,
    among its growth steps that are clear and within its limits, at the one whose tip is
    nearest ``aim`` (over the attempts from the segment before's last steps). Scratch:
    ``con``'s ``xt`` (the trial's start), ``S[0]`` (the growth step's start), ``S[1]``
    and ``S[2]`` (the nearest of an attempt, of all), ``rows``, ``A``, ``r``, ``G``,
    ``b`` and ``y``."""
    n = L.shape[0]
    least = VANISHING / _sum(L)
    for i in range(n):
        x[i] = least
        x[n + i] = 0.0
        x[2 * n + i] = VANISHING * L[i]
    g, rows, A, r, xt = con.g, con.rows, con.A, con.r, con.xt
    back, near, keep = con.S[0], con.S[1], con.S[2]  # a step's start, the nearest (best)
    H, rhs, dth = con.G, con.b, con.y
    most = 0  # growth steps of a segment, at most
    for k in range(n):
        top = seg[k, SEG_LMAX] if seg[k, SEG_FREE] != 0.0 else L[k]
        most = max(most, int(math.ceil(top * GROWTH_STEPS / L[k])) + 1)  # noqa: RUF046
    steps = np.empty((2, most, 3 * n))  # after each growth step: this segment's, the last's
    before = 0  # the growth step at which the last segment ended
    for k in range(n):
        mine, last = k % 2, 1 - k % 2
        retries = RETRIES
        first = max(k - 1, 0)
        free = seg[k, SEG_FREE] != 0.0
        slide = k > 0 and free and seg[k - 1, SEG_FREE] != 0.0
        m = 2 * (k + 1 - first) + (1 if slide else 0)  # bending angles (and the junction)
        ds = L[k] / GROWTH_STEPS
        cushion = CUSHION * ds
        top = seg[k, SEG_LMAX] if free else L[k]
        aimed = free and k == n - 1 and aim.shape[0] == 3
        nearest = best = math.inf
        while True:  # attempts: the last segment's from each of the last steps before
            step = ended = 0
            while True:
                step += 1
                for v in range(3 * n):
                    back[v] = x[v]
                grow = min(L[k] * step / GROWTH_STEPS, top)
                x[2 * n + k] = grow
                merit = _measure(x, obstacles, seg, margin, frames, con, cushion)
                trust = TRUST
                for _ in range(SETTLE):
                    if _smallest(g) >= ENOUGH * cushion:
                        break
                    count = smallest_rows(g, cushion, 3 * n, rows)
                    for a in range(count):
                        j = int(rows[a])
                        bending_gradient(x, n, j, first, k, L[k] if slide else 0.0, seg, frames,
                                         con, A[a])
                        r[a] = cushion - g[j]
                    trace = 0.0
                    for u in range(m):
                        acc = 0.0
                        for a in range(count):
                            acc += A[a, u] * r[a]
                        rhs[u] = acc
                        for v in range(u + 1):
                            acc = 0.0
                            for a in range(count):
                                acc += A[a, u] * A[a, v]
                            H[u, v] = acc
                        trace += H[u, u]
                    if not trace > 0.0:
                        break
                    for u in range(m):
                        H[u, u] += DAMPING * trace / m
                        for v in range(u):
                            H[v, u] = H[u, v]
                    if not cholesky_solve(H, rhs, dth, m):
                        break
                    big = abs(dth[m - 1]) if slide else 0.0
                    for i in range(first, k + 1):
                        v = 2 * (i - first)
                        big = max(big, math.hypot(dth[v], dth[v + 1]))
                    shrink = min(1.0, trust / big) if big > 0.0 else 0.0
                    for v in range(3 * n):
                        xt[v] = x[v]
                    if slide:  # the junction moves along the body, the bending angles kept
                        d = shrink * dth[m - 1] * L[k]
                        ell = x[2 * n + k - 1]
                        d = min(max(d, seg[k - 1, SEG_LMIN] - ell, x[2 * n + k] - seg[k, SEG_LMAX]),
                                seg[k - 1, SEG_LMAX] - ell, x[2 * n + k] - SHORTEST * ds)
                        for i in range(k - 1, k + 1):
                            theta = x[i] * x[2 * n + i]
                            x[2 * n + i] += d if i < k else -d
                            x[i] = max(theta / x[2 * n + i], least)
                    for i in range(first, k + 1):  # l w_i + dth (cos, sin; -sin, cos) phi_i
                        v = 2 * (i - first)
                        along = x[i] + shrink * dth[v] / x[2 * n + i]
                        across = shrink * dth[v + 1] / x[2 * n + i]
                        x[i] = max(math.hypot(along, across), least)
                        x[n + i] += math.atan2(across, along)
                    trial = _measure(x, obstacles, seg, margin, frames, con, cushion)
                    if trial < merit:
                        merit = trial
                        trust = min(2.0 * trust, TRUST)
                    else:  # back, in a smaller trust region
                        for v in range(3 * n):
                            x[v] = xt[v]
                        _measure(x, obstacles, seg, margin, frames, con, cushion)
                        trust *= 0.25
                if free and _smallest(g) < 0.0:
                    if x[2 * n + k] > seg[k, SEG_LMIN] + 0.5 * ds:  # stuck: ends here
                        for v in range(3 * n):
                            x[v] = back[v]
                        ended = step - 1
                        break
                    if (slide and retries > 0 and before > 1
                            and steps[last, before - 2, 2 * n + k - 1] >= seg[k - 1, SEG_LMIN]):
                        retries -= 1  # stuck short of its shortest: the last segment a step
                        before -= 1  # shorter, and this one grown again
                        for v in range(3 * n):
                            x[v] = steps[last, before - 1, v]
                        step = 0
                        nearest = math.inf
                        continue
                for v in range(3 * n):
                    steps[mine, step - 1, v] = x[v]
                ended = step
                if aimed and _smallest(g) >= 0.0 and x[2 * n + k] >= seg[k, SEG_LMIN]:
                    tip = frames.ps[n]
                    d = (tip[0] - aim[0]) ** 2 + (tip[1] - aim[1]) ** 2 + (tip[2] - aim[2]) ** 2
                    if d < nearest:
                        nearest = d
                        for v in range(3 * n):
                            near[v] = x[v]
                if grow >= top:
                    break
            if not aimed:
                break
            if nearest < best:
                best = nearest
                for v in range(3 * n):
                    keep[v] = near[v]
            if (slide and retries > 0 and before > 1
                    and steps[last, before - 2, 2 * n + k - 1] >= seg[k - 1, SEG_LMIN]):
                retries -= 1  # the tip's nearest to the aim with the segment before a
                before -= 1  # step shorter
                for v in range(3 * n):
                    x[v] = steps[last, before - 1, v]
                nearest = math.inf
                continue
            if best < math.inf:
                for v in range(3 * n):
                    x[v] = keep[v]
            break
        before = ended
    for i in range(n):
        if seg[i, SEG_FREE] == 0.0:
            x[2 * n + i] = L[i]
    clear, _ = clearances(x, obstacles, seg, margin, frames, con)
    return clear


@njit(cache=True)
def bending_gradient(x, n, j, first, k, junction, seg, frames, con, out):
    """The gradient of obstacle j's clearance (``con`` and ``frames`` those of ``x``) with
    respect to the bending vectors ``l_i kappa_i (cos phi_i, sin phi_i)`` of segments
    ``first..k``, each in its plane's frame (along it, across it) [per radian], into
    ``out[2 (i - first)]``, ``out[2 (i - first) + 1]``: the ``kappa`` and ``phi``
    gradients divided by ``l_i`` and ``l_i kappa_i`` (``kappa_i`` > 0); with ``junction``
    > 0 also, into ``out[2 (k - first) + 2]``, with respect to the junction of segments
    k - 1 and k moved along the body by ``junction`` (``l_{k-1}`` longer and ``l_k``
    shorter, their bending angles kept: ``d/dl = c_l - (kappa / l) c_kappa`` each)."""
    c = con.c
    slide = junction > 0.0
    contact_gradient(x, n, 3 * n if slide else 2 * n, j, False, seg, frames, con)
    for i in range(first, k + 1):
        v = 2 * (i - first)
        out[v] = c[i] / x[2 * n + i]
        out[v + 1] = c[n + i] / (x[i] * x[2 * n + i])
    if slide:
        a, b = k - 1, k
        out[2 * (k + 1 - first)] = junction * (
            c[2 * n + a] - x[a] / x[2 * n + a] * c[a]
            - c[2 * n + b] + x[b] / x[2 * n + b] * c[b])


@njit(cache=True, inline="always")
def _measure(x, obstacles, seg, margin, frames, con, cushion):
    n = x.shape[0] // 3
    chain_frames(x, n, frames.Rs, frames.ps, frames.cache, frames.Rseg, frames.pseg)
    clearances_within(x, obstacles, seg, margin, frames, con, cushion)
    return _hinge(con.g, cushion)


@njit(cache=True, inline="always")
def _smallest(g):
    out = math.inf
    for j in range(g.shape[0]):
        out = min(out, g[j])
    return out


@njit(cache=True, inline="always")
def _sum(a):
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i]
    return acc


@njit(cache=True, inline="always")
def _hinge(g, cushion):
    acc = 0.0
    for j in range(g.shape[0]):
        if g[j] < cushion:
            acc += (cushion - g[j]) ** 2
    return acc
