"""The iteration loop of one IK solve, shared by every method and driver.

Configuration ``x = [kappa (n), phi (n), l (n)]``. Each iteration evaluates
the frames at ``x``, the error twist ``V_D = log(T_D T_e^-1)`` and
``e_V = |V_D|``, records the first iteration at which each tolerance is
met, and, unless finished, takes one step of the method. Iteration k means
"after k steps"; at most ``max_iter`` steps are taken.

The paper's methods step ``x += beta dx``. ccik's ``lm`` method (beyond the
paper) takes full Levenberg-Marquardt steps ``dx = J^T (J J^T + lambda I)^-1 V``
with damping ``lambda = scale * e_V^2 / 2 + floor`` (Sugihara's rule: strong
far from a solution, vanishing near one, so the last steps are Gauss-Newton),
clamps every bending angle to ``|kappa_i l_i| <= bending_limit`` (no coiling),
and restarts from a seeded random configuration (bending angles within both
``restart_range`` and the limit) when the error has not halved for
``patience`` iterations; a restart counts as an iteration.
"""

import math

import numpy as np
from numba import njit

from ccik._kernels.chain import chain_frames, chain_jacobian, frames_workspace
from ccik._kernels.counter_rng import uniform
from ccik._kernels.jacobi_svd import set_identity, thin_svd
from ccik._kernels.se3 import error_twist
from ccik._kernels.steps import cutoff, dls_apply, pinv_apply, wide_step

METHOD_JACOBIAN = 0
METHOD_DLS = 1
METHOD_VVL = 2
METHOD_LM = 3

# Layout of the ``params`` array of method-specific options.
PARAM_SEED = 0
PARAM_PATIENCE = 1
PARAM_BENDING_LIMIT = 2
PARAM_LM_SCALE = 3
PARAM_LM_FLOOR = 4
PARAM_RESTART_RANGE = 5
N_PARAMS = 6

STATUS_CONVERGED = 0
STATUS_MAX_ITERATIONS = 1
STATUS_NON_FINITE = 2


@njit(cache=True)
def augmented_pinv_step(J, n, V, d, rcond, Ja, Qa, Wa, norms_a, Uta, sa, Vta, rhs_a, dx_a,
                        dy, dl):
    """VVL step ``J_a^+ [V; d]`` from a thin SVD of ``J_a = [J_new; 0 I]`` (n <= 2)."""
    m = 2 * n
    pa = 6 + n
    ma = 3 * n
    for i in range(6):
        rhs_a[i] = V[i]
        for j in range(ma):
            Ja[i, j] = J[i, j]
    for i in range(n):
        rhs_a[6 + i] = d[i]
        for j in range(ma):
            Ja[6 + i, j] = 1.0 if j == m + i else 0.0
    set_identity(Qa, Qa.shape[0])
    ra = thin_svd(Ja, pa, ma, Qa, Wa, norms_a, Uta, sa, Vta)
    pinv_apply(Uta, sa, Vta, ra, pa, ma, rhs_a, cutoff(sa, ra, rcond), dx_a)
    for j in range(m):
        dy[j] = dx_a[j]
    for i in range(n):
        dl[i] = dx_a[m + i]


@njit(cache=True)
def restart_configuration(x, n, L, seed, restart, restart_range):
    """Overwrite kappa, phi of ``x`` with restart number ``restart`` of ``seed``:
    bending angles uniform in [-restart_range, restart_range], planes in [-pi, pi)."""
    base = restart * 2 * n
    for i in range(n):
        theta = restart_range * (2.0 * uniform(seed, base + 2 * i) - 1.0)
        x[i] = theta / L[i]
        x[n + i] = math.pi * (2.0 * uniform(seed, base + 2 * i + 1) - 1.0)


@njit(cache=True)
def solve_one(method, L, target, x0, beta, damping, rcond, max_iter, tols, success_tol,
              x, first_hit, pose_first_hit, history, params):
    """Solve one target; returns ``(status, iterations, error, length_error)``.

    Parameters
    ----------
    method : int, one of the ``METHOD_*`` ids.
    L : (n,) nominal lengths. target : (4, 4) pose T_D. x0 : (3n,) start.
    beta, damping, rcond : step factor, DLS damping, pseudo-inverse cutoff.
    max_iter : maximum number of steps. tols : (T,) tolerances to record.
    success_tol : tolerance of the success criterion.
    x : (3n,) output configuration. first_hit, pose_first_hit : (T,) outputs,
    first iteration at which ``e_V < tol`` and ``max|l - L| < tol``
    (resp. ``e_V < tol`` alone), -1 if never.
    history : (max_iter + 1, 3n + 1) rows ``[x, e_V]`` per iteration, or
    shape (0, *) to record nothing. Rows after the last iteration are NaN.
    params : (N_PARAMS,) method-specific options (``PARAM_*``; used by lm).
    """
    n = L.shape[0]
    m = 2 * n
    is_vvl = method == METHOD_VVL
    is_dls = method == METHOD_DLS
    is_lm = method == METHOD_LM
    seed = int(params[PARAM_SEED])
    patience = int(params[PARAM_PATIENCE])
    bending_limit = params[PARAM_BENDING_LIMIT]
    lm_scale = params[PARAM_LM_SCALE]
    lm_floor = params[PARAM_LM_FLOOR]
    restart_range = params[PARAM_RESTART_RANGE]
    best = math.inf
    stalled = 0
    restarts = 0
    n_cols = 3 * n if is_vvl else m
    n_tols = tols.shape[0]
    record = history.shape[0] > 0

    # Kinematics.
    Rs, ps, cache, Rseg, pseg = frames_workspace(n)
    local = np.empty((3, 6))
    glob = np.empty(6)
    J = np.empty((6, n_cols))
    M3 = np.empty((3, 3))
    V = np.empty(6)
    RD = np.ascontiguousarray(target[:3, :3])
    pD = np.ascontiguousarray(target[:3, 3])
    # Step of a wide Jacobian (m >= 6).
    wide = m >= 6
    mw = m if wide else 6
    ws6 = (np.empty((6, mw)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)),
           np.empty(6), np.empty(6), np.empty(6), np.empty((6, 1)), np.empty((6, 6)))
    nv = n if is_vvl else 1
    wsv = (np.empty((6, 6 + nv)), np.empty((6, 6 + nv)), np.empty((6, 6)), np.empty((6, 6)),
           np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)), np.empty(6), np.empty(6),
           np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(nv),
           np.empty(nv))
    # Step of a tall Jacobian (m < 6): thin SVDs of A and, for VVL, of J_a.
    mt = 6 if wide else m
    Qt = np.empty((mt, mt))
    Wt = np.empty((mt, 6))
    norms_t = np.empty(6)
    Ut = np.empty((mt, 6))
    st = np.empty(mt)
    Vtt = np.empty((mt, mt))
    pa = 6 + n if (is_vvl and not wide) else 1
    ma = 3 * n if (is_vvl and not wide) else 1
    ra = min(pa, ma)
    Qa = np.empty((ra, ra))
    Wa = np.empty((ra, max(pa, ma)))
    norms_a = np.empty(ra)
    Uta = np.empty((ra, pa))
    sa = np.empty(ra)
    Vta = np.empty((ra, ma))
    Ja = np.empty((pa, ma))
    rhs_a = np.empty(pa)
    dx_a = np.empty(ma)
    # Step.
    dy = np.empty(m)
    dl = np.empty(n)
    d = np.empty(n)
    x_new = np.empty(3 * n)

    for j in range(3 * n):
        x[j] = x0[j]
    for k in range(n_tols):
        first_hit[k] = -1
        pose_first_hit[k] = -1
    if record:
        for i in range(history.shape[0]):
            for j in range(history.shape[1]):
                history[i, j] = np.nan

    status = STATUS_MAX_ITERATIONS
    it = 0
    err = 0.0
    lerr = 0.0
    while True:
        chain_frames(x, n, Rs, ps, cache, Rseg, pseg)
        error_twist(RD, pD, Rs[n], ps[n], M3, V)
        err = math.sqrt(V[0] * V[0] + V[1] * V[1] + V[2] * V[2]
                        + V[3] * V[3] + V[4] * V[4] + V[5] * V[5])
        lerr = 0.0
        for i in range(n):
            d[i] = L[i] - x[m + i]
            if abs(d[i]) > lerr:
                lerr = abs(d[i])
        if record:
            for j in range(3 * n):
                history[it, j] = x[j]
            history[it, 3 * n] = err
        done = True
        for k in range(n_tols):
            if err < tols[k]:
                if pose_first_hit[k] < 0:
                    pose_first_hit[k] = it
                if first_hit[k] < 0 and lerr < tols[k]:
                    first_hit[k] = it
            if first_hit[k] < 0:
                done = False
        if done or it >= max_iter:
            break

        if is_lm and patience > 0:
            if err < 0.5 * best:
                best = err
                stalled = 0
            else:
                stalled += 1
            if stalled >= patience:
                restarts += 1
                restart_configuration(x, n, L, seed, restarts,
                                      min(restart_range, bending_limit))
                best = math.inf
                stalled = 0
                it += 1
                continue

        chain_jacobian(x, n, Rs, ps, cache, n_cols, J, local, glob)
        use_damping = (is_dls and damping > 0.0) or is_lm
        if is_lm:
            damping = math.sqrt(lm_scale * 0.5 * err * err + lm_floor)
        if wide:
            wide_step(is_vvl, use_damping, J, m, n, V, d, damping, rcond, ws6, wsv, dy, dl)
        elif is_vvl:
            augmented_pinv_step(J, n, V, d, rcond, Ja, Qa, Wa, norms_a, Uta, sa, Vta,
                                rhs_a, dx_a, dy, dl)
        else:
            set_identity(Qt, m)
            r = thin_svd(J, 6, m, Qt, Wt, norms_t, Ut, st, Vtt)
            if use_damping:
                dls_apply(Ut, st, Vtt, r, m, V, damping, dy)
            else:
                pinv_apply(Ut, st, Vtt, r, 6, m, V, cutoff(st, r, rcond), dy)

        finite = True
        step = 1.0 if is_lm else beta
        for j in range(m):
            x_new[j] = x[j] + step * dy[j]
            if not math.isfinite(x_new[j]):
                finite = False
        if is_lm:
            for i in range(n):
                limit = bending_limit / abs(L[i])
                if x_new[i] > limit:
                    x_new[i] = limit
                elif x_new[i] < -limit:
                    x_new[i] = -limit
        for i in range(n):
            x_new[m + i] = x[m + i] + beta * dl[i] if is_vvl else x[m + i]
            if not math.isfinite(x_new[m + i]):
                finite = False
        if not finite:
            status = STATUS_NON_FINITE
            break
        for j in range(3 * n):
            x[j] = x_new[j]
        it += 1

    if err < success_tol and lerr < success_tol:
        status = STATUS_CONVERGED
    return status, it, err, lerr
