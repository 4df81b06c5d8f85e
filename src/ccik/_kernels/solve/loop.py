"""The iteration loop of one IK solve, shared by every method and driver.

Configuration ``x = [kappa (n), phi (n), l (n)]``. Each iteration evaluates the
frames at ``x``, the error twist ``V_D = log(T_D T_e^-1)`` and the convergence
measures (:mod:`ccik._kernels.solve.convergence`), records the first iteration at which
each tolerance is met, and, unless finished, takes one step of the method (the
rule chosen by :func:`ccik._kernels.solve.steps.step_rule`, applied by ``advance``);
lm restarts when its error stalls (:mod:`ccik._kernels.solve.restarts`). Iteration k means "after k
steps"; at most ``max_iter`` steps are taken, a restart counting as one.

Units: the loop works in lengths divided by the robot's length unit ``u``
(``PARAM_LENGTH_UNIT``, the mean nominal segment length): curvatures are
``kappa u``, lengths ``l / u`` and target positions ``p / u``, so the error twist,
its norm ``e_V``, the Jacobian, the damping and the restart test are
dimensionless and a robot scaled by s (with its targets) takes the same
iterations. At ``u = 1`` (the paper's unit segments) nothing is rescaled. Inputs
and outputs are in the caller's units.

Limits: with ``PARAM_LIMITED`` set, the start, every restart and every step are
moved within the robot's limits (:mod:`ccik._kernels.solve.limits`), so every iterate, and
the returned configuration, lies within them; variables and actuator displacements on
a bound the step pushes against are held there (active sets). With
``PARAM_FREE_LENGTHS`` the lengths of extensible segments are unknowns: the Jacobian
keeps their length columns (3n unknowns, in bending angles rather than curvatures)
and they take no part in the length error.

Tasks: a task other than the plain pose (``PARAM_TASK``, weights) rewrites the
residual and the Jacobian rows (:mod:`ccik._kernels.solve.tasks`); the measures are then the
task's own errors and ``e_V`` the weighted residual's norm. With ``PARAM_BEST``, lm's
last ``PARAM_LM_POLISH`` steps of a run that has not succeeded are monotone steps from
its closest iterate (:mod:`ccik._kernels.solve.polish`).

Output: the returned configuration is the last iterate, or, when ``PARAM_BEST``
is set and the run did not succeed, the iterate closest to success. With
``PARAM_CANONICAL`` set it is returned in canonical form
(:mod:`ccik._kernels.geometry.canonical`). The measures returned are those of the
returned configuration.
"""

import math

import numpy as np
from numba import njit

from ccik._kernels.geometry.canonical import canonicalize
from ccik._kernels.geometry.chain import chain_frames, chain_jacobian
from ccik._kernels.geometry.se3 import error_twist
from ccik._kernels.solve.convergence import distance_to_success, record_hits, succeeds, tip_measures
from ccik._kernels.solve.limits import (
    SEG_FREE,
    bending_coordinates,
    descent_direction,
    enforce_limits,
    enforce_limits_afresh,
    freeze_blocked,
    hold_actuators,
    reset_actuator_set,
    straight_anchor,
)
from ccik._kernels.solve.methods import restarts_on_stall, varies_lengths
from ccik._kernels.solve.params import (
    PARAM_BEST,
    PARAM_CANONICAL,
    PARAM_FREE_LENGTHS,
    PARAM_LENGTH_UNIT,
    PARAM_LIMITED,
    PARAM_LM_POLISH,
    PARAM_MAIN_TOL,
    PARAM_MAX_ITER,
    PARAM_RCOND,
)
from ccik._kernels.solve.polish import (
    POLISH_ACTIVE,
    POLISH_DAMPING2,
    judge_step,
    newton_step,
    reset_polish,
    start_polish,
)
from ccik._kernels.solve.restarts import reset_stall, restart, stalled
from ccik._kernels.solve.steps import (
    advance,
    augmented_pinv_step,
    step_rule,
    tall_step,
    wide_step,
)
from ccik._kernels.solve.tasks import task_jacobian, task_measures, task_settings
from ccik._kernels.solve.workspace import carve_workspace

STATUS_CONVERGED = 0
STATUS_MAX_ITERATIONS = 1
STATUS_NON_FINITE = 2


@njit(cache=True)
def solve_one(settings, L, target, x0, x, first_hit, pose_first_hit, history, scratch):
    """Solve one target; returns ``(status, iterations, e_V, length error, position
    error, rotation error)`` of the returned configuration.

    ``settings`` (:class:`ccik._kernels.solve.params.Settings`): method, options, bounds.
    ``L`` (n,) nominal lengths, ``target`` (4, 4) pose T_D, ``x0`` (3n,) start, all
    in the caller's units. Outputs: ``x`` (3n,) the configuration; ``first_hit``,
    ``pose_first_hit`` (T,) the first iteration meeting tolerance k fully (resp. by
    the pose alone), -1 if never; ``history`` (max_iter + 1, 3n + 1) rows
    ``[x, e_V]`` per iteration (NaN after the last), or shape (0, *) for none.
    ``scratch`` holds the solve's workspace (:func:`ccik._kernels.solve.workspace.carve_workspace`;
    at least :func:`~ccik._kernels.solve.workspace.workspace_size` long).
    """
    method, params, thresholds, seg, act_matrix, act_bounds, act_gram = settings
    limits = (seg, act_matrix, act_bounds, act_gram)
    n = L.shape[0]
    u = params[PARAM_LENGTH_UNIT]
    max_iter = int(params[PARAM_MAX_ITER])
    main = int(params[PARAM_MAIN_TOL])
    keep_best = params[PARAM_BEST] != 0.0
    limited = params[PARAM_LIMITED] != 0.0
    free = params[PARAM_FREE_LENGTHS] != 0.0
    task, w_rot, w_pos, tasked = task_settings(params)
    vvl = varies_lengths(method)
    workspace, _ = carve_workspace(method, n, free, act_matrix.shape[0], scratch)
    frames, pose, jac, step, st, lim = workspace
    Rs, ps, cache, Rseg, pseg = frames
    RD, pD, M3, V = pose
    J, local, glob = jac
    ws6, wsv, tall, aug = step
    Qt, Wt, norms_t, Ut, s_t, Vt_t = tall
    Ja, Qa, Wa, norms_a, Ua, s_a, Vt_a, rhs_a, dx_a = aug
    Ln, xn, x_new, x_best, x_keep, dy, dl, d, best, stall, pol = st
    polish_steps = int(params[PARAM_LM_POLISH])
    polish_from = max_iter - polish_steps
    polishes = (keep_best and restarts_on_stall(method, params) and polish_steps > 0
                and polish_from >= polish_steps)
    z, za, zt, xt, anchor, disp, slack, reach, c_act, q_act, held = lim
    lim_scratch = (za, zt, xt)
    on_bound = False  # an actuator displacement of xn is on one of its bounds
    m = dy.shape[0]  # unknowns per step: 2n, or 3n with free lengths
    wide = m >= 6
    enter_units(L, target, x0, u, Ln, xn, RD, pD)
    reset_records(first_hit, pose_first_hit, history, stall, best)
    reset_polish(pol)
    if limited:  # a start outside the limits is moved inside
        straight_anchor(xn, n, Ln, anchor)
        on_bound = enforce_limits_afresh(xn, anchor, n, Ln, seg, act_matrix,
                                                 act_bounds, z, disp, slack, reach, limits,
                                                 lim_scratch)
    status = STATUS_MAX_ITERATIONS
    it = 0
    while True:
        chain_frames(xn, n, Rs, ps, cache, Rseg, pseg)
        error_twist(RD, pD, Rs[n], ps[n], M3, V)
        if tasked:
            err, pos, rot = task_measures(task, w_rot, w_pos, RD, pD, Rs[n], ps, n, V)
        else:
            err, pos, rot = tip_measures(V, pD, ps, n)
        pos = pos * u
        lerr = length_error(Ln, xn, d, seg, free) * u
        if history.shape[0] > 0:
            record_iterate(history, it, xn, n, u, err)
        done = record_hits(thresholds, it, err, pos, rot, lerr, first_hit, pose_first_hit)
        if keep_best:
            track_closest(thresholds, main, err, pos, rot, lerr, xn, best, x_best, tasked, u)
        if done or it >= max_iter:
            break
        polishing = pol[POLISH_ACTIVE] != 0.0
        jumped = False
        if polishes and not polishing and it >= polish_from:
            start_polish(pol, params, x_best, best[1], xn, x_keep)
            jumped = True
        elif polishing and not judge_step(pol, params, err, xn, x_keep):
            jumped = True
        if jumped:  # xn is an earlier iterate: its actuator displacements afresh
            if limited:
                on_bound = enforce_limits_afresh(xn, xn, n, Ln, seg, act_matrix,
                                                         act_bounds, z, disp, slack, reach,
                                                         limits, lim_scratch)
            it += 1
            continue
        if not polishing and restarts_on_stall(method, params) and stalled(stall, err, params):
            restart(stall, xn, n, Ln, params, seg)
            if limited:
                straight_anchor(xn, n, Ln, anchor)
                on_bound = enforce_limits_afresh(xn, anchor, n, Ln, seg, act_matrix,
                                                         act_bounds, z, disp, slack, reach,
                                                         limits, lim_scratch)
            it += 1
            continue
        chain_jacobian(xn, n, Rs, ps, cache, J.shape[1], J, local, glob)
        if tasked:
            task_jacobian(task, w_rot, w_pos, Rs[n], ps[n], J, J.shape[1])
        if free:
            bending_coordinates(J, xn, n)
            fix_lengths(J, n, seg)
        damped, damping = step_rule(method, params, err)
        if polishing:
            damping = math.sqrt(pol[POLISH_DAMPING2])
        rcond = params[PARAM_RCOND]
        if on_bound:  # hold the bounds the steepest descent J^T V pushes against
            reset_actuator_set(held)
            descent_direction(J, V, m, dy)
            hold_actuators(J, xn, dy, n, m, act_matrix, act_bounds, held, c_act, q_act, disp,
                           cache)
        while True:  # once, or again without variables blocked by a limit
            if polishing and not free:  # Newton steps (the frames are overwritten)
                newton_step(pol, xn, n, tasked, task, w_rot, w_pos, RD, pD, frames, M3, V,
                            jac, dy)
                break
            if wide:
                wide_step(vvl, damped, J, m, n, V, d, damping, rcond, ws6, wsv, dy, dl)
            elif vvl:
                augmented_pinv_step(J, n, V, d, rcond, Ja, Qa, Wa, norms_a, Ua, s_a, Vt_a,
                                    rhs_a, dx_a, dy, dl)
            else:
                tall_step(damped, J, m, V, damping, rcond, Qt, Wt, norms_t, Ut, s_t, Vt_t, dy)
            if not limited:
                break
            blocked = freeze_blocked(J, xn, dy, n, m, seg)
            if on_bound and hold_actuators(J, xn, dy, n, m, act_matrix, act_bounds, held,
                                           c_act, q_act, disp, cache):
                blocked = True
            if not blocked:
                break
        if not advance(method, params, xn, x_new, dy, dl, Ln):
            status = STATUS_NON_FINITE
            break
        if limited:
            on_bound = enforce_limits(x_new, xn, n, Ln, seg, act_matrix, act_bounds,
                                              z, disp, slack, reach, limits, lim_scratch)
        for j in range(3 * n):
            xn[j] = x_new[j]
        it += 1
    success, err, pos, rot, lerr = finish(params, thresholds, u, err, pos, rot, lerr, xn,
                                          x_best, x_new, best, Rs, ps, cache, Rseg, pseg, RD,
                                          pD, M3, V)
    leave_units(xn, n, u, x)
    if success:
        status = STATUS_CONVERGED
    return status, it, err, lerr, pos, rot


@njit(cache=True)
def enter_units(L, target, x0, u, Ln, xn, RD, pD):
    """The problem in kernel units: ``Ln = L / u``, ``xn`` from ``x0``, the target."""
    n = L.shape[0]
    for i in range(n):
        Ln[i] = L[i] / u
        xn[i] = x0[i] * u
        xn[n + i] = x0[n + i]
        xn[2 * n + i] = x0[2 * n + i] / u
    for i in range(3):
        for j in range(3):
            RD[i, j] = target[i, j]
        pD[i] = target[i, 3] / u


@njit(cache=True)
def leave_units(xn, n, u, x):
    """``x`` in the caller's units from the kernel's ``xn``."""
    for i in range(n):
        x[i] = xn[i] / u
        x[n + i] = xn[n + i]
        x[2 * n + i] = xn[2 * n + i] * u


@njit(cache=True)
def reset_records(first_hit, pose_first_hit, history, stall, best):
    for k in range(first_hit.shape[0]):
        first_hit[k] = -1
        pose_first_hit[k] = -1
    for i in range(history.shape[0]):
        for j in range(history.shape[1]):
            history[i, j] = np.nan
    reset_stall(stall)
    best[0] = math.inf


@njit(cache=True)
def length_error(Ln, xn, d, seg, free):
    """``max |L - l|`` over the inextensible segments, in kernel units; leaves
    ``d = L - l`` (0 for extensible segments, whose lengths are unknowns)."""
    n = Ln.shape[0]
    lerr = 0.0
    for i in range(n):
        d[i] = 0.0 if (free and seg[i, SEG_FREE] != 0.0) else Ln[i] - xn[2 * n + i]
        if abs(d[i]) > lerr:
            lerr = abs(d[i])
    return lerr


@njit(cache=True)
def fix_lengths(J, n, seg):
    """Zero the length columns of inextensible segments (their lengths stay)."""
    for i in range(n):
        if seg[i, SEG_FREE] == 0.0:
            for r in range(6):
                J[r, 2 * n + i] = 0.0


@njit(cache=True)
def record_iterate(history, it, xn, n, u, err):
    for i in range(n):
        history[it, i] = xn[i] / u
        history[it, n + i] = xn[n + i]
        history[it, 2 * n + i] = xn[2 * n + i] * u
    history[it, 3 * n] = err


@njit(cache=True)
def closeness(thresholds, main, err, pos, rot, lerr, tasked, u):
    """How far an iterate is from success: ``max measure / bound`` (main tolerance) for
    the plain pose; for other tasks and weights the task's own measure, the weighted
    residual (with the length error in kernel units)."""
    if tasked:
        return math.hypot(err, lerr / u)
    return distance_to_success(thresholds, main, err, pos, rot, lerr)


@njit(cache=True)
def track_closest(thresholds, main, err, pos, rot, lerr, xn, best, x_best, tasked, u):
    """Keep the iterate closest to success (:func:`closeness`) in ``x_best`` and its
    record ``best`` = [closeness, e_V, position, rotation, lengths]."""
    dist = closeness(thresholds, main, err, pos, rot, lerr, tasked, u)
    if dist < best[0]:
        best[0] = dist
        best[1] = err
        best[2] = pos
        best[3] = rot
        best[4] = lerr
        for j in range(xn.shape[0]):
            x_best[j] = xn[j]


@njit(cache=True)
def finish(params, thresholds, u, err, pos, rot, lerr, xn, x_best, x_raw, best, Rs, ps, cache,
           Rseg, pseg, RD, pD, M3, V):
    """Choose the returned configuration in ``xn`` (the last iterate, else the closest
    one; canonical form); returns ``(success, its measures)``. ``x_raw`` is scratch."""
    n = xn.shape[0] // 3
    main = int(params[PARAM_MAIN_TOL])
    success = succeeds(thresholds, main, err, pos, rot, lerr)
    tasked = task_settings(params)[3]
    if (params[PARAM_BEST] != 0.0 and not success
            and best[0] < closeness(thresholds, main, err, pos, rot, lerr, tasked, u)):
        for j in range(3 * n):
            xn[j] = x_best[j]
        err, pos, rot, lerr = best[1], best[2], best[3], best[4]
        success = succeeds(thresholds, main, err, pos, rot, lerr)
    if params[PARAM_CANONICAL] != 0.0:
        for j in range(3 * n):
            x_raw[j] = xn[j]
        if canonicalize(xn, n):
            chain_frames(xn, n, Rs, ps, cache, Rseg, pseg)
            error_twist(RD, pD, Rs[n], ps[n], M3, V)
            task, w_rot, w_pos, _ = task_settings(params)
            if tasked:
                c_err, c_pos, c_rot = task_measures(task, w_rot, w_pos, RD, pD, Rs[n], ps,
                                                    n, V)
            else:
                c_err, c_pos, c_rot = tip_measures(V, pD, ps, n)
            c_pos = c_pos * u
            c_success = succeeds(thresholds, main, c_err, c_pos, c_rot, lerr)
            if success and not c_success:  # rounding of the same arcs: keep the raw form
                for j in range(3 * n):
                    xn[j] = x_raw[j]
            else:
                err, pos, rot, success = c_err, c_pos, c_rot, c_success
    return success, err, pos, rot, lerr
