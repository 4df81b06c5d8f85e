"""Redundancy resolution of one solved target: null-space steps and re-solves, compiled.

After a successful solve the task's solutions around the answer form a manifold; this
moves along it to reduce the secondary objective

    h(x) = sum_i |w_i - r_i|^2,   w_i = kappa_i l_i (cos phi_i, sin phi_i),

the squared distance of the bending vectors from the reference's ``r`` (n, 2) (zero for
least bending). In bending vectors h is smooth everywhere (a straight segment has no
plane angle to wrap), so its gradient over ``(kappa, phi)`` is

    dh/dkappa_i = 2 l_i (dx_i cos phi_i + dy_i sin phi_i),
    dh/dphi_i   = 2 kappa_i l_i (-dx_i sin phi_i + dy_i cos phi_i),

``(dx_i, dy_i) = w_i - r_i``. Each iteration takes the step ``-alpha (I - J^+ J) grad h``
(``J`` the task's rows over ``(kappa, phi)``: the analytic spatial Jacobian of
:func:`ccik._kernels.geometry.chain.chain_jacobian` rewritten by
:func:`ccik._kernels.solve.tasks.task_jacobian`, unweighted, whose null space is the
task's whatever the weights; the null-space component by
:func:`ccik._kernels.linalg.row_space.null_space_component`), then re-solves the task
from there with the solver's own :func:`ccik._kernels.solve.loop.solve_one` (the step
leaves the manifold at second order), at the straight start's lengths. The re-solved
answer is kept if it converged and h (at its own lengths) decreased, else alpha is
halved (down to :data:`MIN_ALPHA`). The first alpha of each step minimises h's
quadratic model along it (:func:`curvature`: h is quadratic in the bending vectors, not
in ``(kappa, phi)``), at most :data:`MAX_ALPHA` (the former fixed first alpha, 1/2 and
doubled after an accepted step up to 1, reduced h by 26.2 % on the study's n = 5 targets
in 34 re-solves per target, by 23.4 % when stopped at the same gain).
It stops after ``iterations`` steps, when the null space is empty or the projected
gradient zero, when no step is accepted, or when an accepted step gains less than
:data:`MIN_GAIN` of h. The answer therefore meets the task's success criterion (and
the robot's limits) as the plain answer does, with h no larger.

The settings of the re-solves may differ from the plain solve's where a trial that does
not converge is concerned, since it is refused anyway: the Python side turns the
closest-iterate record off (about 2 us per re-solve).
"""

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ccik._kernels.geometry.chain import chain_frames, chain_jacobian
from ccik._kernels.geometry.segment import N_CACHE
from ccik._kernels.linalg.row_space import null_space_component
from ccik._kernels.solve.loop import STATUS_CONVERGED, solve_one
from ccik._kernels.solve.params import PARAM_TASK
from ccik._kernels.solve.tasks import task_jacobian

MIN_GAIN = 1e-3
"""Stop when an accepted iteration reduces h by less than this fraction (on the study's
n = 5 targets: 8.6 re-solves per target for a 27.8 % mean reduction; 1e-4: 16 for
29.6 %; 1e-9: 34 for 30.2 %)."""
MIN_ALPHA = 1e-4
"""The line search gives up below this step fraction."""
MAX_ALPHA = 4.0
"""The longest step fraction tried (where h's model along the step is not convex)."""

Resolve = namedtuple("Resolve", "Rs ps cache Rseg pseg J local glob g step x0 xt hit phit "
                                "history rows solve")
"""Scratch of :func:`resolve_one` (:func:`resolve_scratch`): the frames, the task's
Jacobian (6, 2n) and its scratch, the gradient and step (2n,), a trial's start and
answer (3n,), its first hits (T,), an empty history, the row-space scratch and the
workspace of the re-solves."""


@njit(cache=True)
def resolve_scratch(settings, n, size):
    """The :class:`Resolve` scratch of one target of ``n`` segments under ``settings``,
    with a re-solve workspace of ``size``
    (:func:`ccik._kernels.solve.workspace.workspace_size`)."""
    T = settings.thresholds.shape[0]
    return Resolve(np.empty((n + 1, 3, 3)), np.empty((n + 1, 3)), np.empty((n, N_CACHE)),
                   np.empty((3, 3)), np.empty(3), np.empty((6, 2 * n)), np.empty((3, 6)),
                   np.empty(6), np.empty(2 * n), np.empty(2 * n), np.empty(3 * n),
                   np.empty(3 * n), np.empty(T, np.int64), np.empty(T, np.int64),
                   np.empty((0, 3 * n + 1)), np.empty((6, 2 * n)), np.empty(size))


@njit(cache=True)
def objective(x, n, reference):
    """h at ``x`` (3n,) (its own lengths) for the reference bending vectors (n, 2)."""
    h = 0.0
    for i in range(n):
        theta = x[i] * x[2 * n + i]
        dx = theta * math.cos(x[n + i]) - reference[i, 0]
        dy = theta * math.sin(x[n + i]) - reference[i, 1]
        h += dx * dx + dy * dy
    return h


@njit(cache=True)
def gradient(x, n, reference, g):
    """``g`` (2n,) = grad h over ``(kappa, phi)`` at ``x`` (3n,), lengths fixed."""
    for i in range(n):
        length = x[2 * n + i]
        theta = x[i] * length
        c = math.cos(x[n + i])
        s = math.sin(x[n + i])
        dx = theta * c - reference[i, 0]
        dy = theta * s - reference[i, 1]
        g[i] = 2.0 * length * (dx * c + dy * s)
        g[n + i] = 2.0 * theta * (-dx * s + dy * c)


@njit(cache=True)
def curvature(x, n, reference, step):
    """``step^T (d^2 h) step`` at ``x`` (3n,) for ``step`` (2n,) over ``(kappa, phi)``:
    ``sum_i 2 |dw_i|^2 + 2 (w_i - r_i) . d^2 w_i``, ``dw_i = l_i dkappa_i (c, s) +
    theta_i dphi_i (-s, c)``, ``d^2 w_i = 2 l_i dkappa_i dphi_i (-s, c) - theta_i dphi_i^2
    (c, s)``."""
    q = 0.0
    for i in range(n):
        length = x[2 * n + i]
        theta = x[i] * length
        c = math.cos(x[n + i])
        s = math.sin(x[n + i])
        dk = length * step[i]
        dp = step[n + i]
        dx = theta * c - reference[i, 0]
        dy = theta * s - reference[i, 1]
        q += 2.0 * (dk * dk + theta * theta * dp * dp)
        q += 2.0 * (dx * (-2.0 * dk * dp * s - theta * dp * dp * c)
                    + dy * (2.0 * dk * dp * c - theta * dp * dp * s))
    return q


@njit(cache=True)
def task_rows(x, n, task, rs):
    """The task's unweighted rows over ``(kappa, phi)`` at ``x`` into ``rs.J`` (6, 2n)."""
    chain_frames(x, n, rs.Rs, rs.ps, rs.cache, rs.Rseg, rs.pseg)
    chain_jacobian(x, n, rs.Rs, rs.ps, rs.cache, 2 * n, rs.J, rs.local, rs.glob)
    task_jacobian(task, 1.0, 1.0, rs.Rs[n], rs.ps[n], rs.J, 2 * n)


@njit(cache=True)
def resolve_one(settings, L, start_lengths, target, reference, iterations, x, first_hit,
                pose_first_hit, measures, rs, limited, paper):
    """Reduce h from the converged answer ``x`` (3n,) of ``target`` (4, 4) (module doc).

    ``L`` (n,) the nominal lengths, ``start_lengths`` (n,) the lengths every re-solve
    starts from, ``reference`` (n, 2), ``iterations`` the bound on null-space steps,
    ``rs`` the :func:`resolve_scratch`; ``limited``, ``paper`` the re-solves' variant
    (:func:`ccik._kernels.solve.loop.solve_one`). On an accepted step ``x``, ``first_hit``,
    ``pose_first_hit`` (T,) and ``measures`` (4,) = [e_V, length, position, rotation
    errors] are overwritten with the re-solve's. Returns ``(accepted steps, iterations
    of the last accepted re-solve)``.
    """
    n = L.shape[0]
    m = 2 * n
    task = int(settings.params[PARAM_TASK])
    T = first_hit.shape[0]
    h_best = objective(x, n, reference)
    accepted = 0
    solve_iterations = 0
    g, step, x0, xt = rs.g, rs.step, rs.x0, rs.xt
    for _ in range(iterations):
        task_rows(x, n, task, rs)
        gradient(x, n, reference, g)
        rank = null_space_component(rs.J, 6, m, g, step, rs.rows)
        if rank >= m:
            break
        slope = 0.0
        for j in range(m):
            step[j] = -step[j]
            slope += g[j] * step[j]
        if slope >= 0.0:  # no descent left (a zero projected gradient)
            break
        q = curvature(x, n, reference, step)
        alpha = min(-slope / q, MAX_ALPHA) if q > 0.0 else MAX_ALPHA
        gain = 0.0
        found = False
        while alpha > MIN_ALPHA:
            for j in range(m):
                x0[j] = x[j] + alpha * step[j]
            for j in range(n):
                x0[m + j] = start_lengths[j]
            status, it, err, lerr, pos, rot = solve_one(
                settings, L, target, x0, xt, rs.hit, rs.phit, rs.history, rs.solve, limited,
                paper, None)  # no scene: a secondary objective with one is refused
            if status == STATUS_CONVERGED:
                h = objective(xt, n, reference)
                if h < h_best:
                    found = True
                    gain = (h_best - h) / max(h_best, 1e-300)
                    h_best = h
                    for j in range(3 * n):
                        x[j] = xt[j]
                    for k in range(T):
                        first_hit[k] = rs.hit[k]
                        pose_first_hit[k] = rs.phit[k]
                    measures[0] = err
                    measures[1] = lerr
                    measures[2] = pos
                    measures[3] = rot
                    accepted += 1
                    solve_iterations = it
                    break
            alpha *= 0.5
        if not found or gain < MIN_GAIN:
            break
    return accepted, solve_iterations
