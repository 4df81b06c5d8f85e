"""The iteration loop of one IK solve, shared by every method and driver.

Configuration ``x = [kappa (n), phi (n), l (n)]``. Each iteration evaluates the
frames at ``x``, the error twist ``V_D = log(T_D T_e^-1)`` and the convergence
measures (:mod:`ccik._kernels.solve.convergence`), records the first iteration at which
each tolerance is met, and, unless finished, takes one step of the method (the
rule chosen by :func:`ccik._kernels.solve.steps.step_rule`, computed by ``take_step``
and applied by ``advance``); lm (:mod:`ccik._kernels.solve.lm`) restarts when its error
stalls (:mod:`ccik._kernels.solve.restarts`). Iteration k means "after k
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

Scene: with ``scene`` compiled and obstacles given, lm runs in phases, free (as in free
space, its answer kept only if clear, pushed along a redundant task's solutions out of the
obstacles if not) and clear (every iterate clear); see
:mod:`ccik._kernels.solve.collisions`. A converged answer bent past a turn (no success
unless ``PARAM_COIL_SUCCESS``) does not end an lm run that restarts: it searches on.

Tasks: a task other than the plain pose (``PARAM_TASK``, weights) rewrites the
residual and the Jacobian rows (:mod:`ccik._kernels.solve.tasks`); the measures are then the
task's own errors and ``e_V`` the weighted residual's norm. With ``PARAM_BEST``, lm's
last ``PARAM_LM_POLISH`` steps of a run that has not succeeded are monotone steps from
its closest iterate (:mod:`ccik._kernels.solve.polish`).

Output: the returned configuration is the last iterate, or, when ``PARAM_BEST``
is set and the run did not succeed, the iterate closest to success. VVL's virtual
lengths are replaced by the robot's (moved within its limits), and the run succeeds only
when that configuration meets the criterion: a run whose virtual robot has converged
goes on until the robot at its lengths has too. With
``PARAM_CANONICAL`` set it is returned in canonical form
(:mod:`ccik._kernels.geometry.canonical`). The measures returned are those of the
returned configuration.
"""

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ccik._kernels.geometry.canonical import canonicalize
from ccik._kernels.geometry.chain import chain_frames, chain_jacobian
from ccik._kernels.geometry.se3 import error_twist
from ccik._kernels.solve.clear_start import (
    DRAWS,
    FALLBACK,
    FEW_DRAWS,
    INSERTED,
    TRIED,
    clear_start,
)
from ccik._kernels.solve.collisions import (
    clearances,
    clearances_framed,
    hold_contacts,
    keep_clear,
    push_step,
    reset_contacts,
)
from ccik._kernels.solve.convergence import (
    distance_to_success,
    meets_every,
    record_hits,
    succeeds,
    tip_measures,
)
from ccik._kernels.solve.limits import (
    SEG_BENDING,
    SEG_FREE,
    LimitArrays,
    bending_coordinates,
    descent_direction,
    enforce_limits,
    enforce_limits_afresh,
    enforce_limits_from_straight,
    freeze_blocked,
    has_own_limits,
    hold_actuators,
    reset_actuator_set,
)
from ccik._kernels.solve.methods import restarts_on_stall, varies_lengths
from ccik._kernels.solve.params import (
    PARAM_BEST,
    PARAM_CANONICAL,
    PARAM_COIL_SUCCESS,
    PARAM_FREE_LENGTHS,
    PARAM_LENGTH_UNIT,
    PARAM_LIMITED,
    PARAM_LM_POLISH,
    PARAM_MAIN_TOL,
    PARAM_MARGIN,
    PARAM_MAX_ITER,
)
from ccik._kernels.solve.polish import POLISH_ACTIVE, newton_step, reset_polish, returns_to_earlier
from ccik._kernels.solve.restarts import reset_progress, reset_stall, restart, stalled
from ccik._kernels.solve.steps import advance, step_rule, take_step
from ccik._kernels.solve.tasks import (
    TASK_POINTING,
    TASK_POSITION,
    task_jacobian,
    task_measures,
    task_settings,
)
from ccik._kernels.solve.workspace import carve_contacts, carve_workspace

STATUS_CONVERGED = 0
STATUS_MAX_ITERATIONS = 1
STATUS_NON_FINITE = 2
STATUS_COILED = 3
STATUS_COLLISION = 4

COIL_ANGLE = 2.0 * math.pi * (1.0 + 1e-12)
"""A segment whose bending angle |kappa l| exceeds this has coiled onto itself: a full
turn, with room for the rounding of a segment bent to exactly one turn (lm's bending
clamp, 2 pi by default, puts it there; the product ``kappa l`` recomputed in other units
can land an ulp above)."""

Run = namedtuple("Run", "u max_iter main keep_best canonical limited free task polish_from "
                       "virtual coil_success")
"""The options of one run, read once from ``params`` (:func:`run_options`): the length
unit, the iteration budget, the main tolerance's index, whether to keep the closest
iterate and to return the canonical form, limits, free lengths, the
:class:`ccik._kernels.solve.tasks.TaskSettings`, the iteration at which lm's polish
starts (-1: never), whether the lengths are virtual (VVL: the answer takes the robot's
lengths back) and whether a coiled answer counts as a success (the paper's)."""


@njit(cache=True, inline="always")
def solve_one(settings, L, target, x0, x, first_hit, pose_first_hit, history, scratch,
              limited, paper, scene):
    """Solve one target; returns ``(status, iterations, e_V, length error, position
    error, rotation error)`` of the returned configuration.

    ``settings`` (:class:`ccik._kernels.solve.params.Settings`): method, options, bounds.
    ``L`` (n,) nominal lengths, ``target`` (4, 4) pose T_D, ``x0`` (3n,) start, all
    in the caller's units. Outputs: ``x`` (3n,) the configuration; ``first_hit``,
    ``pose_first_hit`` (T,) the first iteration meeting tolerance k fully (resp. by
    the pose alone), -1 if never; ``history`` (max_iter + 1, 3n + 1) rows
    ``[x, e_V]`` per iteration (NaN after the last), or shape (0, *) for none.
    ``scratch`` holds the solve's workspace (:func:`ccik._kernels.solve.workspace.carve_workspace`;
    at least :func:`~ccik._kernels.solve.workspace.workspace_size` long, with the scene's
    obstacles counted).
    ``limited``, ``paper`` and ``scene`` (None or True) choose what is compiled
    (:mod:`ccik._kernels.solve.variants`): None leaves out the limits (resp. the paper's
    steps and VVL's virtual lengths, the scene's clearance), which the settings must then
    not ask for.
    """
    method, params, thresholds = settings.method, settings.params, settings.thresholds
    limits = LimitArrays(settings.segments, settings.matrix, settings.bounds, settings.gram)
    seg = limits.segments  # taken out once: it has a reference count (see the workspace)
    run = run_options(method, params)
    ws, used = carve_workspace(method, L.shape[0], run.free, limits.matrix.shape[0], scratch)
    st = ws.state
    enter_units(L, target, x0, run.u, st, ws.pose)
    reset_records(first_hit, pose_first_hit, history, st)
    on_bound = False
    contact = False
    collided = False
    free_phase = False  # stepping without the scene from con.x0 (scene only)
    start_clear = True  # whether con.x0 is clear (else no clear start was found)
    pushing = False  # in a free phase: from a colliding solution, pushing out of the scene
    retreat = False  # the free phase failed: keep clear from con.x0, or restart
    force_restart = False
    draws = DRAWS
    inserted = False  # whether the robot was inserted into the scene (clear_start)
    phase_from = np.int64(0)
    own_limits = True  # whether the robot itself has limits (scene only: see below)
    if limited is not None:
        on_bound = run.limited and enforce_limits_from_straight(st.x, st.L, limits, ws.lim)
    if scene is not None:
        obstacles = settings.obstacles
        M = obstacles.shape[0]
        margin = params[PARAM_MARGIN]
        con = carve_contacts(M, L.shape[0], scratch, used)
        own_limits = has_own_limits(limits)  # else a free phase steps as without limits
        if M > 0:  # a free phase from the start, clear or not
            start_clear, contact = clearances(st.x, obstacles, seg, margin, ws.frames, con)
            begin_free_phase(st.x, con)
            free_phase = True
    status = STATUS_MAX_ITERATIONS
    it = np.int64(0)  # not a literal 0: the callees compile once, for int64
    framed = False  # whether the frames are those of st.x already (keep_clear's)
    while True:
        err, pos, rot, res = measure(st.x, run, ws.frames, ws.pose, framed)
        framed = False
        lerr = length_error(st, seg, run.free) * run.u
        if history.shape[0] > 0:
            record_iterate(history, it, st.x, run.u, err)
        if scene is not None and free_phase:
            if run.keep_best and start_clear and it == phase_from:  # the phase's start
                track_closest(run, thresholds, (err, pos, rot, lerr), res, st)
            if meets_every(thresholds, err, pos, rot, lerr) and not coil_refused(
                    run, method, params, st.x, seg):
                clear, contact = clearances_framed(st.x, obstacles, seg, margin, ws.frames,
                                                   con)  # the frames measure(st.x) left
                if clear:  # the answer: its hits are those of this iteration
                    record_hits(thresholds, it, err, pos, rot, lerr, first_hit, pose_first_hit)
                    if run.keep_best:
                        track_closest(run, thresholds, (err, pos, rot, lerr), res, st)
                    break
                if not pushing and redundant(run, seg, st.dy.shape[0]):
                    pushing = True  # along the solutions out of the scene
                    reset_progress(st.stall)
                elif not pushing:
                    retreat = True
            if it >= run.max_iter:  # out of iterations: the closest clear configuration
                free_phase = False
                on_bound, contact = back_to_phase_start(st, con, limits, ws, obstacles,
                                                        margin, limited)
                if not start_clear:
                    if st.best[0] < math.inf:  # an earlier phase's iterate
                        for j in range(st.x.shape[0]):
                            st.x[j] = st.x_best[j]
                    else:  # none was ever clear
                        collided = True
                err, pos, rot, res = measure(st.x, run, ws.frames, ws.pose)
                lerr = length_error(st, seg, run.free) * run.u
                break
        else:
            done = record_hits(thresholds, it, err, pos, rot, lerr, first_hit, pose_first_hit)
            if run.keep_best:
                track_closest(run, thresholds, (err, pos, rot, lerr), res, st)
            if done and paper is not None and run.virtual and not meets_on_robot(
                    run, thresholds, lerr, st, ws):
                done = False  # the virtual robot is there, the robot at its lengths not yet
            if done and coil_refused(run, method, params, st.x, seg):
                done = False  # bent past a turn: lm searches on (restarts) for a real answer
            if done or it >= run.max_iter or collided:
                break
        if scene is not None and retreat:  # the free phase failed: keep clear from its start
            retreat = False
            free_phase = False
            pushing = False
            if start_clear:
                on_bound, contact = back_to_phase_start(st, con, limits, ws, obstacles,
                                                        margin, limited)
                it += 1
                continue
            force_restart = True  # no clear start to keep clear from: the next restart
        if returns_to_earlier(st.polish, params, polish_from(run, st, scene), it, res, st):
            # x is an earlier iterate: its actuator displacements afresh
            if limited is not None:
                on_bound = run.limited and enforce_limits_afresh(st.x, st.x, st.L, limits,
                                                                 ws.lim)
                if scene is not None and M > 0:
                    free_phase = False  # the polish keeps clear from the closest iterate
                    pushing = False
                    force_restart = False
                    _, contact = clearances(st.x, obstacles, seg, margin, ws.frames, con)
            it += 1
            continue
        if scene is not None and free_phase and pushing:
            jacobian_at(st.x, run, ws.frames, ws.jac, seg)
            solved, norm = push_step(st.x, ws.jac.J, ws.pose.V, st.dy, run.free, seg, params,
                                     obstacles, margin, ws.frames, con)
            if solved and not stalled(st.stall, norm, params):
                if not advance(method, params, st.x, st.x_new, st.dy, st.dl, st.L):
                    status = STATUS_NON_FINITE
                    break
                if limited is not None and run.limited and own_limits:
                    enforce_limits(st.x_new, st.x, st.L, limits, ws.lim)
                for j in range(st.x.shape[0]):
                    st.x[j] = st.x_new[j]
                it += 1
                continue
            free_phase = False  # stuck
            pushing = False
            if start_clear:  # keep clear from the phase's start instead
                on_bound, contact = back_to_phase_start(st, con, limits, ws, obstacles,
                                                        margin, limited)
                it += 1
                continue
            force_restart = True
        if scene is not None and force_restart and not restarts_on_stall(method, params):
            on_bound, contact = back_to_phase_start(st, con, limits, ws, obstacles, margin,
                                                    limited)
            collided = True  # no clear start, and no restart to find one
            err, pos, rot, res = measure(st.x, run, ws.frames, ws.pose)
            lerr = length_error(st, seg, run.free) * run.u
            break
        polishing = st.polish[POLISH_ACTIVE] != 0.0
        if not polishing and restarts_on_stall(method, params) and (
                force_restart or stalled(st.stall, res, params)):
            if scene is not None and M > 0:
                for j in range(st.x.shape[0]):  # clear if any is: where to stay if no
                    con.xs[j] = con.x0[j] if free_phase or force_restart else st.x[j]
            force_restart = False
            restart(st.stall, st.x, st.L.shape[0], st.L, params, seg)
            if limited is not None:
                on_bound = run.limited and enforce_limits_from_straight(st.x, st.L, limits,
                                                                        ws.lim)
                if scene is not None and M > 0:
                    start_clear, on_bound, contact, how = clear_start(
                        st.stall, st.x, con.xs, st.L, params, limits, ws.lim, obstacles,
                        margin, ws.frames, con, draws, not inserted, ws.pose.pD)
                    if how == FALLBACK and inserted:  # the inserted start's phases failed:
                        start_clear = False  # free phases from fresh draws, as without one
                    inserted = inserted or how == INSERTED or how == TRIED  # once
                    if not start_clear:  # a fresh start all the same, for a free phase
                        draws = FEW_DRAWS  # a cramped scene: later restarts draw fewer
                        restart(st.stall, st.x, st.L.shape[0], st.L, params, seg)
                        on_bound = enforce_limits_from_straight(st.x, st.L, limits, ws.lim)
                    begin_free_phase(st.x, con)
                    free_phase = True
                    pushing = False
                    phase_from = it + 1
            it += 1
            continue
        jacobian_at(st.x, run, ws.frames, ws.jac, seg)
        if polishing and not run.free:  # Newton steps (the frames are overwritten)
            newton_step(st.polish, st.x, run.task, ws.pose, ws.frames, ws.jac, ws.polish, st.dy)
        else:
            rule = step_rule(method, params, res, polishing, st.polish)
            if scene is not None and free_phase and not own_limits:
                take_step(rule, ws.jac.J, ws.pose.V, st.d, ws.step, st.dy, st.dl, paper)
            elif scene is not None and run.limited:
                step_within_limits(rule, on_bound, ws, limits, paper,
                                   contact and not free_phase, con, run.free)
            elif limited is not None and run.limited:
                step_within_limits(rule, on_bound, ws, limits, paper, False, None, run.free)
            else:
                take_step(rule, ws.jac.J, ws.pose.V, st.d, ws.step, st.dy, st.dl, paper)
        if not advance(method, params, st.x, st.x_new, st.dy, st.dl, st.L):
            status = STATUS_NON_FINITE
            break
        if scene is not None and free_phase and not own_limits:
            pass  # nothing to clamp, the scene kept only at the phase's end
        elif limited is not None and run.limited:
            on_bound = enforce_limits(st.x_new, st.x, st.L, limits, ws.lim)
            if scene is not None and M > 0 and not free_phase:
                moved, cut_on_bound, contact = keep_clear(st.x_new, st.x, st.L, limits,
                                                          ws.lim, obstacles, margin,
                                                          ws.frames, con)
                if moved:
                    on_bound = cut_on_bound
                framed = True  # keep_clear's last query was at st.x_new as it ends
        for j in range(st.x.shape[0]):
            st.x[j] = st.x_new[j]
        it += 1
    outcome, err, pos, rot, lerr = finish(run, thresholds, (err, pos, rot, lerr), res, ws,
                                          limits, limited, paper)
    leave_units(st.x, run.u, x)
    if outcome != STATUS_MAX_ITERATIONS:
        status = outcome
    if collided:
        status = STATUS_COLLISION
    return status, it, err, lerr, pos, rot


@njit(cache=True, inline="always")
def begin_free_phase(x, con):
    """Start a free phase from ``x`` (3n,), kept in ``con.x0``: lm first steps without
    the scene, and only if its answer collides (or the phase runs out of iterations)
    starts again from ``x`` keeping clear (if ``x`` is clear)."""
    for j in range(x.shape[0]):
        con.x0[j] = x[j]


@njit(cache=True, inline="always")
def back_to_phase_start(st, con, limits, ws, obstacles, margin, limited):
    """``st.x`` back to the free phase's clear start ``con.x0``, the stall record's
    progress reset; returns ``(on_bound, in_contact)`` there."""
    for j in range(st.x.shape[0]):
        st.x[j] = con.x0[j]
    reset_progress(st.stall)
    on_bound = False
    if limited is not None:
        on_bound = enforce_limits_afresh(st.x, st.x, st.L, limits, ws.lim)
    _, contact = clearances(st.x, obstacles, limits.segments, margin, ws.frames, con)
    return on_bound, contact


@njit(cache=True, inline="always")
def redundant(run, seg, m):
    """Whether the task leaves the unknowns freedom: more of them (the free lengths
    counted only for extensible segments) than it constrains (pose 6, pointing 5,
    position 3)."""
    n = seg.shape[0]
    unknowns = 2 * n
    if m > 2 * n:
        for i in range(n):
            if seg[i, SEG_FREE] != 0.0:
                unknowns += 1
    kind = run.task.kind
    return unknowns > (3 if kind == TASK_POSITION else 5 if kind == TASK_POINTING else 6)


@njit(cache=True, inline="always")
def coil_refused(run, method, params, x, seg):
    """Whether lm searches on from the converged ``x``: a segment is bent past a turn,
    which is no success (unless the options count it), and lm can restart."""
    return (not run.coil_success and restarts_on_stall(method, params)
            and coiled(x, seg.shape[0], seg))


@njit(cache=True, inline="always")
def polish_from(run, st, scene):
    """The iteration at which lm's polish starts (-1: never): the run's, but never with
    a scene while no clear iterate has been found (its closest iterate is a clear one)."""
    if scene is not None and not st.best[0] < math.inf:
        return -1
    return run.polish_from


@njit(cache=True, inline="always")
def run_options(method, params):
    """The :class:`Run` of ``method`` with the options ``params``."""
    max_iter = int(params[PARAM_MAX_ITER])
    keep_best = params[PARAM_BEST] != 0.0
    polish_steps = int(params[PARAM_LM_POLISH])
    polish_from = max_iter - polish_steps
    polishes = (keep_best and restarts_on_stall(method, params) and polish_steps > 0
                and polish_from >= polish_steps)
    return Run(params[PARAM_LENGTH_UNIT], max_iter, int(params[PARAM_MAIN_TOL]), keep_best,
               params[PARAM_CANONICAL] != 0.0, params[PARAM_LIMITED] != 0.0,
               params[PARAM_FREE_LENGTHS] != 0.0, task_settings(params),
               polish_from if polishes else -1,
               varies_lengths(method) and params[PARAM_FREE_LENGTHS] == 0.0,
               params[PARAM_COIL_SUCCESS] != 0.0)


@njit(cache=True, inline="always")
def measure(x, run, frames, pose, framed=False):
    """The frames at ``x`` (unless ``framed``: they are already) and its error twist (or
    weighted task residual) in ``pose.V``; returns ``(e_V, position error, rotation
    error, residual)``, the position error in the caller's units, ``residual`` the norm
    of ``pose.V`` (``e_V`` for the plain pose)."""
    n = x.shape[0] // 3
    Rs, ps = frames.Rs, frames.ps
    if not framed:
        chain_frames(x, n, Rs, ps, frames.cache, frames.Rseg, frames.pseg)
    error_twist(pose.RD, pose.pD, Rs[n], ps[n], pose.M3, pose.V)
    if run.task.tasked:
        err, pos, rot, res = task_measures(run.task, pose, Rs[n], ps, n)
    else:
        err, pos, rot = tip_measures(pose.V, pose.pD, ps, n)
        res = err
    return err, pos * run.u, rot, res


@njit(cache=True, inline="always")
def jacobian_at(x, run, frames, jac, seg):
    """The Jacobian of the task at ``x`` (frames evaluated) into ``jac.J``; with free
    lengths in bending angles, inextensible segments' length columns zero."""
    n = x.shape[0] // 3
    J = jac.J
    Rs, ps = frames.Rs, frames.ps
    chain_jacobian(x, n, Rs, ps, frames.cache, J.shape[1], J, jac.local, jac.glob)
    task = run.task
    if task.tasked:
        task_jacobian(task.kind, task.w_rot, task.w_pos, Rs[n], ps[n], J, J.shape[1])
    if run.free:
        bending_coordinates(J, x, n)
        fix_lengths(J, n, seg)


@njit(cache=True, inline="always")
def step_within_limits(rule, on_bound, ws, limits, paper, contact, con, free):
    """The step ``dy`` (and ``dl``) of ``rule`` (:func:`ccik._kernels.solve.steps.take_step`),
    again without the variables, actuator displacements and obstacle contacts a limit or
    the scene blocks (active sets, :mod:`ccik._kernels.solve.limits`,
    :mod:`ccik._kernels.solve.collisions`) until none is newly blocked; ``con`` is the
    contacts' scratch, or None (no scene: that code is not compiled)."""
    st, J, V, lim, cache = ws.state, ws.jac.J, ws.pose.V, ws.lim, ws.frames.cache
    n, m = st.L.shape[0], st.dy.shape[0]
    seg = limits.segments
    if on_bound or contact:  # hold what the steepest descent J^T V pushes against
        reset_actuator_set(lim.active)
        descent_direction(J, V, m, st.dy)
        if on_bound:
            hold_actuators(J, st.x, st.dy, limits, lim, cache)
        if con is not None and contact:
            reset_contacts(con)
            hold_contacts(J, st.x, st.dy, free, seg, ws.frames, con, lim.active, lim.q)
    while True:  # once, or again without variables blocked by a limit
        take_step(rule, J, V, st.d, ws.step, st.dy, st.dl, paper)
        blocked = freeze_blocked(J, st.x, st.dy, n, m, seg)
        if on_bound and hold_actuators(J, st.x, st.dy, limits, lim, cache):
            blocked = True
        if con is not None and contact and hold_contacts(J, st.x, st.dy, free, seg, ws.frames,
                                                         con, lim.active, lim.q):
            blocked = True
        if not blocked:
            break


@njit(cache=True)
def enter_units(L, target, x0, u, state, pose):
    """The problem in kernel units: ``state.L = L / u``, ``state.x`` from ``x0``, the
    target into ``pose``."""
    n = L.shape[0]
    Ln, xn, RD, pD = state.L, state.x, pose.RD, pose.pD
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
def leave_units(xn, u, x):
    """``x`` in the caller's units from the kernel's ``xn``."""
    n = xn.shape[0] // 3
    for i in range(n):
        x[i] = xn[i] / u
        x[n + i] = xn[n + i]
        x[2 * n + i] = xn[2 * n + i] * u


@njit(cache=True)
def reset_records(first_hit, pose_first_hit, history, state):
    for k in range(first_hit.shape[0]):
        first_hit[k] = -1
        pose_first_hit[k] = -1
    for i in range(history.shape[0]):
        for j in range(history.shape[1]):
            history[i, j] = np.nan
    reset_stall(state.stall)
    state.best[0] = math.inf
    reset_polish(state.polish)


@njit(cache=True, inline="always")
def length_error(state, seg, free):
    """``max |L - l|`` over the inextensible segments, in kernel units; leaves
    ``state.d = L - l`` (0 for extensible segments, whose lengths are unknowns)."""
    Ln, xn, d = state.L, state.x, state.d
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
def record_iterate(history, it, xn, u, err):
    n = xn.shape[0] // 3
    for i in range(n):
        history[it, i] = xn[i] / u
        history[it, n + i] = xn[n + i]
        history[it, 2 * n + i] = xn[2 * n + i] * u
    history[it, 3 * n] = err


@njit(cache=True)
def closeness(run, thresholds, measures, res):
    """How far an iterate of ``measures = (e_V, position, rotation, lengths)`` and
    weighted residual norm ``res`` is from success: ``max measure / bound`` (main
    tolerance) for the plain pose; for other tasks and weights the task's own measure,
    the weighted residual (with the length error in kernel units)."""
    err, pos, rot, lerr = measures
    if run.task.tasked:
        return math.hypot(res, lerr / run.u)
    return distance_to_success(thresholds, run.main, err, pos, rot, lerr)


@njit(cache=True, inline="always")
def track_closest(run, thresholds, measures, res, state):
    """Keep the iterate ``state.x`` closest to success (:func:`closeness`) in
    ``state.x_best`` and its record ``state.best`` = [closeness, e_V, position,
    rotation, lengths]."""
    dist = closeness(run, thresholds, measures, res)
    best = state.best
    if dist < best[0]:
        best[0] = dist
        best[1], best[2], best[3], best[4] = measures
        xn, x_best = state.x, state.x_best
        for j in range(xn.shape[0]):
            x_best[j] = xn[j]


@njit(cache=True)
def finish(run, thresholds, measures, res, ws, limits, limited, paper):
    """Choose the returned configuration in ``ws.state.x`` (the last iterate, else the
    closest one; the robot's own lengths after virtual ones; canonical form); returns
    ``(outcome, its measures)``, ``outcome`` a ``STATUS_*``: converged, coiled (converged,
    but a segment without a bending limit is bent past a turn, when that is not a
    success) or max-iterations (not converged). ``state.x_new`` is scratch; the frames
    and the pose are overwritten; ``limited``, ``paper`` as in :func:`solve_one`."""
    state, frames, pose = ws.state, ws.frames, ws.pose
    xn, x_best, x_raw, best = state.x, state.x_best, state.x_new, state.best
    n = xn.shape[0] // 3
    err, pos, rot, lerr = measures
    success = succeeds(thresholds, run.main, err, pos, rot, lerr)
    if run.keep_best and not success and best[0] < closeness(run, thresholds, measures, res):
        for j in range(3 * n):
            xn[j] = x_best[j]
        err, pos, rot, lerr = best[1], best[2], best[3], best[4]
        success = succeeds(thresholds, run.main, err, pos, rot, lerr)
    if paper is not None and run.virtual:  # the robot's configuration: its lengths,
        for i in range(n):                 # within its limits
            xn[2 * n + i] = state.L[i]
        if limited is not None and run.limited:
            enforce_limits_afresh(xn, xn, state.L, limits, ws.lim)
        err, pos, rot, _ = measure(xn, run, frames, pose)
        success = succeeds(thresholds, run.main, err, pos, rot, lerr)
    if run.canonical:
        for j in range(3 * n):
            x_raw[j] = xn[j]
        if canonicalize(xn, n):
            c_err, c_pos, c_rot, _ = measure(xn, run, frames, pose)
            c_success = succeeds(thresholds, run.main, c_err, c_pos, c_rot, lerr)
            if success and not c_success:  # rounding of the same arcs: keep the raw form
                for j in range(3 * n):
                    xn[j] = x_raw[j]
            else:
                err, pos, rot, success = c_err, c_pos, c_rot, c_success
    if not success:
        return STATUS_MAX_ITERATIONS, err, pos, rot, lerr
    if not run.coil_success and coiled(xn, n, limits.segments):
        return STATUS_COILED, err, pos, rot, lerr
    return STATUS_CONVERGED, err, pos, rot, lerr


@njit(cache=True)
def meets_on_robot(run, thresholds, lerr, state, ws):
    """Whether the iterate ``state.x`` with the robot's lengths instead of its virtual ones
    meets the success criterion (``lerr`` the virtual gap); the frames and the residual
    of ``state.x`` are restored (``state.x_new`` is scratch)."""
    xn, xr, Ln = state.x, state.x_new, state.L
    n = Ln.shape[0]
    for j in range(2 * n):
        xr[j] = xn[j]
    for i in range(n):
        xr[2 * n + i] = Ln[i]
    err, pos, rot, _ = measure(xr, run, ws.frames, ws.pose)
    ok = succeeds(thresholds, run.main, err, pos, rot, lerr)
    measure(xn, run, ws.frames, ws.pose)
    return ok


@njit(cache=True)
def coiled(x, n, seg):
    """Whether a segment without a bending limit is bent past a turn, ``|kappa l| > 2
    pi``: coiled onto itself, which no real segment can take."""
    for i in range(n):
        if math.isinf(seg[i, SEG_BENDING]) and abs(x[i] * x[2 * n + i]) > COIL_ANGLE:
            return True
    return False
