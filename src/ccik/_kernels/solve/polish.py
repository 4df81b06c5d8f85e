"""lm's closing refinement of an unsuccessful run: monotone damped Newton steps from the
iterate closest to the target.

lm's main phase (error-scaled damping and restarts) is made for targets it can reach;
on an unreachable one it keeps restarting and none of its iterates is a least-squares
minimum. Its last ``LMOptions.polish`` steps therefore go back to the closest iterate
so far and take damped steps without restarts: Newton steps (:func:`newton_step`; for
extensible robots, whose steps are in bending angles, Levenberg-Marquardt steps). A
step that raises the (weighted) error is undone and its damping quadrupled, one that
does not is kept and its damping divided by three. The error then falls monotonically to a local
minimum of the task's residual: the closest answer, reported with ``success=False``.
A run that succeeds before them never polishes; a run of fewer than ``2 polish`` steps
does not either.
"""

import math

import numpy as np
from numba import njit

from ccik._kernels.geometry.chain import chain_frames, chain_jacobian
from ccik._kernels.geometry.se3 import error_twist
from ccik._kernels.solve.limits import descent_direction
from ccik._kernels.solve.params import PARAM_LM_FLOOR, PARAM_LM_SCALE
from ccik._kernels.solve.tasks import task_jacobian, task_measures

# Layout of the polish record (4,).
POLISH_ACTIVE = 0
POLISH_DAMPING2 = 1  # lambda^2 of the next step
POLISH_ERROR = 2  # error of the kept iterate
POLISH_UNDONE = 3  # the last step was undone: the iterate is the kept one again
N_POLISH = 4


@njit(cache=True)
def reset_polish(pol):
    for k in range(N_POLISH):
        pol[k] = 0.0


@njit(cache=True)
def start_polish(pol, params, x_best, best_err, xn, x_keep):
    """Go back to the closest iterate ``x_best`` (error ``best_err``) and start polishing."""
    for j in range(xn.shape[0]):
        xn[j] = x_best[j]
        x_keep[j] = x_best[j]
    pol[POLISH_ACTIVE] = 1.0
    pol[POLISH_DAMPING2] = (params[PARAM_LM_SCALE] * 0.5 * best_err * best_err
                            + params[PARAM_LM_FLOOR])
    pol[POLISH_ERROR] = best_err
    pol[POLISH_UNDONE] = 1.0  # xn is the kept iterate: step from it


@njit(cache=True)
def judge_step(pol, params, err, xn, x_keep):
    """Judge the last step, whose iterate ``xn`` has error ``err``: undo it (False:
    take no step this iteration) or keep it; returns whether to step from ``xn``."""
    if pol[POLISH_UNDONE] != 0.0:
        pol[POLISH_UNDONE] = 0.0
        return True
    if err > pol[POLISH_ERROR] or not math.isfinite(err):
        for j in range(xn.shape[0]):
            xn[j] = x_keep[j]
        pol[POLISH_DAMPING2] *= 4.0
        pol[POLISH_UNDONE] = 1.0
        return False
    pol[POLISH_DAMPING2] = max(pol[POLISH_DAMPING2] / 3.0, params[PARAM_LM_FLOOR])
    pol[POLISH_ERROR] = err
    for j in range(xn.shape[0]):
        x_keep[j] = xn[j]
    return True


@njit(cache=True)
def _gradient(x, n, m, tasked, task, w_rot, w_pos, RD, pD, frames, M3, V, jac, out):
    """``out = J^T V`` at ``x`` (minus the gradient of |V|^2 / 2), weighted residual and
    task rows; ``frames``, ``jac`` are the chain's scratch (overwritten)."""
    Rs, ps, cache, Rseg, pseg = frames
    J, local, glob = jac
    chain_frames(x, n, Rs, ps, cache, Rseg, pseg)
    error_twist(RD, pD, Rs[n], ps[n], M3, V)
    if tasked:
        task_measures(task, w_rot, w_pos, RD, pD, Rs[n], ps, n, V)
    chain_jacobian(x, n, Rs, ps, cache, m, J, local, glob)
    if tasked:
        task_jacobian(task, w_rot, w_pos, Rs[n], ps[n], J, m)
    descent_direction(J, V, m, out)


@njit(cache=True)
def newton_step(pol, xn, n, tasked, task, w_rot, w_pos, RD, pD, frames, M3, V, jac, dy):
    """A damped Newton step ``dy = (H + lambda I)^-1 J^T V`` on ``(kappa, phi)`` (2n
    unknowns), ``H`` the Hessian of ``|V|^2 / 2`` by central differences of ``J^T V``
    (Gauss-Newton's ``J^T J`` misses the residual's curvature, which rules the
    convergence to a minimum of large residual); lambda (``POLISH_DAMPING2``) is raised
    until ``H + lambda I`` is positive definite. Overwrites the frames and Jacobian."""
    m = 2 * n
    g0 = np.empty(m)
    gp = np.empty(m)
    gm = np.empty(m)
    H = np.empty((m, m))
    A = np.empty((m, m))
    xt = xn.copy()
    _gradient(xn, n, m, tasked, task, w_rot, w_pos, RD, pD, frames, M3, V, jac, g0)
    for j in range(m):
        h = 1e-6 * max(1.0, abs(xn[j]))
        xt[j] = xn[j] + h
        _gradient(xt, n, m, tasked, task, w_rot, w_pos, RD, pD, frames, M3, V, jac, gp)
        xt[j] = xn[j] - h
        _gradient(xt, n, m, tasked, task, w_rot, w_pos, RD, pD, frames, M3, V, jac, gm)
        xt[j] = xn[j]
        for i in range(m):
            H[i, j] = -(gp[i] - gm[i]) / (2.0 * h)
    for _ in range(60):
        lam = pol[POLISH_DAMPING2]
        for i in range(m):
            for j in range(m):
                A[i, j] = 0.5 * (H[i, j] + H[j, i])
            A[i, i] += lam
        if _cholesky_solve(A, g0, dy, m):
            return
        pol[POLISH_DAMPING2] = max(4.0 * lam, 1e-12)
    for j in range(m):
        dy[j] = 0.0


@njit(cache=True)
def _cholesky_solve(A, b, out, m):
    """Solve ``A out = b`` for symmetric ``A`` (m, m) by Cholesky in place; False if
    ``A`` is not positive definite."""
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        A[j, j] = math.sqrt(s)
        for i in range(j + 1, m):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / A[j, j]
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * out[k]
        out[i] = s / A[i, i]
    for i in range(m - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, m):
            s -= A[k, i] * out[k]
        out[i] = s / A[i, i]
    return True
