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

Units: the loop works in lengths divided by the robot's length unit ``u``
(``PARAM_LENGTH_UNIT``, the mean nominal segment length): curvatures are
``kappa u``, lengths ``l / u`` and target positions ``p / u``, so the error
twist, its norm ``e_V``, the Jacobian, lm's damping and restart test are
dimensionless and a robot scaled by s (with its targets) takes the same
iterations. At ``u = 1`` (the paper's unit segments) nothing is rescaled.
Inputs and outputs are in the caller's units.

Convergence: each iteration measures ``e_V``, the tip's position error
``|p_D - p_e|`` [length], its rotation error (the angle of ``R_D R_e^T``,
which is ``|omega|`` of the error twist) [rad] and ``max |l - L|`` [length].
Row k of ``thresholds`` (T, 4) bounds these four (``inf`` = not tested):
tolerance k is met by the pose when the first three are below their bounds,
and fully when the fourth is too. The row ``PARAM_MAIN_TOL`` is the success
criterion.

Output: the returned configuration is the last iterate, or, when
``PARAM_BEST`` is set and the run did not converge, the iterate closest to
success (smallest ``max_j measure_j / bound_j`` of the main row). With
``PARAM_CANONICAL`` set, every segment is returned with ``kappa >= 0`` (an arc
``(kappa, phi)`` is the same as ``(-kappa, phi + pi)``) and ``phi`` wrapped to
``(-pi, pi]``; a straight segment keeps its plane, wrapped. The measures
returned are those of the returned configuration.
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
PARAM_LENGTH_UNIT = 6
PARAM_MAIN_TOL = 7
PARAM_BEST = 8
PARAM_CANONICAL = 9
N_PARAMS = 10

# Columns of the ``thresholds`` array: what each tolerance bounds.
BOUND_TWIST = 0
BOUND_POSITION = 1
BOUND_ROTATION = 2
BOUND_LENGTHS = 3
N_BOUNDS = 4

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
def tip_measures(RD, pD, Rs, ps, n, M3, V):
    """``(e_V, position error, rotation error)`` of the frames ``Rs``, ``ps``
    against the target ``(RD, pD)``; writes the error twist into ``V``."""
    error_twist(RD, pD, Rs[n], ps[n], M3, V)
    rot2 = V[0] * V[0] + V[1] * V[1] + V[2] * V[2]
    err = math.sqrt(rot2 + V[3] * V[3] + V[4] * V[4] + V[5] * V[5])
    d0 = pD[0] - ps[n, 0]
    d1 = pD[1] - ps[n, 1]
    d2 = pD[2] - ps[n, 2]
    return err, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), math.sqrt(rot2)


@njit(cache=True)
def meets(thresholds, k, err, pos, rot):
    """Whether the pose measures meet the bounds of tolerance ``k``."""
    return (err < thresholds[k, BOUND_TWIST] and pos < thresholds[k, BOUND_POSITION]
            and rot < thresholds[k, BOUND_ROTATION])


@njit(cache=True)
def distance_to_success(thresholds, k, err, pos, rot, lerr):
    """``max_j measure_j / bound_j`` over the finite bounds of row ``k`` (< 1: met)."""
    out = 0.0
    values = (err, pos, rot, lerr)
    for j in range(N_BOUNDS):
        bound = thresholds[k, j]
        if math.isfinite(bound):
            out = max(out, values[j] / bound)
    return out


@njit(cache=True)
def canonical_arc(kappa, phi):
    """``(|kappa|, plane)`` of the arc ``(kappa, phi)`` with the plane in (-pi, pi].

    ``(kappa, phi)`` and ``(-kappa, phi + pi)`` are the same arc. An angle
    already in range is shifted by pi at most; one outside (a run's planes can
    drift to 1e8 rad) is reduced by ``atan2(sin, cos)``, whose argument
    reduction is exact, unlike subtracting multiples of a rounded 2 pi.
    """
    flip = kappa < 0.0
    if -math.pi < phi <= math.pi:
        if flip:
            phi = phi + math.pi if phi <= 0.0 else phi - math.pi
    else:
        s = math.sin(phi)
        c = math.cos(phi)
        if flip:
            s = -s
            c = -c
        phi = math.atan2(s, c)
    if phi <= -math.pi:
        phi = math.pi
    return abs(kappa), phi


@njit(cache=True)
def canonicalize(x, n):
    """Every segment of ``x`` in canonical form (:func:`canonical_arc`); returns
    whether ``x`` changed."""
    changed = False
    for i in range(n):
        kappa, phi = canonical_arc(x[i], x[n + i])
        if kappa != x[i] or phi != x[n + i]:
            changed = True
        x[i] = kappa
        x[n + i] = phi
    return changed


@njit(cache=True)
def solve_one(method, L, target, x0, beta, damping, rcond, max_iter, thresholds,
              x, first_hit, pose_first_hit, history, params):
    """Solve one target; returns ``(status, iterations, error, length_error,
    position_error, rotation_error)`` of the returned configuration.

    Parameters
    ----------
    method : int, one of the ``METHOD_*`` ids.
    L : (n,) nominal lengths. target : (4, 4) pose T_D. x0 : (3n,) start.
    beta, damping, rcond : step factor, DLS damping, pseudo-inverse cutoff.
    max_iter : maximum number of steps.
    thresholds : (T, 4) bounds of each recorded tolerance (see the module doc).
    x : (3n,) output configuration. first_hit, pose_first_hit : (T,) outputs,
    first iteration meeting tolerance k fully (resp. by the pose alone), -1 if
    never.
    history : (max_iter + 1, 3n + 1) rows ``[x, e_V]`` per iteration, or
    shape (0, *) to record nothing. Rows after the last iteration are NaN.
    params : (N_PARAMS,) options (``PARAM_*``). Lengths are in the caller's
    units; ``params[PARAM_LENGTH_UNIT]`` is the robot's length unit.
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
    u = params[PARAM_LENGTH_UNIT]
    main = int(params[PARAM_MAIN_TOL])
    keep_best = params[PARAM_BEST] != 0.0
    canonical = params[PARAM_CANONICAL] != 0.0
    best = math.inf
    stalled = 0
    restarts = 0
    n_cols = 3 * n if is_vvl else m
    n_tols = thresholds.shape[0]
    record = history.shape[0] > 0

    # Dimensionless problem: lengths in units of u.
    Ln = np.empty(n)
    for i in range(n):
        Ln[i] = L[i] / u
    xn = np.empty(3 * n)
    for i in range(n):
        xn[i] = x0[i] * u
        xn[n + i] = x0[n + i]
        xn[m + i] = x0[m + i] / u
    RD = np.ascontiguousarray(target[:3, :3])
    pD = np.empty(3)
    for i in range(3):
        pD[i] = target[i, 3] / u

    # Kinematics.
    Rs, ps, cache, Rseg, pseg = frames_workspace(n)
    local = np.empty((3, 6))
    glob = np.empty(6)
    J = np.empty((6, n_cols))
    M3 = np.empty((3, 3))
    V = np.empty(6)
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
    # Closest iterate to success (PARAM_BEST).
    x_best = np.empty(3 * n)
    closest = math.inf
    best_measures = (math.inf, math.inf, math.inf, math.inf)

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
    pos = 0.0
    rot = 0.0
    while True:
        chain_frames(xn, n, Rs, ps, cache, Rseg, pseg)
        err, pos, rot = tip_measures(RD, pD, Rs, ps, n, M3, V)
        pos = pos * u
        lerr = 0.0
        for i in range(n):
            d[i] = Ln[i] - xn[m + i]
            if abs(d[i]) > lerr:
                lerr = abs(d[i])
        lerr = lerr * u
        if record:
            for i in range(n):
                history[it, i] = xn[i] / u
                history[it, n + i] = xn[n + i]
                history[it, m + i] = xn[m + i] * u
            history[it, 3 * n] = err
        done = True
        for k in range(n_tols):
            if meets(thresholds, k, err, pos, rot):
                if pose_first_hit[k] < 0:
                    pose_first_hit[k] = it
                if first_hit[k] < 0 and lerr < thresholds[k, BOUND_LENGTHS]:
                    first_hit[k] = it
            if first_hit[k] < 0:
                done = False
        if keep_best:
            dist = distance_to_success(thresholds, main, err, pos, rot, lerr)
            if dist < closest:
                closest = dist
                best_measures = (err, pos, rot, lerr)
                for j in range(3 * n):
                    x_best[j] = xn[j]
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
                restart_configuration(xn, n, Ln, seed, restarts,
                                      min(restart_range, bending_limit))
                best = math.inf
                stalled = 0
                it += 1
                continue

        chain_jacobian(xn, n, Rs, ps, cache, n_cols, J, local, glob)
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
            x_new[j] = xn[j] + step * dy[j]
            if not math.isfinite(x_new[j]):
                finite = False
        if is_lm:
            for i in range(n):
                limit = bending_limit / abs(Ln[i])
                if x_new[i] > limit:
                    x_new[i] = limit
                elif x_new[i] < -limit:
                    x_new[i] = -limit
        for i in range(n):
            x_new[m + i] = xn[m + i] + beta * dl[i] if is_vvl else xn[m + i]
            if not math.isfinite(x_new[m + i]):
                finite = False
        if not finite:
            status = STATUS_NON_FINITE
            break
        for j in range(3 * n):
            xn[j] = x_new[j]
        it += 1

    success = meets(thresholds, main, err, pos, rot) and lerr < thresholds[main, BOUND_LENGTHS]
    if keep_best and not success and closest < distance_to_success(thresholds, main, err, pos,
                                                                   rot, lerr):
        for j in range(3 * n):
            xn[j] = x_best[j]
        err, pos, rot, lerr = best_measures
        success = meets(thresholds, main, err, pos, rot) and \
            lerr < thresholds[main, BOUND_LENGTHS]
    if canonical:
        for j in range(3 * n):
            x_new[j] = xn[j]
        if canonicalize(xn, n):
            chain_frames(xn, n, Rs, ps, cache, Rseg, pseg)
            c_err, c_pos, c_rot = tip_measures(RD, pD, Rs, ps, n, M3, V)
            c_pos = c_pos * u
            c_success = meets(thresholds, main, c_err, c_pos, c_rot) and \
                lerr < thresholds[main, BOUND_LENGTHS]
            if success and not c_success:  # rounding of the same arcs: keep the raw form
                for j in range(3 * n):
                    xn[j] = x_new[j]
            else:
                err, pos, rot, success = c_err, c_pos, c_rot, c_success
    for i in range(n):
        x[i] = xn[i] / u
        x[n + i] = xn[n + i]
        x[m + i] = xn[m + i] * u
    if success:
        status = STATUS_CONVERGED
    return status, it, err, lerr, pos, rot
