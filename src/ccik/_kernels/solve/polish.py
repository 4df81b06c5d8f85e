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

from numba import njit

from ccik._kernels.geometry.chain import chain_frames, chain_jacobian
from ccik._kernels.geometry.se3 import error_twist
from ccik._kernels.linalg.cholesky import cholesky_solve
from ccik._kernels.solve.limits import descent_direction
from ccik._kernels.solve.lm import lm_damping2
from ccik._kernels.solve.params import PARAM_LM_FLOOR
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
    pol[POLISH_DAMPING2] = lm_damping2(params, best_err)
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


@njit(cache=True, inline="always")
def returns_to_earlier(pol, params, polish_from, it, err, state):
    """Whether iteration ``it`` (error ``err``) returns to an earlier iterate instead of
    stepping: the polish starts (at ``polish_from``; < 0: never) from the closest
    iterate, or undoes its last step (:func:`judge_step`). ``state``: the solve's
    :class:`ccik._kernels.solve.workspace.State`."""
    if pol[POLISH_ACTIVE] == 0.0:
        if 0 <= polish_from <= it:
            start_polish(pol, params, state.x_best, state.best[1], state.x, state.x_keep)
            return True
        return False
    return not judge_step(pol, params, err, state.x, state.x_keep)


@njit(cache=True)
def _gradient(x, task, pose, frames, jac, out):
    """``out = J^T V`` (m,) at ``x`` (minus the gradient of |V|^2 / 2), weighted residual
    and task rows; ``frames``, ``jac`` are the chain's scratch (overwritten)."""
    n = x.shape[0] // 3
    m = out.shape[0]
    Rs, ps = frames.Rs, frames.ps
    J = jac.J
    chain_frames(x, n, Rs, ps, frames.cache, frames.Rseg, frames.pseg)
    error_twist(pose.RD, pose.pD, Rs[n], ps[n], pose.M3, pose.V)
    if task.tasked:
        task_measures(task, pose, Rs[n], ps, n)
    chain_jacobian(x, n, Rs, ps, frames.cache, m, J, jac.local, jac.glob)
    if task.tasked:
        task_jacobian(task.kind, task.w_rot, task.w_pos, Rs[n], ps[n], J, m)
    descent_direction(J, pose.V, m, out)


@njit(cache=True)
def newton_step(pol, x, task, pose, frames, jac, scratch, dy):
    """A damped Newton step ``dy = (H + lambda I)^-1 J^T V`` on ``(kappa, phi)`` (2n
    unknowns), ``H`` the Hessian of ``|V|^2 / 2`` by central differences of ``J^T V``
    (Gauss-Newton's ``J^T J`` misses the residual's curvature, which rules the
    convergence to a minimum of large residual); lambda (``POLISH_DAMPING2``) is raised
    until ``H + lambda I`` is positive definite. ``task``: the
    :class:`ccik._kernels.solve.tasks.TaskSettings`; ``pose``, ``frames``, ``jac``,
    ``scratch``: the workspace's :class:`~ccik._kernels.solve.workspace.Pose`,
    ``Frames``, ``Jac`` and ``PolishScratch`` (``g0, gp, gm`` (2n,), ``H, A`` (2n, 2n),
    ``xt`` (3n,)). Overwrites the frames and Jacobian; allocates nothing."""
    n = x.shape[0] // 3
    m = 2 * n
    g0, gp, gm, H, A, xt = scratch
    for j in range(3 * n):
        xt[j] = x[j]
    _gradient(x, task, pose, frames, jac, g0)
    for j in range(m):
        h = 1e-6 * max(1.0, abs(x[j]))
        xt[j] = x[j] + h
        _gradient(xt, task, pose, frames, jac, gp)
        xt[j] = x[j] - h
        _gradient(xt, task, pose, frames, jac, gm)
        xt[j] = x[j]
        for i in range(m):
            H[i, j] = -(gp[i] - gm[i]) / (2.0 * h)
    for _ in range(60):
        lam = pol[POLISH_DAMPING2]
        for i in range(m):
            for j in range(m):
                A[i, j] = 0.5 * (H[i, j] + H[j, i])
            A[i, i] += lam
        if cholesky_solve(A, g0, dy, m):
            return
        pol[POLISH_DAMPING2] = max(4.0 * lam, 1e-12)
    for j in range(m):
        dy[j] = 0.0
