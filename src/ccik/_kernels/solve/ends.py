"""Several targets at once: a point, a pointing target or a pose for the end of any
segment, solved together by Levenberg-Marquardt on the stacked residuals.

Target k asks the end of segment ``seg[k]`` (0-based; n - 1 is the tip) for the task
``kind[k]`` (:mod:`ccik._kernels.solve.tasks`: pose, position or pointing) of the pose
``(RD[k], pD[k])``, its rows scaled by ``weight[k]``. The end of segment s depends on the
segments 0..s only, and a column of the spatial Jacobian is the same twist whichever end
it moves, so target k's rows are the tip's spatial Jacobian with the columns of the
segments after s zeroed, rewritten for its task at that end (:func:`stacked`). The
residual ``r`` (6K,) and Jacobian ``A`` (6K, 2n) stack them; a step solves

    ``(A^T A + lambda^2 I) dy = A^T r``,  ``lambda^2 = scale |r|^2 / 2 + floor``

(lm's damping, by Cholesky), every bending angle then clamped to lm's bending limit and
the configuration moved within the robot's limits. When ``|r|`` has not halved in
``patience`` iterations the run restarts from lm's next seeded restart. A run succeeds
when every target is within its tolerances (position and rotation errors of that end,
unweighted); otherwise the iterate of smallest ``|r|`` is returned. Lengths are the
robot's (inextensible); the unknowns are ``(kappa, phi)``. Kernel units as in the loop.

With a scene (``obstacles`` (M, N_OBSTACLE), M > 0) every iterate keeps the margin as in
the loop (:mod:`ccik._kernels.solve.collisions`): the start and every restart are drawn
until clear (none clear: ``STATUS_COLLISION``), and a step whose end is not clear is
corrected onto the violated clearance or cut back towards the last iterate. Contacts
are not held as an active set here: a step into an obstacle is corrected every time.
"""

import math

import numpy as np
from numba import njit

from ccik._kernels.geometry.chain import chain_frames, chain_jacobian, frames_workspace
from ccik._kernels.geometry.se3 import error_twist, so3_log
from ccik._kernels.linalg.cholesky import cholesky_solve
from ccik._kernels.solve.clear_start import DRAWS, clear_start
from ccik._kernels.solve.collisions import contact_scratch, keep_clear
from ccik._kernels.solve.limits import enforce_limits, enforce_limits_from_straight
from ccik._kernels.solve.lm import clamp_bending, lm_damping2
from ccik._kernels.solve.restarts import STALL_RESTARTS, reset_stall, restart, stalled
from ccik._kernels.solve.tasks import TASK_POSE, task_jacobian, task_residual
from ccik._kernels.solve.workspace import Frames

STATUS_CONVERGED = 0
STATUS_MAX_ITERATIONS = 1
STATUS_COLLISION = 4


@njit(cache=True)
def stacked(x, n, seg, kind, weight, RD, pD, frames, J, Jk, local, glob, M3, V, A, r, errors):
    """Fill the stacked Jacobian ``A`` (6K, 2n) and residual ``r`` (6K,) at ``x`` (3n,),
    with ``r(x + dy) ~ r(x) - A dy``, and each target's unweighted position and rotation
    errors into ``errors`` (K, 2). ``frames`` (:func:`frames_workspace`), ``J``, ``Jk``
    (6, 2n), ``local`` (3, 6), ``glob`` (6,), ``M3`` (3, 3), ``V`` (6,) are scratch."""
    Rs, ps, cache, Rseg, pseg = frames
    chain_frames(x, n, Rs, ps, cache, Rseg, pseg)
    m = 2 * n
    chain_jacobian(x, n, Rs, ps, cache, m, J, local, glob)
    for t in range(kind.shape[0]):
        s = seg[t]
        Re, pe = Rs[s + 1], ps[s + 1]
        if kind[t] == TASK_POSE:
            error_twist(RD[t], pD[t], Re, pe, M3, V)
            for i in range(3):
                for j in range(3):
                    M3[i, j] = (RD[t, i, 0] * Re[j, 0] + RD[t, i, 1] * Re[j, 1]
                                + RD[t, i, 2] * Re[j, 2])
            so3_log(M3, glob)  # the rotation error R_D R_e^T
            rot = math.sqrt(glob[0] ** 2 + glob[1] ** 2 + glob[2] ** 2)
        else:
            task_residual(kind[t], RD[t], pD[t], Re, pe, V)
            rot = math.sqrt(V[0] ** 2 + V[1] ** 2 + V[2] ** 2)  # the pointing angle, or 0
        errors[t, 0] = math.sqrt((pD[t, 0] - pe[0]) ** 2 + (pD[t, 1] - pe[1]) ** 2
                                 + (pD[t, 2] - pe[2]) ** 2)
        errors[t, 1] = rot
        for row in range(6):
            for c in range(m):
                k = c if c < n else c - n  # the segment of column c
                Jk[row, c] = J[row, c] if k <= s else 0.0
        if kind[t] != TASK_POSE:
            task_jacobian(kind[t], 1.0, 1.0, Re, pe, Jk, m)
        w = weight[t]
        for row in range(6):
            r[6 * t + row] = w * V[row]
            for c in range(m):
                A[6 * t + row, c] = w * Jk[row, c]


@njit(cache=True)
def solve_ends(x, L, seg, kind, weight, RD, pD, ptol, rtol, params, max_iter, limits, lim,
               obstacles, margin, errors):
    """Solve the targets from the start ``x`` (3n,, kernel units, moved within the
    limits first; overwritten with the answer); returns ``(status, iterations, restarts, |r|)``, the
    answer's errors in ``errors`` (K, 2). ``ptol`` (K,) and ``rtol`` (K,) are each target's
    tolerances, ``params`` the solver's ``PARAM_*`` (lm's options), ``limits`` a
    :class:`ccik._kernels.solve.limits.LimitArrays` and ``lim`` its
    :class:`ccik._kernels.solve.workspace.LimitScratch`; ``obstacles`` (M, N_OBSTACLE)
    the scene and ``margin`` its clearance (kernel units; M = 0: none)."""
    n = L.shape[0]
    m = 2 * n
    K = kind.shape[0]
    Rs, ps, cache, Rseg, pseg = frames_workspace(n)
    frames = Frames(Rs, ps, cache, Rseg, pseg)
    scene = obstacles.shape[0] > 0
    con = contact_scratch(obstacles.shape[0], n)
    J = np.empty((6, m))
    Jk = np.empty((6, m))
    local = np.empty((3, 6))
    glob = np.empty(6)
    M3 = np.empty((3, 3))
    V = np.empty(6)
    A = np.empty((6 * K, m))
    r = np.empty(6 * K)
    G = np.empty((m, m))
    g = np.empty(m)
    dy = np.empty(m)
    x_new = np.empty(3 * n)
    x_best = x.copy()
    best = math.inf
    stall = np.zeros(STALL_RESTARTS + 1)
    reset_stall(stall)
    status = STATUS_MAX_ITERATIONS
    it = 0
    enforce_limits_from_straight(x, L, limits, lim)
    if scene:
        fallback = x.copy()
        clear, _, _, _ = clear_start(stall, x, fallback, L, params, limits, lim, obstacles,
                                  margin, frames, con, DRAWS, True, np.empty(0))
        if not clear:
            stacked(x, n, seg, kind, weight, RD, pD, frames, J, Jk, local, glob, M3, V, A, r,
                    errors)
            return STATUS_COLLISION, 0, int(stall[STALL_RESTARTS]), math.inf
    while True:
        stacked(x, n, seg, kind, weight, RD, pD, frames, J, Jk, local, glob, M3, V, A, r,
                errors)
        norm = 0.0
        for i in range(6 * K):
            norm += r[i] * r[i]
        norm = math.sqrt(norm)
        done = True
        for t in range(K):
            if not (errors[t, 0] <= ptol[t] and errors[t, 1] <= rtol[t]):
                done = False
        if norm < best or done:
            best = norm
            x_best[:] = x
        if done:
            status = STATUS_CONVERGED
            break
        if it >= max_iter:
            break
        it += 1
        if stalled(stall, norm, params):
            _restart(stall, x, L, params, limits, lim, obstacles, margin, frames, con, scene)
            continue
        damping2 = lm_damping2(params, norm)
        for i in range(m):
            s = 0.0
            for q in range(6 * K):
                s += A[q, i] * r[q]
            g[i] = s
            for j in range(i + 1):
                s = 0.0
                for q in range(6 * K):
                    s += A[q, i] * A[q, j]
                G[i, j] = s
                G[j, i] = s
            G[i, i] += damping2
        if not cholesky_solve(G, g, dy, m):
            _restart(stall, x, L, params, limits, lim, obstacles, margin, frames, con, scene)
            continue
        for i in range(3 * n):
            x_new[i] = x[i]
        for i in range(m):
            x_new[i] += dy[i]
        clamp_bending(x_new, n, params)
        enforce_limits(x_new, x, L, limits, lim)
        if scene:
            keep_clear(x_new, x, L, limits, lim, obstacles, margin, frames, con)
        x[:] = x_new
    if status != STATUS_CONVERGED:
        x[:] = x_best
        stacked(x, n, seg, kind, weight, RD, pD, frames, J, Jk, local, glob, M3, V, A, r,
                errors)
    return status, it, int(stall[STALL_RESTARTS]), best


@njit(cache=True)
def _restart(stall, x, L, params, limits, lim, obstacles, margin, frames, con, scene):
    """lm's next restart within the limits, drawn until clear with a scene (a restart
    that finds none clear keeps ``x``, the last iterate, which is)."""
    n = L.shape[0]
    if not scene:
        restart(stall, x, n, L, params, limits.segments)
        enforce_limits_from_straight(x, L, limits, lim)
        return
    fallback = x.copy()
    restart(stall, x, n, L, params, limits.segments)
    enforce_limits_from_straight(x, L, limits, lim)
    clear_start(stall, x, fallback, L, params, limits, lim, obstacles, margin, frames, con,
                DRAWS, False, np.empty(0))
