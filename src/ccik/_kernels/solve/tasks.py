"""What a solve drives to zero: the residual and Jacobian rows of each task type.

Every method works on a 6-vector residual ``V`` and the 6-row Jacobian ``J`` whose
rows are ``[omega; v]``; a task other than the full pose rewrites both in place, so
every method, driver and step supports every task unchanged:

* ``TASK_POSE``: the error twist ``V = log(T_D T_e^-1)`` and the spatial Jacobian
  (the paper's); with weights other than 1, a weighted pose: the rotation vector of
  ``R_D R_e^T`` (the twist's first three rows) scaled by ``w_rot`` and the position
  error ``p_D - p_e`` (rows as for the position task) scaled by ``w_pos``, so the
  weights trade the tip's distance against its rotation (the twist's own translation
  rows mix the two through the lever arm).
* ``TASK_POSITION``: ``V = [0; p_D - p_e]``; the tip point moves by
  ``dp = v + omega x p_e``, so the rows become ``[0; J_v - [p_e]x J_omega]``.
* ``TASK_POINTING``: position as above, and for the tip's z axis ``z_e`` the rotation
  vector ``rho`` of the smallest rotation taking ``z_e`` to the target direction
  ``z_D`` (``|rho|`` is the pointing angle); ``z_e`` moves by ``omega x z_e``, which
  rotation about ``z_e`` leaves alone, so the rotation rows become
  ``(I - z_e z_e^T) J_omega``. Rotation about the tip axis is free (5 DoF).

The measures (:func:`ccik._kernels.solve.convergence.tip_measures`) are taken on the
unweighted residual, so they are the task's own errors whatever the weights: the
rotation measure is the rotation angle (pose), the pointing angle (pointing) or 0
(position, no rotation), and ``e_V`` is the error twist's norm (pose) or the unweighted
residual's (position, pointing). The weighted residual's norm is what the methods
drive down (damping, stalls, the closest iterate).
"""

import math
from collections import namedtuple

from numba import njit

from ccik._kernels.solve.convergence import tip_measures
from ccik._kernels.solve.params import PARAM_TASK, PARAM_WEIGHT_POSITION, PARAM_WEIGHT_ROTATION

TASK_POSE = 0
TASK_POSITION = 1
TASK_POINTING = 2

TaskSettings = namedtuple("TaskSettings", "kind w_rot w_pos tasked")
"""The task of a solve (:func:`task_settings`): its ``TASK_*`` kind, the weights, and
whether it rewrites the plain pose's residual and Jacobian at all."""


@njit(cache=True, inline="always")
def task_settings(params):
    """The :class:`TaskSettings` ``(task, w_rot, w_pos, tasked)``; ``tasked`` is False for
    the plain pose, whose residual and Jacobian are used as computed."""
    task = int(params[PARAM_TASK])
    w_rot = params[PARAM_WEIGHT_ROTATION]
    w_pos = params[PARAM_WEIGHT_POSITION]
    return TaskSettings(task, w_rot, w_pos, task != TASK_POSE or w_rot != 1.0 or w_pos != 1.0)


@njit(cache=True)
def task_residual(task, RD, pD, Re, pe, V):
    """Overwrite the error twist ``V`` (6,) with the residual of ``task`` (unweighted)
    for the target ``(RD, pD)`` and the tip ``(Re, pe)`` (for the pose: the weighted
    pose's rows)."""
    for i in range(3):
        V[3 + i] = pD[i] - pe[i]
    if task == TASK_POSE:
        return
    if task == TASK_POSITION:
        V[0] = 0.0
        V[1] = 0.0
        V[2] = 0.0
        return
    ze0, ze1, ze2 = Re[0, 2], Re[1, 2], Re[2, 2]
    zd0, zd1, zd2 = RD[0, 2], RD[1, 2], RD[2, 2]
    c0 = ze1 * zd2 - ze2 * zd1
    c1 = ze2 * zd0 - ze0 * zd2
    c2 = ze0 * zd1 - ze1 * zd0
    s = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    cos_angle = ze0 * zd0 + ze1 * zd1 + ze2 * zd2
    angle = math.atan2(s, cos_angle)
    if s > 1e-300:
        f = angle / s
    elif cos_angle > 0.0:
        f = 1.0  # aligned: rho = 0
    else:  # opposite: half a turn about any axis normal to z_e (here: x_e)
        c0, c1, c2 = Re[0, 0], Re[1, 0], Re[2, 0]
        f = math.pi
    V[0] = f * c0
    V[1] = f * c1
    V[2] = f * c2


@njit(cache=True)
def weigh_residual(w_rot, w_pos, V):
    """Scale the rotation rows of ``V`` by ``w_rot`` and the translation rows by
    ``w_pos`` (position tasks have no rotation rows to scale)."""
    for i in range(3):
        V[i] *= w_rot
        V[3 + i] *= w_pos


@njit(cache=True)
def task_jacobian(task, w_rot, w_pos, Re, pe, J, cols):
    """Rewrite the spatial Jacobian ``J`` (6, >= cols) into the rows of ``task``,
    weighted; see the module doc."""
    for j in range(cols):
        w0, w1, w2 = J[0, j], J[1, j], J[2, j]
        J[3, j] += w1 * pe[2] - w2 * pe[1]  # velocity of the tip point
        J[4, j] += w2 * pe[0] - w0 * pe[2]
        J[5, j] += w0 * pe[1] - w1 * pe[0]
        if task == TASK_POSITION:
            J[0, j] = 0.0
            J[1, j] = 0.0
            J[2, j] = 0.0
        elif task == TASK_POINTING:
            z0, z1, z2 = Re[0, 2], Re[1, 2], Re[2, 2]
            along = w0 * z0 + w1 * z1 + w2 * z2
            J[0, j] = w0 - along * z0
            J[1, j] = w1 - along * z1
            J[2, j] = w2 - along * z2
        for r in range(3):
            J[r, j] *= w_rot
            J[3 + r, j] *= w_pos


@njit(cache=True)
def task_measures(task, pose, Re, ps, n):
    """Turn the error twist in ``pose.V`` into the weighted residual of ``task`` (a
    :class:`TaskSettings`) for the target ``pose.RD``, ``pose.pD`` (a
    :class:`ccik._kernels.solve.workspace.Pose`) and the tip ``Re``, ``ps[n]``; returns
    ``(e_V, position error, rotation error, weighted residual norm)``: the task's own
    (unweighted) errors, whatever the weights, and the norm the method drives down.
    ``e_V`` is the error twist's norm for the pose and the unweighted residual's norm
    for the position and pointing tasks."""
    V = pose.V
    twist = 0.0
    for i in range(6):
        twist += V[i] * V[i]
    task_residual(task.kind, pose.RD, pose.pD, Re, ps[n], V)
    err, pos, rot = tip_measures(V, pose.pD, ps, n)
    if task.kind == TASK_POSE:
        err = math.sqrt(twist)
    weigh_residual(task.w_rot, task.w_pos, V)
    acc = 0.0
    for i in range(6):
        acc += V[i] * V[i]
    return err, pos, rot, math.sqrt(acc)
